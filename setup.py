"""The compiled part of sinergy: the heuristics' core (``sinergy.heuristics._relaxed``, C).

Everything else is in pyproject.toml. The extension is optional: where no C compiler is found,
``pip install .`` still installs sinergy, whose heuristics then run in pure Python (the reference
implementation), with a warning when first used.
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "sinergy.heuristics._relaxed",
            ["src/sinergy/heuristics/_relaxed.c"],
            extra_compile_args=["-O2"],
            optional=True,
        )
    ]
)

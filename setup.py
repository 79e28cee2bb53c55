"""The compiled parts of sinergy: the heuristics' core (``sinergy.heuristics._relaxed``, C), the
lifted successor generator's join loop (``sinergy.compile._successors``, C), the width searches'
novelty tables (``sinergy.search._novelty``, C) and the first generation's random programs
(``sinergy.gp._programs``, C).

Everything else is in pyproject.toml. The extensions are optional: where no C compiler is found,
``pip install .`` still installs sinergy, whose heuristics then run in pure Python (the reference
implementation), and so do its successor generators, with a warning when first used, and its
novelty tables and its random programs (the same values and programs, computed in Python).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "sinergy.heuristics._relaxed",
            ["src/sinergy/heuristics/_relaxed.c"],
            extra_compile_args=["-O2"],
            optional=True,
        ),
        Extension(
            "sinergy.compile._successors",
            ["src/sinergy/compile/_successors.c"],
            extra_compile_args=["-O2"],
            optional=True,
        ),
        Extension(
            "sinergy.search._novelty",
            ["src/sinergy/search/_novelty.c"],
            extra_compile_args=["-O2"],
            optional=True,
        ),
        Extension(
            "sinergy.gp._programs",
            ["src/sinergy/gp/_programs.c"],
            extra_compile_args=["-O2"],
            optional=True,
        ),
    ]
)

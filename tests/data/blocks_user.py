"""Blocksworld with a hand, written the way the README's "Writing a domain" teaches: the shipped
example (``sinergy.domains.blocks``, ``sinergy solve blocks BLOCKS-6``) itself, operators with
typed parameters and plain World calls, no compile hooks, no candidates hooks, no fitness of its
own (the goal count), under the name of its PDDL twin ``blocks-user.pddl`` (for Fast Downward),
whose problems name ``blocks-user``.

A fresh copy of the shipped file's module: the built-in domain (``load_domain("blocks")``) is
not touched by the renaming.
"""

import importlib.util

_spec = importlib.util.find_spec("sinergy.domains.blocks")
assert _spec is not None and _spec.origin is not None
_spec = importlib.util.spec_from_file_location("_blocks_for_blocks_user", _spec.origin)
assert _spec is not None and _spec.loader is not None
shipped = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(shipped)

domain = shipped.domain
domain.name = "blocks-user"

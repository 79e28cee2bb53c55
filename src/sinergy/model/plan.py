"""Plans in IPC format: one ``(operator arg …)`` per line, then a cost line.

>>> print(format_plan([("put-in", ("o1", "b1")), ("move-briefcase", ("b1", "l2"))]), end="")
(put-in o1 b1)
(move-briefcase b1 l2)
; cost = 2 (unit cost)
>>> print(format_plan([("move-up-slow", ("slow0-0", "n0", "n2"))], cost=14), end="")
(move-up-slow slow0-0 n0 n2)
; cost = 14 (general cost)
>>> read_plan("(put-in o1 b1)\\n; a comment\\n(MOVE-BRIEFCASE b1 l2)\\n")
[('put-in', ('o1', 'b1')), ('move-briefcase', ('b1', 'l2'))]
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from ..errors import InputError

__all__ = ["Action", "format_plan", "read_plan"]

Action = tuple[str, tuple[str, ...]]

_STEP = re.compile(r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^()\s]+)((?:\s+[^()\s]+)*)\s*\)\s*(?:\[[^\]]*\])?\s*$")


def format_plan(plan: Sequence[Action], cost: float | None = None) -> str:
    """The IPC text of a plan; ``cost``: its action cost (None: unit cost, the number of steps)."""
    lines = ["(" + " ".join((name, *args)) + ")" for name, args in plan]
    if cost is None:
        lines.append(f"; cost = {len(plan)} (unit cost)")
    else:
        exact = cost if isinstance(cost, int) else int(cost) if float(cost).is_integer() else cost
        lines.append(f"; cost = {exact} (general cost)")
    return "\n".join(lines) + "\n"


def read_plan(text: str, *, file: str | None = None) -> list[Action]:
    """Read an IPC plan: steps ``(op a b)`` (optionally ``0: (op a b) [1]``); ``;`` comments."""
    plan: list[Action] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        m = _STEP.match(line)
        if m is None:
            raise InputError(
                f"not a plan step: {raw.strip()!r} (expected '(operator arg ...)')", file=file, line=number
            )
        plan.append((m.group(1).lower(), tuple(a.lower() for a in m.group(2).split())))
    return plan

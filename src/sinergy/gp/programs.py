"""Programs: flat post-order lists of codes, grown at random, measured, cut into subtrees.

Codes ``< n_ops`` are operators (of arity ``arity[c]``), codes ``>= n_ops`` terminals. A subtree
is a contiguous slice ending at its root.

>>> subtree_start([5, 6, 0, 7, 1], 4, n_ops=5, arity=[2, 2, 0, 0, 0])
0
>>> depth([5, 6, 0, 7, 1], 5, [2, 2, 0, 0, 0])
3
"""

from __future__ import annotations

import random
from collections.abc import Sequence

from .encoding import Encoding

__all__ = ["Program", "ProgramTooLarge", "depth", "random_program", "subtree_start"]

Program = list[int]


def subtree_start(program: Sequence[int], end: int, n_ops: int, arity: Sequence[int]) -> int:
    """Index of the first node of the subtree whose root is ``program[end]``.

    Codes ``>= n_ops`` are terminals; ``arity[c]`` is the arity of operator ``c``.
    """
    need = 1
    i = end + 1
    while need:
        i -= 1
        c = program[i]
        need += (arity[c] if c < n_ops else 0) - 1
    return i


def depth(program: Sequence[int], n_ops: int, arity: Sequence[int]) -> int:
    """Depth of a post-order program (a single terminal has depth 1)."""
    stack: list[int] = []
    push = stack.append
    for c in program:
        k = arity[c] if c < n_ops else 0
        if k == 0:
            push(1)
        elif k == 1:
            stack[-1] += 1
        else:
            d = max(stack[len(stack) - k :]) + 1
            del stack[len(stack) - k :]
            push(d)
    return stack[-1]


class ProgramTooLarge(Exception):
    """A random program grew past its ``give_up`` size."""


def random_program(
    rng: random.Random, enc: Encoding, max_depth: int, *, full: bool, give_up: int | None = None
) -> Program:
    """A random program of depth ≤ ``max_depth`` (exactly, along every branch, when ``full``).

    ``give_up``: raise :class:`ProgramTooLarge` as soon as it passes that many nodes (a full
    tree of depth 10 over 6-ary PDDL actions has 60 M nodes: it is abandoned, not built)."""
    functions = enc.functions
    leaves = len(enc.op_terminals) + (1 if enc.n_terminals else 0)
    out: Program = []

    def leaf() -> None:
        j = rng.randrange(leaves)
        if j < len(enc.op_terminals):
            out.append(enc.op_terminals[j])
        else:
            out.append(enc.terminal(rng.randrange(enc.n_terminals)))

    def grow(d: int) -> None:
        if d <= 1 or not functions:
            leaf()
            return
        if not full and rng.randrange(len(functions) + leaves) >= len(functions):
            leaf()
            return
        code = functions[rng.randrange(len(functions))]
        for _ in range(enc.arity[code]):
            grow(d - 1)
        out.append(code)
        if give_up is not None and len(out) > give_up:
            raise ProgramTooLarge

    grow(max_depth)
    return out

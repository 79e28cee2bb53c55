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
from types import ModuleType

from .encoding import Encoding

_compiled: ModuleType | None
try:
    from . import _programs as _compiled
except ImportError:  # built by pip install . (setup.py); without it the Python below grows them all
    _compiled = None

__all__ = ["Program", "ProgramTooLarge", "depth", "random_program", "random_program_reference", "subtree_start"]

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
    tree of depth 10 over 6-ary PDDL actions has 60 M nodes: it is abandoned, not built).

    The same program, from the same draws, as :func:`random_program_reference`: the first
    generation's trees (and the larger ones abandoned half-grown) are hundreds of thousands of
    nodes, most of a trivial problem's time to its first plan after the imports, and
    ``randrange`` is three Python calls a draw. A plain :class:`random.Random` (whose
    ``randrange(n)`` is a rejection loop over ``getrandbits(n.bit_length())``) grows them in C
    (:mod:`sinergy.gp._programs`, on the generator's own state, taken and put back) from depth
    :data:`COMPILED_FROM` on, where that pays for the state's round trip, and below it (or
    without the extension) by :func:`_grown_inline`; another generator by the reference."""
    leaves = len(enc.op_terminals) + (1 if enc.n_terminals else 0)
    if type(rng) is not random.Random or not _RANDBELOW_IS_GETRANDBITS or not leaves:
        return random_program_reference(rng, enc, max_depth, full=full, give_up=give_up)
    if _compiled is not None and max_depth >= COMPILED_FROM and enc.n_terminals < _COMPILED_CHOICES:
        return _grown_compiled(rng, enc, max_depth, full, give_up)
    return _grown_inline(rng, enc, max_depth, full, give_up)


_COMPILED_CHOICES = 1 << 32
"""The C grower draws from at most 2^32 choices (32-bit words of the generator); a task whose
terminals number more (types of many prime sizes: their least common multiple) grows inline."""

COMPILED_FROM = 5
"""The depth from which :func:`random_program` grows a tree in C: the generator's state (624
words) taken and put back costs about what a depth-4 tree's Python draws do."""


def _grown_compiled(rng: random.Random, enc: Encoding, max_depth: int, full: bool, give_up: int | None) -> Program:
    assert _compiled is not None
    version, state, gauss = rng.getstate()
    program, state = _compiled.grow(
        state, enc.functions, enc.op_terminals, enc.arity, enc.n_terminals, enc.n_ops, max_depth, full,
        -1 if give_up is None else give_up,
    )  # fmt: skip
    rng.setstate((version, state, gauss))
    if program is None:
        raise ProgramTooLarge
    return program


def _grown_inline(rng: random.Random, enc: Encoding, max_depth: int, full: bool, give_up: int | None) -> Program:
    """:func:`random_program_reference`'s tree, its draws ``randrange``'s own loop inline and its
    recursion a stack (for a plain :class:`random.Random` with a leaf to draw)."""
    functions, op_terminals, arity = enc.functions, enc.op_terminals, enc.arity
    leaves = len(op_terminals) + (1 if enc.n_terminals else 0)
    n_opt, n_terms, n_ops = len(op_terminals), enc.n_terminals, enc.n_ops
    nf = len(functions)
    nfl = nf + leaves
    kf, kfl, kl, kt = nf.bit_length(), nfl.bit_length(), leaves.bit_length(), n_terms.bit_length()
    bits = rng.getrandbits
    out: Program = []
    push = out.append
    codes: list[int] = []  # the open internal nodes, innermost last; the next node's depth
    left: list[int] = []  # is max_depth - len(codes), and left[i] children of codes[i] remain
    while True:
        if max_depth - len(codes) > 1 and nf:
            if full:
                inner = True
            else:
                r = bits(kfl)
                while r >= nfl:
                    r = bits(kfl)
                inner = r < nf
            if inner:
                r = bits(kf)
                while r >= nf:
                    r = bits(kf)
                codes.append(functions[r])
                left.append(arity[functions[r]])
                continue
        r = bits(kl)
        while r >= leaves:
            r = bits(kl)
        if r < n_opt:
            push(op_terminals[r])
        else:
            r = bits(kt)
            while r >= n_terms:
                r = bits(kt)
            push(n_ops + r)
        while codes:  # the nodes this leaf completes, innermost first
            left[-1] -= 1
            if left[-1]:
                break
            left.pop()
            push(codes.pop())
            if give_up is not None and len(out) > give_up:
                raise ProgramTooLarge
        else:
            return out


# ``randrange(n)`` is ``_randbelow(n)``, which is this rejection loop unless getrandbits is
# overridden (then random_program's tests, which compare it to the reference, say so)
_RANDBELOW_IS_GETRANDBITS = getattr(random.Random, "_randbelow", None) is getattr(
    random.Random, "_randbelow_with_getrandbits", 0
)


def random_program_reference(
    rng: random.Random, enc: Encoding, max_depth: int, *, full: bool, give_up: int | None = None
) -> Program:
    """:func:`random_program` as first written: recursive, one ``randrange`` a draw (the
    reference its tests compare it to, and what runs for another kind of ``rng``)."""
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

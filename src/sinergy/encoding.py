"""The encoding of Sections 4–5: a planning task seen as a GP problem.

* Operators of arity ≥ 1 are GP **functions**, operators of arity 0 are **terminals**.
* The supplementary terminals ``t1 … tn`` give the typeless closure: ``n`` is the least
  common multiple of the numbers of instances of the concepts operators take, and
  ``convert_to(t_i, T)`` is the ``((i - 1) mod |T|)``-th instance of ``T`` — every object of a
  concept gets the same number ``n / |T|`` of terminals (Table 2). ``n`` is only a number:
  no table of that size is ever built, and a terminal's value is its index ``i - 1``.
* Every operator returns the value of its first argument; an operator of arity 0 returns
  the value of ``t1``.
* Optional **connectives** (:data:`CONNECTIVES`) are GP functions that are not operators:
  ``prog2`` runs its two arguments in order and returns the first one's value; it is no plan
  step. They let 0-ary operators (the robot domains' moves) form programs of many steps.

Programs are flat post-order lists of codes: ``0 … n_ops-1`` are the operators (connectives
last), ``n_ops + v`` is the terminal ``t(v+1)``. A subtree is a contiguous slice ending at its root.

>>> from sinergy.domains import load_domain
>>> from sinergy.instances import load_instance
>>> domain = load_domain("briefcase")
>>> enc = Encoding(compile_task(domain, load_instance("fig3", domain)))
>>> enc.n_terminals
6
>>> [enc.task.names[enc.convert_to(v, "location")] for v in range(6)]
['l1', 'l2', 'l3', 'l1', 'l2', 'l3']
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

from .errors import InputError
from .language import Operator
from .task import Task, compile_task

__all__ = ["CONNECTIVES", "Encoding", "compile_task"]


def _connective(*values: int) -> bool:
    """A connective's call: its arguments have run already; it changes nothing and is no step."""
    return False


CONNECTIVES: dict[str, int] = {"prog2": 2, "prog3": 3}
"""Structural GP functions by name, with their arity."""


class Encoding:
    """Functions, terminals and ``convert_to`` of one task."""

    def __init__(self, task: Task, *, connectives: Sequence[str] = ()) -> None:
        self.task = task
        usable: list[Operator] = []
        for op in task.operators:
            empty = [t for t in op.params if task.count(t) == 0]
            if empty:
                print(
                    f"warning: operator {op.name} is left out: the problem has no {', '.join(sorted(set(empty)))}",
                    file=sys.stderr,
                )
                continue
            usable.append(op)
        if not usable:
            raise InputError(f"no operator of domain {task.domain.name} can be applied to problem {task.problem.name}")
        for name in connectives:
            if name not in CONNECTIVES:
                raise InputError(f"unknown connective {name} (known: {', '.join(CONNECTIVES)})")
        self.n_real_ops = len(usable)
        usable += [
            Operator(name, ("object",) * CONNECTIVES[name], _connective, len(usable) + i)
            for i, name in enumerate(connectives)
        ]
        self.operators: list[Operator] = usable
        self.n_ops = len(usable)
        self.arity: list[int] = [op.arity for op in usable]
        self.functions: list[int] = [c for c, op in enumerate(usable) if op.arity > 0]
        self.op_terminals: list[int] = [c for c, op in enumerate(usable) if op.arity == 0]
        counts = sorted({task.count(t) for op in usable[: self.n_real_ops] for t in op.params})
        self.n_terminals: int = math.lcm(*counts) if counts else 0
        self.param_ranges: list[tuple[tuple[int, int], ...]] = [
            tuple(task.type_range[t][:1] + (task.count(t),) for t in op.params) for op in usable[: self.n_real_ops]
        ] + [() for _ in usable[self.n_real_ops :]]  # connectives convert nothing
        self.code_of: dict[str, int] = {op.name: c for c, op in enumerate(usable)}

    def convert_to(self, value: int, type_name: str) -> int:
        """The object (id) that terminal value ``value`` (``t{value+1}``) stands for in ``type_name``."""
        lo, hi = self.task.type_range[type_name]
        return lo + value % (hi - lo)

    def is_connective(self, code: int) -> bool:
        return self.n_real_ops <= code < self.n_ops

    def is_terminal(self, code: int) -> bool:
        return code >= self.n_ops or self.arity[code] == 0

    def code_arity(self, code: int) -> int:
        return 0 if code >= self.n_ops else self.arity[code]

    def terminal(self, value: int) -> int:
        """The code of supplementary terminal ``t{value+1}``."""
        return self.n_ops + value

    def primitive_name(self, code: int) -> str:
        if code >= self.n_ops:
            return f"t{code - self.n_ops + 1}"
        return self.operators[code].name

    def arguments(self, code: int, values: Sequence[int]) -> tuple[int, ...]:
        """The objects an operator call with terminal ``values`` acts on."""
        return tuple(lo + v % n for (lo, n), v in zip(self.param_ranges[code], values))

    def action_text(self, code: int, objects: Sequence[int]) -> str:
        names = self.task.names
        return "(" + " ".join((self.operators[code].name, *(names[o] for o in objects))) + ")"

    def program_text(self, program: Sequence[int]) -> str:
        """A post-order program as the paper writes it: ``(move-briefcase (put-in t1 t2) t2)``."""
        stack: list[str] = []
        for code in program:
            k = self.code_arity(code)
            name = self.primitive_name(code)
            if k == 0:
                stack.append(name if code >= self.n_ops else f"({name})")
            else:
                args = stack[len(stack) - k :]
                del stack[len(stack) - k :]
                stack.append("(" + " ".join((name, *args)) + ")")
        if len(stack) != 1:
            raise ValueError("not a complete program")
        return stack[0]

    def parse_program(self, text: str) -> list[int]:
        """Read a program written as in Table 3 (``t1`` or ``(t1)`` for a terminal)."""
        tokens = text.replace("(", " ( ").replace(")", " ) ").split()
        pos = 0

        def fail(message: str) -> InputError:
            return InputError(f"program: {message}")

        def read() -> list[int]:
            nonlocal pos
            if pos >= len(tokens):
                raise fail("unexpected end of program")
            tok = tokens[pos]
            pos += 1
            if tok == ")":
                raise fail("unexpected ')'")
            if tok != "(":
                return [self._leaf(tok)]
            if pos >= len(tokens):
                raise fail("unexpected end of program")
            head = tokens[pos].lower()
            pos += 1
            args: list[int] = []
            while pos < len(tokens) and tokens[pos] != ")":
                args.extend(read())
                args.append(-1)  # marks an argument boundary
            if pos >= len(tokens):
                raise fail("missing ')'")
            pos += 1
            n_args = args.count(-1)
            body = [c for c in args if c != -1]
            if head.startswith("t") and head[1:].isdigit() and n_args == 0:
                return [self._leaf(head)]
            code = self.code_of.get(head)
            if code is None:
                known = ", ".join(op.name for op in self.operators)
                raise fail(f"unknown operator {head} (operators: {known})")
            if n_args != self.arity[code]:
                raise fail(f"{head} takes {self.arity[code]} argument(s), got {n_args}")
            return [*body, code]

        program = read()
        if pos != len(tokens):
            raise fail(f"unexpected text after the program: {' '.join(tokens[pos:])}")
        return program

    def _leaf(self, token: str) -> int:
        tok = token.lower()
        if tok.startswith("t") and tok[1:].isdigit():
            i = int(tok[1:])
            if not 1 <= i <= self.n_terminals:
                raise InputError(f"program: terminal {tok} is out of range t1..t{self.n_terminals}")
            return self.terminal(i - 1)
        code = self.code_of.get(tok)
        if code is not None and self.arity[code] == 0:
            return code
        raise InputError(f"program: unknown terminal {token}")

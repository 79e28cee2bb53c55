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

>>> from sinergy.solving.load import load
>>> enc = Encoding(load("briefcase", "fig3").task)
>>> enc.n_terminals
6
>>> [enc.task.names[enc.convert_to(v, "location")] for v in range(6)]
['l1', 'l2', 'l3', 'l1', 'l2', 'l3']
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Sequence
from typing import Any

from ..compile.task import Task
from ..errors import InputError, SinergyWarning
from ..model.language import Operator
from .binding import BINDINGS, DEFAULT_BINDING, PAPER_BINDING, Binding

__all__ = ["COMPOSE", "CONNECTIVES", "DEFAULT_BINDING", "Encoding", "make_encoding"]

MAX_PROGRAM_NESTING = 500
"""The deepest program text :meth:`Encoding.parse_program` reads (parentheses)."""

_TERMINAL = re.compile(r"t[0-9]+")
"""A supplementary terminal ``t1``, ``t2``, ...: ASCII digits only (``str.isdigit`` takes ``t²``
and ``t٣``)."""


def _short(text: str, most: int = 24) -> str:
    """``text``, cut to ``most`` characters (a message is one line)."""
    return text if len(text) <= most else text[: most - 3] + "..."


def _connective(*values: int) -> bool:
    """A connective's call: its arguments have run already; it changes nothing and is no step."""
    return False


CONNECTIVES: dict[str, int] = {"prog2": 2, "prog3": 3}
"""Structural GP functions by name, with their arity."""


COMPOSE = ("leaves", "chain", "binary")
"""How operators without GP arguments (0-ary, or 0-ary once the turn binds their robot) compose:

* ``leaves``: they are GP terminals; the domain's connectives (``prog2``) build longer programs;
* ``chain``: each takes one argument it only runs first and passes on (the paper's closure with
  a value carried through), so a program is a chain ``(move-east (move-north t1))``;
* ``binary``: each is both a terminal and a function of two arguments that runs both, then itself.
"""


def _usable_operators(task: Task, operators: Sequence[str] | None) -> list[Operator]:
    """The task's operators an encoding can call: those named in ``operators`` (None: all),
    less those the problem lacks objects for (a warning names each) or that need a concept it
    has none of (``wait`` without mobile blocks). Raises InputError when none is left."""
    if operators is not None:
        unknown = sorted(set(operators) - {op.name for op in task.operators})
        if unknown:
            raise InputError(f"domain {task.domain.name} has no operator {', '.join(unknown)}")
    usable: list[Operator] = []
    for op in task.operators:
        if operators is not None and op.name not in operators:
            continue
        if op.needs is not None and task.count(op.needs) == 0:
            continue  # the operator does not exist for this problem (e.g. wait without mobile blocks)
        empty = [t for t in op.params if task.count(t) == 0]
        if empty:
            warnings.warn(
                f"operator {op.name} is left out: the problem has no {', '.join(sorted(set(empty)))}",
                SinergyWarning,
                stacklevel=3,  # the caller of Encoding(...)
            )
            continue
        usable.append(op)
    if not usable:
        raise InputError(f"no operator of domain {task.domain.name} can be applied to problem {task.problem.name}")
    return usable


class Encoding:
    """Functions, terminals and ``convert_to`` of one task.

    Options (a domain names its combinations in :attr:`sinergy.Domain.encodings`):

    * ``connectives``: structural functions (:data:`CONNECTIVES`);
    * ``compose``: see :data:`COMPOSE`;
    * ``turns``: a concept whose objects take turns — an operator whose first parameter is of
      that concept gets it from the turn, not from a GP argument: the i-th call (counted from 0
      in execution order, applied or refused) of such an operator is made by object
      ``i mod count`` (the paper's 2RNP: even calls by robot 1, odd calls by robot 2);
    * ``typed``: a subtree's value is one object per parameter type — its first argument's value
      with the types of its own parameters replaced by the objects it was called with (applied
      or refused) — so that in
      ``(move-briefcase (put-in t3 t5) t7)`` the briefcase moved is the one just loaded (b5), not
      ``convert_to(t3, briefcase)`` as in the paper. A terminal still stands for an object of
      every type;
    * ``operators``: only these operators of the domain (by name; default all) — e.g. the
      navigation operators that solve a refined goal of a hierarchical domain;
    * ``binding``: ``paper`` (a call acts on the objects ``convert_to`` gives, or is refused) or
      ``applicable`` (a refused call acts instead on an applicable instantiation chosen from the
      same values: :mod:`sinergy.gp.binding`).
    """

    def __init__(
        self,
        task: Task,
        *,
        connectives: Sequence[str] = (),
        compose: str = "leaves",
        turns: str | None = None,
        typed: bool = False,
        operators: Sequence[str] | None = None,
        binding: str = PAPER_BINDING,
    ) -> None:
        self.task = task
        self.name: str | None = None  # the domain's name for these options (make_encoding)
        if binding not in BINDINGS:
            raise InputError(f"unknown binding {binding!r} (known: {', '.join(BINDINGS)})")
        self.binding = binding
        if compose not in COMPOSE:
            raise InputError(f"unknown composition {compose!r} (known: {', '.join(COMPOSE)})")
        usable = _usable_operators(task, operators)
        for name in connectives:
            if name not in CONNECTIVES:
                raise InputError(f"unknown connective {name} (known: {', '.join(CONNECTIVES)})")
        self.turns = turns
        self.turn_range: tuple[int, int] = (0, 0)
        if turns is not None:
            if turns not in task.type_range:
                raise InputError(f"turns: domain {task.domain.name} has no concept {turns}")
            self.turn_range = (task.type_range[turns][0], task.count(turns))
        self._lay_out_codes(usable, connectives, compose)
        self._lay_out_values(typed)
        # applicable binding: how each operator's refused calls are bound again (None: never,
        # under paper binding, and for calls that take no object from a GP argument)
        self.rebinding: list[Binding | None] = [
            Binding(task, op, range(int(turn), op.arity))
            if binding == "applicable" and c < self.n_real_ops and params
            else None
            for c, (op, turn, params) in enumerate(zip(self.operators, self.turn_bound, self.bound_params))
        ]
        self.code_of: dict[str, int] = {}
        self._codes_of: dict[str, list[int]] = {}
        for c, op in enumerate(self.operators):
            self.code_of.setdefault(op.name, c)
            self._codes_of.setdefault(op.name, []).append(c)
        self.sequence = next(c for c in self._codes_of["prog2"] if c >= self.n_real_ops)
        """The code of ``prog2``: ``(prog2 a b)`` runs ``a``, then ``b``."""

    def _lay_out_codes(self, usable: Sequence[Operator], connectives: Sequence[str], compose: str) -> None:
        """The codes: the usable operators (each with its GP arity; under ``binary`` the 0-ary
        ones again as functions of two arguments), then the connectives; which are functions,
        which terminals, and the parameters each takes from GP arguments."""
        # one entry per code: (operator, GP arity, first parameter bound by the turn)
        entries: list[tuple[Operator, int, bool]] = []
        for op in usable:
            turn = self.turns is not None and bool(op.params) and op.params[0] == self.turns
            k = op.arity - turn
            entries.append((op, 1 if k == 0 and compose == "chain" else k, turn))
        if compose == "binary":
            entries += [(op, 2, turn) for op, k, turn in entries if k == 0]
        self.n_real_ops = len(entries)
        # ``prog2`` is always there to sequence programs (local search writes the actions it
        # finds after a program: sinergy.gp.local); a domain that does not name it does not
        # grow random programs with it
        hidden = [] if "prog2" in connectives else ["prog2"]
        entries += [
            (Operator(name, ("object",) * CONNECTIVES[name], _connective, len(entries) + i), CONNECTIVES[name], False)
            for i, name in enumerate([*connectives, *hidden])
        ]
        self.operators: list[Operator] = [op for op, _, _ in entries]
        self.n_ops = len(entries)
        self.arity: list[int] = [k for _, k, _ in entries]
        self.turn_bound: list[bool] = [turn for _, _, turn in entries]
        self.functions: list[int] = [c for c, k in enumerate(self.arity) if k > 0 and c < len(entries) - len(hidden)]
        self.op_terminals: list[int] = [c for c, k in enumerate(self.arity) if k == 0]
        # the parameters that take their object from a GP argument, per code
        self.bound_params: list[tuple[str, ...]] = [
            op.params[turn:] if c < self.n_real_ops else () for c, (op, _, turn) in enumerate(entries)
        ]

    def _lay_out_values(self, typed: bool) -> None:
        """The supplementary terminals (their number the lcm of the bound parameters' object
        counts: Table 2), each code's parameter ranges, and the value slots of typed subtrees."""
        task = self.task
        counts = sorted({task.count(t) for params in self.bound_params for t in params})
        self.n_terminals: int = math.lcm(*counts) if counts else 0
        if not self.n_terminals and any(k for k in self.arity[: self.n_real_ops]):
            self.n_terminals = 1  # a leaf to start from (chain); under binary, t1 is a no-op leaf, a wait
        self.param_ranges: list[tuple[tuple[int, int], ...]] = [
            tuple(task.type_range[t][:1] + (task.count(t),) for t in params) for params in self.bound_params
        ]
        self.typed = typed
        self.value_types: tuple[str, ...] = tuple(sorted({t for params in self.bound_params for t in params}))
        slot = {t: i for i, t in enumerate(self.value_types)}
        self.slots: list[tuple[int, ...]] = [tuple(slot[t] for t in params) for params in self.bound_params]
        self._value_ranges = [task.type_range[t][:1] + (task.count(t),) for t in self.value_types]

    # -- semantics, shared by the slow trace and the compiled calls -------------------
    def bind(self, code: int, values: Sequence[Any], turn: int = 0) -> tuple[int, ...]:
        """The objects an operator call acts on: its GP argument values converted to its
        parameter types (``convert_to``), after the turn's object when the turn binds one."""
        out = [self.turn_range[0] + turn % self.turn_range[1]] if self.turn_bound[code] else []
        for (lo, n), s, v in zip(self.param_ranges[code], self.slots[code], values):
            out.append(v[s] if isinstance(v, tuple) else lo + v % n)
        return tuple(out)

    def node_value(self, code: int, values: Sequence[Any], objects: Sequence[int]) -> Any:
        """The value a call returns: its first argument's (``t1`` without arguments); when
        typed, with the slots of its own parameter types set to the objects it acted on."""
        first = values[0] if values else 0
        if not self.typed or code >= self.n_real_ops or not self.slots[code]:
            return first
        record = list(self.typed_value(first))
        for s, o in zip(self.slots[code], objects[self.turn_bound[code] :]):
            record[s] = o
        return tuple(record)

    def typed_value(self, value: Any) -> tuple[int, ...]:
        """A value as one object per type: a terminal ``t(v+1)`` converted to each type."""
        if isinstance(value, tuple):
            return value
        return tuple(lo + value % n for lo, n in self._value_ranges)

    def convert_to(self, value: int, type_name: str) -> int:
        """The object (id) that terminal value ``value`` (``t{value+1}``) stands for in ``type_name``."""
        lo, hi = self.task.type_range[type_name]
        return lo + value % (hi - lo)

    def is_connective(self, code: int) -> bool:
        return self.n_real_ops <= code < self.n_ops

    def code_arity(self, code: int) -> int:
        return 0 if code >= self.n_ops else self.arity[code]

    def terminal(self, value: int) -> int:
        """The code of supplementary terminal ``t{value+1}``."""
        return self.n_ops + value

    def primitive_name(self, code: int) -> str:
        if code >= self.n_ops:
            return f"t{code - self.n_ops + 1}"
        return self.operators[code].name

    def action_text(self, code: int, objects: Sequence[int]) -> str:
        names = self.task.names
        return "(" + " ".join((self.operators[code].name, *(names[o] for o in objects))) + ")"

    def call_text(self, code: int, objects: Sequence[int]) -> str:
        """An operator call as messages name it: ``operator (put-in o1 b1) (file.py:12)``."""
        source = self.operators[code].source
        return f"operator {self.action_text(code, objects)}" + (f" ({source})" if source else "")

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

        depth = deepest = 0
        for tok in tokens:
            depth += (tok == "(") - (tok == ")")
            deepest = max(deepest, depth)
        if deepest > MAX_PROGRAM_NESTING:  # read recursively below
            raise fail(f"nested {deepest} levels deep (at most {MAX_PROGRAM_NESTING} are read)")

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
            if _TERMINAL.fullmatch(head) and n_args == 0:
                return [self._leaf(head)]
            codes = self._codes_of.get(head)
            if codes is None:
                known = ", ".join(dict.fromkeys(op.name for op in self.operators))
                raise fail(f"unknown operator {_short(head)} (operators: {known})")
            for code in codes:
                if n_args == self.arity[code]:
                    return [*body, code]
            takes = " or ".join(str(self.arity[c]) for c in codes)
            raise fail(f"{head} takes {takes} argument(s), got {n_args}")

        program = read()
        if pos != len(tokens):
            raise fail(f"unexpected text after the program: {_short(' '.join(tokens[pos:]), 60)}")
        return program

    def _leaf(self, token: str) -> int:
        tok = token.lower()
        if _TERMINAL.fullmatch(tok):
            digits = tok[1:].lstrip("0")
            i = int(digits) if 0 < len(digits) <= 18 else (0 if not digits else -1)  # int() refuses 4,300 digits
            if not 1 <= i <= self.n_terminals:
                raise InputError(f"program: terminal {_short(tok)} is out of range t1..t{self.n_terminals}")
            return self.terminal(i - 1)
        for code in self._codes_of.get(tok, ()):
            if self.arity[code] == 0:
                return code
        raise InputError(f"program: unknown terminal {_short(token)}")


def make_encoding(
    task: Task, name: str | None = None, *, operators: Sequence[str] | None = None, binding: str | None = None
) -> Encoding:
    """The encoding ``name`` (None: the default) the task's domain declares (with only
    ``operators``, by name, when given), with ``binding`` (None: the encoding's own, else the
    domain's recommendation, else :data:`~sinergy.gp.binding.DEFAULT_BINDING`, the one place the
    default is decided)."""
    options = task.domain.encoding_options(name)
    if operators is not None:
        options["operators"] = operators
    if binding is not None:
        options["binding"] = binding
    options.setdefault("binding", task.domain.binding or DEFAULT_BINDING)
    encoding = Encoding(task, **options)
    encoding.name = name or task.domain.encoding_names()[0]
    return encoding

"""Code generation: a PDDL action schema as Python source for one integer-coded task.

:func:`compile_schema` writes the source of one schema for one task and ``exec``-s it once:
fact ids are folded into integer arithmetic over the argument ids, static facts are read from
the task's table, constants are ids, quantifiers are loops over id ranges that test each
condition as soon as its variables are bound. Nothing is grounded; the source is a few lines per
schema. Same semantics as the interpreter (:mod:`sinergy.compile.interpret`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from ..model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, Visitor, free_variables, nnf
from ..model.schema import EQUALITY, Cost, Effect, EffectForAll, Literal, Schema, When, members

if TYPE_CHECKING:
    from .task import Task

__all__ = ["compile_schema"]

Env = dict[str, tuple[str, str]]
"""A variable's Python expression and its type, by variable."""


class _Expression(Visitor[str, Env]):
    """A formula as a Python boolean expression (the cases of the code generator)."""

    def __init__(self, coder: _Coder) -> None:
        self.coder = coder

    def atom(self, f: Atom, env: Env) -> str:
        coder = self.coder
        if f.predicate == EQUALITY:
            (x, _), (y, _) = (coder.term(a, env) for a in f.args)
            return f"({x} == {y})"
        fid, guard, static = coder.fact(f, env)
        test = f"(({fid}) in S)" if static else f"facts[{fid}]"
        return f"({guard} and {test})" if guard else test

    def negation(self, f: Not, env: Env) -> str:
        return f"(not {self.visit(f.body, env)})"

    def conjunction(self, f: And, env: Env) -> str:
        return "(" + " and ".join(self.visit(p, env) for p in f.parts) + ")" if f.parts else "True"

    def disjunction(self, f: Or, env: Env) -> str:
        return "(" + " or ".join(self.visit(p, env) for p in f.parts) + ")" if f.parts else "False"

    def exists(self, f: Exists, env: Env) -> str:
        return f"any(True {' '.join(self.coder.hoisted(f.variables, f.body, env))})"

    def forall(self, f: ForAll, env: Env) -> str:
        return f"(not any(True {' '.join(self.coder.hoisted(f.variables, nnf(f.body, False), env))}))"


class _Coder:
    """Generates the Python source of one schema for one task."""

    def __init__(self, task: Task, schema: Schema) -> None:
        self.task = task
        self.domain = task.domain
        self.schema = schema
        self.names: dict[str, Any] = {}  # globals of the generated code
        self.counter = itertools.count()
        self.lines: list[str] = []
        self.expression = _Expression(self)

    def constant(self, value: Any, prefix: str = "K") -> str:
        name = f"{prefix}{next(self.counter)}"
        self.names[name] = value
        return name

    def ranges(self, type_name: str) -> list[tuple[int, int]]:
        out: list[tuple[int, int]] = []
        for t in members(self.domain, type_name):
            lo, hi = self.task.type_range[t]
            if hi > lo and not any(a <= lo and hi <= b for a, b in out):
                out.append((lo, hi))
        return out

    def iterable(self, type_name: str) -> str:
        rs = self.ranges(type_name)
        if len(rs) == 1:
            return f"range({rs[0][0]}, {rs[0][1]})"
        ids = sorted({o for lo, hi in rs for o in range(lo, hi)})
        return self.constant(tuple(ids), "R")

    def membership(self, x: str, type_name: str) -> str:
        rs = self.ranges(type_name)
        if not rs:
            return "False"
        return "(" + " or ".join(f"{lo} <= {x} < {hi}" for lo, hi in rs) + ")"

    def term(self, arg: str, env: Env) -> tuple[str, str]:
        """(Python expression, type) of an atom argument."""
        if arg.startswith("?"):
            return env[arg]
        return str(self.task.object_id[arg]), self.domain.constants[arg]

    def fact(self, a: Atom, env: Env) -> tuple[str, str, bool]:
        """(fact id expression, type guard or "", static) of an atom."""
        p = self.domain.predicates[a.predicate]
        lay = self.task.layouts[p.index]
        parts: list[str] = []
        guards: list[str] = []
        base = lay.base
        for arg, stride, want in zip(a.args, lay.strides, p.params):
            x, have = self.term(arg, env)
            if not all(self.domain.is_subtype(m, want) for m in members(self.domain, have)):
                guards.append(self.membership(x, want))
            if x.isdigit():
                base += int(x) * stride
            else:
                parts.append(x if stride == 1 else f"{x} * {stride}")
        expr = " + ".join([str(base)] + parts) if base or not parts else " + ".join(parts)
        return expr, " and ".join(guards), p.static

    def formula(self, f: Formula, env: Env) -> str:
        """A Python expression for ``f`` (the state is ``facts``, static facts ``S``)."""
        return self.expression.visit(f, env)

    def hoisted(self, variables: Sequence[tuple[str, str]], body: Formula, env: Env) -> list[str]:
        """Loop clauses over ``variables`` with each conjunct of ``body`` tested right after the
        loop of the last variable it mentions (``for q0 in R if A(q0) for q1 in R if B(q0, q1)``):
        ``forall (?o ?old) (when (and (in ?o ?b) (at ?o ?old)) ...)`` looks at ``?old`` only for
        the objects in the briefcase."""
        inner = dict(env)
        level = _levels(variables, body)
        clauses: list[str] = []
        for k in level.get(-1, []):
            clauses.append(f"if {self.formula(k, inner)}")
        for i, (var, t) in enumerate(variables):
            name = f"q{next(self.counter)}"
            inner[var] = (name, t)
            clauses.append(f"for {name} in {self.iterable(t)}")
            clauses.extend(f"if {self.formula(k, inner)}" for k in level.get(i, []))
        return clauses

    def number(self, x: Any, env: Env) -> str:
        if isinstance(x, int | float):
            return repr(float(x))
        if len(x) == 2:
            name, args = x
            key = "(" + "".join(self.term(a, env)[0] + ", " for a in args) + ")"
            table = self.constant(self.task.numbers.get(name, {}), "N")
            return f"{table}[{key}]"
        op = x[0]
        return f"({self.number(x[1], env)} {op} {self.number(x[2], env)})"

    def emit(self, text: str, depth: int) -> None:
        self.lines.append("    " * depth + text)

    def effects(self, items: Sequence[Effect], env: Env, depth: int, direct: bool) -> None:
        """Effect code: ``direct`` writes the state (unconditional literals, deletes first);
        otherwise appends fact ids to D (deletes) and A (adds) and costs to C."""
        if direct:
            literals = [e for e in items if isinstance(e, Literal)]
            for positive in (False, True):
                for lit in literals:
                    if lit.positive == positive:
                        fid, guard, _ = self.fact(lit.atom, env)
                        write = f"facts[{fid}] = {int(positive)}"
                        self.emit(f"if {guard}: {write}" if guard else write, depth)
            return
        for e in items:
            match e:
                case Literal(a, positive):
                    fid, guard, _ = self.fact(a, env)
                    write = f"{'A' if positive else 'D'}.append({fid})"
                    self.emit(f"if {guard}: {write}" if guard else write, depth)
                case When(condition, inner):
                    self.emit(f"if {self.formula(condition, env)}:", depth)
                    self.emit("pass", depth + 1)
                    self.effects(inner, env, depth + 1, False)
                case EffectForAll(variables, (When(condition, body),)):
                    # one conditional effect: its conjuncts tested as soon as their variables are bound
                    scope = dict(env)
                    d = depth
                    level = _levels(variables, condition)
                    for i, (var, t) in enumerate([("", ""), *variables]):
                        if i:
                            name = f"q{next(self.counter)}"
                            scope[var] = (name, t)
                            self.emit(f"for {name} in {self.iterable(t)}:", d)
                            d += 1
                        tests = level.get(i - 1, [])
                        if tests:
                            self.emit(f"if {' and '.join(self.formula(k, scope) for k in tests)}:", d)
                            d += 1
                    self.emit("pass", d)
                    self.effects(body, scope, d, False)
                case EffectForAll(variables, inner):
                    scope = dict(env)
                    d = depth
                    for var, t in variables:
                        name = f"q{next(self.counter)}"
                        scope[var] = (name, t)
                        self.emit(f"for {name} in {self.iterable(t)}:", d)
                        d += 1
                    self.emit("pass", d)
                    self.effects(inner, scope, d, False)
                case Cost(amount):
                    self.emit(f"C.append({self.number(amount, env)})", depth)

    def source(self) -> str:
        schema = self.schema
        env: Env = {}
        args = []
        for i, (var, t) in enumerate(schema.params):
            env[var] = (f"x{i}", t)
            args.append(f"x{i}")
        self.emit(f"def {_python_name(schema.name)}(world, {', '.join(args)}):" if args else "def op(world):", 0)
        self.emit("facts = world.facts", 1)
        checks = [self.membership(f"x{i}", t) for i, (_, t) in enumerate(schema.params) if t.startswith("either:")]
        checks.append(self.formula(schema.precondition, env))
        self.emit(f"if not ({' and '.join(checks)}):", 1)
        self.emit("return False", 2)
        simple = all(isinstance(e, Literal | Cost) for e in schema.effects)
        costs = [e for e in schema.effects if isinstance(e, Cost)]
        if simple:
            if costs:
                self.emit("try:", 1)
                self.emit(f"c = {' + '.join(self.number(e.amount, env) for e in costs)}", 2)
                self.emit("except (KeyError, ZeroDivisionError):", 1)
                self.emit("return False", 2)
            self.effects(schema.effects, env, 1, True)
        else:
            self.emit("D = []; A = []; C = []", 1)
            self.emit("try:", 1)
            self.effects(schema.effects, env, 2, False)
            self.emit("except (KeyError, ZeroDivisionError):", 1)
            self.emit("return False", 2)
            self.emit("for f in D: facts[f] = 0", 1)
            self.emit("for f in A: facts[f] = 1", 1)
            self.emit("c = sum(C)", 1)
        self.emit("world.changes += 1", 1)
        if costs or not simple:
            self.emit("world.cost += c", 1)
        self.emit("return True", 1)
        return "\n".join(self.lines) + "\n"


def _levels(variables: Sequence[tuple[str, str]], condition: Formula) -> dict[int, list[Formula]]:
    """The conjuncts of ``condition`` by the index of the last of ``variables`` each mentions
    (-1: none), i.e. the loop after which each can be tested."""
    names = [v for v, _ in variables]
    level: dict[int, list[Formula]] = {}
    for part in condition.parts if isinstance(condition, And) else (condition,):
        used = free_variables(part) & set(names)
        level.setdefault(max((names.index(v) for v in used), default=-1), []).append(part)
    return level


def _python_name(name: str) -> str:
    return "op_" + "".join(ch if ch.isalnum() else "_" for ch in name)


def compile_schema(task: Task, schema: Schema) -> Callable[..., bool]:
    """The schema as a fast operator body over ``task``'s :class:`~sinergy.compile.world.FastWorld`."""
    coder = _Coder(task, schema)
    source = coder.source()
    namespace: dict[str, Any] = {"S": task.static_facts, **coder.names}
    exec(compile(source, f"<pddl action {schema.name}>", "exec"), namespace)  # noqa: S102 - our own generated code
    function: Callable[..., bool] = namespace[_python_name(schema.name) if schema.params else "op"]
    function.__doc__ = source
    return function

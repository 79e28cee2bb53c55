"""Code generation: a PDDL action schema as Python source for one integer-coded task.

:func:`compile_schema` writes the source of one schema for one task and ``exec``-s it once:
fact ids are folded into integer arithmetic over the argument ids, static facts are read from
the task's table, constants are ids, quantifiers are loops over id ranges that test each
condition as soon as its variables are bound (a conjunct that uses none of them before the
loop). Nothing is grounded; the source is a few lines per schema. Same semantics as the
interpreter (:mod:`sinergy.compile.interpret`).

Python's compiler refuses code nested too deeply (about 200 parentheses, 100 indentation
levels, 20 nested loops). Nested ``and``/``or`` are flattened, so depth comes only from
alternating connectives and quantifiers; a schema whose generated code would still pass
:data:`MAX_NESTING` (a shape no IPC domain comes near: theirs stay under 10) runs on the
interpreter instead, with the same semantics.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from ..errors import SinergyWarning
from ..model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, Visitor, free_variables, nnf, split_variables
from ..model.schema import EQUALITY, Cost, Effect, EffectForAll, Literal, Schema, When, members
from .interpret import Interpreted
from .world import ones

if TYPE_CHECKING:
    from .task import Task

__all__ = ["compile_schema", "MAX_NESTING"]

MAX_NESTING = (100, 40, 12)
"""The deepest generated code compiled (parentheses, indentation levels, nested loops and
``try`` blocks): at most half of CPython's own limits (200, 100, 20), so nothing close to a
limit is handed to the compiler; deeper schemas run on :class:`~sinergy.compile.interpret.Interpreted`.
Every ``and``/``or`` alternation the PDDL reader takes (:data:`~sinergy.io.pddl.parser.MAX_DEPTH`
levels) is compiled."""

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
        parts = _flat(f, And)
        return "(" + " and ".join(self.visit(p, env) for p in parts) + ")" if parts else "True"

    def disjunction(self, f: Or, env: Env) -> str:
        parts = _flat(f, Or)
        return "(" + " or ".join(self.visit(p, env) for p in parts) + ")" if parts else "False"

    def exists(self, f: Exists, env: Env) -> str:
        return self.coder.some(f.variables, f.body, env)

    def forall(self, f: ForAll, env: Env) -> str:
        # for all bindings B  <=>  no binding satisfies (not B)
        return f"(not {self.coder.some(f.variables, nnf(f.body, False), env)})"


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

    def loop(self, var: str, t: str, tests: list[Formula], scope: Env) -> tuple[str, list[Formula]]:
        """The iterable of loop variable ``var`` (of type ``t``; ``scope`` binds the variables
        before it) and the tests left to make in the loop: over the type's objects,
        or, when one of ``tests`` is a positive dynamic atom that holds ``var`` once, over the
        objects for which it holds, found in its row of the state (``bytearray.find``; the
        atom needs no test then): ``(forall (?o - obj) (when (in ?o ?b) …))`` looks at the
        objects in ``?b`` only, not at each object."""
        rs = self.ranges(t)
        if len(rs) == 1:
            lo, hi = rs[0]
            for k, f in enumerate(tests):
                if not (isinstance(f, Atom) and f.predicate != EQUALITY and f.args.count(var) == 1):
                    continue
                p = self.domain.predicates[f.predicate]
                if p.static:
                    continue
                j = f.args.index(var)
                if not all(self.domain.is_subtype(m, p.params[j]) for m in members(self.domain, t)):
                    continue
                start, guard, _ = self.fact(f, {**scope, var: (str(lo), t)})
                if guard:
                    continue
                stride = self.task.layouts[p.index].strides[j]
                return f"O(facts, {start}, {hi - lo}, {stride}, {lo})", tests[:k] + tests[k + 1 :]
        return self.iterable(t), tests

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

    def some(self, variables: Sequence[tuple[str, str]], body: Formula, env: Env) -> str:
        """Whether some binding of ``variables`` satisfies ``body``: the conjuncts of ``body``
        that use none of the variables first, then a generator over the variables (at least
        one: without variables, ``body`` itself) with each other conjunct tested right after
        the loop of the last variable it mentions (``for q0 in R if A(q0) for q1 in R if
        B(q0, q1)``): ``forall (?o ?old) (when (and (in ?o ?b) (at ?o ?old)) ...)`` looks at
        ``?old`` only for the objects in the briefcase. A variable the body does not mention
        is not looped over: it only needs an object of its type (:func:`split_variables`)."""
        variables, unused = split_variables(tuple(variables), body)
        if any(not self.ranges(t) for _, t in unused):
            return "False"
        if not variables:
            return self.formula(body, env)
        inner = dict(env)
        level = _levels(variables, body)
        outside = [self.formula(k, inner) for k in level.get(-1, [])]
        clauses: list[str] = []
        for i, (var, t) in enumerate(variables):
            name = f"q{next(self.counter)}"
            iterable, tests = self.loop(var, t, level.get(i, []), inner)
            inner[var] = (name, t)
            clauses.append(f"for {name} in {iterable}")
            clauses.extend(f"if {self.formula(k, inner)}" for k in tests)
        search = f"any(True {' '.join(clauses)})"
        return f"({' and '.join([*outside, search])})" if outside else search

    def number(self, x: Any, env: Env) -> str:
        if isinstance(x, int | float):
            return repr(float(x)) if math.isfinite(x) else self.constant(float(x))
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
                        tests = level.get(i - 1, [])
                        if i:
                            name = f"q{next(self.counter)}"
                            iterable, tests = self.loop(var, t, tests, scope)
                            scope[var] = (name, t)
                            self.emit(f"for {name} in {iterable}:", d)
                            d += 1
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


def _flat(f: And | Or, kind: type[And] | type[Or]) -> list[Formula]:
    """The parts of ``f`` with nested formulas of the same ``kind`` spliced in, in order:
    ``(and a (and b c))`` has the parts a, b, c."""
    out: list[Formula] = []
    stack: list[Formula] = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, kind):
            stack.extend(reversed(g.parts))
        else:
            out.append(g)
    return out


def _levels(variables: Sequence[tuple[str, str]], condition: Formula) -> dict[int, list[Formula]]:
    """The conjuncts of ``condition`` by the index of the last of ``variables`` each mentions
    (-1: none), i.e. the loop after which each can be tested. A variable named twice is the
    later one (as in the interpreter's binding)."""
    position = {v: i for i, (v, _) in enumerate(variables)}
    level: dict[int, list[Formula]] = {}
    for part in _flat(condition, And) if isinstance(condition, And) else [condition]:
        used = free_variables(part) & position.keys()
        level.setdefault(max((position[v] for v in used), default=-1), []).append(part)
    return level


def _nesting(source: str) -> tuple[int, int, int]:
    """The deepest parentheses, indentation levels and nested blocks (``for``, ``try``) of
    generated ``source`` (lines indented by four spaces; no string holds a bracket)."""
    parens = deepest = 0
    for ch in source:
        if ch in "([{":
            parens += 1
            deepest = max(deepest, parens)
        elif ch in ")]}":
            parens -= 1
    indent = blocks = 0
    open_blocks: list[int] = []  # the indentation of each enclosing for/try
    for line in source.splitlines():
        depth = (len(line) - len(line.lstrip(" "))) // 4
        indent = max(indent, depth)
        while open_blocks and open_blocks[-1] >= depth:
            open_blocks.pop()
        if line.lstrip().startswith(("for ", "try:")):
            open_blocks.append(depth)
            blocks = max(blocks, len(open_blocks))
    return deepest, indent, blocks


def _python_name(name: str) -> str:
    return "op_" + "".join(ch if ch.isalnum() else "_" for ch in name)


def compile_schema(task: Task, schema: Schema) -> Callable[..., bool]:
    """The schema as a fast operator body over ``task``'s :class:`~sinergy.compile.world.FastWorld`:
    generated code, or the interpreter where that code would be nested deeper than
    :data:`MAX_NESTING` (the body's ``__doc__`` is the source, or says it is interpreted)."""
    coder = _Coder(task, schema)
    source = coder.source()
    if any(n > limit for n, limit in zip(_nesting(source), MAX_NESTING)):
        return _interpreted(task, schema, "nested deeper than the generated code goes")
    namespace: dict[str, Any] = {"S": task.static_facts, "O": _ones, **coder.names}
    try:
        code = compile(source, f"<pddl action {schema.name}>", "exec")
    except (SyntaxError, RecursionError, MemoryError) as error:  # a limit of this Python not foreseen
        warnings.warn(
            f"action {schema.name}: its generated code does not compile ({type(error).__name__}: {error});"
            " it runs interpreted",
            SinergyWarning,
            stacklevel=2,
        )
        return _interpreted(task, schema, "generated code did not compile")
    exec(code, namespace)  # noqa: S102 - our own generated code
    function: Callable[..., bool] = namespace[_python_name(schema.name) if schema.params else "op"]
    function.__doc__ = source
    return function


def _ones(facts: bytearray, start: int, n: int, stride: int, lo: int) -> list[int]:
    """``lo + k`` for each ``k < n`` with ``facts[start + k * stride]`` set: the objects for which
    an atom holds, read from its row (or column) of the state."""
    return ones(facts[start : start + n] if stride == 1 else facts[start : start + (n - 1) * stride + 1 : stride], lo)


def _interpreted(task: Task, schema: Schema, why: str) -> Callable[..., bool]:
    """The schema as the interpreter runs it, as a body over ``task``'s world."""
    body = Interpreted(task.domain, schema)

    def interpreted(world: Any, *objects: int) -> bool:
        return body(world, *objects)

    interpreted.__doc__ = f"action {schema.name}: interpreted ({why})"
    return interpreted

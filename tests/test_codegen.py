"""Generated operator code against the interpreter, on every quantifier and nesting shape.

:func:`~sinergy.compile.codegen.compile_schema` must accept any schema the reader can build and
behave exactly like :class:`~sinergy.compile.interpret.Interpreted`: same verdict, same state
after, same cost, from any state and for any arguments of the parameters' types. The property
tests build random schemas over one small domain (quantifiers whose body uses none, some or all
of their variables, a variable named twice, a type without objects, ``either`` types, equality,
constants, costs that are undefined or divide by zero, conditional effects under ``forall``,
nesting deeper than Python's compiler takes) and compare both bodies on random states. The
issue-17 domain (a quantifier body with a conjunct that does not use the quantified variable)
is solved, validated and run as a program through the command line.
"""

from __future__ import annotations

import math
import random
import warnings
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sinergy.compile import compile_task
from sinergy.compile.codegen import MAX_NESTING, compile_schema
from sinergy.compile.interpret import Interpreted
from sinergy.errors import InputError
from sinergy.io.pddl import parse_domain_text
from sinergy.io.pddl.parser import MAX_DEPTH, parse_problem_text
from sinergy.model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, show
from sinergy.model.schema import Cost, Effect, EffectForAll, Literal, Schema, When

# -- the domain every random schema is compiled for ----------------------------------------------

DOMAIN = """\
(define (domain shapes)
  (:requirements :adl :typing :action-costs)
  (:types b - a  a c d one - object)
  (:constants k - b)
  (:predicates (p ?x - a) (q ?x - b) (r ?x ?y - a) (u ?x - d) (z) (s ?x - a ?y - d) (e ?x - c))
  (:functions (total-cost) - number (w ?x - a) - number)
  (:action touch :parameters (?x - a ?y - b ?v - d)
    :precondition (and (s ?x ?v))
    :effect (and (p ?x) (q ?y) (r ?x ?x) (u ?v) (z) (e ?x) (increase (total-cost) (w ?x)))))
"""
# type c has no objects, type one a single one; (w ?x) is defined for a1 and b1 only; s is the one static predicate
PROBLEM = """\
(define (problem one) (:domain shapes)
  (:objects a1 a2 - a b1 b2 - b d1 d2 - d o1 - one)
  (:init (s a1 d1) (s b1 d2) (s k d1) (= (w a1) 2) (= (w b1) 0.5) (= (total-cost) 0))
  (:goal (z)))
"""

PARAMS = (("?x", "a"), ("?y", "b"), ("?v", "either:b:d"))
PREDICATES = {"p": 1, "q": 1, "r": 2, "u": 1, "z": 0, "s": 2, "e": 1}
DYNAMIC = ["p", "q", "r", "u", "z", "e"]
TYPES = {"a": 5, "b": 3, "c": 0, "d": 2, "either:b:d": 5, "object": 8, "one": 1}
"""The types a quantifier ranges over, with their objects (constant k included)."""
ROOM = 400
"""The most bindings of the quantifiers around any one place of a random schema."""


@pytest.fixture(scope="module")
def task():
    domain = parse_domain_text(DOMAIN, file="shapes.pddl")
    return compile_task(domain, parse_problem_text(PROBLEM, file="one.pddl"), infer_types=False)


# -- random schemas ------------------------------------------------------------------------------
# Hypothesis draws the shape (how deep, how long the chains, a seed); a plain generator seeded
# with it builds the schema (drawing every node through Hypothesis costs ten times the test).


class _Shapes:
    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)

    def atom(self, scope: list[str], dynamic_only: bool = False) -> Atom:
        name = self.rng.choice(DYNAMIC if dynamic_only else [*PREDICATES, "="])
        arity = 2 if name == "=" else PREDICATES[name]
        return Atom(name, tuple(self.rng.choice([*scope, "k"]) for _ in range(arity)))

    def variables(self, scope: list[str], room: int) -> tuple[tuple[tuple[str, str], ...], int]:
        """1-3 variables (fresh, a name written twice, or shadowing one in scope) of types
        whose bindings fit in ``room``, and the room left inside them."""
        out: list[tuple[str, str]] = []
        for _ in range(self.rng.randint(1, 3)):
            roll = self.rng.randrange(6)
            if out and roll == 0:
                name = out[0][0]
            elif roll == 1:
                name = self.rng.choice(scope)
            else:
                name = f"?q{len(scope) + len(out)}"
            t = self.rng.choice([t for t, n in TYPES.items() if n <= room])
            room //= max(1, TYPES[t])
            out.append((name, t))
        return tuple(out), room

    def formula(self, scope: list[str], depth: int, room: int = ROOM) -> Formula:
        rng = self.rng
        kind = rng.choice(["atom", "atom", "not", "and", "or", "exists", "forall"] if depth else ["atom"])
        if kind == "atom":
            return self.atom(scope)
        if kind == "not":
            return Not(self.formula(scope, depth - 1, room))
        if kind in ("and", "or"):
            parts = tuple(self.formula(scope, depth - 1, room) for _ in range(rng.randint(0, 3)))
            return (And if kind == "and" else Or)(parts)
        variables, room = self.variables(scope, room)
        inner = [*scope, *(v for v, _ in variables)]
        if rng.random() < 0.5:  # a conjunction with parts using none, some or all of the new variables
            body: Formula = And(tuple(self.formula(rng.choice([scope, inner]), depth - 1, room) for _ in range(3)))
        else:
            body = self.formula(inner, depth - 1, room)
        return (Exists if kind == "exists" else ForAll)(variables, body)

    def chain(self, scope: list[str], length: int) -> Formula:
        """Alternating connectives and quantifiers ``length`` deep around a small formula."""
        rng = self.rng
        f = self.formula(scope, 2, 20)
        for _ in range(length):
            kind = rng.choice(["not", "and", "or", "exists", "forall"])
            if kind == "not":
                f = Not(f)
            elif kind in ("and", "or"):
                other = self.atom(scope)
                f = (And if kind == "and" else Or)((other, f) if rng.random() < 0.5 else (f, other))
            else:
                f = (Exists if kind == "exists" else ForAll)(((f"?n{rng.randrange(4)}", "d"),), f)
        return f

    def amount(self, scope: list[str], depth: int = 2) -> Any:
        kind = self.rng.choice(["number", "function", "sum", "ratio"][: 4 if depth else 2])
        if kind == "number":
            return float(self.rng.randint(0, 3))
        if kind == "function":
            return ("w", (self.rng.choice([*scope, "k"]),))
        return ("+" if kind == "sum" else "/", self.amount(scope, depth - 1), self.amount(scope, depth - 1))

    def literal(self, scope: list[str]) -> Literal:
        return Literal(self.atom(scope, dynamic_only=True), self.rng.random() < 0.5)

    def effects(self, scope: list[str], depth: int, room: int = ROOM) -> tuple[Effect, ...]:
        rng = self.rng
        out: list[Effect] = []
        for _ in range(rng.randint(1, 3)):
            kind = rng.choice(["literal", "literal", "cost", "when", "forall", "forall-when"][: 6 if depth else 4])
            if kind == "literal":
                out.append(self.literal(scope))
            elif kind == "cost":
                out.append(Cost(self.amount(scope)))
            elif kind == "when":
                out.append(When(self.formula(scope, 2, room), (self.literal(scope), self.literal(scope))))
            else:
                variables, inside = self.variables(scope, room)
                inner = [*scope, *(v for v, _ in variables)]
                if kind == "forall":
                    out.append(EffectForAll(variables, self.effects(inner, depth - 1, inside)))
                else:
                    when = When(self.formula(inner, 2, inside), (self.literal(inner), self.literal(inner)))
                    out.append(EffectForAll(variables, (when,)))
        return tuple(out)

    def effect_chain(self, scope: list[str], length: int) -> tuple[Effect, ...]:
        """``forall`` effects ``length`` deep (past Python's 20 nested loops) over a type of
        one object or none, with a literal beside each."""
        inner = [*scope, *(f"?f{i}" for i in range(length))]
        core = self.effects(inner, 0, 1)
        for i in reversed(range(length)):
            forall = EffectForAll(((f"?f{i}", self.rng.choice(["one", "c"])),), core)
            core = (forall, Literal(Atom("z", ()), True))
        return core

    def schema(self, depth: int, chain: int, effect_depth: int, effect_chain: int) -> Schema:
        scope = [v for v, _ in PARAMS]
        pre = self.chain(scope, chain) if chain else self.formula(scope, depth)
        eff = self.effect_chain(scope, effect_chain) if effect_chain else self.effects(scope, effect_depth)
        return Schema("shape", PARAMS, pre, eff)


schemas = st.builds(
    lambda seed, *shape: _Shapes(seed).schema(*shape),
    st.integers(0, 2**32 - 1),
    st.integers(0, 5),  # formula depth
    st.one_of(st.just(0), st.integers(0, 120)),  # a long alternating chain instead
    st.integers(0, 3),  # effect depth
    st.one_of(st.just(0), st.integers(0, 30)),  # nested forall effects instead
)


# -- comparing the two bodies ------------------------------------------------------------------


def _same_cost(a: float, b: float) -> bool:
    """Equal costs, up to the rounding of a sum grouped another way: the generated code adds a
    step's cost terms one after the other, the interpreter adds each forall binding's subtotal.
    Hypothesis found ``(forall (?q) (and (increase (total-cost) (w ?x)) (increase (total-cost)
    (/ (w ?v) 3.0))))`` costing 5.333333333333334 one way and 5.333333333333333 the other."""
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


def _compare(task, schema: Schema, seed: int, states: int = 6) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a compile failure the nesting limits did not foresee fails the test
        fast = compile_schema(task, schema)
    plain = Interpreted(task.domain, schema)
    rng = random.Random(seed)
    for _ in range(states):
        state = bytes(rng.random() < 0.4 for _ in range(task.n_facts))
        args = [rng.choice(task.objects(t)) for t in ("a", "b")]
        args.append(rng.choice([*task.objects("b"), *task.objects("d")]))
        a, b = task.world(), task.world()
        a.reset(state)
        b.reset(state)
        verdict = fast(a, *args)
        assert verdict == plain(b, *args), (show(schema.precondition), args)
        assert a.facts == b.facts and _same_cost(a.cost, b.cost), (schema.effects, args)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(schema=schemas, seed=st.integers(0, 2**32 - 1))
def test_compiled_schemas_behave_as_the_interpreter_on_random_shapes(task, schema, seed):
    _compare(task, schema, seed)


def _text(effects: tuple[Effect, ...]) -> str:
    def amount(x) -> str:
        if isinstance(x, float):
            return repr(x)
        if len(x) == 2:
            return f"({x[0]} {' '.join(x[1])})"
        return f"({x[0]} {amount(x[1])} {amount(x[2])})"

    def one(e: Effect) -> str:
        match e:
            case Literal(a, positive):
                return str(a) if positive else f"(not {a})"
            case Cost(x):
                return f"(increase (total-cost) {amount(x)})"
            case When(condition, inner):
                return f"(when {_pddl(condition)} (and {' '.join(map(one, inner))}))"
            case EffectForAll(variables, inner):
                return f"(forall ({' '.join(f'{v} - {_pddl_type(t)}' for v, t in variables)}) {_text(inner)})"
        raise AssertionError(e)

    return f"(and {' '.join(map(one, effects))})"


def _pddl_type(t: str) -> str:
    return f"(either {' '.join(t.split(':')[1:])})" if t.startswith("either:") else t


def _pddl(f: Formula) -> str:
    return show(f).replace("either:b:d", "(either b d)")


def _domain_with(action: str) -> str:
    """The shapes domain with one more action."""
    return DOMAIN.rstrip()[:-1] + "\n" + action + ")\n"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(schema=schemas, seed=st.integers(0, 2**32 - 1))
def test_schemas_read_from_text_compile_as_the_interpreter_runs_them(schema, seed):
    """The same shapes written as PDDL, through the reader (which flattens nesting and refuses
    what stays deeper than :data:`MAX_DEPTH`), the task's compiled body against the reader's
    interpreted one."""
    params = " ".join(f"{v} - {_pddl_type(t)}" for v, t in schema.params)
    pre, eff = _pddl(schema.precondition), _text(schema.effects)
    action = f"(:action shape :parameters ({params})\n :precondition {pre}\n :effect {eff})"
    try:
        domain = parse_domain_text(_domain_with(action), file="d.pddl")
    except InputError as error:
        assert f"nested more than {MAX_DEPTH} levels deep" in str(error), error
        return
    task = compile_task(domain, parse_problem_text(PROBLEM, file="one.pddl"), infer_types=False)
    op = domain.operators["shape"]
    fast, plain = task.body(op), op.body
    rng = random.Random(seed)
    for _ in range(6):
        state = bytes(rng.random() < 0.4 for _ in range(task.n_facts))
        args = [rng.choice(task.objects(t)) for t in op.params]
        a, b = task.world(), task.world()
        a.reset(state)
        b.reset(state)
        assert fast(a, *args) == plain(b, *args)
        assert a.facts == b.facts and _same_cost(a.cost, b.cost)


# -- the shapes of issue 17, one by one ---------------------------------------------------------


def _schema(task, pre: str, eff: str = "(z)") -> Schema:
    params = " ".join(f"{v} - {_pddl_type(t)}" for v, t in PARAMS)
    text = _domain_with(f"(:action shape :parameters ({params}) :precondition {pre} :effect {eff})")
    return parse_domain_text(text, file="d.pddl").operators["shape"].body.schema


@pytest.mark.parametrize(
    "pre",
    [
        "(exists (?m - a) (and (p ?x) (r ?x ?m) (r ?m ?x)))",  # the issue's: a conjunct without ?m
        "(exists (?m - a) (p ?x))",  # no conjunct uses ?m
        "(forall (?m - a) (p ?x))",
        "(forall (?m - a) (or (p ?x) (r ?m ?x)))",  # negated: a conjunction with a part without ?m
        "(exists (?m - c) (p ?x))",  # a type without objects: false whatever the body
        "(forall (?m - c) (p ?x))",  # ... and vacuously true
        "(exists (" + " ".join(f"?m{i}" for i in range(60)) + " - a) (p ?x))",  # 60 variables, 2^60 bindings
        "(forall (" + " ".join(f"?m{i}" for i in range(60)) + " - a) (or (p ?x) (r ?m0 ?m59)))",
        "(and " * 400 + "(p ?x)" + ")" * 400,
        "(or " * 400 + "(p ?x)" + ")" * 400,
        "(not " * 401 + "(p ?x)" + ")" * 401,
        "".join(f"(exists (?m{i} - a) " for i in range(400)) + "(p ?m399)" + ")" * 400,
        "(and (p ?x) (or (q ?y) " * 32 + "(z)" + "))" * 32,  # 64 alternating levels: read, compiled
    ],
    ids=["issue", "unused", "forall-unused", "forall-or", "empty-exists", "empty-forall", "exists-60", "forall-60",
         "and-400", "or-400", "not-401", "exists-400", "alternating-64"],
)  # fmt: skip
def test_issue_shapes_compile_and_agree_with_the_interpreter(task, pre):
    schema = _schema(task, pre)
    assert "interpreted" not in (compile_schema(task, schema).__doc__ or "")
    for seed in range(10):
        _compare(task, schema, seed)


def test_effects_nested_past_pythons_limits_agree_with_the_interpreter(task):
    """400 nested forall effects read as one forall over 400 variables (of a type with one
    object): 400 nested loops are more than Python compiles, so that body is interpreted."""
    deep = "".join(f"(forall (?f{i} - one) " for i in range(400)) + "(and (p ?x) (r ?x ?x))" + ")" * 400
    schema = _schema(task, "(p ?x)", "(and (z) " + deep + ")")
    assert len(schema.effects[1].variables) == 400
    assert "interpreted" in compile_schema(task, schema).__doc__
    for seed in range(5):
        _compare(task, schema, seed)
    # forall effects with other effects beside them: not merged, 25 nested loops
    text = "(and (z) " + "".join(f"(forall (?f{i} - one) (and (q k) " for i in range(25)) + "(p ?x)" + "))" * 25 + ")"
    schema = _schema(task, "(p ?x)", text)
    assert "interpreted" in compile_schema(task, schema).__doc__
    for seed in range(5):
        _compare(task, schema, seed)


def test_nesting_past_the_limit_is_refused_with_its_line():
    deep = "(and (p ?x) (or (q ?y) " * 40 + "(z)" + "))" * 40
    text = _domain_with(f"(:action deep :parameters (?x - a ?y - b)\n :precondition {deep} :effect (z))")
    with pytest.raises(InputError) as info:
        parse_domain_text(text, file="d.pddl")
    assert str(info.value).startswith(f"d.pddl:11: action deep is nested more than {MAX_DEPTH} levels deep")
    goal = PROBLEM.replace("(:goal (z))", "(:goal " + "(and (z) (or (z) " * 40 + "(z)" + "))" * 40 + ")")
    with pytest.raises(InputError) as info:
        parse_problem_text(goal, file="one.pddl")
    assert str(info.value).startswith(f"one.pddl:4: the goal is nested more than {MAX_DEPTH} levels deep")


def test_the_nesting_limits_leave_python_a_margin():
    assert MAX_NESTING[0] * 2 <= 200 and MAX_NESTING[1] * 2 <= 100 and MAX_NESTING[2] < 20


# -- the issue's domain through the command line ----------------------------------------------------

VAC = """\
(define (domain vac) (:requirements :strips :typing :existential-preconditions)
  (:types ball room) (:predicates (at ?b - ball ?r - room) (door ?x ?y - room))
  (:action move :parameters (?b - ball ?from ?to - room)
    :precondition (exists (?via - room) (and (at ?b ?from) (door ?from ?via) (door ?via ?to)))
    :effect (and (not (at ?b ?from)) (at ?b ?to))))
"""
VAC_PROBLEM = """\
(define (problem p) (:domain vac) (:objects b1 - ball r1 r2 r3 - room)
  (:init (at b1 r1) (door r1 r2) (door r2 r3)) (:goal (at b1 r3)))
"""


@pytest.mark.parametrize(
    "precondition",
    [
        "(exists (?via - room) (and (at ?b ?from) (door ?from ?via) (door ?via ?to)))",
        "(and (door ?from ?to) (exists (?v - room) (at ?b ?from)))",
        "(and (door ?from ?to) (forall (?v - room) (at ?b ?from)))",
        "(and (door ?from ?to) (exists (" + " ".join(f"?v{i}" for i in range(60)) + " - room) (at ?b ?from)))",
    ],
    ids=["issue", "exists-unused", "forall-unused", "exists-60"],
)
def test_the_issue_domain_solves_validates_and_runs_programs(run_cli, tmp_path, precondition):
    domain = tmp_path / "vac.pddl"
    problem = tmp_path / "p.pddl"
    domain.write_text(VAC.replace(VAC.splitlines()[3].split(":precondition ")[1], precondition))
    problem.write_text(VAC_PROBLEM)
    plan = tmp_path / "plan.txt"
    code, out, err = run_cli(
        "solve", str(domain), str(problem), "--seed", "1", "--generations", "20", "--population", "20",
        "--workers", "1", "--plan-file", str(plan), "--no-progress",
    )  # fmt: skip
    assert code == 0, err
    assert "Traceback" not in err
    code, out, err = run_cli("validate", str(domain), str(problem), str(plan))
    assert code == 0 and out.startswith("valid:"), (out, err)
    bad = tmp_path / "bad.txt"
    bad.write_text("(move b1 r2 r3)\n")
    code, out, _ = run_cli("validate", str(domain), str(problem), str(bad))
    assert code == 1 and out.startswith("invalid: step 1 (move b1 r2 r3)")
    code, out, err = run_cli("program", str(domain), str(problem), "(move t1 t1 t1)")
    assert code == 0 and "1: (move b1 r1 r1)" in out, err

"""Plan validation on a plain reference world, without the GP machinery.

The state is a set of fact tuples ``(predicate, name, ...)``; every world call checks the
predicate's arity and argument types. A plan is a list of ``(operator, object names)``; it is
valid when every step's preconditions hold in turn from the initial state and the goal holds
at the end. After every applied step the domain's processes run (their plain bodies), so a plan is
checked in the dynamic world it will execute in.
Every plan sinergy prints as a solution has passed :func:`validate_plan`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from ..compile.task import Task
from ..errors import DomainError
from ..model.axioms import close
from ..model.formulas import And, Atom, ForAll, Formula, Not, Truth, Variables
from ..model.language import Domain, DomainCodeError, Object, Predicate, World, code_error, fatal
from ..model.problem import Problem

__all__ = ["ReferenceWorld", "PlanCheck", "validate_plan", "goal_holds"]

FactTuple = tuple[str, ...]


class ReferenceWorld(World):
    """Facts as a set of tuples of names; type-checked; no caching (``value``/``subjects``
    read plain look-up tables of the same facts by name, each predicate's built the first time
    it is asked for and kept with every add and delete after).

    ``journal``: when a dict, every fact an add or a delete changes from then on is noted in it
    (the first time) with whether it held before, so that :func:`validate_plan` can tell
    whether a step changed the world without copying the facts at every step."""

    __slots__ = (
        "task", "facts", "static", "_last", "_first", "_by_last", "_by_first", "cost", "_exact", "deriving",
        "journal",
    )  # fmt: skip

    def __init__(self, task: Task) -> None:
        self.task = task
        self.cost = 0.0
        self._exact = Fraction(0)  # the same sum without rounding: ``cost`` may overflow to inf
        self.deriving = False  # True while derived facts are set (sinergy.model.axioms.close)
        self.journal: dict[FactTuple, bool] | None = None
        self.facts: set[FactTuple] = set()
        self.static: set[FactTuple] = set()
        # plain lookups by name for value()/subjects(): (predicate, all args but the last) ->
        # last args, and (predicate, all args but the first) -> first args, of the predicates
        # in _by_last and _by_first (each built when first read: a grid's 40,000 neighbour
        # facts took a third of a plan's check to index, and a PDDL body reads none of them)
        self._last: dict[FactTuple, set[str]] = {}
        self._first: dict[FactTuple, set[str]] = {}
        self._by_last: set[str] = set()
        self._by_first: set[str] = set()
        predicates = task.domain.predicates
        static, facts = self.static, self.facts
        for f in task.problem.init:
            (static if predicates[f.predicate].static else facts).add((f.predicate, *f.args))
        if task.domain.axioms:  # derived facts: the plain naive fixpoint of their rules
            close(task.domain, self)

    @staticmethod
    def _keys(fact: FactTuple) -> tuple[FactTuple, FactTuple]:
        """The look-up keys of a fact: without its last argument, without its first."""
        return fact[:-1], (fact[0], *fact[2:])

    def _table(self, predicate: Predicate, last: bool) -> dict[FactTuple, set[str]]:
        """The look-up table by all arguments but the last (``last``) or the first, with
        ``predicate``'s facts in it (put there now if it has not been read before)."""
        table, done = (self._last, self._by_last) if last else (self._first, self._by_first)
        name = predicate.name
        if name not in done:
            done.add(name)
            for fact in self.static if predicate.static else self.facts:
                if fact[0] == name and len(fact) > 1:
                    key = fact[:-1] if last else (name, *fact[2:])
                    table.setdefault(key, set()).add(fact[-1] if last else fact[1])
        return table

    def _index(self, fact: FactTuple) -> None:
        if len(fact) > 1:  # a 0-ary predicate has neither values nor subjects
            last, first = self._keys(fact)
            if fact[0] in self._by_last:
                self._last.setdefault(last, set()).add(fact[-1])
            if fact[0] in self._by_first:
                self._first.setdefault(first, set()).add(fact[1])

    def _unindex(self, fact: FactTuple) -> None:
        if len(fact) > 1:
            last, first = self._keys(fact)
            if fact[0] in self._by_last:
                self._last[last].discard(fact[-1])
            if fact[0] in self._by_first:
                self._first[first].discard(fact[1])

    def _fact(self, predicate: Predicate, args: Sequence[int]) -> FactTuple:
        task = self.task
        if task.domain.predicates.get(predicate.name) is not predicate:
            raise DomainError(f"{predicate.name} is not a predicate of domain {task.domain.name}")
        if len(args) != predicate.arity:
            raise DomainError(f"predicate {predicate.name} takes {predicate.arity} argument(s), got {len(args)}")
        for a, t in zip(args, predicate.params):
            lo, hi = task.type_range[t]
            if not (isinstance(a, int) and lo <= a < hi):
                what = task.names[a] if isinstance(a, int) and 0 <= a < len(task.names) else repr(a)
                raise DomainError(f"({predicate.name} ...): argument {what} is not a {t}")
        return (predicate.name, *(task.names[a] for a in args))

    def is_fact(self, predicate: Predicate, *args: int) -> bool:
        fact = self._fact(predicate, args)
        return fact in (self.static if predicate.static else self.facts)

    def _changeable(self, predicate: Predicate) -> None:
        """Refuse a change to a static predicate, or to a derived one outside its rules."""
        if predicate.static:
            raise DomainError(f"predicate {predicate.name} is static and cannot be changed")
        if predicate.derived and not self.deriving:
            raise DomainError(f"predicate {predicate.name} is derived (set by its rules) and cannot be changed")

    def add_fact(self, predicate: Predicate, *args: int) -> None:
        self._changeable(predicate)
        fact = self._fact(predicate, args)
        if fact not in self.facts:
            if self.journal is not None:
                self.journal.setdefault(fact, False)
            self.facts.add(fact)
            self._index(fact)

    def delete_fact(self, predicate: Predicate, *args: int) -> None:
        self._changeable(predicate)
        fact = self._fact(predicate, args)
        if fact in self.facts:
            if self.journal is not None:
                self.journal.setdefault(fact, True)
            self.facts.remove(fact)
            self._unindex(fact)

    def values(self, predicate: Predicate, *args: int) -> list[int]:
        if predicate.arity != len(args) + 1:
            raise DomainError(f"value of {predicate.name}: give {predicate.arity - 1} argument(s), got {len(args)}")
        candidates = self.task.objects(predicate.params[-1])
        if not candidates:
            return []
        last, _ = self._keys(self._fact(predicate, (*args, candidates[0])))  # type-checks args
        return self._ids(self._table(predicate, True).get(last, ()), predicate.params[-1])

    def value(self, predicate: Predicate, *args: int) -> int | None:
        found = self.values(predicate, *args)
        return found[0] if found else None

    def subjects(self, predicate: Predicate, *rest: int) -> list[int]:
        if predicate.arity != len(rest) + 1:
            raise DomainError(f"subjects of {predicate.name}: give {predicate.arity - 1} argument(s), got {len(rest)}")
        candidates = self.task.objects(predicate.params[0])
        if not candidates:
            return []
        _, first = self._keys(self._fact(predicate, (candidates[0], *rest)))  # type-checks rest
        return self._ids(self._table(predicate, False).get(first, ()), predicate.params[0])

    def _ids(self, names: set[str] | tuple[()], type_name: str) -> list[int]:
        """Object ids of ``names`` that are of ``type_name``, in id order."""
        lo, hi = self.task.type_range[type_name]
        ids = (self.task.object_id[n] for n in names)
        return sorted(i for i in ids if lo <= i < hi)

    def objects(self, concept: type[Object] | str) -> range:
        return self.task.objects(concept)

    def name(self, obj: int) -> str:
        return self.task.names[obj]

    def object_named(self, name: str) -> int:
        if name not in self.task.object_id:
            raise DomainError(f"unknown object {name}")
        return self.task.object_id[name]

    def number(self, function: str, *args: int) -> float | None:
        if function not in self.task.domain.functions:
            raise DomainError(f"unknown function {function}")
        names = tuple(self.task.names[a] for a in args)
        for name, fargs, value in self.task.problem.numbers:
            if name == function and fargs == names:
                return value
        return None

    def add_cost(self, amount: float) -> None:
        self.cost += amount
        if math.isfinite(amount):
            self._exact += Fraction(amount)

    def exact_cost(self) -> float | int:
        """The cost added: ``cost``, or, when that sum overflowed the floats (each amount
        finite), the exact one as a Python int (a sum that large is a whole number)."""
        if math.isfinite(self.cost) or self._exact == 0:
            return self.cost
        return round(self._exact)


class _GoalTruth(Truth[dict[str, str]]):
    """Whether a goal formula holds in a reference state (fact tuples by name)."""

    def __init__(self, domain: Domain, facts: set[FactTuple], static: set[FactTuple], task: Task) -> None:
        self.domain, self.facts, self.static, self.task = domain, facts, static, task

    def atom(self, f: Atom, env: dict[str, str]) -> bool:
        if f.predicate == "=":
            return env.get(f.args[0], f.args[0]) == env.get(f.args[1], f.args[1])
        fact = (f.predicate, *(env.get(a, a) for a in f.args))
        return fact in (self.static if self.domain.predicates[f.predicate].static else self.facts)

    def bindings(self, variables: Variables, env: dict[str, str]) -> list[dict[str, str]]:
        return [{**env, **b} for b in _bindings(variables, self.task)]


def goal_holds(
    domain: Domain,
    problem: Problem,
    facts: set[FactTuple],
    static: set[FactTuple],
    task: Task,
    env: dict[str, str] | None = None,
) -> bool:
    """Whether ``problem``'s goal formula holds in a reference state."""
    return _GoalTruth(domain, facts, static, task).holds(problem.goal, env or {})


def _bindings(variables: Variables, task: Task) -> list[dict[str, str]]:
    result: list[dict[str, str]] = [{}]
    for var, type_name in variables:
        result = [{**b, var: task.names[o]} for b in result for o in task.objects(type_name)]
    return result


@dataclass(frozen=True, slots=True)
class PlanCheck:
    """The verdict on a plan: ``valid``, and where it fails (step index from 1) and why."""

    valid: bool
    failed_step: int | None = None
    reason: str | None = None
    goals_hold: bool = False
    cost: float = 0.0  # the plan's action cost (its length under unit costs)


def validate_plan(task: Task, plan: Sequence[tuple[str, Sequence[str]]]) -> PlanCheck:
    """Simulate ``plan`` (operator name, argument names) from the initial state on a
    :class:`ReferenceWorld` and check every step applies and the goal holds at the end."""
    domain = task.domain
    world = ReferenceWorld(task)
    for i, (name, args) in enumerate(plan, start=1):
        text = "(" + " ".join((name, *args)) + ")"
        op = domain.operators.get(name)
        if op is None:
            return PlanCheck(False, i, f"step {i} {text}: unknown operator {name}")
        if len(args) != op.arity:
            return PlanCheck(False, i, f"step {i} {text}: {name} takes {op.arity} argument(s), got {len(args)}")
        objects = []
        for a, t in zip(args, op.params):
            o = task.object_id.get(a)
            if o is None:
                return PlanCheck(False, i, f"step {i} {text}: unknown object {a}")
            if op.explain is None and not domain.is_subtype(task.object_type[o], t):
                return PlanCheck(False, i, f"step {i} {text}: {a} is a {task.object_type[o]}, not a {t}")
            objects.append(o)
        world.journal = {}  # what this step changes (a copy of the facts a step cost rnp's 200 steps 10,000 each)
        try:
            applied = task.plain_body(op)(world, *objects)
        except DomainCodeError:
            raise
        except DomainError as error:
            return PlanCheck(False, i, f"step {i} {text}: {error}")
        except BaseException as error:  # the domain's code, guarded as in every phase
            if fatal(error):
                where = f" ({op.source})" if op.source else ""
                raise code_error(f"operator {text}{where}", error) from None
            if not isinstance(error, Exception):
                raise  # an interrupt (a signal, the time limit's timer)
            return PlanCheck(False, i, f"step {i} {text}: operator raised {type(error).__name__}: {error}")
        if applied is not True:
            if any((fact in world.facts) != held for fact, held in world.journal.items()):
                return PlanCheck(False, i, f"step {i} {text}: operator changed the world but reported failure")
            why = op.explain(world, *objects) if op.explain else "preconditions do not hold"
            return PlanCheck(False, i, f"step {i} {text}: {why}")
    cost = world.exact_cost() if task.has_costs else float(len(plan))
    if not goal_holds(domain, task.problem, world.facts, world.static, task):
        missing = unreached_goals(domain, task.problem, world.facts, world.static, task)
        detail = f": {', '.join(missing[:5])}{', ...' if len(missing) > 5 else ''}" if missing else ""
        return PlanCheck(False, None, f"the plan ends with some goal not achieved{detail}", cost=cost)
    return PlanCheck(True, None, None, True, cost)


def unreached_goals(
    domain: Domain, problem: Problem, facts: set[FactTuple], static: set[FactTuple], task: Task
) -> list[str]:
    """The conjuncts of the goal (quantifiers expanded) that do not hold, as text."""
    out: list[str] = []
    truth = _GoalTruth(domain, facts, static, task)

    def walk(f: Formula, env: dict[str, str]) -> None:
        if isinstance(f, And):
            for part in f.parts:
                walk(part, env)
        elif isinstance(f, ForAll):
            for b in truth.bindings(f.variables, env):
                walk(f.body, b)
        elif not truth.holds(f, env):
            out.append(_formula_text(f, env))

    walk(problem.goal, {})
    return out


def _formula_text(f: Formula, env: dict[str, str]) -> str:
    if isinstance(f, Atom):
        return "(" + " ".join((f.predicate, *(env.get(a, a) for a in f.args))) + ")"
    if isinstance(f, Not):
        return f"(not {_formula_text(f.body, env)})"
    return "a " + type(f).__name__.lower() + " goal" + (f" (line {f.line})" if f.line else "")

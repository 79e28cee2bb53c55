"""The unified-planning front end: a UP problem converted directly into sinergy's model.

:func:`convert` reads a ``unified_planning.model.Problem`` (built with UP's Python API, or read
by UP's own readers) into the same :class:`~sinergy.Domain` and :class:`~sinergy.Problem` the
PDDL reader builds — through the PDDL reader's own builder,
:func:`~sinergy.io.pddl.build_domain`, so the checks, static predicates, compiled bodies and
connectives are those of a PDDL domain — and keeps the way back: :meth:`Converted.plan` turns a
sinergy plan into a ``SequentialPlan`` of the original problem's actions and objects. No PDDL
text is written or read.

What is converted: user types, flat or hierarchical (a type's parent, else ``object``); boolean
fluents as predicates; objects an action names as domain constants (as PDDL writes them), the
others as the problem's objects, each type's in the problem's order; the initial state (the
values set, and a fluent's default ``True`` for every grounding not set); instantaneous actions
with preconditions and effects — ``and``, ``or``, ``not``, ``implies``, ``iff``, ``=`` between
objects, ``exists``, ``forall``; effects that make a fluent true or false, conditional ones,
``forall`` ones; the goals; the quality metric ``MinimizeActionCosts`` with integer constant
costs (each action's cost an ``(increase (total-cost) c)`` effect, the problem minimising
total cost) and ``MinimizeSequentialPlanLength`` (sinergy's unit cost: a plan's cost is its
length). Conditions are first simplified by UP's simplifier, as UP's PDDL writer does; an action
whose precondition simplifies to false is left out (it can never apply), as the writer does.
Anything else (numeric fluents, durative actions, …: outside the engine's ``supported_kind``)
raises an :class:`~sinergy.errors.InputError` naming it. So every problem the engine accepts
is converted directly: nothing goes through PDDL text.

Names: sinergy's names are PDDL-like (lowercase letters, digits, ``-``, ``_``, starting with a
letter). A UP name already of that form is kept; any other is lowercased, every other character
made ``_``, prefixed with ``x_`` when it does not start with a letter, and suffixed ``_``, ``__``,
… until it is unlike every name given before it in its kind (types, predicates and
actions share one kind, objects another, each action's parameters and variables a third). So
``Robot 1``, ``at(x)``, ``1st``, ``A`` beside ``a`` all convert, and the plan maps back through
the names given, never by parsing them.

>>> from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Object, Problem, UserType
>>> Room = UserType("Room")
>>> at = Fluent("At", BoolType(), r=Room)
>>> go = InstantaneousAction("go to!", a=Room, b=Room)
>>> go.add_precondition(at(go.a)); go.add_effect(at(go.a), False); go.add_effect(at(go.b), True)
>>> p = Problem("demo"); _ = p.add_fluent(at, default_initial_value=False); p.add_action(go)
>>> r1, r2 = Object("Room 1", Room), Object("2nd room", Room); p.add_objects([r1, r2])
>>> p.set_initial_value(at(r1), True); p.add_goal(at(r2))
>>> converted = convert(p)
>>> sorted(converted.domain.operators), converted.problem.objects
(['go_to_'], (('room_1', 'room'), ('x_2nd_room', 'room')))
>>> print(converted.plan([("go_to_", ("room_1", "x_2nd_room"))]))
SequentialPlan:
    go to!(Room 1, 2nd room)
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable
from typing import Any

import unified_planning as up
from unified_planning.model import FNode, InstantaneousAction
from unified_planning.model.metrics import MinimizeActionCosts, MinimizeSequentialPlanLength
from unified_planning.plans import ActionInstance, SequentialPlan

from ..errors import InputError
from ..model.formulas import And, Atom, Exists, Fact, ForAll, Formula, Not, Or
from ..model.language import ROOT_TYPE, Domain
from ..model.plan import Action
from ..model.problem import Problem
from ..model.schema import EQUALITY, Cost, Effect, EffectForAll, Literal, Schema, When
from .pddl import build_domain, check_depth

__all__ = ["Converted", "Names", "convert"]

_VALID = re.compile(r"^[a-z][a-z0-9_\-]*$")
_RESERVED = frozenset({ROOT_TYPE, EQUALITY, "total-cost", "prog2", "either"})


class Names:
    """An injective naming of UP names in sinergy's form (see the module's docstring)."""

    def __init__(self, taken: Iterable[str] = ()) -> None:
        self.used: set[str] = set(taken)

    def __call__(self, name: str) -> str:
        base = name if _VALID.match(name) else name.lower()
        if not _VALID.match(base):
            base = re.sub(r"[^a-z0-9_\-]", "_", base)
            if not base[:1].isalpha():
                base = "x_" + base
        candidate = base
        while candidate in self.used:  # as UP's PDDL writer makes a keyword a name: object -> object_
            candidate += "_"
        self.used.add(candidate)
        return candidate


class Converted:
    """A UP problem as sinergy's :attr:`domain` and :attr:`problem`, and the way back to its
    actions and objects (:meth:`plan`); :attr:`seconds`: the time the conversion took."""

    def __init__(
        self,
        up_problem: up.model.Problem,
        domain: Domain,
        problem: Problem,
        actions: dict[str, InstantaneousAction],
        objects: dict[str, up.model.Object],
        seconds: float,
    ) -> None:
        self.up_problem = up_problem
        self.domain = domain
        self.problem = problem
        self.actions = actions
        self.objects = objects
        self.seconds = seconds

    def action(self, step: Action) -> ActionInstance:
        """One step of a sinergy plan as an action instance of the UP problem."""
        name, args = step
        em = self.up_problem.environment.expression_manager
        return ActionInstance(self.actions[name], tuple(em.ObjectExp(self.objects[a]) for a in args))

    def plan(self, actions: Iterable[Action]) -> SequentialPlan:
        """A sinergy plan as a ``SequentialPlan`` of the UP problem's actions and objects."""
        return SequentialPlan([self.action(a) for a in actions], self.up_problem.environment)


def convert(problem: up.model.Problem) -> Converted:
    """Convert ``problem`` into sinergy's model (see the module's docstring); an
    :class:`~sinergy.errors.InputError` names what cannot be converted."""
    t0 = time.perf_counter()
    converted = _Converter(problem).run()
    converted.seconds = time.perf_counter() - t0
    return converted


Scope = dict[Any, str]
"""UP parameters and variables in scope -> their sinergy variable names (``?x``)."""


class _Converter:
    def __init__(self, problem: up.model.Problem) -> None:
        self.up = problem
        self.file = f"<UP problem {problem.name}>"
        self.names = Names(_RESERVED)  # types, predicates, actions
        self.object_names = Names()
        self.types: dict[Any, str] = {}
        self.predicates: dict[Any, str] = {}
        self.objects: dict[Any, str] = {}  # UP object -> name
        self.object_nodes: dict[FNode, str] = {}  # UP object expression -> name
        self.constants: set[Any] = set()  # objects named in actions
        self.simplify: Callable[[FNode], FNode] = problem.environment.simplifier.simplify
        self.variables = Names()  # an action's parameters and variables (the goal's variables)
        self.variable_names: dict[Any, str] = {}

    def fail(self, message: str) -> InputError:
        return InputError(f"sinergy cannot convert this problem: {message}", file=self.file)

    # -- names ---------------------------------------------------------------------------------
    def type_name(self, t: Any) -> str:
        if not t.is_user_type():
            raise self.fail(f"{t} is not a user type (sinergy's objects and parameters are of user types)")
        return self.types[t]

    def object_name(self, node: FNode) -> str:
        """The name of an object expression (remembered by node: UP shares its nodes)."""
        name = self.object_nodes.get(node)
        if name is None:
            name = self.object_nodes[node] = self.objects[node.object()]
        return name

    def term(self, node: FNode, scope: Scope) -> str:
        if node.is_object_exp():
            if self.in_action:
                self.constants.add(node.object())
            return self.object_name(node)
        if node.is_parameter_exp():
            return scope[node.parameter()]
        if node.is_variable_exp():
            return scope[node.variable()]
        raise self.fail(f"{node} is not an object, a parameter or a variable")

    def bound(self, variables: Iterable[Any], scope: Scope) -> tuple[tuple[tuple[str, str], ...], Scope]:
        inner = dict(scope)
        out = []
        for v in variables:
            name = self.variable_names.get(v)
            if name is None:  # the same variable quantified again keeps its name
                name = self.variable_names[v] = "?" + self.variables(v.name)
            inner[v] = name
            out.append((name, self.type_name(v.type)))
        return tuple(out), inner

    # -- formulas ------------------------------------------------------------------------------
    def formula(self, node: FNode, scope: Scope) -> Formula:
        """A (simplified) UP condition as a formula, read flat as the PDDL reader reads its text."""
        if node.is_fluent_exp():
            fluent = node.fluent()
            if not fluent.type.is_bool_type():
                raise self.fail(f"numeric fluent {fluent.name} in a condition")
            return Atom(self.predicates[fluent], tuple(self.term(a, scope) for a in node.args))
        if node.is_and():
            return And(_spliced((self.formula(a, scope) for a in node.args), And))
        if node.is_or():
            return Or(_spliced((self.formula(a, scope) for a in node.args), Or))
        if node.is_not():
            inner = self.formula(node.arg(0), scope)
            return inner.body if isinstance(inner, Not) else Not(inner)
        if node.is_implies():
            return self.implies(self.formula(node.arg(0), scope), self.formula(node.arg(1), scope))
        if node.is_iff():  # as UP writes it: (and (imply a b) (imply b a))
            a, b = self.formula(node.arg(0), scope), self.formula(node.arg(1), scope)
            return And(_spliced((self.implies(a, b), self.implies(b, a)), And))
        if node.is_equals():
            left, right = node.arg(0), node.arg(1)
            if not (left.type.is_user_type() and right.type.is_user_type()):
                raise self.fail(f"numeric comparison {node}")
            return Atom(EQUALITY, (self.term(left, scope), self.term(right, scope)))
        if node.is_exists() or node.is_forall():
            quantifier = Exists if node.is_exists() else ForAll
            variables, inner_scope = self.bound(node.variables(), scope)
            body = self.formula(node.arg(0), inner_scope)
            if isinstance(body, quantifier) and not {v for v, _ in body.variables} & {v for v, _ in variables}:
                return quantifier((*variables, *body.variables), body.body)
            return quantifier(variables, body)
        if node.is_true():
            return And(())
        if node.is_false():
            return Or(())
        raise self.fail(f"condition {node} (sinergy reads and, or, not, implies, iff, =, exists, forall)")

    @staticmethod
    def implies(a: Formula, b: Formula) -> Formula:
        return Or(_spliced((Not(a), b), Or))

    def conjunction(self, conditions: Iterable[FNode], scope: Scope) -> Formula | None:
        """The conjunction of ``conditions`` simplified, split at a top-level ``and``; None when
        one is false."""
        parts: list[Formula] = []
        for condition in conditions:
            c = condition if condition.is_fluent_exp() else self.simplify(condition)
            if c.is_false():
                return None
            if c.is_true():
                continue
            parts.append(self.formula(c, scope))
        return And(_spliced(parts, And))

    # -- actions -------------------------------------------------------------------------------
    in_action = False

    def schema(self, action: Any, name: str, cost: FNode | None) -> Schema | None:
        if not isinstance(action, InstantaneousAction):
            raise self.fail(f"action {action.name} is not instantaneous")
        self.in_action = True
        try:
            return self._schema(action, name, cost)
        finally:  # however it ends: the goal's objects are not constants
            self.in_action = False

    def _schema(self, action: InstantaneousAction, name: str, cost: FNode | None) -> Schema | None:
        self.variables, self.variable_names = Names(), {}
        scope: Scope = {}
        params = []
        for p in action.parameters:
            var = "?" + self.variables(p.name)
            scope[p] = var
            params.append((var, self.type_name(p.type)))
        precondition = self.conjunction(action.preconditions, scope)
        if precondition is None:
            return None  # never applies
        effects: list[Effect] = []
        for e in action.effects:
            effect = self.effect(e, scope)
            if effect is not None:
                effects.append(effect)
        if cost is not None:
            effects.append(Cost(float(self.cost(action, cost))))
        return Schema(name, tuple(params), precondition, tuple(effects))

    def effect(self, e: Any, scope: Scope) -> Effect | None:
        if not e.is_assignment() or not e.fluent.type.is_bool_type():
            raise self.fail(f"effect {e} (sinergy's effects make a fluent true or false)")
        value = self.simplify(e.value)
        if not value.is_bool_constant():
            raise self.fail(f"effect {e}: the value assigned must be true or false")
        variables, inner = self.bound(e.forall, scope) if e.is_forall() else ((), scope)
        fluent = e.fluent
        atom = Atom(self.predicates[fluent.fluent()], tuple(self.term(a, inner) for a in fluent.args))
        effect: Effect = Literal(atom, value.is_true())
        condition = self.simplify(e.condition)
        if condition.is_false():
            return None
        if not condition.is_true():
            effect = When(self.formula(condition, inner), (effect,))
        return EffectForAll(variables, (effect,)) if variables else effect

    def cost(self, action: Any, cost: FNode) -> int:
        value = self.simplify(cost)
        if not value.is_int_constant():
            raise self.fail(f"action {action.name}: its cost {cost} is not an integer constant")
        amount: int = value.constant_value()
        if amount < 0:
            raise self.fail(f"action {action.name}: its cost {amount} is negative")
        return amount

    # -- the whole problem ---------------------------------------------------------------------
    def run(self) -> Converted:
        p = self.up
        for t in p.user_types:
            self.types[t] = self.names(t.name)
        type_decls = [
            (self.types[t], ROOT_TYPE if t.father is None else self.types[t.father], None) for t in p.user_types
        ]
        predicate_decls: list[tuple[str, list[tuple[str, str, int | None]], int | None]] = []
        for fluent in p.fluents:
            if not fluent.type.is_bool_type():
                raise self.fail(f"fluent {fluent.name} is not boolean (sinergy plans with boolean fluents)")
            self.predicates[fluent] = name = self.names(fluent.name)
            params = Names()
            predicate_decls.append(
                (name, [("?" + params(a.name), self.type_name(a.type), None) for a in fluent.signature], None)
            )
        for obj in p.all_objects:
            self.type_name(obj.type)
            self.objects[obj] = self.object_names(obj.name)
        costs = self.metric()
        schemas: list[Schema] = []
        actions: dict[str, InstantaneousAction] = {}
        for action in p.actions:
            name = self.names(action.name)
            schema = self.schema(action, name, None if costs is None else costs(action))
            if schema is not None:
                schemas.append(schema)
                actions[name] = action
        constants = [(self.objects[o], self.types[o.type], None) for o in p.all_objects if o in self.constants]
        domain_name = Names()(p.name or "up") + "-domain"
        domain = build_domain(
            domain_name,
            types=type_decls,
            constants=constants,
            predicates=predicate_decls,
            actions=schemas,
            file=self.file,
        )
        self.variables, self.variable_names = Names(), {}
        goal = self.conjunction(p.goals, {})
        problem = Problem(
            name=p.name or "up",
            domain_name=domain_name,
            objects=tuple((self.objects[o], self.types[o.type]) for o in p.all_objects if o not in self.constants),
            init=self.init(),
            goal=Or(()) if goal is None else goal,
            source=self.file,
            metric=None if costs is None else "minimize (total-cost)",
        )
        check_depth([problem.goal], "the goal", self.file, None)
        return Converted(p, domain, problem, actions, {n: o for o, n in self.objects.items()}, 0.0)

    def metric(self) -> Callable[[Any], FNode | None] | None:
        """Each action's cost (None: unit costs)."""
        metrics = self.up.quality_metrics
        if len(metrics) > 1:
            raise self.fail(f"{len(metrics)} quality metrics (sinergy optimises one)")
        if not metrics or isinstance(metrics[0], MinimizeSequentialPlanLength):
            return None
        metric = metrics[0]
        if not isinstance(metric, MinimizeActionCosts):
            raise self.fail(f"quality metric {metric} (sinergy minimises action costs or plan length)")

        def cost(action: Any) -> FNode:
            found = metric.get_action_cost(action)
            if found is None:
                raise self.fail(f"action {action.name} has no cost")
            return found

        return cost

    def init(self) -> tuple[Fact, ...]:
        facts: list[Fact] = []
        explicit = self.up.explicit_initial_values
        for node, value in explicit.items():
            if not node.is_fluent_exp() or not node.fluent().type.is_bool_type():
                raise self.fail(f"initial value of {node}")
            if value.is_true():
                facts.append(Atom(self.predicates[node.fluent()], tuple(self.object_name(a) for a in node.args)))
            elif not value.is_false():
                raise self.fail(f"initial value {value} of {node}")
        for fluent, default in self.up.fluents_defaults.items():
            if default.is_true():  # every grounding not set otherwise holds
                for node in up.model.fluent.get_all_fluent_exp(self.up, fluent):
                    if node not in explicit:
                        facts.append(Atom(self.predicates[fluent], tuple(self.object_name(a) for a in node.args)))
        return tuple(facts)


def _spliced(parts: Iterable[Formula], kind: type[And] | type[Or]) -> tuple[Formula, ...]:
    """``parts`` with the parts of each one of the same ``kind`` in its place (as the PDDL reader)."""
    return tuple(q for p in parts for q in (p.parts if isinstance(p, kind) else (p,)))

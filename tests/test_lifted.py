"""The lifted relaxation (:mod:`sinergy.heuristics.lifted`) against the ground one and against a
brute-force relaxed reachability, on random states of shared IPC and paper tasks."""

from __future__ import annotations

import heapq
import itertools
import math
import random

import pytest

from sinergy.gp.heuristics import RelaxedTask
from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.heuristics.lifted import LiftedRelaxation
from sinergy.model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, nnf, relevant_variables
from sinergy.model.schema import EQUALITY, EffectForAll, Literal, When, members
from sinergy.solving.load import load

from .conftest import shared_path

# tasks the ground relaxation is exact on (no disjunction of dynamic atoms left once statics are decided)
EXACT = [
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-4-0.pddl"),
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-5-0.pddl"),
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl"),
    ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl"),
    ("ipc/assembly/domain.pddl", "ipc/assembly/prob01.pddl"),  # forall, when, a static or
    ("paper/domains/rnp.pddl", "paper/rnp/rnp-2.pddl"),
]
# tasks with exists / or over dynamic atoms: the ground relaxation keeps only the common atoms
DISJUNCTIVE = [
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f1-2.pddl"),
    ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-2-0.pddl"),
    ("ipc/movie/domain.pddl", "ipc/movie/prob01.pddl"),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-4.pddl"),
]


def _load(files):
    loaded = load(str(shared_path(files[0])), str(shared_path(files[1])))
    return loaded.encoding


def _states(enc, n, seed, steps=12):
    """The initial state and the states along random walks of applicable actions."""
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    rng = random.Random(seed)
    out = [bytes(enc.task.init)]
    while len(out) < n:
        facts, cost = bytes(enc.task.init), 0.0
        for _ in range(rng.randrange(1, steps)):
            children = local.successors(facts, cost)
            if not children:
                break
            _, facts, cost, _ = rng.choice(children)
            out.append(facts)
    return out[:n]


def _goals(task):
    return [f for _, _, fids in task.goal.groups for f in fids]


def _ground_hmax(relaxed, facts, goals):
    """h_max on the ground relaxed task's units (the reference, written out here)."""
    open_goals = [g for g in goals if not facts[g]]
    if not open_goals:
        return 0.0
    cost = {}
    left = [len(pre) for _, pre, _ in relaxed.units]
    value = [0.0] * len(left)
    consumers = {}
    for u, (_, pre, _) in enumerate(relaxed.units):
        for f in pre:
            consumers.setdefault(f, []).append(u)
    heap = [(0.0, f) for f in range(len(facts)) if facts[f]]
    for u, n in enumerate(left):
        if n == 0:
            heap += [(1.0, g) for g in relaxed.units[u][2]]
    heapq.heapify(heap)
    while heap:
        c, f = heapq.heappop(heap)
        if f in cost:
            continue
        cost[f] = c
        for u in consumers.get(f, ()):
            left[u] -= 1
            value[u] = max(value[u], c)
            if left[u] == 0:
                for g in relaxed.units[u][2]:
                    if g not in cost:
                        heapq.heappush(heap, (value[u] + 1.0, g))
    return max(cost.get(g, math.inf) for g in open_goals)


class _Reach:
    """Brute-force relaxed reachability: every ground action (parameters over their types) applied
    whenever its precondition holds in the reached facts with negated dynamic atoms true, until
    nothing new is added; formulas decided exactly (or, exists, forall over the objects)."""

    def __init__(self, task):
        self.task = task
        self.domain = task.domain
        self.actions = []
        for op in task.operators:
            schema = op.body.schema
            domains = [self.objects(t) for _, t in schema.params]
            for combo in itertools.product(*domains):
                env = dict(zip((v for v, _ in schema.params), combo))
                self.actions.append((nnf(schema.precondition), schema.effects, env))

    def objects(self, type_name):
        out = []
        for t in members(self.domain, type_name):
            out += [o for o in self.task.objects(t) if o not in out]
        return out

    def fid(self, a, env):
        p = self.domain.predicates[a.predicate]
        args = tuple(env[x] if x.startswith("?") else self.task.object_id[x] for x in a.args)
        for o, t in zip(args, p.params):
            if o not in self.objects(t):
                return None, p
        return self.task.fact_id(p, args), p

    def holds(self, f: Formula, env, reached) -> bool:
        if isinstance(f, Atom):
            if f.predicate == EQUALITY:
                a, b = (env[x] if x.startswith("?") else self.task.object_id[x] for x in f.args)
                return a == b
            fid, p = self.fid(f, env)
            if fid is None:
                return False
            return fid in self.task.static_facts if p.static else fid in reached
        if isinstance(f, Not):
            if f.body.predicate != EQUALITY and not self.domain.predicates[f.body.predicate].static:
                return True
            return not self.holds(f.body, env, reached)
        if isinstance(f, And):
            return all(self.holds(p, env, reached) for p in f.parts)
        if isinstance(f, Or):
            return any(self.holds(p, env, reached) for p in f.parts)
        used, unused = relevant_variables(f)
        inhabited = all(self.objects(t) for _, t in unused)
        bindings = (
            dict(env, **dict(zip((v for v, _ in used), c)))
            for c in itertools.product(*(self.objects(t) for _, t in used))
        )
        if isinstance(f, Exists):
            return inhabited and any(self.holds(f.body, b, reached) for b in bindings)
        assert isinstance(f, ForAll)
        return not inhabited or all(self.holds(f.body, b, reached) for b in bindings)

    def adds(self, effects, env, reached, out):
        for e in effects:
            if isinstance(e, Literal) and e.positive:
                fid, _ = self.fid(e.atom, env)
                if fid is not None:
                    out.add(fid)
            elif isinstance(e, When):
                if self.holds(nnf(e.condition), env, reached):
                    self.adds(e.effects, env, reached, out)
            elif isinstance(e, EffectForAll):
                for c in itertools.product(*(self.objects(t) for _, t in e.variables)):
                    self.adds(e.effects, dict(env, **dict(zip((v for v, _ in e.variables), c))), reached, out)

    def reached(self, facts):
        reached = {f for f in range(len(facts)) if facts[f]}
        while True:
            new: set[int] = set()
            for pre, effects, env in self.actions:
                if self.holds(pre, env, reached):
                    self.adds(effects, env, reached, new)
            if new <= reached:
                return reached
            reached |= new


def _check_plan(lifted, relaxed, facts, goals):
    """The h_FF relaxed plan: each step a ground unit of the relaxed task (its action, the fact
    among its adds, its precondition within the step's), applicable in order from ``facts``,
    reaching every goal; its size is h_FF."""
    plan = lifted.relaxed_plan(facts, goals)
    assert plan is not None
    units = {}
    for a, pre, adds in relaxed.units:
        units.setdefault(relaxed.actions[a], []).append((set(pre), set(adds)))
    for action, pres, f in plan:
        assert any(f in adds and pre <= set(pres) for pre, adds in units.get(action, ())), (action, f)
    reached = {g for g in range(len(facts)) if facts[g]}
    left = list(plan)
    while left:
        ready = [s for s in left if set(s[1]) <= reached]
        assert ready, "a relaxed plan step whose precondition is never reached"
        for s in ready:
            reached.add(s[2])
            left.remove(s)
    assert set(goals) <= reached
    return len({a for a, _, _ in plan})


@pytest.mark.parametrize("files", EXACT, ids=lambda f: f[1].split("/")[-1])
def test_lifted_equals_the_ground_relaxation_where_that_is_exact(files):
    enc = _load(files)
    task = enc.task
    lifted, relaxed = LiftedRelaxation(task), RelaxedTask(task)
    goals = _goals(task)
    for facts in _states(enc, 25, seed=1):
        h = lifted.h_add(facts, goals)
        assert h == relaxed.h_add(facts, goals)
        hmax = lifted.h_max(facts, goals)
        assert hmax == _ground_hmax(relaxed, facts, goals)
        helpful: set[int] = set()
        hff = lifted.h_add(facts, goals, ff=True, helpful=helpful)
        assert hmax <= hff <= h or (h == 0 and hff == 0)
        if 0 < h < math.inf:
            assert _check_plan(lifted, relaxed, facts, goals) == hff
            assert helpful, "some relaxed-plan fact is reached by an applicable action"
        for g in goals[:3]:  # single goals too (the fitness asks for them after an inf)
            assert lifted.h_add(facts, [g]) == relaxed.h_add(facts, [g])


def _conditional(effects) -> bool:
    return any(isinstance(e, When) or (isinstance(e, EffectForAll) and _conditional(e.effects)) for e in effects)


@pytest.mark.parametrize("files", EXACT, ids=lambda f: f[1].split("/")[-1])
def test_helpful_actions_are_the_relaxed_plans_applicable_actions_lifted_and_ground(files):
    """Operator-level helpful actions (FD's preferred operators): each relaxation's are the
    actions of its own relaxed plan whose precondition holds in the state — the real successors'
    actions among that plan's (these tasks have no negative preconditions; where a plan step is
    an action's conditional effect, its condition must hold too, so there they are some of
    them) — the compiled core's equal the Python reference's, and the lifted relaxation's equal
    the ground one's wherever their relaxed plans are the same actions (they break h_add's ties
    apart)."""
    enc = _load(files)
    task = enc.task
    lifted, relaxed = LiftedRelaxation(task), RelaxedTask(task)
    reference = RelaxedTask(task, compiled=False)
    t = relaxed.tables
    by_action: dict[int, list[tuple[int, ...]]] = {}  # each action's units' preconditions, from the tables
    for u, a in enumerate(t.action):
        if a >= 0:
            by_action.setdefault(a, []).append(tuple(t.pre[t.pre_start[u] : t.pre_start[u + 1]]))
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    goals = _goals(task)
    names = task.names
    conditional = any(_conditional(op.body.schema.effects) for op in task.operators)
    compared = 0
    for facts in _states(enc, 25, seed=3):
        applicable = set()
        for (code, objects), _, _, _ in local.successors(facts, 0.0):
            op = enc.operators[code]
            applicable.add("(" + " ".join((op.name, *(names[o] for o in objects))) + ")")
        ground: set[tuple[int, tuple[int, ...]]] = set()
        plan: set[int] = set()
        h = relaxed.h_add(facts, goals, ff=True, actions=ground)
        assert relaxed.h_ff(facts, goals, plan=plan) == h
        ground_plan = {relaxed.actions[a] for a in plan}
        expected = ground_plan & applicable
        got = {lifted.action_name(k) for k in ground}
        assert got <= expected if conditional else got == expected
        same: set[tuple[int, tuple[int, ...]]] = set()
        assert reference.h_add(facts, goals, ff=True, actions=same) == h and same == ground
        # by definition: the plan's actions with a unit whose preconditions all hold
        state = relaxed.state(facts)
        holds = {a for a in plan if any(all(state[g] for g in pre) for pre in by_action[a])}
        assert {relaxed._action_key(a) for a in holds} == ground
        assert relaxed.core.applicable(state, plan) == relaxed.reference.applicable(state, plan)
        mine: set[tuple[int, tuple[int, ...]]] = set()
        hl = lifted.h_add(facts, goals, ff=True, actions=mine)
        lifted_plan = {a for a, _, _ in lifted.relaxed_plan(facts, goals) or ()}
        expected = lifted_plan & applicable
        got = {lifted.action_name(k) for k in mine}
        assert got <= expected if conditional else got == expected
        if 0 < h < math.inf:
            assert mine and ground, "a relaxed plan starts with an applicable action"
        if lifted_plan == ground_plan:
            compared += 1
            assert (mine <= ground if conditional else mine == ground) and hl == h
    assert compared >= 10


@pytest.mark.parametrize("files", DISJUNCTIVE, ids=lambda f: f[1].split("/")[-1])
def test_lifted_is_exact_on_disjunctions_and_dead_ends(files):
    """Where the ground relaxation over-approximates an or / exists, the lifted one is at least
    as large (exact alternatives), and it is infinite exactly where brute-force relaxed
    reachability says a goal is unreachable."""
    enc = _load(files)
    task = enc.task
    lifted, relaxed = LiftedRelaxation(task), RelaxedTask(task)
    reach = _Reach(task)
    goals = _goals(task)
    for facts in _states(enc, 12, seed=2):
        h = lifted.h_add(facts, goals)
        assert h >= relaxed.h_add(facts, goals)
        hmax = lifted.h_max(facts, goals)
        reachable = set(goals) <= reach.reached(facts)
        assert (hmax < math.inf) == reachable == (h < math.inf)
        for g in goals:
            assert (lifted.h_max(facts, [g]) < math.inf) == (g in reach.reached(facts))
        hff = lifted.h_add(facts, goals, ff=True)
        assert hff <= h
        if 0 < h < math.inf:
            plan = lifted.relaxed_plan(facts, goals)
            assert plan is not None and len({a for a, _, _ in plan}) == hff


def test_a_dead_end_is_infinite():
    """One-way roads: from ``a`` the place ``e`` is never reached (h = inf for h_add, h_FF and
    h_max alike), ``b`` is; from ``b`` after the road back is gone, ``a`` is a dead end."""
    from sinergy.compile import compile_task
    from sinergy.io.pddl import parse_domain_text, parse_problem_text

    domain = parse_domain_text(
        """(define (domain d) (:requirements :typing :negative-preconditions)
        (:types place)
        (:predicates (at ?p - place) (road ?a ?b - place) (visited ?p - place))
        (:action go :parameters (?a ?b - place)
          :precondition (and (at ?a) (road ?a ?b) (or (visited ?a) (not (visited ?b))))
          :effect (and (at ?b) (not (at ?a)) (visited ?b))))"""
    )
    problem = parse_problem_text(
        """(define (problem p) (:domain d) (:objects a b c e - place)
        (:init (at a) (road a b) (road c e))
        (:goal (and (visited b) (at e))))"""
    )
    task = compile_task(domain, problem)
    lifted = LiftedRelaxation(task)
    p = task.domain.predicates
    ids = task.object_id
    visited_b = task.fact_id(p["visited"], (ids["b"],))
    at_e = task.fact_id(p["at"], (ids["e"],))
    assert lifted.h_add(task.init, [visited_b]) == 1.0
    for h in (lifted.h_add(task.init, [visited_b, at_e]), lifted.h_add(task.init, [at_e], ff=True),
              lifted.h_max(task.init, [at_e])):  # fmt: skip
        assert h == math.inf
    at_a = task.fact_id(p["at"], (ids["a"],))
    at_b = bytearray(task.n_facts)
    at_b[task.fact_id(p["at"], (ids["b"],))] = 1
    assert lifted.h_max(at_b, [at_a]) == math.inf and lifted.h_add(task.init, [at_a]) == 0.0


def test_the_deliver_domain_by_hand(tmp_path):
    """test_pddl's DELIVER (either, constants, a static or, =, imply, forall/when, a 0-ary action):
    the values worked out by hand for the ground relaxation, and the ground values on every
    single fact from random states."""
    from sinergy.compile import compile_task
    from sinergy.io.domains import load_domain
    from sinergy.io.instances import load_instance

    from .test_pddl import DELIVER, DELIVER_PROBLEM

    (tmp_path / "d.pddl").write_text(DELIVER)
    (tmp_path / "p.pddl").write_text(DELIVER_PROBLEM)
    domain = load_domain(str(tmp_path / "d.pddl"))
    task = compile_task(domain, load_instance(str(tmp_path / "p.pddl"), domain))
    lifted, relaxed = LiftedRelaxation(task), RelaxedTask(task)
    p, ids = task.domain.predicates, task.object_id
    delivered = task.fact_id(p["delivered"], (ids["box"],))
    at_depot = task.fact_id(p["at"], (ids["t1"], ids["depot"]))
    assert lifted.h_add(task.init, [delivered]) == 5.0
    assert lifted.h_add(task.init, [delivered], ff=True) == 5.0
    assert lifted.h_add(task.init, [at_depot]) == 3.0
    assert lifted.h_add(task.init, [delivered, at_depot], ff=True) == 5.0  # the drives are shared
    assert lifted.h_add(task.init, [delivered, at_depot]) == 8.0
    plan = lifted.relaxed_plan(task.init, [at_depot])
    assert plan is not None and {a for a, _, _ in plan} == {"(drive t1 a b)", "(drive t1 b depot)", "(open-gates)"}
    rng = random.Random(0)
    for _ in range(30):
        facts = bytearray(task.n_facts)
        for f in rng.sample(range(task.n_facts), rng.randrange(1, 4)):
            facts[f] = 1
        for g in range(task.n_facts):
            assert lifted.h_add(facts, [g]) == relaxed.h_add(facts, [g])
            assert lifted.h_max(facts, [g]) == _ground_hmax(relaxed, facts, [g])


def test_a_python_domain_is_refused_with_a_clear_message(fig3):
    from sinergy.errors import InputError

    with pytest.raises(InputError, match="needs a PDDL domain"):
        LiftedRelaxation(fig3.task)


@pytest.mark.parametrize("kind", ["lifted", "ground"])
def test_helpful_actions_pick_few_children_where_helpful_facts_hold_in_all(tmp_path, kind):
    """Holding a block among 30 on the table, with the goal two others stacked: the relaxed
    plan frees the hand by one action, and every one of the 31 children (a put-down, or a stack
    on any clear block) holds the helpful fact (handempty); the helpful actions are the plan's
    one action there, so one child is preferred (the lead of blocksworld-large-simple p-500)."""
    blocks = [f"b{i}" for i in range(1, 31)]
    problem = tmp_path / "p.pddl"
    problem.write_text(
        f"(define (problem p) (:domain blocks) (:objects h {' '.join(blocks)})"
        f" (:init (holding h) {' '.join(f'(ontable {b}) (clear {b})' for b in blocks)})"
        " (:goal (on b1 b2)))"
    )
    loaded = load(str(shared_path("ipc/blocks/domain.pddl")), str(problem))
    enc = loaded.encoding
    task = enc.task
    relaxation = LiftedRelaxation(task) if kind == "lifted" else RelaxedTask(task)
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    facts = bytes(task.init)
    helpful: set[int] = set()
    actions: set[tuple[int, tuple[int, ...]]] = set()
    assert relaxation.h_add(facts, _goals(task), ff=True, helpful=helpful, actions=actions) == 3
    children = local.successors(facts, 0.0)
    assert len(children) == 31
    holding = [step for step, child, _, _ in children if any(child[f] for f in helpful)]
    assert len(holding) == 31
    names = {(task.operators.index(enc.operators[c]), o) for (c, o), _, _, _ in children}
    assert len(actions) == 1 and actions <= names

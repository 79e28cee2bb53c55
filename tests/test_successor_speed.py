"""The compiled successor generator (sinergy.compile._successors, C) against its pure-Python
reference (SuccessorGenerator.reference): the same instantiations in the same order, on reachable
states and on random byte states (which reach joins no plan does), from random start objects."""

from __future__ import annotations

import os
import random
import sys
import warnings

import pytest

from sinergy.compile import compile_task, successors
from sinergy.compile.successors import SuccessorGenerator
from sinergy.errors import SinergyWarning
from sinergy.gp.encoding import make_encoding
from sinergy.gp.programs import random_program
from sinergy.gp.simulator import Simulator
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.model.language import Operator
from sinergy.solving.load import load

from .conftest import shared_path

TASKS = [
    ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl"),
    ("ipc/sokoban-sat08-strips/domain.pddl", "ipc/sokoban-sat08-strips/p01.pddl"),
    ("ipc/visitall-sat11-strips/domain.pddl", "ipc/visitall-sat11-strips/problem12.pddl"),
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl"),
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-4-0.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p01.pddl"),
    ("ipc/grid/domain.pddl", "ipc/grid/prob01.pddl"),
    ("ipc/assembly/domain.pddl", "ipc/assembly/prob01.pddl"),
    ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-2-0.pddl"),
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f2-0.pddl"),
    ("ipc/movie/domain.pddl", "ipc/movie/prob01.pddl"),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-3.pddl"),
    ("paper/domains/rnp.pddl", "paper/rnp/rnp-1.pddl"),
]


def test_ci_builds_the_compiled_generator_and_uses_it():
    """In CI the extension must be built by ``pip install -e .``, so the comparisons below test the C."""
    if os.environ.get("CI") != "true":
        pytest.skip("CI only (outside CI an install without a compiler falls back to the reference)")
    core = successors._core_class()
    assert core is not None and core.__module__ == "sinergy.compile._successors"
    task = load(str(shared_path(TASKS[0][0])), str(shared_path(TASKS[0][1]))).task
    assert isinstance(SuccessorGenerator(task, task.operators[0].body.schema)._core, core)


def _pddl_operators(task) -> list[Operator]:
    return [op for op in task.operators if hasattr(op.body, "schema")]


@pytest.mark.parametrize("domain, problem", TASKS)
def test_the_compiled_generator_gives_the_references_instantiations_in_its_order(domain, problem):
    if successors._core_class() is None:
        pytest.skip("the compiled successor generator is not built")
    enc = make_encoding(load(str(shared_path(domain)), str(shared_path(problem))).task)
    task = enc.task
    rng = random.Random(7)
    sim = Simulator(enc)
    states = [bytes(task.init)]
    while len(states) < 8:  # reachable states
        sim.evaluate(random_program(rng, enc, rng.randint(2, 8), full=False))
        states.append(bytes(sim.world.facts))
    for density in (0.05, 0.3, 0.7):  # and states no plan reaches: many more joins succeed
        states.append(bytes(int(rng.random() < density) for _ in range(task.n_facts)))
    compared = 0
    for op in _pddl_operators(task):
        gen = SuccessorGenerator(task, op.body.schema)
        assert gen._core is not None
        ranges = [list(task.objects(t)) for t in op.params]
        for state in states:
            for facts in (state, bytearray(state)):
                start = tuple(rng.choice(r) if r else 0 for r in ranges)
                compiled = gen.candidates(facts, start)
                assert isinstance(compiled, list)
                assert compiled == list(gen.reference(facts, start)), (op.name, start)
                compared += len(compiled)
    assert compared > 0


MIXED = """
(define (domain mixed) (:requirements :adl :typing)
  (:types a b c - object)
  (:constants home - b)
  (:predicates (on ?x - (either a c) ?y - b) (link ?y ?z - b) (free ?x - object) (ready))
  (:action shift :parameters (?x - (either a c) ?y ?z - b)
    :precondition (and (on ?x ?y) (link ?y ?z) (free ?z) (ready))
    :effect (and (not (on ?x ?y)) (on ?x ?z)))
  (:action home :parameters (?x - (either a c))
    :precondition (and (link home home) (on ?x home) (free ?x))
    :effect (not (free ?x)))
  (:action any-free :parameters (?x - object ?w - (either a c))
    :precondition (and (free ?x) (free ?w))
    :effect (ready))
  (:action start :parameters () :precondition (not (ready)) :effect (ready)))
"""


def test_either_types_constants_and_ground_atoms_match_the_reference():
    """Parameters of an ``either`` of types apart in the numbering (a mask, not an interval),
    constants in producers and tests, atoms without variables, a schema without parameters."""
    if successors._core_class() is None:
        pytest.skip("the compiled successor generator is not built")
    objects = " ".join(f"a{i}" for i in range(5)) + " - a " + " ".join(f"b{i}" for i in range(6)) + " - b "
    objects += " ".join(f"c{i}" for i in range(4)) + " - c"
    links = " ".join(f"(link b{i} b{(i * 5 + 1) % 6})" for i in range(6)) + " (link home home) (link home b2)"
    problem = parse_problem_text(
        f"(define (problem p) (:domain mixed) (:objects {objects}) (:init {links} (on a1 b0)) (:goal (ready)))"
    )
    task = compile_task(parse_domain_text(MIXED), problem)
    rng = random.Random(11)
    for op in task.operators:
        gen = SuccessorGenerator(task, op.body.schema)
        ranges = [list(task.objects(t)) for t in op.params]
        found = 0
        for density in (0.1, 0.4, 0.8, 1.0):
            for _ in range(6):
                facts = bytes(int(rng.random() < density) for _ in range(task.n_facts))
                start = tuple(rng.choice(r) for r in ranges)
                compiled = gen.candidates(facts, start)
                assert compiled == list(gen.reference(facts, start)), (op.name, start)
                found += len(compiled)
        assert found > 0, op.name


def test_past_the_cores_limit_the_rest_comes_from_the_reference_in_order(monkeypatch):
    """A call with more instantiations than CORE_LIMIT: the compiled core's first ones, then the
    reference's from there on, the whole the reference's sequence (and the core's list stops at
    its limit)."""
    if successors._core_class() is None:
        pytest.skip("the compiled successor generator is not built")
    task = load(str(shared_path(TASKS[0][0])), str(shared_path(TASKS[0][1]))).task
    rng = random.Random(5)
    facts = bytes(int(rng.random() < 0.5) for _ in range(task.n_facts))
    monkeypatch.setattr(successors, "CORE_LIMIT", 3)
    longer = 0
    for op in _pddl_operators(task):
        gen = SuccessorGenerator(task, op.body.schema)
        start = tuple(task.objects(t)[-1] for t in op.params)
        reference = list(gen.reference(facts, start))
        assert list(gen.candidates(facts, start)) == reference, op.name
        assert gen._core.candidates(facts, start, 3) == reference[:3]
        longer += len(reference) > 3
    assert longer > 0


def test_without_the_compiled_generator_the_reference_runs_with_one_warning(monkeypatch):
    successors._core_class.cache_clear()
    monkeypatch.setitem(sys.modules, "sinergy.compile._successors", None)  # the import fails
    try:
        task = load(str(shared_path(TASKS[0][0])), str(shared_path(TASKS[0][1]))).task
        op = _pddl_operators(task)[0]
        with pytest.warns(SinergyWarning, match="not built"):
            gen = SuccessorGenerator(task, op.body.schema)
        assert gen._core is None
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            other = SuccessorGenerator(task, op.body.schema)  # said once only
        start = tuple(task.objects(t)[0] for t in op.params)
        assert list(gen.candidates(task.init, start)) == list(other.reference(task.init, start))
    finally:
        successors._core_class.cache_clear()

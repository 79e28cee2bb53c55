"""The ground relaxed task's fast build (:class:`sinergy.heuristics.ground._Flat`, a function written
per STRIPS schema) against the reference (binding by binding, ``RelaxedTask(task, fast=False)``):
the same actions, units, tables and not- facts, on shared tasks and on a domain made to reach
every branch of the written code (constants, equalities both ways, negative static tests,
arguments outside a predicate's type, either-types, deletes that add not- facts, no parameters)."""

from __future__ import annotations

import pytest

from sinergy.compile import compile_task
from sinergy.errors import InputError
from sinergy.heuristics import ground
from sinergy.heuristics.ground import RelaxedTask
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.solving.load import load

from .conftest import shared_path

SHARED = [
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl"),
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob04.pddl"),
    ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p01.pddl"),
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-5-0.pddl"),
    ("ipc/sokoban-sat08-strips/domain.pddl", "ipc/sokoban-sat08-strips/p01.pddl"),
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f2-0.pddl"),
    ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-2-0.pddl"),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-4.pddl"),
    ("paper/domains/rnp.pddl", "paper/rnp/rnp-5.pddl"),
]

MIX = """
(define (domain mix)
  (:requirements :strips :typing :equality :negative-preconditions)
  (:types room thing - object ball box - thing)
  (:constants hub - room)
  (:predicates (link ?a - room ?b - room) (at ?t - thing ?r - room) (heavy ?b - ball)
               (holds ?x - box ?t - thing) (in ?b - ball ?r - room) (marked ?r - room) (free))
  (:action go
    :parameters (?t - thing ?a - room ?b - room)
    :precondition (and (at ?t ?a) (link ?a ?b) (not (= ?a ?b)) (not (link ?b hub)))
    :effect (and (at ?t ?b) (not (at ?t ?a)) (in ?t ?b)))
  (:action mark
    :parameters (?r - room ?s - room)
    :precondition (and (= ?r ?s) (link hub ?r) (free))
    :effect (and (marked ?r) (not (free))))
  (:action grab
    :parameters (?x - box ?t - thing)
    :precondition (and (heavy ?t) (at ?x hub) (at ?t hub))
    :effect (and (holds ?x ?t) (not (at ?t hub))))
  (:action toss
    :parameters (?z - (either ball room) ?r - room)
    :precondition (and (at ?z ?r) (marked ?r))
    :effect (and (in ?z hub) (marked ?z)))
  (:action reset
    :parameters ()
    :precondition (marked hub)
    :effect (free)))
"""

MIX_PROBLEM = """
(define (problem mix-1) (:domain mix)
  (:objects r1 r2 r3 - room b1 b2 - ball x1 - box)
  (:init (link hub r1) (link r1 hub) (link r1 r2) (link r2 r3) (link r3 r1) (link r2 r2)
         (at b1 hub) (at b2 r1) (at x1 hub) (heavy b1) (free))
  (:goal (and (marked r3) (in b2 r3) (holds x1 b1) (not (free)) (not (at b2 r1)))))
"""


def _built(task, fast: bool, **limits) -> tuple[object, ...]:
    r = RelaxedTask(task, fast=fast, **limits)
    t = r.tables
    return (
        list(r.actions),
        r.units,
        [bytes(a) for a in t.arguments()[2:]],
        (t.n_facts, t.n_actions),
        list(r._neg.facts),
        dict(r._negated_goals),
    )


@pytest.fixture
def always_flat(monkeypatch):
    """Every STRIPS schema through the written code, however few its bindings."""
    monkeypatch.setattr(ground, "_FLAT_FROM", 0)


@pytest.mark.parametrize("domain, problem", SHARED, ids=[p.split("/")[-1] + "-" + d.split("/")[-2] for d, p in SHARED])
def test_the_fast_build_gives_the_references_relaxed_task(domain, problem, always_flat):
    task = load(str(shared_path(domain)), str(shared_path(problem))).task
    fast = _built(task, True)
    assert fast[1], "a relaxation with units"
    assert fast == _built(task, False)


def test_the_fast_build_agrees_on_every_branch_of_its_written_code(always_flat):
    task = compile_task(parse_domain_text(MIX), parse_problem_text(MIX_PROBLEM))
    fast = _built(task, True)
    assert fast == _built(task, False)
    actions = fast[0]
    assert "(reset)" in actions and "(mark r1 r1)" in actions and "(mark r1 r2)" not in actions
    assert "(go b2 r1 r2)" in actions and "(go b2 r2 r2)" not in actions  # ?a = ?b refused
    assert not any(a.startswith("(go") and a.endswith(" r1)") for a in actions)  # (link r1 hub) refuses r1
    assert "(grab x1 b1)" in actions and "(grab x1 x1)" not in actions  # heavy: balls only
    assert fast[4], "deletes of (free) and (at) add not- facts"


def test_the_fast_build_is_the_one_used_and_refuses_alike(monkeypatch, always_flat):
    task = load(str(shared_path("paper/domains/rnp.pddl")), str(shared_path("paper/rnp/rnp-3.pddl"))).task
    written: list[str] = []
    source = ground._Flat.source
    monkeypatch.setattr(ground._Flat, "source", lambda self, *a: written.append(self.schema.name) or source(self, *a))
    RelaxedTask(task)
    assert len(written) == len(task.operators)
    for fast in (True, False):
        with pytest.raises(InputError, match="passes 10 units"):
            RelaxedTask(task, fast=fast, max_units=10)
    monkeypatch.setattr(ground, "MAX_BINDINGS", 50)
    for fast in (True, False):
        with pytest.raises(InputError, match="bindings enumerated"):
            RelaxedTask(task, fast=fast)

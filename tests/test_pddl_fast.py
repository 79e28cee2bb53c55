"""The fast problem reader (:mod:`sinergy.io.pddl.fast`) reads exactly what the Lark reader reads,
and gives up (the Lark reader then reads it, errors and all) on anything else."""

from __future__ import annotations

from pathlib import Path

import pytest

from sinergy.errors import InputError
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.io.pddl.fast import Unsure, domain_parts, problem_parts
from sinergy.io.pddl.parser import _parse, _strip_comments
from tests.conftest import shared_path


def _files(domains: bool) -> list[Path]:
    """Every PDDL problem (or domain) of the shared selection and of tests/data, but the 1 MB
    grid problems (Lark takes seconds on each; their small siblings are here)."""
    roots = [shared_path("ipc"), shared_path("paper"), Path(__file__).parent / "data"]
    out = []
    for root in roots:
        for path in sorted(root.rglob("*.pddl")):
            if path.stat().st_size > 300_000:
                continue
            text = path.read_text(encoding="utf-8-sig", errors="replace").lower()
            is_domain = "(domain " in text.replace("(:domain", "")
            if is_domain == domains and (domains or "(problem" in text):
                out.append(path)
    return out


PROBLEMS = _files(domains=False)
DOMAINS = _files(domains=True)


def test_there_are_problems_and_domains_to_compare():
    assert len(PROBLEMS) > 100
    assert len(DOMAINS) > 20


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shared_domain_reads_the_same_as_with_lark(path):
    text = _strip_comments(path.read_text(encoding="utf-8-sig").lower())
    # axioms compare by identity: their reprs hold every field
    assert repr(domain_parts(text)) == repr(_parse("domain", text, str(path)))


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shared_problem_reads_the_same_as_with_lark(path):
    text = path.read_text(encoding="utf-8-sig").lower()
    assert problem_parts(text) == _parse("problem", text, str(path))


CORNERS = {
    "comments and lines": """; a comment (with parentheses
        (define (problem p) ; here too
          (:domain d)
          (:requirements :strips :typing)
          (:objects a b - t c
             d - object e)
          (:init (p a) ;(q b)
                 (q b c) (r))
          (:goal (and (p a)
                      (q b c))))""",
    "quantifiers merged and not": """(define (problem p) (:domain d)
          (:init)
          (:goal (and (exists (?x ?y - t) (exists (?z) (p ?x ?z)))
                      (exists (?x) (exists (?x) (p ?x)))
                      (forall (? x - t) (forall (?y) (imply (p ?x) (not (not (q ?x ?y))))))
                      (or (p a) (or (p b) (and (and (p c) (p d)))))
                      (not (= a b)) (= ?x a) (imply (or (p a)) (or (p b) (p c))))))""",
    "numbers and metric": """(define (problem p) (:domain d)
          (:objects a)
          (:init (= (total-cost) 0) (= (f a) 1.5) (= g 2) (p a))
          (:goal (p a))
          (:metric minimize (total-cost)))""",
    "bare metric": "(define (problem p) (:domain d) (:init) (:goal (and)) (:metric minimize total-cost))",
    "either type": "(define (problem p) (:domain d) (:init) (:goal (exists (?x - (either a b)) (p ?x))))",
    "maximize": "(define (problem p) (:domain d) (:init) (:goal (p)) (:metric maximize (f a b)))",
}


@pytest.mark.parametrize("name", CORNERS)
def test_corners_of_the_grammar_read_the_same(name):
    text = CORNERS[name].lower()
    assert problem_parts(text) == _parse("problem", text, None)


UNSURE = {
    "negative init": ("(define (problem p) (:domain d) (:init (not (p a))) (:goal (p a)))", "negative literals"),
    "numeric goal": ("(define (problem p) (:domain d) (:init) (:goal (> (f) 1)))", "numeric-fluents"),
    "missing goal": ("(define (problem p) (:domain d) (:init (p a)))", "syntax error"),
    "bad token": ("(define (problem p) (:domain d) (:init (p a$)) (:goal (p a)))", "syntax error"),
    "keyword name": ("(define (problem p) (:domain d) (:objects and) (:init) (:goal (p)))", None),
    "two points": ("(define (problem p) (:domain d) (:init (= (f) 1.2.3)) (:goal (p)))", "not a number"),
    "sum metric": ("(define (problem p) (:domain d) (:init) (:goal (p)) (:metric minimize (+ (f) 1)))", "metric"),
    "unknown requirement": ("(define (problem p) (:domain d) (:requirements :foo) (:init) (:goal (p)))", "syntax"),
    "text after": ("(define (problem p) (:domain d) (:init) (:goal (p))) (p)", "syntax error"),
    "end of file": ("(define (problem p) (:domain d) (:init (p a)", "end of file"),
    "deep": ("(define (problem p) (:domain d) (:init) (:goal " + "(not (and " * 150 + "(p)" + "))" * 150 + "))", None),
}


@pytest.mark.parametrize("name", UNSURE)
def test_what_the_fast_reader_is_unsure_of_lark_reads_with_its_errors(name):
    text, error = UNSURE[name]
    with pytest.raises(Unsure):
        problem_parts(text)
    if error is None:  # valid, or refused later: both readers' results through the public reader
        try:
            parse_problem_text(text, file="p.pddl")
        except InputError as e:
            assert "p.pddl" in str(e)
        return
    with pytest.raises(InputError, match=error) as caught:
        parse_problem_text(text, file="p.pddl")
    assert str(caught.value).startswith("p.pddl:1")


def test_a_large_grid_problem_reads_the_same_as_with_lark():
    """One 1 MB problem (rnp-5: 10,000 objects, 50,000 facts), as the planner reads it."""
    path = shared_path("paper/rnp/rnp-5.pddl")
    text = path.read_text(encoding="utf-8-sig").lower()
    assert problem_parts(text) == _parse("problem", text, str(path))


DOMAIN_CORNERS = {
    "every section and construct": """(define (domain d)
          (:requirements :adl :action-costs :derived-predicates)
          (:types a b - object c - a)
          (:constants k1 k2 - a k3)
          (:predicates (p ?x - a) (q ?x ?y - (either a b)) (r) (s ?z - (either c)))
          (:functions (total-cost) - number (f ?x - a) (g) - number)
          (:derived (r) (exists (?x - a) (p ?x)))
          (:action one
            :parameters (?x - a ?y)
            :precondition (and (p ?x) (not (= ?x ?y)) (imply (r) (q ?x k1)))
            :effect (and (not (p ?x)) (p ?y)
                         (forall (?z - a) (forall (?w) (when (and (p ?z) (q ?z ?w)) (and (r) (not (p ?w))))))
                         (when (r) (p k2))
                         (increase (total-cost) 2)))
          (:action two :parameters () :precondition () :effect ())
          (:action three :parameters (?x) :effect (increase (total-cost) (f ?x)))
          (:action four :parameters (?x) :precondition (p ?x))
          (:derived (s ?z - c) (and (p ?z) (r))))""",
}

DOMAIN_UNSURE = {
    "numeric effect": "(define (domain d) (:action a :parameters () :effect (decrease (f) 1)))",
    "sections out of order": "(define (domain d) (:predicates (p)) (:types t))",
    "oneof": "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (oneof (p) (not (p)))))",
    "durative": "(define (domain d) (:durative-action a :parameters ()))",
    "bare word effect": "(define (domain d) (:predicates (p)) (:action a :parameters () :effect x and (p)))",
    "nested when": "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (when (p) (when (p) (p)))))",
}


@pytest.mark.parametrize("name", DOMAIN_CORNERS)
def test_corners_of_the_domain_grammar_read_the_same(name):
    text = DOMAIN_CORNERS[name].lower()
    assert repr(domain_parts(text)) == repr(_parse("domain", text, None))


@pytest.mark.parametrize("name", DOMAIN_UNSURE)
def test_domains_the_fast_reader_is_unsure_of_get_lark_s_message(name):
    text = DOMAIN_UNSURE[name]
    with pytest.raises(Unsure):
        domain_parts(text)
    with pytest.raises(InputError) as caught:
        parse_domain_text(text, file="d.pddl")
    assert str(caught.value).startswith("d.pddl:")

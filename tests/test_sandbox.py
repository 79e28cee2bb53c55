"""Domain code and inputs that must not crash, hang or exhaust the planner (issue 29): a
misbehaving operator, hook or domain file, a time limit that holds in every phase, a memory
budget, and type systems that are large or deep."""

from __future__ import annotations

import math
from pathlib import Path

from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.gp.run import Run, program_packer
from sinergy.gp.settings import Settings
from sinergy.io.pddl import read_domain, read_problem

from .conftest import SINERGY, run_process


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def prime_types_task(tmp_path: Path, counts: list[int], *, extra: bool = False) -> tuple[Path, Path]:
    """A PDDL domain one action of which takes one object of each of ``len(counts)`` types with
    ``counts`` objects (the terminals: their lcm); ``extra``: a second action over a type of 2."""
    types = [f"t{i}" for i in range(len(counts))]
    params = " ".join(f"?x{i} - {t}" for i, t in enumerate(types))
    mark = "(:action mark :parameters (?u - u) :precondition (done) :effect (q ?u))" if extra else ""
    domain = f"""(define (domain primes) (:requirements :strips :typing)
      (:types {" ".join(types)} u)
      (:predicates (done) (p ?a - t0) (q ?u - u))
      (:action go :parameters ({params}) :precondition (p ?x0) :effect (done))
      {mark})"""
    objects = " ".join(" ".join(f"o{i}_{j}" for j in range(n)) + f" - t{i}" for i, n in enumerate(counts))
    goal = "(and (done) (q u2))" if extra else "(done)"
    problem = f"""(define (problem primes1) (:domain primes) (:objects {objects} u1 u2 - u)
      (:init (p o0_5)) (:goal {goal}))"""
    return _write(tmp_path, "primes-domain.pddl", domain), _write(tmp_path, "primes.pddl", problem)


# -- big and odd type systems -------------------------------------------------------------------


def test_program_keys_hold_codes_past_two_to_the_32_and_64():
    for codes in (10, 1 << 16, (1 << 16) + 1, 1 << 32, (1 << 32) + 1, 1 << 64, (1 << 64) + 5, 10**40):
        pack = program_packer(codes)
        programs = [[0], [codes - 1], [codes - 1, 0], [0, codes - 1], [1, 2, 3], [codes - 2]]
        keys = [pack(p) for p in programs if min(p) >= 0]
        assert len(set(keys)) == len(keys), codes


def test_six_prime_sized_types_taken_by_one_action_plan(tmp_path):
    """89·83·79·73·71·67 terminals and a second action over 2 objects: the lcm is past 2^32 (the
    cache's keys were unsigned ints: OverflowError); twelve prime counts put it past 2^64."""
    for counts, extra in (([97, 89, 83, 79, 73, 71, 67], True), ([97, 89, 83, 79, 73, 71, 67, 61, 59, 53, 47, 43, 41], False)):
        domain_file, problem_file = prime_types_task(tmp_path, counts, extra=extra)
        domain = read_domain(domain_file)
        encoding = Encoding(compile_task(domain, read_problem(problem_file, domain)))
        # (p ?x0) is static with one fact: ?x0's type is refined to that object alone
        assert encoding.n_terminals == math.lcm(*counts[1:], *([2] if extra else [])) > 1 << 32
        run = Run(encoding, Settings(seed=1, population=20, generations=5, local_search=0, growth=0))
        result = run.run()
        assert result.evaluations > 0
        assert result.solved


def test_six_prime_sized_types_from_the_command_line_with_two_workers(tmp_path):
    domain_file, problem_file = prime_types_task(tmp_path, [97, 89, 83, 79, 73, 71], extra=True)
    proc = run_process(
        [*SINERGY, "solve", str(domain_file), str(problem_file), "--generations", "5", "--workers", "2", "--no-progress"],
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "(mark u2)" in proc.stdout


def _type_chain(tmp_path: Path, n: int) -> tuple[Path, Path]:
    types = "\n".join(f"t{i} - t{i - 1}" if i else "t0 - object" for i in range(n))
    domain = f"""(define (domain chain) (:requirements :strips :typing) (:types {types})
      (:predicates (p ?a - t0) (q ?a - t0))
      (:action go :parameters (?x - t{n - 1}) :precondition (p ?x) :effect (q ?x)))"""
    problem = f"(define (problem c) (:domain chain) (:objects a b - t{n - 1} c - t3) (:init (p a)) (:goal (q a)))"
    return _write(tmp_path, "chain-domain.pddl", domain), _write(tmp_path, "chain.pddl", problem)


def test_a_chain_of_thousands_of_types_compiles(tmp_path):
    """990 nested types passed Python's recursion limit (types were numbered recursively)."""
    domain_file, problem_file = _type_chain(tmp_path, 5000)
    domain = read_domain(domain_file)
    task = compile_task(domain, read_problem(problem_file, domain))
    assert task.names[task.type_range["t3"][0] :] == ["c", "b", "a"]  # a type's own objects first
    assert task.count("t4999") == 2 and task.count("t0") == 3 and task.count("t4") == 2


def test_objects_are_numbered_depth_first_each_type_contiguous():
    from sinergy.model.language import Domain
    from sinergy.model.problem import Problem

    d = Domain("tree")
    for name, parent in (("a", "object"), ("b", "object"), ("a1", "a"), ("a2", "a"), ("a11", "a1")):
        d.add_type(name, parent)
    d.add_operator("noop", ("a",), lambda w, x: False)
    objects = (("x", "a2"), ("y", "a11"), ("z", "a"), ("w", "b"), ("v", "a1"), ("r", "object"))
    from sinergy.model.formulas import And

    task = compile_task(d, Problem("p", "tree", objects, (), And(())), check=False)
    assert task.names == ["r", "z", "v", "y", "x", "w"]
    assert task.type_range == {
        "object": (0, 6), "a": (1, 5), "a1": (2, 4), "a11": (3, 4), "a2": (4, 5), "b": (5, 6),
    }  # fmt: skip

"""The cost of handing a unified-planning problem to sinergy (:mod:`sinergy.up`), side by side:

* **direct**: :func:`sinergy.io.from_up.convert`, UP's objects into sinergy's model (what the
  engine does);
* **PDDL files**: sinergy reading the same problem from a domain and a problem file (the files
  are written by this script, in the text UP's PDDLWriter gives, not timed);
* **writer route**: the engine's former route, UP's PDDLWriter writing the problem as text in
  memory and sinergy's reader reading it (only at the sizes in ``--writer-objects``: it grows
  quadratically, 17 s at 1,000 objects).

On a briefcase problem built with UP's Python API with N objects (N/2 portables, N/2 - 1
locations, one briefcase; a goal per portable). Each figure is the median of ``--runs`` runs;
building the problem in UP is timed once, for reference.

    python benchmarks/up_conversion.py --objects 1000 20000 --writer-objects 1000 --runs 3
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from unified_planning.io import PDDLWriter
from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not, Object, Problem, UserType

from sinergy.io.from_up import convert
from sinergy.io.pddl import parse_domain_text, parse_problem_text, read_domain, read_problem


def build(n: int) -> Problem:
    location, portable, briefcase = UserType("location"), UserType("portable"), UserType("briefcase")
    at = Fluent("at", BoolType(), p=portable, l=location)
    bat = Fluent("bat", BoolType(), b=briefcase, l=location)
    inside = Fluent("in", BoolType(), p=portable, b=briefcase)
    move = InstantaneousAction("move", b=briefcase, f=location, t=location)
    b, f, t = move.parameters
    move.add_precondition(bat(b, f))
    move.add_precondition(Not(bat(b, t)))
    move.add_effect(bat(b, t), True)
    move.add_effect(bat(b, f), False)
    put = InstantaneousAction("put-in", p=portable, b=briefcase, l=location)
    p, b2, l2 = put.parameters
    put.add_precondition(at(p, l2))
    put.add_precondition(bat(b2, l2))
    put.add_effect(inside(p, b2), True)
    put.add_effect(at(p, l2), False)
    problem = Problem(f"bp-{n}")
    for fl in (at, bat, inside):
        problem.add_fluent(fl, default_initial_value=False)
    problem.add_actions([move, put])
    locations = [Object(f"l{i}", location) for i in range(n // 2 - 1)]
    portables = [Object(f"o{i}", portable) for i in range(n // 2)]
    case = Object("b0", briefcase)
    problem.add_objects([*locations, *portables, case])
    problem.set_initial_value(bat(case, locations[0]), True)
    for i, o in enumerate(portables):
        problem.set_initial_value(at(o, locations[i % len(locations)]), True)
        problem.add_goal(inside(o, case))
    return problem


DOMAIN = """(define (domain bp-domain)
 (:requirements :strips :typing :negative-preconditions)
 (:types location portable briefcase)
 (:predicates (at ?p - portable ?l - location) (bat ?b - briefcase ?l - location) (in ?p - portable ?b - briefcase))
 (:action move
  :parameters ( ?b - briefcase ?f - location ?t - location)
  :precondition (and (bat ?b ?f) (not (bat ?b ?t)))
  :effect (and (bat ?b ?t) (not (bat ?b ?f))))
 (:action put-in
  :parameters ( ?p - portable ?b - briefcase ?l - location)
  :precondition (and (at ?p ?l) (bat ?b ?l))
  :effect (and (in ?p ?b) (not (at ?p ?l)))))
"""


def problem_text(n: int) -> str:
    """The problem :func:`build` makes, as PDDL text (PDDLWriter's layout; the writer itself is too
    slow at these sizes)."""
    locations = [f"l{i}" for i in range(n // 2 - 1)]
    portables = [f"o{i}" for i in range(n // 2)]
    init = ["(bat b0 l0)"] + [f"(at {o} {locations[i % len(locations)]})" for i, o in enumerate(portables)]
    goals = [f"(in {o} b0)" for o in portables]
    return (
        f"(define (problem bp-{n}-problem)\n (:domain bp-domain)\n (:objects\n"
        f"   {' '.join(locations)} - location\n   {' '.join(portables)} - portable\n   b0 - briefcase\n )\n"
        f" (:init {' '.join(init)})\n (:goal (and {' '.join(goals)}))\n)\n"
    )


def median_seconds(run: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def writer_route(problem: Problem) -> None:
    writer = PDDLWriter(problem, needs_requirements=True)
    parse_domain_text(writer.get_domain())
    parse_problem_text(writer.get_problem())


def commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, nargs="+", default=[1000, 20000])
    parser.add_argument("--writer-objects", type=int, nargs="*", default=[1000], help="sizes to time the writer at")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    print(f"commit {commit()}; median of {args.runs} runs; seconds")
    print()
    print(
        "| objects | goals | UP build (once) | direct | PDDL files | writer route | files / direct | writer / direct |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as folder:
        for n in args.objects:
            t0 = time.perf_counter()
            problem = build(n)
            built = time.perf_counter() - t0
            converted = convert(problem)
            assert len(converted.problem.objects) + len(converted.domain.constants) == len(problem.all_objects)
            direct = median_seconds(lambda problem=problem: convert(problem), args.runs)
            domain_file, problem_file = Path(folder, "domain.pddl"), Path(folder, f"bp-{n}.pddl")
            domain_file.write_text(DOMAIN)
            problem_file.write_text(problem_text(n))
            read = read_problem(problem_file)
            assert len(read.objects) == len(converted.problem.objects) and len(read.init) == len(converted.problem.init)
            files = median_seconds(lambda d=domain_file, p=problem_file: (read_domain(d), read_problem(p)), args.runs)
            if n in args.writer_objects:
                written = median_seconds(lambda problem=problem: writer_route(problem), args.runs)
                writer, ratio = f"{written:.3f}", f"{written / direct:.0f}x"
            else:
                writer, ratio = "-", "-"
            print(
                f"| {len(problem.all_objects):,} | {len(problem.goals):,} | {built:.2f} | {direct:.3f} | {files:.3f}"
                f" | {writer} | {files / direct:.2f}x | {ratio} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

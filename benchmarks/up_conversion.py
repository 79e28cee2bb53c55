"""The cost of handing a unified-planning problem to sinergy (:mod:`sinergy.up`): UP's
PDDLWriter writes it as text in memory, sinergy's PDDL reader reads that. Measured against
sinergy reading the same problem's PDDL text itself, on a briefcase problem built with UP's
API with N objects (N/2 portables, N/2 - 1 locations, 1 briefcase).

    python benchmarks/up_conversion.py --objects 20000
"""

from __future__ import annotations

import argparse
import time

from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not, Object, Problem, UserType

from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.up import Converted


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=20000)
    args = parser.parse_args()
    t0 = time.perf_counter()
    problem = build(args.objects)
    built = time.perf_counter() - t0
    converted = Converted(problem)
    t1 = time.perf_counter()
    domain_text, problem_text = converted.writer.get_domain(), converted.writer.get_problem()
    written = time.perf_counter() - t1
    t2 = time.perf_counter()
    parse_domain_text(domain_text)
    parse_problem_text(problem_text)
    read = time.perf_counter() - t2
    print(f"{len(problem.all_objects)} objects, {len(problem.goals)} goals; UP build {built:.2f} s")
    print(f"UP problem -> sinergy (PDDLWriter in memory + sinergy's reader): {converted.seconds:.2f} s")
    print(f"  of which PDDLWriter alone: {written:.2f} s; sinergy reading the same PDDL text: {read:.2f} s")


if __name__ == "__main__":
    main()

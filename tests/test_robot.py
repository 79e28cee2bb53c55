"""The robot domain (RNP): each operator's semantics on small maps, and solving."""

from __future__ import annotations

import pytest

from sinergy.compile import compile_task
from sinergy.domains.grid import grid_problem
from sinergy.gp.encoding import make_encoding
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.maps import parse_map


def run(map_text: str, program: str):
    domain = load_domain("robot")
    task = compile_task(domain, grid_problem(parse_map(map_text, name="t"), "robot"))
    enc = make_encoding(task)
    sim = Simulator(enc)
    trace = sim.trace(enc.parse_program(program))
    world = sim.world
    at = domain.predicates["at"]
    block = domain.predicates["block"]
    robot_cell = task.names[world.value(at, task.object_id["r"])]
    blocks = sorted(task.names[c] for c in task.objects("cell") if world.is_fact(block, c))
    return [s.applied for s in trace.steps], robot_cell, blocks, trace.evaluation


# Maps: the first line is the north edge; (x, y) counts from the south-west corner.


def test_moves_into_free_cells_and_the_fitness_is_manhattan():
    applied, cell, _, ev = run("...\n.RG\n...\n", "(prog2 (move-north) (move-east))")
    assert applied == [True, True] and cell == "c2-2"
    assert ev.fitness == 1 and not ev.solved  # G is at (2, 1)


@pytest.mark.parametrize(
    "grid, op",
    [
        ("R.G\n", "(move-north)"),  # north edge
        ("R.G\n", "(move-west)"),  # west edge
        ("R#G\n", "(move-east)"),  # a block
    ],
)
def test_moves_into_edges_and_blocks_are_refused(grid, op):
    applied, cell, _, _ = run(grid, op)
    assert applied == [False] and cell == "c0-0"


def test_push_moves_the_block_and_the_robot():
    applied, cell, blocks, _ = run("R#..G\n", "(push-east)")
    assert applied == [True] and cell == "c1-0" and blocks == ["c2-0"]


@pytest.mark.parametrize(
    "grid, op, why",
    [
        ("R.#G\n", "(push-east)", "no block next to the robot"),
        ("..G\nR##\n", "(push-east)", "a block behind the block"),
        ("G.\nR#\n", "(push-east)", "the edge behind the block"),
    ],
)
def test_pushes_into_blocks_and_edges_are_refused(grid, op, why):
    applied, cell, _, _ = run(grid, op)
    assert applied == [False], why
    assert cell == "c0-0"


def test_moves_and_pushes_into_the_other_robot_are_refused():
    domain = load_domain("robot")
    # a second robot is a robot too, even in the one-robot domain's grid mechanics
    task = compile_task(domain, grid_problem(parse_map("RS#.\nGH..\n", name="t"), "robot"))
    enc = make_encoding(task)
    sim = Simulator(enc)
    assert [s.applied for s in sim.trace(enc.parse_program("(move-east)")).steps] == [False]
    task2 = compile_task(domain, grid_problem(parse_map("R#S\nG.H\n", name="t"), "robot"))
    enc2 = make_encoding(task2)
    assert [s.applied for s in Simulator(enc2).trace(enc2.parse_program("(push-east)")).steps] == [False]


def test_solve_rnp_1_and_3_optimally(run_cli):
    for name, optimum in (("RNP-1", 6), ("RNP-3", 14)):
        code, out, err = run_cli("solve", "robot", name, "--seed", "1", "--generations", "60", "--no-progress")
        assert code == 0, err
        lines = out.strip().splitlines()
        assert lines[-1] == f"; cost = {len(lines) - 1} (unit cost)"
        assert all(
            line in {f"({k}-{d})" for k in ("move", "push") for d in ("north", "south", "east", "west")}
            for line in lines[:-1]
        )
        assert len(lines) - 1 >= optimum

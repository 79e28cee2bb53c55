"""A* optimal plan lengths: meta.json's optima, pushes, two robots in each other's way, no plan."""

from __future__ import annotations

import json

import pytest

from sinergy.check.gridsearch import (
    State,
    Step,
    apply_step,
    initial_state,
    optimal_length,
    replay,
    search,
    solves,
    successors,
)
from sinergy.io.maps import parse_map, read_map
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def meta():
    return json.loads(shared_path("paper/meta.json").read_text())


@pytest.mark.parametrize(
    "name", ["rnp-1", "rnp-2", "rnp-3", "rnp-8", "rnp-p10", "2rnp-1", "2rnp-2", "2rnp-3", "2rnp-4"]
)
def test_optimum_equals_meta(name, meta):
    m = read_map(shared_path(f"paper/maps/{name}.map"))
    result = search(m)
    assert result.status == "solved"
    assert result.length == meta[("2rnp/" if name.startswith("2rnp") else "rnp/") + name]["opt"]
    assert len(result.steps) == result.length
    assert solves(m, result.steps)


def test_walled_in_start_needs_a_push():
    m = parse_map("..G\n#..\nR#.\n")
    result = search(m)
    assert result.length == 4 == m.manhattan()
    assert result.steps[0] == Step(0, "east", push=True)
    (path,), blocks = replay(m, result.steps)
    assert path[0] == (0, 0) and path[-1] == (2, 2) and len(path) == 5
    assert (2, 0) in blocks and (1, 0) not in blocks


def test_detour_when_the_block_would_leave_the_grid():
    assert optimal_length(parse_map("....\nR#.G\n")) == 5


def test_two_robots_make_way_for_each_other():
    m = parse_map(".#.\nR.S\nG 2 0\nH 0 0\n")
    result = search(m)
    assert result.length == 6  # one robot leaves the bottom row and comes back: 4 + 2
    assert solves(m, result.steps)
    assert {step.robot for step in result.steps} == {0, 1}


@pytest.mark.parametrize(
    "text",
    [
        "R#G\n",  # the block cannot be pushed off the grid
        "R##.G\n",  # nor into another block
        "RS\nG 1 0\nH 0 0\n",  # robots cannot pass or push each other
    ],
)
def test_unreachable(text):
    m = parse_map(text)
    result = search(m)
    assert result.status == "unreachable"
    assert result.length is None and result.steps == ()
    assert optimal_length(m) is None


def test_expansion_limit():
    m = read_map(shared_path("paper/maps/2rnp-4.map"))
    result = search(m, max_expansions=10)
    assert result.status == "limit" and result.length is None and result.expanded == 10
    assert optimal_length(m, max_expansions=10) is None


def test_push_rules():
    m = parse_map("R#S\n...\nG 2 1\nH 0 1\n")
    start = initial_state(m)
    # R cannot push the block into S; S cannot step onto the block's far side either.
    assert apply_step(m, start, Step(0, "east", push=True)) is None
    assert apply_step(m, start, Step(1, "west", push=True)) is None
    assert apply_step(m, start, Step(0, "east")) is None  # a block is there: it would be a push
    assert apply_step(m, start, Step(0, "north")) is None  # off the grid
    moved = apply_step(m, start, Step(0, "south"))
    assert moved == State(((0, 0), (2, 1)), frozenset({(1, 1)}))
    # With R gone south, S can push the block west into R's old cell.
    pushed = apply_step(m, moved, Step(1, "west", push=True))
    assert pushed == State(((0, 0), (1, 1)), frozenset({(0, 1)}))
    assert {str(step) for step, _ in successors(m, start)} == {"R south", "S south"}


def test_replay_rejects_an_inapplicable_step():
    m = parse_map("R.G\n")
    with pytest.raises(ValueError, match="step 2"):
        replay(m, [Step(0, "east"), Step(0, "north")])
    assert not solves(m, [Step(0, "east")])
    assert solves(m, [Step(0, "east"), Step(0, "east")])


@pytest.mark.parametrize(
    "text",
    [
        "R#.a.\n.....\n.b..G\na cycle 3 1 2 1 2 2\nb line 3 0\n",  # two mobile blocks that get in each other's way
        "..S.H\nR#a.G\n.....\na cycle 2 0\n",  # two robots
    ],
)
def test_the_searchs_coded_moves_agree_with_the_step_rules(text):
    """The A* works on numbered cells (its own copy of the rules, for speed): every state it can
    reach from a state of a random walk is the one apply_step's rules give, with the same
    numbering, step by step; its plan replays under those rules and solves the map."""
    import random

    from sinergy.check.gridsearch import _Coded, initial_state, solves, successors

    m = parse_map(text)
    coded = _Coded(m)

    def code(state):
        return (
            tuple(y * m.width + x for x, y in state.robots)
            + state.phases
            + tuple(sorted(y * m.width + x for x, y in state.blocks))
        )

    assert code(initial_state(m)) == coded.start
    rng = random.Random(0)
    state = initial_state(m)
    for _ in range(40):
        moves = successors(m, state)
        coded_state = code(state)
        k, n = coded.k, coded.n_mob
        for step, after in moves:
            robots, blocks = code(after)[:k], code(after)[k + n :]
            assert coded.advance(robots, blocks, coded_state[k : k + n]) == after.phases, (step, state)
        state = rng.choice(moves)[1]
    result = search(m)
    assert result.status == "solved" and solves(m, result.steps)

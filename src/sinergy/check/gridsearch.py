"""Exact optimal plan lengths for robot-navigation maps, by A*.

The moves (the paper's RNP/2RNP): a robot moves north, south, east or west into a free
neighbouring cell, or pushes the block in the neighbouring cell ``X`` into the free cell ``Y``
right behind ``X`` (the robot moving into ``X``). Robots are obstacles to each other and cannot
push each other; a block cannot be pushed off the grid, into another block or into a robot. Each
plan step moves exactly one robot (either one, with two robots), so a plan's length is its number
of steps; a map is solved when every robot stands on its own destination (blocks anywhere).

**Mobile blocks** (:mod:`sinergy.io.maps`, semantics in :mod:`sinergy.domains.grid`, implemented
here again, on purpose independently of the domain code, so that the two check each other
(``tests/test_dynamic.py`` replays the planner's plans here): a state also holds each mobile block's phase (its
index on its route; its cell is that route cell). After every step, each mobile block in name order
goes to the next cell of its route if no block, mobile block or robot holds it, else stays with
its phase unchanged (a route cell equal to the current one is a pause that always advances). A
robot cannot move into a mobile block's cell, a block cannot be pushed into one, a mobile block
cannot be pushed; the step ``wait`` (any robot) moves nothing but lets the mobile blocks move,
and exists only on maps with mobile blocks.

The search is A* over states (robot positions, phases, block set) with the sum of the robots' Manhattan
distances to their destinations as the heuristic: admissible and consistent (a step moves one
robot by one cell), so the first goal taken from the open list is optimal. Ties on ``f`` go to the
deeper node, then to the one reached with fewer pushes, then to the newest.

>>> from sinergy.io.maps import parse_map
>>> m = parse_map('''
... ..G
... ##.
... R#.
... ''')
>>> r = search(m)
>>> r.status, r.length, [str(s) for s in r.steps]
('solved', 4, ['R east (push)', 'R north (push)', 'R east', 'R north'])
>>> optimal_length(parse_map("R#G"))  # the block cannot leave the grid
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

from ..io.maps import Cell, GridMap

__all__ = [
    "DIRECTIONS",
    "WAIT",
    "SearchResult",
    "State",
    "Step",
    "apply_step",
    "initial_state",
    "is_goal",
    "optimal_length",
    "replay",
    "search",
    "solves",
    "states",
    "successors",
]

#: The four directions and their ``(dx, dy)``: north is ``y + 1``, east ``x + 1``.
DIRECTIONS: dict[str, Cell] = {"north": (0, 1), "south": (0, -1), "east": (1, 0), "west": (-1, 0)}
_NAMES = tuple(DIRECTIONS)
_ROBOT_NAMES = "RS"


@dataclass(frozen=True, slots=True)
class Step:
    """One plan step: robot ``robot`` (0 for R, 1 for S) goes one cell in ``direction``, or
    waits when ``direction`` is ``"wait"`` (maps with mobile blocks only).

    ``push`` says whether it pushes a block (the block moves one cell further the same way).
    """

    robot: int
    direction: str
    push: bool = False

    def __str__(self) -> str:
        return f"{_ROBOT_NAMES[self.robot]} {self.direction}" + (" (push)" if self.push else "")


WAIT = "wait"


@dataclass(frozen=True, slots=True)
class State:
    """Where the robots (in robot order) and the blocks are, and each mobile block's phase
    (in the map's order; empty without mobile blocks)."""

    robots: tuple[Cell, ...]
    blocks: frozenset[Cell]
    phases: tuple[int, ...] = ()

    def mobile_cells(self, m: GridMap) -> tuple[Cell, ...]:
        """The cell of each mobile block of ``m`` in this state."""
        return tuple(mobile.route[k] for mobile, k in zip(m.mobiles, self.phases))


def _advance(m: GridMap, robots: tuple[Cell, ...], blocks: frozenset[Cell], phases: tuple[int, ...]) -> tuple[int, ...]:
    """The phases after one step: each mobile block in order goes on if its next cell is free."""
    if not phases:
        return phases
    new = list(phases)
    cells = [mobile.route[k] for mobile, k in zip(m.mobiles, phases)]
    for i, mobile in enumerate(m.mobiles):
        k = (new[i] + 1) % len(mobile.route)
        there = mobile.route[k]
        if there != cells[i] and (there in blocks or there in robots or there in cells):
            continue
        new[i] = k
        cells[i] = there
    return tuple(new)


@dataclass(frozen=True, slots=True)
class SearchResult:
    """The outcome of :func:`search`.

    ``status`` is ``"solved"`` (``length`` is the optimum, ``steps`` an optimal plan),
    ``"unreachable"`` (every reachable state was expanded: no plan exists) or ``"limit"`` (the
    search stopped after ``max_expansions`` expansions; nothing is known). ``length`` is ``None``
    and ``steps`` empty unless solved. ``expanded`` counts the states expanded (the goal state is
    not expanded), ``generated`` the distinct states reached, ``seconds`` the wall time.
    """

    status: Literal["solved", "unreachable", "limit"]
    length: int | None
    steps: tuple[Step, ...]
    expanded: int
    generated: int
    seconds: float


def initial_state(m: GridMap) -> State:
    """The state at the start of ``m`` (every mobile block at phase 0)."""
    return State(m.starts, m.blocks, (0,) * len(m.mobiles))


def is_goal(m: GridMap, state: State) -> bool:
    """Whether every robot stands on its destination."""
    return state.robots == m.goals


def apply_step(m: GridMap, state: State, step: Step) -> State | None:
    """The state after ``step``, or ``None`` when it is not applicable.

    Not applicable: the target cell is off the grid or holds the other robot or a mobile block;
    it holds a block that cannot be pushed (the cell behind is off the grid, a block, a robot or a
    mobile block); ``step.push`` disagrees with whether the target cell holds a block; a wait on a
    map without mobile blocks, or a wait that pushes. The mobile blocks then move (see the module
    docstring).
    """
    if not 0 <= step.robot < len(state.robots):
        return None
    if step.direction == WAIT:
        if not m.mobiles or step.push:
            return None
        return State(state.robots, state.blocks, _advance(m, state.robots, state.blocks, state.phases))
    dx, dy = DIRECTIONS[step.direction]
    x, y = state.robots[step.robot]
    target = (x + dx, y + dy)
    mobiles = state.mobile_cells(m)
    if not m.in_bounds(*target) or target in state.robots or target in mobiles:
        return None
    robots = state.robots[: step.robot] + (target,) + state.robots[step.robot + 1 :]
    blocks = state.blocks
    if target not in blocks:
        if step.push:
            return None
    else:
        behind = (target[0] + dx, target[1] + dy)
        if not step.push or not m.in_bounds(*behind) or behind in blocks or behind in state.robots:
            return None
        if behind in mobiles:
            return None
        blocks = (blocks - {target}) | {behind}
    return State(robots, blocks, _advance(m, robots, blocks, state.phases))


def successors(m: GridMap, state: State) -> list[tuple[Step, State]]:
    """Every applicable step from ``state`` with the state it leads to (robot order, then N, S, E, W;
    then, with mobile blocks, R's wait — every robot's wait leads to the same state)."""
    result = []
    for robot in range(len(state.robots)):
        for direction in _NAMES:
            for push in (False, True):
                after = apply_step(m, state, Step(robot, direction, push))
                if after is not None:
                    result.append((Step(robot, direction, push), after))
    if m.mobiles:
        after = apply_step(m, state, Step(0, WAIT))
        assert after is not None
        result.append((Step(0, WAIT), after))
    return result


def states(m: GridMap, steps: Iterable[Step]) -> list[State]:
    """The state at the start of ``m`` and after each of ``steps`` (for pictures of a plan).
    Raises :class:`ValueError` at an inapplicable step."""
    state = initial_state(m)
    out = [state]
    for number, step in enumerate(steps, start=1):
        after = apply_step(m, state, step)
        if after is None:
            raise ValueError(f"step {number} ({step}) is not applicable")
        state = after
        out.append(state)
    return out


def replay(m: GridMap, steps: Iterable[Step]) -> tuple[tuple[tuple[Cell, ...], ...], frozenset[Cell]]:
    """Run ``steps`` from the start of ``m``: each robot's path (its start, then a cell per move of
    that robot; a wait adds none) and the blocks at the end. Raises :class:`ValueError` at an
    inapplicable step."""
    state = initial_state(m)
    paths: list[list[Cell]] = [[cell] for cell in m.starts]
    for number, step in enumerate(steps, start=1):
        after = apply_step(m, state, step)
        if after is None:
            raise ValueError(f"step {number} ({step}) is not applicable")
        state = after
        if step.direction != WAIT:
            paths[step.robot].append(state.robots[step.robot])
    return tuple(tuple(path) for path in paths), state.blocks


def _tables(m: GridMap) -> tuple[list[list[int]], list[int], list[list[int]]]:
    """Cells numbered ``y * width + x``: ``neighbours[c][d]`` the cell in direction ``d`` (or -1),
    the robots' goal cells, and ``distance[i][c]`` the Manhattan distance from ``c`` to robot i's goal."""
    width, height = m.width, m.height
    deltas = list(DIRECTIONS.values())
    neighbours = [
        [(y + dy) * width + (x + dx) if 0 <= x + dx < width and 0 <= y + dy < height else -1 for dx, dy in deltas]
        for y in range(height)
        for x in range(width)
    ]
    goals = [gy * width + gx for gx, gy in m.goals]
    size = width * height
    distance = [[abs(c % width - g % width) + abs(c // width - g // width) for c in range(size)] for g in goals]
    return neighbours, goals, distance


class _Coded:
    """``m`` with cells numbered ``y * width + x`` (:func:`_tables`), the search's view of it: a
    state is the flat tuple (robot cells…, phases…, sorted block cells…), a step's code is
    ``robot * 8 + direction * 2 + push``, or :attr:`wait_code` for a wait."""

    def __init__(self, m: GridMap) -> None:
        self.width, self.k = m.width, m.robots
        self.neighbours, goals, self.distance = _tables(m)
        self.goal_key = tuple(goals)
        self.routes = [tuple(y * self.width + x for x, y in mobile.route) for mobile in m.mobiles]
        self.n_mob = len(self.routes)
        self.wait_code = 8 * self.k
        width = self.width
        self.start = (
            tuple(sy * width + sx for sx, sy in m.starts)
            + (0,) * self.n_mob
            + tuple(sorted(by * width + bx for bx, by in m.blocks))
        )

    def advance(self, robots: tuple[int, ...], blocks: Iterable[int], phases: tuple[int, ...]) -> tuple[int, ...]:
        """The mobile blocks' phases after a step (the rule of :func:`_advance`, on cell numbers)."""
        routes = self.routes
        if not routes:
            return ()
        taken = set(blocks)
        taken.update(robots)
        cells = [route[p] for route, p in zip(routes, phases)]
        new = list(phases)
        for i, route in enumerate(routes):
            j = (new[i] + 1) % len(route)
            there = route[j]
            if there != cells[i] and (there in taken or there in cells):
                continue
            new[i] = j
            cells[i] = there
        return tuple(new)

    def step(self, code: int) -> Step:
        """The step a code stands for."""
        if code == self.wait_code:
            return Step(0, WAIT)
        return Step(code // 8, _NAMES[code % 8 // 2], bool(code % 2))


def search(m: GridMap, *, max_expansions: int = 2_000_000) -> SearchResult:
    """A* from the start of ``m`` to its goal (see the module docstring); at most ``max_expansions``
    states are expanded. Memory grows with the states reached, about 600 bytes each: the default
    limit reaches about 6 million states (some 3.5 GB) on the 100x100 two-robot 2RNP-5.

    A state is the flat tuple (robot cells…, phases…, sorted block cells…), the phases those of
    the mobile blocks (none on a static map); a step moves or pushes, or (with mobile blocks)
    waits, and then the mobile blocks move."""
    started = time.perf_counter()
    coded = _Coded(m)
    k, n_mob, wait_code, start = coded.k, coded.n_mob, coded.wait_code, coded.start
    routes, neighbours, distance, advance = coded.routes, coded.neighbours, coded.distance, coded.advance
    h0 = sum(distance[i][start[i]] for i in range(k))
    # state -> (g, parent state, step code = robot * 8 + direction * 2 + push, or wait_code)
    seen: dict[tuple[int, ...], tuple[int, tuple[int, ...] | None, int]] = {start: (0, None, -1)}
    counter = 0
    open_list: list[tuple[int, int, int, int, tuple[int, ...]]] = [(h0, 0, 0, 0, start)]
    expanded = 0
    status: Literal["solved", "unreachable", "limit"] = "unreachable"
    found: tuple[int, ...] | None = None
    while open_list:
        f, minus_g, pushes, _, state = heapq.heappop(open_list)
        g = -minus_g
        if seen[state][0] < g:
            continue  # a stale entry: reached more cheaply since
        robots = state[:k]
        if robots == coded.goal_key:
            status, found = "solved", state
            break
        if expanded >= max_expansions:
            status = "limit"
            break
        expanded += 1
        phases = state[k : k + n_mob]
        blocks = state[k + n_mob :]
        block_set = set(blocks)
        mobile_cells = {route[p] for route, p in zip(routes, phases)}
        h = f - g
        g1 = g + 1
        children: list[tuple[tuple[int, ...], int, int]] = []  # (child, code, h of the child)
        for i in range(k):
            p = robots[i]
            around = neighbours[p]
            dist = distance[i]
            for d in range(4):
                q = around[d]
                if q < 0 or q in robots or q in mobile_cells:
                    continue
                if q in block_set:
                    r = neighbours[q][d]
                    if r < 0 or r in block_set or r in robots or r in mobile_cells:
                        continue
                    new_blocks = tuple(sorted([r if b == q else b for b in blocks]))
                    code = i * 8 + d * 2 + 1
                else:
                    new_blocks = blocks
                    code = i * 8 + d * 2
                new_robots = robots[:i] + (q,) + robots[i + 1 :]
                children.append(
                    (new_robots + advance(new_robots, new_blocks, phases) + new_blocks, code, h - dist[p] + dist[q])
                )
        if routes:
            children.append((robots + advance(robots, blocks, phases) + blocks, wait_code, h))
        for child, code, h1 in children:
            known = seen.get(child)
            if known is not None and known[0] <= g1:
                continue
            seen[child] = (g1, state, code)
            counter -= 1
            heapq.heappush(open_list, (g1 + h1, -g1, pushes + (code < wait_code and code & 1), counter, child))
    steps = _path(coded, seen, found)
    return SearchResult(
        status,
        len(steps) if found is not None else None,
        tuple(steps),
        expanded,
        len(seen),
        time.perf_counter() - started,
    )


def _path(
    coded: _Coded, seen: dict[tuple[int, ...], tuple[int, tuple[int, ...] | None, int]], found: tuple[int, ...] | None
) -> list[Step]:
    """The steps from the start to ``found`` (none when it is None), following the parents."""
    steps: list[Step] = []
    node = found
    while node is not None:
        _, parent, code = seen[node]
        if parent is not None:
            steps.append(coded.step(code))
        node = parent
    steps.reverse()
    return steps


def optimal_length(m: GridMap, *, max_expansions: int = 2_000_000) -> int | None:
    """The length of an optimal plan for ``m``, or ``None`` when there is no plan or the search
    went past ``max_expansions`` expansions (:func:`search` tells the two apart)."""
    return search(m, max_expansions=max_expansions).length


def solves(m: GridMap, steps: Iterable[Step]) -> bool:
    """Whether ``steps`` are all applicable from the start of ``m`` and end with every robot on its destination."""
    try:
        paths, _ = replay(m, steps)
    except ValueError:
        return False
    return tuple(path[-1] for path in paths) == m.goals

"""Dynamic environments: processes in the domain language, mobile blocks in the grid domains.

Maps: the first line is the north edge; (x, y) counts from the south-west corner.
"""

from __future__ import annotations

import warnings

import pytest
from PIL import Image

from sinergy import Domain, Object, World
from sinergy.app.draw import grid_steps
from sinergy.check.gridsearch import WAIT, Step, apply_step, initial_state, replay, search, solves
from sinergy.check.validate import ReferenceWorld, validate_plan
from sinergy.compile import compile_task
from sinergy.domains.grid import grid_problem
from sinergy.errors import DomainError, InputError, SinergyWarning
from sinergy.gp.encoding import make_encoding
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.instances import instance_path
from sinergy.io.maps import GridMap, Mobile, format_map, parse_map, read_map
from sinergy.model.formulas import And, Atom
from sinergy.model.problem import Fact, Problem
from sinergy.solving.planner import solve

GIF_MAGIC = b"GIF8"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
CORRIDOR_OPTIMUM = 16  # A*: 14 moves east and 2 waits (tests below check it independently too)


def task_of(text: str, domain: str = "robot"):
    return compile_task(load_domain(domain), grid_problem(parse_map(text, name="t"), domain))


def cells_now(task, world) -> dict[str, tuple[int, int]]:
    """Each mobile block's cell (x, y) in ``world``, by letter."""
    d = task.domain
    route, phase = d.predicates["route"], d.predicates["phase"]
    out = {}
    for m in task.objects("mobile"):
        cell = task.names[world.value(route, m, world.value(phase, m))]
        x, y = cell[1:].split("-")
        out[task.names[m].removeprefix("mobile-")] = (int(x), int(y))
    return out


def robot_cell(task, world, robot: str = "r") -> str:
    return task.names[world.value(task.domain.predicates["at"], task.object_id[robot])]


def run_steps(task, names: list[str], *, plain: bool):
    """Run operators by name on a fast world (compiled bodies) or on a reference world (plain
    bodies); returns, per step, (applied, mobile cells after it)."""
    world = ReferenceWorld(task) if plain else task.world()
    out = []
    for name in names:
        op = task.domain.operators[name]
        body = task.plain_body(op) if plain else task.body(op)
        out.append((body(world), cells_now(task, world)))
    return out, world


# -- trajectories, phase by phase ---------------------------------------------------------


@pytest.mark.parametrize("plain", [False, True], ids=["compiled", "plain"])
def test_a_cycle_route_is_followed_phase_by_phase(plain):
    # route (1,1) (2,1) (2,2) (2,2) (1,2): a pause at (2,2), then back to the start
    task = task_of("....\n.a..\nR..G\na cycle 2 1 2 2 2 2 1 2\n")
    assert cells_now(task, task.world()) == {"a": (1, 1)}  # time 0: the route's first cell
    steps, _ = run_steps(task, ["wait"] * 9, plain=plain)
    assert all(applied is True for applied, _ in steps)
    expected = [(2, 1), (2, 2), (2, 2), (1, 2), (1, 1)] * 2
    expected = expected[:9]
    assert [cells["a"] for _, cells in steps] == expected


@pytest.mark.parametrize("plain", [False, True], ids=["compiled", "plain"])
def test_a_line_route_goes_back_and_forth(plain):
    task = task_of(".....\nR...G\na....\na line 3 0\n")
    steps, _ = run_steps(task, ["wait"] * 7, plain=plain)
    assert [cells["a"] for _, cells in steps] == [(1, 0), (2, 0), (3, 0), (2, 0), (1, 0), (0, 0), (1, 0)]


@pytest.mark.parametrize("plain", [False, True], ids=["compiled", "plain"])
def test_a_mobile_block_waits_for_a_robot_and_resumes(plain):
    task = task_of("....G\n..a.R\na line 4 0\n")  # route (2,0) (3,0) (4,0) (3,0); R stands on (4,0)
    steps, world = run_steps(task, ["wait", "wait", "wait", "move-north", "wait"], plain=plain)
    assert [cells["a"] for _, cells in steps] == [(3, 0), (3, 0), (3, 0), (4, 0), (3, 0)]
    assert robot_cell(task, world) == "c4-1"


@pytest.mark.parametrize("plain", [False, True], ids=["compiled", "plain"])
def test_a_mobile_block_waits_for_a_pushed_block_and_then_for_the_robot(plain):
    task = task_of(".....\nR#.a.\n....G\na cycle 2 1\n")  # a: (3,1) <-> (2,1)
    plan = ["push-east", "move-north", "move-east", "push-south", "move-north"]
    steps, world = run_steps(task, plan, plain=plain)
    assert [applied for applied, _ in steps] == [True] * 5
    # the block pushed into (2,1) holds a back; then the robot stands there; then a goes
    assert [cells["a"] for _, cells in steps] == [(3, 1), (3, 1), (3, 1), (3, 1), (2, 1)]
    assert robot_cell(task, world) == "c2-2"


def test_mobile_blocks_move_in_map_order_and_block_each_other():
    # a (letter order first) takes (2,1) before b tries it; b then waits
    task = task_of("..b..\nR...G\n..a..\na cycle 2 1\nb cycle 2 1\n")
    steps, _ = run_steps(task, ["wait", "wait"], plain=False)
    assert steps[0][1] == {"a": (2, 1), "b": (2, 2)}
    assert steps[1][1] == {"a": (2, 0), "b": (2, 1)}


# -- what robots may do -------------------------------------------------------------------

CROSSING = "##a##\nR...G\n##.##\na line 2 0\n"  # a crosses the corridor at x = 2: (2,2) (2,1) (2,0) (2,1)


@pytest.mark.parametrize("plain", [False, True], ids=["compiled", "plain"])
def test_a_robot_cannot_enter_or_push_a_mobile_block_nor_push_a_block_into_it(plain):
    task = task_of(CROSSING)
    # after one step a stands in the corridor at (2,1), right next to the robot at (1,1)
    steps, world = run_steps(task, ["move-east", "move-east", "push-east"], plain=plain)
    assert [applied for applied, _ in steps] == [True, False, False]
    assert robot_cell(task, world) == "c1-1" and steps[-1][1] == {"a": (2, 1)}
    # a refused step is no step: time does not pass, a stays
    task = task_of(".....\nR#a.G\n.....\na cycle 3 1\n")
    steps, _ = run_steps(task, ["push-east"], plain=plain)
    assert steps == [(False, {"a": (2, 1)})]


def test_validate_names_the_step_that_collides_and_accepts_the_timed_plan():
    task = task_of(CROSSING)
    bad = validate_plan(task, [("move-east", ())] * 4)
    assert not bad.valid and bad.failed_step == 2
    assert bad.reason == "step 2 (move-east): cell c2-1 is occupied by mobile block a at that moment"
    pushed = validate_plan(task, [("move-east", ()), ("push-east", ())])
    assert pushed.reason == "step 2 (push-east): cell c2-1 holds mobile block a, and mobile blocks cannot be pushed"
    good = validate_plan(task, [("move-east", ()), ("wait", ())] + [("move-east", ())] * 3)
    assert good.valid
    # (wait) takes no argument in the one-robot domain
    assert not validate_plan(task, [("wait", ("r",))]).valid


def test_pushing_a_block_into_a_mobile_block_is_refused_with_a_reason():
    task = task_of("....G\nR#.a.\n.....\na stay\n")
    check = validate_plan(task, [("push-east", ()), ("push-east", ())])
    assert check.failed_step == 2
    assert "cannot be pushed into cell c3-1: it is occupied by mobile block a at that moment" in check.reason


def test_the_compiled_and_the_plain_simulation_agree_on_a_program():
    task = task_of(CROSSING)
    enc = make_encoding(task)
    program = enc.parse_program("(prog2 (prog2 move-east wait) (prog2 move-east (prog2 move-east move-east)))")
    fast, plain = Simulator(enc), Simulator(enc, compiled=False)
    assert fast.evaluate(program) == plain.evaluate(program)
    assert fast.evaluate(program).solved and fast.actions(program)[1] == ("wait", ())


# -- operator sets and static maps --------------------------------------------------------

EIGHT = [f"{a}-{d}" for a in ("move", "push") for d in ("north", "south", "east", "west")]


def test_wait_exists_only_on_maps_with_mobile_blocks():
    static = compile_task(load_domain("robot"), grid_problem(read_map(instance_path("RNP-3")), "robot"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SinergyWarning)  # silently, not with a warning
        enc = make_encoding(static)
    assert [op.name for op in enc.operators] == [*EIGHT, "prog2"]
    assert static.processes == [] and len(static.init) == 2 * 64  # (at r c) and (block c): as before
    # today's compiled bodies, not wrapped and without an occupancy check (wait is declared, unused)
    assert {body.__name__ for body in static.bodies[:8]} == {"move_alone", "push_block"}
    dynamic = compile_task(load_domain("robot"), grid_problem(read_map(instance_path("DRNP-3")), "robot"))
    assert [op.name for op in make_encoding(dynamic).operators] == [*EIGHT, "wait", "prog2"]
    assert [p.name for p, _ in dynamic.processes] == ["mobile-blocks"]


def test_two_robots_wait_is_turn_bound_under_the_paper_encoding():
    text = ".....S\nR..a.H\nG.....\na line 3 2\n"
    task = task_of(text, "two-robots")
    paper = make_encoding(task, "paper")
    code = paper.code_of["wait"]
    assert paper.turn_bound[code] and paper.arity[code] == 0
    argument = make_encoding(task, "argument")
    assert argument.arity[argument.code_of["wait"]] == 1
    assert validate_plan(task, [("wait", ("s",)), ("wait", ("r",))]).valid is False  # goals not reached
    assert "not a robot" in (validate_plan(task, [("wait", ("c0-0",))]).reason or "")


def test_a_frozen_map_never_moves_its_blocks():
    m = read_map(instance_path("DRNP-corridor"))
    frozen = m.frozen()
    assert [mobile.route for mobile in frozen.mobiles] == [(mobile.start,) for mobile in m.mobiles]
    task = compile_task(load_domain("robot"), grid_problem(frozen, "robot"))
    assert task.processes == []  # compile gives None: nothing moves, nothing is wrapped
    assert validate_plan(task, [("move-east", ())] * 14).valid


# -- the process API, on a domain of its own ---------------------------------------------


def counter_domain(compiled: bool):
    domain = Domain("counter")

    @domain.concept
    class Tick(Object): ...

    now = domain.predicate("now", Tick)
    goal = domain.predicate("flag", Tick)

    @domain.operator
    def step(w: World, t: Tick) -> bool:
        if w.is_fact(goal, t):
            return False
        w.add_fact(goal, t)
        return True

    def advance(w: World) -> None:  # the clock moves after every applied step
        ticks = w.objects(Tick)
        k = next(t for t in ticks if w.is_fact(now, t))
        w.delete_fact(now, k)
        w.add_fact(now, ticks[(k - ticks[0] + 1) % len(ticks)])

    domain.add_process("clock", advance, compile=(lambda task: advance) if compiled else None)
    objects = (("t0", "tick"), ("t1", "tick"), ("t2", "tick"))
    problem = Problem("p", "counter", objects, (Fact("now", ("t0",)),), And((Atom("flag", ("t1",)),)))
    return domain, compile_task(domain, problem), now


@pytest.mark.parametrize("compiled", [False, True])
def test_processes_run_after_applied_steps_only(compiled):
    domain, task, now = counter_domain(compiled)
    world = task.world()
    body = task.body(domain.operators["step"])
    t0, t1 = task.object_id["t0"], task.object_id["t1"]
    assert body(world, t0) is True and world.is_fact(now, t1)  # applied: the clock ticked
    changes = world.changes
    assert body(world, t0) is False and world.is_fact(now, t1)  # refused: no tick, no change
    assert world.changes == changes
    assert validate_plan(task, [("step", ("t0",)), ("step", ("t1",))]).valid


def test_a_process_compiled_to_none_wraps_nothing_and_names_are_checked():
    domain = Domain("d")

    @domain.concept
    class Thing(Object): ...

    @domain.operator
    def poke(w: World, t: Thing) -> bool:
        return True

    domain.add_process("idle", lambda w: None, compile=lambda task: None)
    with pytest.raises(DomainError, match="declared twice"):
        domain.add_process("idle", lambda w: None)
    with pytest.raises(DomainError, match="not a valid name"):
        domain.add_process("Bad Name", lambda w: None)
    task = compile_task(domain, Problem("p", "d", (("x", "thing"),), (), And(())))
    assert task.processes == [] and task.bodies[0] is poke


def test_the_decorators_declare_processes_and_needs():
    domain = Domain("d")

    @domain.concept
    class Thing(Object): ...

    @domain.concept
    class Rare(Object): ...

    @domain.operator("nudge", needs=Rare)
    def nudge(w: World, t: Thing) -> bool:
        return True

    @domain.process("tick")
    def tick(w: World) -> None:
        pass

    assert domain.operators["nudge"].needs == "rare" and list(domain.processes) == ["tick"]
    task = compile_task(domain, Problem("p", "d", (("x", "thing"),), (), And(())))
    with pytest.raises(InputError, match="no operator"):  # nudge does not exist without a rare
        make_encoding(task)


# -- planning, validation, independent replay ---------------------------------------------


def test_gridsearch_knows_the_corridor_needs_two_waits():
    m = read_map(instance_path("DRNP-corridor"))
    dynamic, frozen = search(m), search(m.frozen())
    assert dynamic.length == CORRIDOR_OPTIMUM and frozen.length == 14
    assert sum(s.direction == WAIT for s in dynamic.steps) == 2
    assert not solves(m, frozen.steps)  # the frozen world's optimum collides
    assert apply_step(parse_map("R.G"), initial_state(parse_map("R.G")), Step(0, WAIT)) is None  # no wait


def test_a_gp_plan_of_the_corridor_validates_and_gridsearch_confirms_it():
    domain = load_domain("robot")
    m = read_map(instance_path("DRNP-corridor"))
    task = compile_task(domain, grid_problem(m, "robot"))
    settings = Settings(**domain.settings, generations=150, seed=4, time_limit=30)
    solution = solve(make_encoding(task), settings, workers=1)
    assert solution.confirmed and validate_plan(task, solution.plan).valid
    assert solves(m, grid_steps(solution.plan))  # the independent simulation agrees
    assert len(solution.plan) >= CORRIDOR_OPTIMUM
    again = solve(make_encoding(task), settings, workers=1)
    assert again.plan == solution.plan  # the same seed, the same run


def test_gridsearch_and_the_validator_agree_on_random_plans():
    """The domain's mobile blocks (validate_plan) and gridsearch's own agree step by step."""
    import random

    m = read_map(instance_path("DRNP-3"))
    task = compile_task(load_domain("robot"), grid_problem(m, "robot"))
    names = [*EIGHT, "wait"]
    rng = random.Random(7)
    refused = 0
    for _ in range(300):
        plan = [(rng.choice(names), ()) for _ in range(rng.randint(1, 30))]
        check = validate_plan(task, plan)
        try:
            replay(m, grid_steps(plan))
            first_refused = None
        except ValueError as error:
            first_refused = int(str(error).split()[1])
        assert check.failed_step == first_refused
        assert solves(m, grid_steps(plan)) == check.valid
        refused += first_refused is not None
    assert refused > 50  # collisions and refusals were exercised


# -- maps ---------------------------------------------------------------------------------


def test_trajectories_round_trip_through_the_text_format():
    # G shares a's start, so it is given as a line; trajectories in any order
    text = "..b..\nR.a..\n.....\nc....\nc stay\nG 2 2\na line 2 0\nb cycle 3 3 3 2 2 2\n"
    m = parse_map(text, name="t")
    assert [mobile.name for mobile in m.mobiles] == ["a", "b", "c"] and m.goals == ((2, 2),)
    assert m.mobiles[0].route == ((2, 2), (2, 1), (2, 0), (2, 1))
    assert m.mobiles[1].route == ((2, 3), (3, 3), (3, 2), (2, 2))
    assert m.mobiles[2].route == ((0, 0),)
    again = parse_map(format_map(m), name="t")
    assert again == m
    written = format_map(m)
    assert "a line 2 0" in written and "b cycle 3 3 3 2 2 2" in written and "c stay" in written and "G 2 2" in written
    assert parse_map(format_map(m.frozen()), name="t") == m.frozen()


@pytest.mark.parametrize(
    "text, line, column, words",
    [
        ("R.a\n..G\n", 1, 3, "mobile block 'a' in column 3 has no trajectory line"),
        (
            "R.a\n..G\na line 2 0\na stay\n",
            4,
            None,
            "duplicate trajectory for mobile block 'a' (already given at line 3)",
        ),
        ("R..\n..G\nb stay\n", 3, None, "no 'b' in the grid"),
        ("R.a\n...\n..G\na cycle 1 2 0 0\n", 4, None, "route cells (1, 2) and (0, 0) are not neighbours"),
        ("R.a\n...\n..G\na cycle 2 1 1 1\n", 4, None, "route cells (1, 1) and (2, 2) are not neighbours"),
        ("R.a\n..G\na line 2 5\n", 3, None, "cell (2, 5) outside the 3x2 grid"),
        ("R.a\n..G\na line 0 0\n", 3, None, "neither the row nor the column"),
        ("R.a\n..G\na line 2 1\n", 3, None, "is its start"),
        ("R.a\n..G\na line two 0\n", 3, None, "'two' is not an integer"),
        ("R.a\n..G\na spin 1 1\n", 3, None, "unknown trajectory 'spin'"),
        ("R.a\n..G\na cycle 1\n", 3, None, "'cycle' takes cells"),
        ("R.a\n..G\na stay 1 1\n", 3, None, "'stay' takes no coordinates"),
        ("R.a\n..G\na line 2 0\n...\n", 4, None, "grid row after the destination lines"),
    ],
)
def test_bad_trajectories_name_the_file_and_line(text, line, column, words):
    with pytest.raises(InputError) as caught:
        parse_map(text, file="bad.map")
    assert caught.value.line == line and caught.value.column == column
    assert words in caught.value.message


def test_a_grid_map_checks_its_mobile_blocks():
    with pytest.raises(ValueError, match="starts on a block"):
        GridMap("m", 3, 1, frozenset({(1, 0)}), ((0, 0),), ((2, 0),), mobiles=(Mobile("a", ((1, 0),)),))
    with pytest.raises(ValueError, match="not neighbours"):
        GridMap("m", 3, 2, frozenset(), ((0, 0),), ((2, 0),), mobiles=(Mobile("a", ((1, 1), (2, 0))),))
    with pytest.raises(ValueError, match="share the start"):
        GridMap("m", 3, 2, frozenset(), ((0, 0),), ((2, 0),), mobiles=(Mobile("a", ((1, 1),)), Mobile("b", ((1, 1),))))


def test_the_built_in_dynamic_instances_are_the_generated_files(tmp_path):
    import os
    import sys
    from pathlib import Path

    from tests.conftest import run_process

    root = Path(__file__).resolve().parent.parent
    out = run_process(
        [sys.executable, str(root / "benchmarks" / "make_dynamic_maps.py"), "--out", str(tmp_path / "maps")],
        env={**os.environ, "PYTHONPATH": str(root / "src")},
        cwd=root,
    )
    assert out.returncode == 0, out.stderr
    for name in ("DRNP-3", "DRNP-8", "DRNP-corridor"):
        packaged = instance_path(name)
        assert (tmp_path / "maps" / packaged.name).read_text() == packaged.read_text()
        assert read_map(packaged).mobiles


# -- the command line ---------------------------------------------------------------------


def test_cli_solves_and_validates_a_dynamic_map(run_cli, tmp_path):
    plan = tmp_path / "plan.txt"
    code, out, err = run_cli(
        "solve", "robot", "DRNP-corridor", "--workers", "1", "--generations", "150", "--seed", "2",
        "--no-progress", "--plan-file", str(plan),
    )  # fmt: skip
    assert code == 0 and "solved" in err
    code, out, _ = run_cli("validate", "robot", "DRNP-corridor", str(plan))
    assert code == 0 and out.startswith("valid:")
    straight = tmp_path / "straight.txt"
    straight.write_text("(move-east)\n" * 14)
    code, out, _ = run_cli("validate", "robot", "DRNP-corridor", str(straight))
    assert code == 1
    assert out.strip() == "invalid: step 7 (move-east): cell c7-2 is occupied by mobile block a at that moment"
    bad = tmp_path / "bad.map"
    bad.write_text("R.a\n..G\na line 1 0\n")
    code, out, err = run_cli("solve", "robot", str(bad), "--generations", "2", "--no-progress")
    assert code == 2 and f"{bad}:3" in err and out == ""


def test_draw_writes_an_animated_gif_and_a_png_strip(run_cli, tmp_path):
    gif, png = tmp_path / "plan.gif", tmp_path / "plan.png"
    for out in (gif, png):
        code, _, err = run_cli(
            "solve", "robot", "DRNP-corridor", "--workers", "1", "--generations", "60", "--seed", "1",
            "--no-progress", "--draw", str(out),
        )  # fmt: skip
        assert code == 0 and f"drawn: {out}" in err
    assert gif.read_bytes().startswith(GIF_MAGIC)
    with Image.open(gif) as image:
        assert image.is_animated and image.n_frames >= CORRIDOR_OPTIMUM  # every state of a short plan
    assert png.read_bytes().startswith(PNG_MAGIC)
    with Image.open(png) as image:
        assert image.width > 2 * image.height  # a strip of frames, not one square picture


def test_draw_caps_the_frames_of_a_long_plan(tmp_path):
    from sinergy.app.draw import MAX_FRAMES, draw_frames, sample_frames

    assert sample_frames(5, 100) == [0, 1, 2, 3, 4]
    picked = sample_frames(300, 100)
    assert len(picked) == 100 and picked[0] == 0 and picked[-1] == 299
    m = read_map(instance_path("DRNP-8"))
    steps = search(m).steps
    assert len(steps) >= 198
    out = tmp_path / "big.gif"
    assert draw_frames(m, steps, out, gif=True) == MAX_FRAMES
    with Image.open(out) as image:
        assert image.n_frames == MAX_FRAMES

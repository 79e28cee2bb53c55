"""The execution context (:mod:`sinergy.parallel.context`): one object travels from the command
line or the library down to the islands, the keyword arguments of the public functions still
work, a hierarchy's runs read the solve's one deadline, and Ray actors build their islands
within the time limit."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pytest

from sinergy.deadline import Deadline
from sinergy.gp.settings import Settings
from sinergy.parallel import islands
from sinergy.parallel.context import Context, ContextFields
from sinergy.parallel.islands import evolve
from sinergy.solving import hierarchy
from sinergy.solving.load import Source, load
from sinergy.solving.planner import solve

SMALL = Settings(population=30, generations=12, seed=2, islands=2, migration_interval=4, migrants=2)
GRIPPER = Path(__file__).parent / "data" / "gripper_user.py"
GRIPPER_4 = Path(__file__).parent / "data" / "gripper-user-4.pddl"


@pytest.fixture(scope="module")
def fig3():
    return load("briefcase", "fig3").encoding


def test_the_keyword_arguments_name_the_fields_of_the_context():
    """``ContextFields`` (the public functions' keyword arguments) is the context's fields, no
    more and no fewer: a field added to one is added to the other."""
    assert set(ContextFields.__annotations__) == {f.name for f in dataclasses.fields(Context)}


def test_a_context_is_derived_not_changed():
    context = Context(workers=2)
    derived = context.derive(backend="ray")
    assert (context.backend, derived.backend, derived.workers) == ("process", "ray", 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        context.workers = 3  # type: ignore[misc]
    assert Context.of(None, {}) == Context() and Context.of(context, {}) is context
    assert Context.of(context, {"workers": 4}) == Context(workers=4)


def test_within_keeps_the_earlier_deadline():
    soon, late = Deadline.after(5), Deadline.after(500)
    assert Context(deadline=soon).within(100).deadline is soon
    assert Context(deadline=late).within(100).deadline.at < late.at  # type: ignore[union-attr,operator]
    assert Context().within(None) == Context() and Context().within(float("inf")) == Context()
    assert Context().within(100).deadline.limited  # type: ignore[union-attr]


def test_timed_makes_the_run_its_own_deadline_only_when_it_has_none():
    given = Deadline.after(50)
    assert Context(deadline=given).timed(Settings(time_limit=5)).deadline is given
    made = Context().timed(Settings(time_limit=5)).deadline
    assert made is not None and 4 < (made.left() or 0) <= 5
    assert not Context().timed(Settings()).deadline.limited  # type: ignore[union-attr]


def test_a_context_and_keyword_arguments_give_the_identical_run(fig3):
    """The same run whether its context comes whole, as keyword arguments, or both, with one
    worker or two (what a context holds changes nothing in what the run computes)."""
    seen: list[list[int]] = [[], [], []]
    by_context = evolve(fig3, SMALL, Context(workers=2, on_generation=lambda s: seen[0].append(s.generation)))
    by_keywords = evolve(fig3, SMALL, workers=2, on_generation=lambda s: seen[1].append(s.generation))
    both = evolve(fig3, SMALL, Context(workers=1), workers=2, on_generation=lambda s: seen[2].append(s.generation))
    serial = evolve(fig3, SMALL)
    programs = {tuple(r.program) for r in (by_context, by_keywords, both, serial)}
    assert len(programs) == 1 and by_context.evaluations == serial.evaluations
    assert seen[0] == seen[1] == seen[2] == list(range(1, SMALL.generations + 1))


def test_the_planner_passes_one_context_down_with_its_rechecks(fig3, monkeypatch):
    """``solve`` hands ``evolve`` the context it was given, deadline made, its own re-checks added
    as ``on_solved``, nothing else changed."""
    from sinergy.solving import planner

    got: list[Context] = []

    def spy(encoding, settings, context):
        got.append(context)
        return evolve(encoding, settings, context)

    monkeypatch.setattr(planner, "evolve", spy)
    hook = print
    deadline = Deadline.after(60)
    solution = solve(fig3, SMALL, Context(workers=2, on_best=hook), deadline=deadline)
    assert solution.confirmed
    (context,) = got
    assert context.deadline is deadline and context.workers == 2 and context.on_best is hook
    assert isinstance(context.on_solved, planner.Rechecks)


def _brnp_task(tmp_path: Path):
    """A 3x1 corridor: fetch o1 at the east end, bring it to the start (two levels)."""
    path = tmp_path / "corridor.brnp"
    path.write_text("R..\no1 at 2 0 to 0 0\n")
    return load("brnp", str(path)).task


def test_a_hierarchy_level_runs_within_the_solves_one_deadline(tmp_path, monkeypatch):
    """Every GP run of a hierarchical solve gets the solve's deadline itself (not a clock of its
    own started from what was left), and at most as many workers as its islands."""
    got: list[Context] = []
    real = hierarchy.evolve

    def spy(encoding, settings, context):
        got.append(context)
        return real(encoding, settings, context)

    monkeypatch.setattr(hierarchy, "evolve", spy)
    deadline = Deadline.after(120)
    solution = hierarchy.solve_hierarchy(_brnp_task(tmp_path), seed=0, context=Context(workers=3, deadline=deadline))
    assert solution.runs == len(got) > 1
    assert all(c.deadline is deadline and c.workers == 1 for c in got)  # BRNP's levels: one island each


def test_a_hierarchy_time_limit_counts_from_the_call(tmp_path, monkeypatch):
    got: list[Context] = []

    def spy(encoding, settings, context):
        got.append(context)
        return islands.evolve(encoding, settings, context)

    monkeypatch.setattr(hierarchy, "evolve", spy)
    before = time.monotonic()
    hierarchy.solve_hierarchy(_brnp_task(tmp_path), seed=0, time_limit=300)
    ends = {c.deadline.at for c in got if c.deadline is not None}
    assert len(ends) == 1 and before + 300 <= ends.pop() <= time.monotonic() + 300  # type: ignore[operator]


def test_ray_actors_build_their_islands_within_the_time_limit(tmp_path, local_ray):
    """A Ray actor's set-up (reading the domain, building its islands) counts against the
    deadline as the process workers' does: a domain that takes two minutes to load in the
    actors ends the run at its time limit, its islands stopped by it before their start."""
    slow = tmp_path / "slow_gripper.py"
    slow.write_text("import time\ntime.sleep(120)\n" + GRIPPER.read_text())
    encoding = load(str(GRIPPER), str(GRIPPER_4)).encoding  # the coordinator's: not the slow file
    start = time.monotonic()
    settings = Settings(population=20, generations=None, time_limit=3, islands=2)
    context = Context(workers=2, backend="ray", source=Source.of(str(slow), str(GRIPPER_4)))
    result = evolve(encoding, settings, context, deadline=Deadline.after(3))
    wall = time.monotonic() - start
    assert result.stopped == "time-limit" and result.generations == 0 and not result.program
    assert wall < 60, f"{wall:.1f} s: the actors' set-up was not bounded"


def test_the_anytime_time_limit_counts_from_the_call():
    """``anytime``'s deadline is the call's, as ``solve``'s is and the command line's is the
    command's: a run first read after its time limit has passed stops at its first generation
    (its own clock started at the first read gave it the whole limit again)."""
    import sinergy

    run = sinergy.anytime("briefcase", "BP-3", seed=1, time_limit=0.3, local_search=0)
    time.sleep(0.6)
    for _ in run:  # read to its end
        pass
    assert run.result is not None and run.result.stats.stopped == "time-limit"
    assert run.result.stats.generations <= 1

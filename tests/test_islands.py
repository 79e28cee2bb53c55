"""Islands: determinism whatever runs them (in turn, processes, Ray actors), and migration."""

from __future__ import annotations

import json
import os
import pickle
import signal
from dataclasses import asdict, replace
from multiprocessing.connection import Connection

import pytest

from sinergy.compile import compile_task
from sinergy.gp.encoding import make_encoding
from sinergy.gp.run import Run, Stop
from sinergy.gp.selection import key_of
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.parallel import Island, evolve, island_seed
from sinergy.parallel.runners import Command, Processes
from sinergy.solving.load import Source

SETTINGS = Settings(population=40, generations=25, seed=3, islands=3, migration_interval=5, migrants=2)


@pytest.fixture(scope="module")
def rnp3():
    domain = load_domain("robot")
    return make_encoding(compile_task(domain, load_instance("RNP-3", domain)))


def fingerprint(result):
    """Everything of a run but its clock."""
    history = [{k: v for k, v in asdict(s).items() if k != "seconds"} for s in result.history]
    return (
        result.program,
        result.evaluation,
        result.first_solution_generation,
        result.first_solution_length,
        result.generations,
        result.evaluations,
        result.stopped,
        history,
    )


def test_the_same_seed_and_islands_give_the_identical_run_with_any_number_of_workers(rnp3):
    serial = evolve(rnp3, SETTINGS, workers=1)
    assert fingerprint(evolve(rnp3, SETTINGS, workers=2)) == fingerprint(serial)
    assert fingerprint(evolve(rnp3, SETTINGS, workers=3)) == fingerprint(serial)
    assert len(serial.history) == SETTINGS.generations
    # each generation's statistics cover the three islands, each a run of its own seed
    starts = [Run(rnp3, replace(SETTINGS, seed=island_seed(SETTINGS.seed, i))) for i in range(3)]
    for run in starts:
        run.start()
    assert serial.history[0].evaluations == sum(run.evaluations for run in starts)
    assert serial.history[0].solved_count == sum(run.history[0].solved_count for run in starts)


def test_one_island_is_the_plain_run_and_islands_differ_by_seed(rnp3):
    one = evolve(rnp3, replace(SETTINGS, islands=1))
    assert fingerprint(one) == fingerprint(Run(rnp3, replace(SETTINGS, islands=1)).run())
    assert len({island_seed(7, i) for i in range(100)}) == 100
    assert island_seed(7, 0) == 7


def _ranked(island, worst_first=False):
    """Population indexes, best first (worst first: among equals, the first in the population)."""
    run = island.run
    keys = [key_of(e, len(p)) for e, p in zip(run.evals, run.population)]
    return sorted(range(len(keys)), key=keys.__getitem__, reverse=worst_first)


def test_migration_sends_the_best_to_the_next_island_replacing_its_worst(rnp3):
    a, b = Island(rnp3, SETTINGS, 0), Island(rnp3, SETTINGS, 1)
    migrants = a.start().emigrants
    b.start()
    assert migrants == [a.run.population[i] for i in _ranked(a)[: SETTINGS.migrants]]
    before = list(b.run.population)
    worst = _ranked(b, worst_first=True)[: SETTINGS.migrants]
    b.epoch(1, migrants)  # take them in, breed nothing more (already at generation 1)
    assert [b.run.population[i] for i in worst] == migrants
    assert all(b.run.population[i] == before[i] for i in range(len(before)) if i not in worst)


def test_epochs_follow_the_migration_interval_and_carry_the_migrants(rnp3, monkeypatch):
    calls = []
    original = Island.epoch

    def spy(self, until, immigrants):
        calls.append((self.index, until, len(immigrants)))
        return original(self, until, immigrants)

    monkeypatch.setattr(Island, "epoch", spy)
    evolve(rnp3, replace(SETTINGS, generations=17, migration_interval=4, migrants=3), workers=1)
    assert sorted({until for _, until, _ in calls}) == [5, 9, 13, 17]
    # epoch k takes in what the neighbour had after epoch k-2: nothing in the first epoch
    assert {(until, n) for _, until, n in calls} == {(5, 0), (9, 3), (13, 3), (17, 3)}
    assert len(calls) == 4 * SETTINGS.islands
    # without migrants the islands evolve apart: a different run
    assert fingerprint(evolve(rnp3, replace(SETTINGS, migrants=0))) != fingerprint(evolve(rnp3, SETTINGS))


def test_an_island_takes_in_its_neighbours_best_of_two_epochs_before(rnp3, monkeypatch):
    reports, received = {}, {}
    original_epoch, original_report = Island.epoch, Island._report

    def report(self, stopped):
        r = original_report(self, stopped)
        reports[(self.index, self.run.generation)] = r.emigrants
        return r

    def epoch(self, until, immigrants):
        received[(self.index, until)] = immigrants
        return original_epoch(self, until, immigrants)

    monkeypatch.setattr(Island, "_report", report)
    monkeypatch.setattr(Island, "epoch", epoch)
    evolve(rnp3, replace(SETTINGS, generations=21), workers=1)
    for (i, until), immigrants in received.items():
        if until > 6:  # epoch k >= 2 ends at generation until = 1 + 5k: the neighbour's epoch k-2
            assert immigrants == reports[((i - 1) % 3, until - 10)]


def test_the_cli_runs_islands_in_processes(run_cli, tmp_path):
    out = tmp_path / "run.json"
    code, stdout, _ = run_cli(
        "solve", "robot", "RNP-3", "--workers", "2", "--islands", "2", "--population", "60",
        "--generations", "40", "--seed", "2", "--no-progress", "--json", str(out),
    )  # fmt: skip
    data = json.loads(out.read_text())
    assert code == 0 and data["solved"] and data["settings"]["islands"] == 2
    assert stdout.strip().splitlines()[-1] == f"; cost = {data['plan_length']} (unit cost)"


def test_ray_actors_give_the_process_backends_run(rnp3, local_ray):
    by_ray = evolve(rnp3, SETTINGS, workers=2, backend="ray", source=Source.of("robot", "RNP-3"))
    assert fingerprint(by_ray) == fingerprint(evolve(rnp3, SETTINGS, workers=2))


# -- the coordinator's pipes under Ctrl-C ---------------------------------------------------------
@pytest.fixture
def ctrl_c():
    """SIGINT raising ``KeyboardInterrupt`` here, whatever the suite was started with (a
    background job inherits it ignored), and an alarm that fails a test hung on a pipe."""

    def hung(signum, frame):
        raise TimeoutError("the coordinator hung on a worker's pipe")

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    alarm = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, 60)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, alarm)
        signal.signal(signal.SIGINT, previous)


def _ended_politely(runner: Processes) -> None:
    """Closed: every worker was told to close and did (none had to be terminated)."""
    runner.close()
    assert [process.exitcode for process, _ in runner.workers] == [0] * len(runner.workers)


def test_ctrl_c_in_the_middle_of_a_report_waits_for_the_whole_of_it(rnp3, ctrl_c, monkeypatch):
    """A Ctrl-C between two reads of one report (an island's state, as checkpoints send it):
    the report is read whole, the ``KeyboardInterrupt`` comes after it, and the interrupt gets
    every island's report. (It used to come in the middle: the rest of the report was then read
    as the next message's length, and the coordinator hung on it — a CI run did.)"""
    runner = Processes([Island(rnp3, SETTINGS, i, checkpoint_every=1) for i in range(2)], 2)
    reads: list[int] = []
    real = Connection._recv

    def in_small_reads(handle, n):
        data = os.read(handle, min(n, 4096))
        reads.append(len(data))
        if len(reads) == 2:  # the first read was the length, this one is the report's first part
            os.kill(os.getpid(), signal.SIGINT)
        return data

    try:
        for i in range(2):
            runner.submit(i, Command.START)
        monkeypatch.setattr(Connection, "_recv", lambda self, size, read=None: real(self, size, in_small_reads))
        with pytest.raises(KeyboardInterrupt):
            runner.next()
        assert len(reads) > 3  # the report went on being read after the signal
        reports = runner.interrupt()
        assert sorted(r.index for r in reports) == [0, 1]
        for report in reports:  # each one whole: the island's state in it unpickles
            assert report.state is not None and pickle.loads(report.state[1])["epoch"] == 0
    finally:
        monkeypatch.undo()
        _ended_politely(runner)


def test_ctrl_c_in_the_middle_of_a_command_neither_cuts_nor_loses_it(rnp3, ctrl_c, monkeypatch):
    """A Ctrl-C while a large command (an epoch with many immigrants) is written to a worker's
    pipe: the command reaches the worker whole, and the interrupt gets the island's report.
    (Written from the main thread, it used to be cut where the ``KeyboardInterrupt`` came: the
    worker read the half it got and waited for the rest, the coordinator waited for nothing.)"""
    runner = Processes([Island(rnp3, SETTINGS, i) for i in range(2)], 2)
    writes: list[int] = []
    real = Connection._send

    def in_small_writes(self, buf, write=None):
        view = memoryview(buf)
        for start in range(0, len(view), 4096):
            real(self, view[start : start + 4096])
            writes.append(len(view[start : start + 4096]))
            if len(writes) == 2:  # the length went first, the command's first part now
                os.kill(os.getpid(), signal.SIGINT)

    try:
        for i in range(2):
            runner.submit(i, Command.START)
        best = max((runner.next() for _ in range(2)), key=lambda r: r.index).emigrants[0]
        immigrants = [list(best) for _ in range(1 + 20_000 // len(pickle.dumps(best)))]  # several writes' worth
        monkeypatch.setattr(Connection, "_send", in_small_writes)
        with pytest.raises(KeyboardInterrupt):
            runner.submit(1, Command.EPOCH, 6, immigrants)
            runner.next()  # the signal comes here at the latest
        reports = runner.interrupt()
        # the worker answered the command: its epoch bred whole, or stopped by the interrupt …
        assert [r.index for r in reports] == [1]
        assert reports[0].generation == 6 or reports[0].stopped is Stop.INTERRUPTED
        assert len(writes) > 3  # it went on being written after the signal
        # … and read it whole: the close after it, which it obeyed, came in as a message of its own
    finally:
        monkeypatch.undo()
        _ended_politely(runner)


def test_a_plan_re_checked_while_the_islands_ran_is_kept_when_the_end_has_no_time_left(rnp3, monkeypatch):
    """The coordinator re-checks each better solving program as reports come in (``on_solved``);
    at the end, past the time limit, the re-check of the run's best is cut short at once (the
    deadline is long gone), and the plan re-checked earlier is the solution, not a lost one."""
    import time

    from sinergy.deadline import Deadline
    from sinergy.solving import planner
    from sinergy.solving.planner import Rechecks, solution_of

    told: list[tuple[int, ...]] = []
    settings = replace(SETTINGS, generations=60, stop_at_first=True)
    result = evolve(rnp3, settings, workers=2, on_solved=lambda p: told.append(tuple(p)))
    assert result.solved and told and tuple(result.program) in told
    serial = evolve(rnp3, settings, workers=1, on_solved=lambda p: told.append(()))
    assert fingerprint(serial) == fingerprint(result) and () not in told  # no idle time: not told

    early = Rechecks(rnp3, None)
    early(result.program)
    gone = Deadline.after(-60)  # passed a minute ago
    check = planner.validate_plan
    monkeypatch.setattr(planner, "validate_plan", lambda *a: (time.sleep(1), check(*a))[1])  # a slow re-check
    kept = solution_of(rnp3, result, gone, early)  # its own plan, checked while the run went on
    assert kept.confirmed and kept.plan == early.done[tuple(result.program)][0]
    other = replace(result, program=[*result.program, result.program[-1]])  # not re-checked yet
    assert not solution_of(rnp3, other, gone).confirmed  # cut short, nothing earlier: not a solution
    fallback = solution_of(rnp3, other, gone, early)
    assert fallback.confirmed and fallback.plan == kept.plan and fallback.cost == kept.cost


def _slow_island(index: int, seconds: float):
    """``Island.start`` with island ``index`` spending ``seconds`` before its first generation
    (a portfolio's hill-climbing that spends a minute in its first generation)."""
    import time

    start = Island.start

    def slow_start(self):
        if self.index == index:
            time.sleep(seconds)
        return start(self)

    return slow_start


def test_stop_at_first_with_a_time_limit_ends_at_the_first_confirmed_plan(rnp3, monkeypatch):
    """Two islands on two workers, ``stop_at_first`` and a time limit: island 1 solves RNP-3
    at once while island 0 is still in its first epoch; the confirmed plan ends the run then,
    not after island 0's epoch (nor at the time limit), and island 0 counts with what it had
    reported (nothing)."""
    import time

    from sinergy.deadline import Deadline

    monkeypatch.setattr(Island, "start", _slow_island(0, 60))  # the workers are forked with it
    settings = replace(SETTINGS, islands=2, generations=60, stop_at_first=True, time_limit=120)
    told: list[tuple[int, ...]] = []
    start = time.monotonic()

    def confirm(program):
        told.append(tuple(program))
        return True

    result = evolve(rnp3, settings, workers=2, on_solved=confirm, deadline=Deadline.after(120))
    assert time.monotonic() - start < 30  # not island 0's minute, nor the time limit's two
    assert result.solved and result.stopped is Stop.FIRST_SOLUTION and tuple(result.program) in told
    # a plan not confirmed (its re-check failed or was not made) does not end the run early
    monkeypatch.setattr(Island, "start", _slow_island(0, 3))
    start = time.monotonic()
    waited = evolve(rnp3, settings, workers=2, on_solved=lambda program: False)
    assert time.monotonic() - start >= 3 and waited.solved


def test_stop_at_first_without_a_time_limit_waits_for_the_epoch_the_same_whatever_the_workers(rnp3, monkeypatch):
    """Without a time limit the run stays the clock's no matter: the first solution's epoch is
    read whole, the identical run with one worker or two, a slow island waited for."""
    monkeypatch.setattr(Island, "start", _slow_island(0, 2))
    settings = replace(SETTINGS, islands=2, generations=60, stop_at_first=True)
    two = evolve(rnp3, settings, workers=2, on_solved=lambda program: True)
    one = evolve(rnp3, settings, workers=1)
    assert two.solved and fingerprint(two) == fingerprint(one)

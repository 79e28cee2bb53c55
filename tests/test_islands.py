"""Islands: determinism whatever runs them (in turn, processes, Ray actors), and migration."""

from __future__ import annotations

import json
import shutil
import tempfile
from dataclasses import asdict, replace

import pytest

from sinergy.compile import compile_task
from sinergy.gp.encoding import make_encoding
from sinergy.gp.run import Run
from sinergy.gp.selection import key_of
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.parallel import Island, evolve, island_seed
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


def test_ray_actors_give_the_process_backends_run(rnp3):
    import ray  # in the test dependencies

    folder = tempfile.mkdtemp(prefix="ray-", dir="/tmp")  # short: Ray's socket paths live under it
    try:
        ray.init(
            num_cpus=2,
            include_dashboard=False,
            _temp_dir=folder,
            _node_ip_address="127.0.0.1",
            logging_level="ERROR",
            log_to_driver=False,
        )
        source = Source.of("robot", "RNP-3")
        by_ray = evolve(rnp3, SETTINGS, workers=2, backend="ray", source=source)
    finally:
        ray.shutdown()
        shutil.rmtree(folder, ignore_errors=True)
    assert fingerprint(by_ray) == fingerprint(evolve(rnp3, SETTINGS, workers=2))

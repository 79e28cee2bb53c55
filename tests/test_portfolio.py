"""The islands as a portfolio (``--search portfolio``, ``--search ehc,alt-bfws``): each island its
own search, by its index alone (sinergy.search.registry, sinergy.parallel.island)."""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import pytest

import sinergy
from sinergy.compile import compile_task
from sinergy.gp.encoding import make_encoding
from sinergy.gp.run import Stop
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.parallel import Island, evolve, island_seed
from sinergy.search.registry import PORTFOLIO, check, entries, per_island, resolve
from sinergy.solving.checkpoint import read
from sinergy.solving.load import load
from tests.test_islands import fingerprint

DATA = Path(__file__).parent / "data"

BLOCKS = (str(DATA / "blocks-user.pddl"), str(DATA / "blocks-user-6.pddl"))  # PDDL, six blocks
PY_BLOCKS = (str(DATA / "blocks_user.py"), str(DATA / "blocks-user-6.pddl"))  # the same, a Python black box
SMALL = {"population": 30, "generations": 12, "migration_interval": 3, "migrants": 2, "seed": 5, "local_search": 60}


def _encoding(domain: str, problem: str):
    return load(domain, problem).encoding


@pytest.fixture(scope="module")
def blocks():
    return _encoding(*BLOCKS)


# -- parsing and validation -------------------------------------------------------------------


def test_a_portfolio_is_a_name_the_portfolio_or_a_comma_list_of_searches():
    assert entries("portfolio") == PORTFOLIO == ("ehc-lama", "alt-bfws")
    assert entries("ehc,alt-bfws,bfws") == ("ehc", "alt-bfws", "bfws")
    assert entries(" bfws-r , ehc") == ("bfws-r", "ehc")
    for good in ("auto", "ehc", "portfolio", "ehc,alt-bfws", "bfws,bfws-r,ehc", "ehc,ehc"):
        assert check(good) is None, good
    assert "unknown nope" in (check("ehc,nope") or "")
    assert "unknown auto" in (check("auto,ehc") or "")  # auto is a whole portfolio, not an entry
    assert "unknown portfolio" in (check("ehc,portfolio") or "")
    assert "an empty name" in (check("ehc,") or "")
    assert "portfolio" in (check("nope") or "")
    with pytest.raises(ValueError, match="unknown nope in the portfolio ehc,nope"):
        Settings(search="ehc,nope")


@pytest.mark.parametrize(
    ("flag", "message"),
    [("ehc,nope", "unknown nope in the portfolio"), ("sideways", "search must be one of"), (",", "an empty name")],
)
def test_a_bad_portfolio_on_the_command_line_is_one_line_and_exit_2(run_cli, flag, message):
    code, stdout, stderr = run_cli("solve", *BLOCKS, "--search", flag, "--generations", "1", "--no-progress")
    assert code == 2 and stdout == ""
    assert message in stderr and len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr


# -- the assignment ---------------------------------------------------------------------------


def test_auto_runs_lama_first_on_derived_predicates(blocks):
    """PDDL with axioms: lama (25 of 25 on the axiom domains, where hill-climbing stalls), then
    hill-climbing; PDDL without them: the portfolio; one island runs the first."""
    power = _encoding(str(DATA / "axioms" / "power-domain.pddl"), str(DATA / "axioms" / "power-1.pddl")).task
    assert power.axioms is not None and blocks.task.axioms is None
    assert per_island("auto", power, "auto", 3) == ("lama", "ehc", "lama")
    assert resolve("auto", power, "auto") == "lama"
    assert per_island("auto", blocks.task, "auto", 2) == PORTFOLIO
    assert per_island("portfolio", power, "auto", 2) == PORTFOLIO  # named, not chosen


def test_island_i_runs_the_i_mod_n_th_search(blocks):
    task = blocks.task
    assert per_island("ehc,alt-bfws,bfws", task, "auto", 5) == ("ehc", "alt-bfws", "bfws", "ehc", "alt-bfws")
    assert per_island("portfolio", task, "auto", 3) == ("ehc-lama", "alt-bfws", "ehc-lama")
    assert per_island("bfws", task, "auto", 2) == ("bfws", "bfws")
    assert [resolve("ehc,alt-bfws", task, "auto", i) for i in range(4)] == ["ehc", "alt-bfws", "ehc", "alt-bfws"]
    settings = Settings(**SMALL, islands=3, search="bfws-r,ehc")
    assert [Island(blocks, settings, i).run.search for i in range(3)] == ["bfws-r", "ehc", "bfws-r"]


def test_auto_is_a_portfolio_on_pddl_and_on_a_black_box_and_ehc_on_the_briefcase(blocks):
    assert per_island("auto", blocks.task, "auto", 2) == PORTFOLIO
    assert resolve("auto", blocks.task, "auto") == "ehc-lama"  # one island: the portfolio's first
    python = _encoding(*PY_BLOCKS)
    assert per_island("auto", python.task, "auto", 3) == ("bfws-r", "bfws", "bfws-r")
    assert resolve("auto", python.task, "auto") == "bfws-r"
    domain = load_domain("briefcase")
    briefcase = compile_task(domain, load_instance("BP-3", domain))
    assert per_island("auto", briefcase, "auto", 2) == ("ehc", "ehc")


def test_the_first_island_of_each_search_is_that_searchs_run_alone(blocks):
    """Island 1 of ``ehc,alt-bfws`` starts as alt-bfws alone does, with the run's own seed; the
    islands of one search differ by seed as ever."""
    settings = Settings(**SMALL, islands=4, search="ehc,alt-bfws")
    mixed, alone = Island(blocks, settings, 1), Island(blocks, replace(settings, search="alt-bfws", islands=1), 0)
    a, b = mixed.start(), alone.start()
    assert mixed.run.local is not None and mixed.run.local.width is not None  # a width search runs there
    assert (a.evaluations, a.best, a.emigrants) == (b.evaluations, b.best, b.emigrants)
    assert [Island(blocks, settings, i).run.settings.seed for i in range(4)] == [
        island_seed(5, 0),
        island_seed(5, 0),
        island_seed(5, 1),
        island_seed(5, 1),
    ]
    same = Settings(**SMALL, islands=3, search="ehc")
    assert [Island(blocks, same, i).run.settings.seed for i in range(3)] == [island_seed(5, i) for i in range(3)]
    hill = Island(blocks, settings, 0)
    assert hill.run.search == "ehc" and hill.run.local is not None and hill.run.local.width is None


def test_one_island_with_a_portfolio_runs_its_first_search(blocks):
    one = evolve(blocks, Settings(**SMALL, islands=1, search="alt-bfws,ehc"))
    alone = evolve(blocks, Settings(**SMALL, islands=1, search="alt-bfws"))
    assert fingerprint(one) == fingerprint(alone)


# -- determinism, JSON, checkpoints -----------------------------------------------------------


def test_a_portfolio_gives_the_identical_run_with_any_number_of_workers(blocks):
    settings = Settings(**SMALL, islands=3, search="portfolio")
    serial = evolve(blocks, settings, workers=1)
    assert fingerprint(evolve(blocks, settings, workers=2)) == fingerprint(serial)
    assert fingerprint(evolve(blocks, settings, workers=3)) == fingerprint(serial)
    # and the portfolio is not the all-hill-climbing run
    assert serial.local_search is not None and serial.local_search["width_searches"] > 0
    plain = evolve(blocks, replace(settings, search="ehc"), workers=1)
    assert plain.local_search is not None and plain.local_search["width_searches"] == 0


def test_json_names_each_islands_search(run_cli, tmp_path):
    out = tmp_path / "run.json"
    args = ["solve", *BLOCKS, "--generations", "3", "--population", "30", "--no-progress", "--json", str(out)]
    code, _, _ = run_cli(*args, "--workers", "1", "--islands", "3", "--search", "ehc,alt-bfws")
    data = json.loads(out.read_text())
    assert code == 0 and data["searches"] == ["ehc", "alt-bfws", "ehc"] and data["search"] == "ehc"
    assert data["settings"]["search"] == "ehc,alt-bfws"
    run_cli(*args, "--workers", "1", "--islands", "2")  # auto on PDDL: the portfolio
    data = json.loads(out.read_text())
    assert data["searches"] == list(PORTFOLIO) and data["settings"]["search"] == "auto"
    run_cli(*args, "--workers", "1", "--islands", "1", "--search", "portfolio")
    assert json.loads(out.read_text())["searches"] == ["ehc-lama"]  # one island: the first
    run_cli(*args, "--workers", "1", "--islands", "2", "--local-search", "0")
    data = json.loads(out.read_text())
    assert data["searches"] is None and data["search"] is None


@pytest.mark.parametrize("workers", [1, 2])
def test_a_portfolio_resumes_from_its_checkpoint_to_the_uninterrupted_run(tmp_path, workers):
    settings = {**SMALL, "generations": 16, "islands": 2, "migration_interval": 4, "search": "portfolio"}
    whole = sinergy.solve(*BLOCKS, workers=1, **settings)
    path = tmp_path / "portfolio.ckpt"
    sinergy.solve(*BLOCKS, workers=workers, checkpoint=path, checkpoint_every=4, **{**settings, "generations": 9})
    assert read(str(path)).kind == "islands"
    resumed = sinergy.solve(*BLOCKS, workers=3 - workers, resume=path, **settings)
    assert resumed.plan_text() == whole.plan_text()
    assert resumed.stats.evaluations == whole.stats.evaluations
    assert resumed.stats.generations == whole.stats.generations
    assert resumed.stats.first_solution_generation == whole.stats.first_solution_generation


def test_when_the_clock_ends_the_run_what_every_island_reached_counts(monkeypatch):
    """An island slow per generation (hill-climbing's first may take the whole minute) must not
    hide a plan its neighbour found in later generations: under the time limit the run is read
    where each island got, not at the slowest one's epoch."""
    domain = load_domain("robot")
    rnp3 = make_encoding(compile_task(domain, load_instance("RNP-3", domain)))
    start = Island.start

    def slow(self):
        if self.index == 0:
            time.sleep(3)  # past the run's 2 s: island 0 ends its first generation out of time
        return start(self)

    monkeypatch.setattr(Island, "start", slow)
    settings = Settings(population=40, generations=None, time_limit=2, seed=3, islands=2, migration_interval=2)
    result = evolve(rnp3, settings, workers=2)
    assert result.stopped is Stop.TIME_LIMIT
    # island 0 stopped in epoch 0 (generation 1); island 1 had bred its epoch 1, up to generation 3
    assert result.generations == 3

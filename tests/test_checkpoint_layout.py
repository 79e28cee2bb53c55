"""The state a checkpoint pickles (:meth:`sinergy.gp.state.Snapshot.layout`), and checkpoints of
the layout before it, which still resume.

``tests/data/checkpoints/main-run.ckpt`` and ``main-islands.ckpt`` were written by sinergy's code
before the run's state became one object (a dict of the run's attributes listed by hand, five of
them named with a leading underscore: ``_cache_bytes``, ``_best_suffix``, ``_stalled``,
``_population_best``, ``_shortened``), by::

    sinergy.solve(BP_ADL, BP_4, seed=3, population=30, generations=9,
                  checkpoint="main-run.ckpt", checkpoint_every=4)
    sinergy.solve(BP_ADL, BP_4, seed=3, population=20, generations=9, islands=2,
                  migration_interval=4, checkpoint="main-islands.ckpt", checkpoint_every=4)

Resumed to 20 generations, each ends exactly as the uninterrupted run of this code. (A change of
the settings' fields or of what a seed does makes them another run's: write them again with
the lines above, on the code before the change.)
"""

from __future__ import annotations

import dataclasses
import pickle
import shutil
from pathlib import Path

import pytest

import sinergy
from sinergy.gp.run import Driver, Run
from sinergy.gp.settings import Settings
from sinergy.gp.state import RunState, Snapshot
from sinergy.solving.checkpoint import read
from sinergy.solving.load import load
from tests.conftest import shared_path

OLD = Path(__file__).parent / "data" / "checkpoints"
UNDERSCORED = {"cache_bytes", "best_suffix", "stalled", "population_best", "shortened"}
RUNS = {
    "main-run.ckpt": {"seed": 3, "population": 30},
    "main-islands.ckpt": {"seed": 3, "population": 20, "islands": 2, "migration_interval": 4},
}


def _bp4() -> tuple[str, str]:
    return str(shared_path("paper/domains/bp-adl.pddl")), str(shared_path("paper/bp-adl/bp-4.pddl"))


@pytest.mark.parametrize("name", sorted(RUNS))
def test_a_checkpoint_of_the_layout_before_the_run_state_resumes_to_the_uninterrupted_run(tmp_path, name):
    path = tmp_path / name
    shutil.copy(OLD / name, path)
    saved = read(str(path))
    layouts = (
        [saved.state]
        if saved.kind == "run"
        else [pickle.loads(blob)["run"] for _, blob in saved.state["islands"].values()]
    )
    for layout in layouts:  # the old layout indeed: the underscored names
        assert {f"_{n}" for n in UNDERSCORED} <= set(layout) and not UNDERSCORED & set(layout)
    domain, problem = _bp4()
    settings = RUNS[name]
    whole = sinergy.solve(domain, problem, generations=20, **settings)
    resumed = sinergy.solve(domain, problem, generations=20, resume=path, **settings)
    assert resumed.plan_text() == whole.plan_text()
    assert (resumed.stats.evaluations, resumed.stats.generations) == (whole.stats.evaluations, whole.stats.generations)
    assert resumed.stats.first_solution_generation == whole.stats.first_solution_generation


def test_the_layout_is_the_run_state_s_fields_and_the_memories_of_local_search_and_growth():
    domain, problem = _bp4()
    encoding = load(domain, problem).encoding
    settings = Settings(seed=1, population=20, generations=3)
    marks: list[Snapshot] = []
    Driver(Run(encoding, settings), marking=True, on_mark=marks.append).complete()
    assert [m.generation for m in marks] == [1, 2, 3]
    layout = marks[1].layout()
    fields = {f.name for f in dataclasses.fields(RunState)}
    assert set(layout) == fields | {"widened", "led", "width", "growth", "elapsed"}
    assert len(layout["history"]) == 2 and layout["generation"] == 2  # as the run was then
    # read back through pickle, as a checkpoint does: the same state, field by field
    again = Snapshot.read(pickle.loads(pickle.dumps(layout)))
    assert again.layout() == layout
    # and a run restored from it goes on as the run did
    whole = Run(encoding, settings).run()
    run = Run(encoding, settings)
    run.restore(layout)
    resumed = run.run()
    assert (resumed.program, resumed.evaluations, resumed.generations) == (
        whole.program,
        whole.evaluations,
        whole.generations,
    )


def test_a_layout_of_another_shape_is_refused():
    with pytest.raises(KeyError):
        Snapshot.read({"population": [[1, 2, 3]], "junk": True})

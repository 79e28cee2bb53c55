"""What the command does before its search starts: work done once, not once per island, and
imports only of what the run needs."""

from __future__ import annotations

import copy
import gc
import os
import random
import sys
import weakref

import pytest

from sinergy.errors import InputError
from sinergy.gp import programs
from sinergy.gp.encoding import make_encoding
from sinergy.gp.programs import ProgramTooLarge, random_program, random_program_reference
from sinergy.gp.simulator import Simulator
from sinergy.heuristics.ground import RelaxedTask
from sinergy.solving.load import load
from tests.conftest import run_process, shared_path


@pytest.fixture(scope="module")
def blocks():
    folder = shared_path("ipc/blocks")
    return load(str(folder / "domain.pddl"), str(folder / "probBLOCKS-5-1.pddl")).task


def test_the_islands_simulators_share_one_relaxation_with_the_values_of_a_fresh_one(blocks):
    encoding = make_encoding(blocks)
    one, two = Simulator(encoding, fitness="hff"), Simulator(encoding, fitness="auto")
    assert one.goal.relaxed is two.goal.relaxed  # type: ignore[attr-defined]
    fresh = RelaxedTask(blocks)
    shared = one.goal.relaxed  # type: ignore[attr-defined]
    assert shared.actions == fresh.actions
    rng = random.Random(0)
    goals = [f for _, _, fids in blocks.goal.groups for f in fids]
    assert goals
    for _ in range(30):
        facts = bytearray(blocks.init)
        for f in rng.sample(range(len(facts)), k=5):
            facts[f] ^= 1
        assert shared.h_add(facts, goals, ff=True) == fresh.h_add(facts, goals, ff=True)


def test_a_refused_relaxation_is_refused_again_without_grounding_again(blocks, monkeypatch):
    built = []
    original = RelaxedTask.__init__

    def small(self, task, **options):
        built.append(task)
        original(self, task, max_units=3)

    task = load(str(shared_path("ipc/blocks/domain.pddl")), str(shared_path("ipc/blocks/probBLOCKS-4-0.pddl"))).task
    monkeypatch.setattr(RelaxedTask, "__init__", small)
    for _ in range(2):
        with pytest.raises(InputError, match="passes 3 units"):
            RelaxedTask.shared(task)
    assert built == [task]


def test_solving_a_pddl_problem_imports_no_plotting_cluster_unified_planning_or_lark_module(tmp_path):
    """matplotlib, ray, unified_planning, numpy and tqdm cost a whole-process start-up 0.1-1 s
    each and serve only --draw, --backend ray, the UP engine and the experiments; Lark (and the
    ``pddl`` package's grammar) about 0.2 s, and serve only texts the fast reader is not sure of.
    One worker (the default on one core) needs none of the worker processes' modules either
    (multiprocessing, ctypes, logging, socket, subprocess: 15-20 ms), nor the hierarchy, the
    text maps, tempfile or traceback, which only other kinds of run or an error's path use."""
    folder = shared_path("ipc/blocks")
    code = (
        "import sys, runpy\n"
        "sys.argv = ['sinergy', 'solve', sys.argv[1], sys.argv[2], '--stop-at-first', '--no-progress',\n"
        "            '--workers', '1', '--json', sys.argv[3], '--plan-file', sys.argv[4]]\n"
        "try:\n"
        "    runpy.run_module('sinergy', run_name='__main__')\n"
        "except SystemExit:\n"
        "    pass\n"
        "heavy = ('matplotlib', 'ray', 'unified_planning', 'numpy', 'tqdm', 'PIL', 'lark', 'pddl')\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy))\n"
        "unused = ('multiprocessing', 'ctypes', 'logging', 'socket', 'subprocess', 'tempfile', 'traceback',\n"
        "          'sinergy.solving.hierarchy', 'sinergy.io.maps', 'importlib.resources')\n"
        "print(sorted(m for m in unused if m in sys.modules))\n"
    )
    args = [str(folder / "domain.pddl"), str(folder / "probBLOCKS-4-0.pddl"), str(tmp_path / "run.json")]
    out = run_process([sys.executable, "-c", code, *args, str(tmp_path / "plan")], timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-2:] == ["[]", "[]"]
    steps = [line for line in (tmp_path / "plan").read_text().splitlines() if line.startswith("(")]
    assert len(steps) == 6 and (tmp_path / "run.json").is_file()  # the outputs written, still


def test_a_shared_relaxation_goes_with_its_task():
    folder = shared_path("ipc/blocks")
    task = load(str(folder / "domain.pddl"), str(folder / "probBLOCKS-4-1.pddl")).task
    relaxed = weakref.ref(RelaxedTask.shared(task))
    gone = weakref.ref(task)
    del task
    gc.collect()
    assert gone() is None and relaxed() is None


def _grown(grow, rng, encoding, depth, full, give_up):
    try:
        if grow in (programs._grown_compiled, programs._grown_inline):
            return grow(rng, encoding, depth, full, give_up)
        return grow(rng, encoding, depth, full=full, give_up=give_up)
    except ProgramTooLarge:
        return None


GROWERS = [random_program, programs._grown_inline] + ([programs._grown_compiled] if programs._compiled else [])


@pytest.mark.parametrize(
    "domain, problem, binding",
    [
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl", "paper"),
        ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl", "applicable"),
        ("ipc/assembly/domain.pddl", "ipc/assembly/prob01.pddl", "paper"),
        ("robot", "RNP-3", None),
        ("briefcase", "fig3", None),
    ],
)
@pytest.mark.parametrize("grow", GROWERS, ids=lambda f: f.__name__)
def test_random_programs_are_the_references_draw_for_draw(domain, problem, binding, grow):
    """The first generation's programs, grown inline or in C (sinergy.gp.programs, whichever
    random_program picks), are the recursive reference's from the same seed, and leave the
    generator in the same state: the same run follows (full and grown trees, every depth the run
    uses, the size cap that abandons a tree mid-way)."""
    if domain.endswith(".pddl"):
        domain, problem = str(shared_path(domain)), str(shared_path(problem))
    encoding = load(domain, problem, binding=binding).encoding
    compared = abandoned = 0
    for seed in range(12):
        fast, reference = random.Random(seed), random.Random(seed)
        for depth in (1, 2, 4, 5, 6, 10):
            for full in (False, True):
                for give_up in (None, 2000, 40) if depth < 6 else (2000, 40):
                    one = _grown(grow, fast, encoding, depth, full, give_up)
                    two = _grown(random_program_reference, reference, encoding, depth, full, give_up)
                    assert one == two
                    compared += 1
                    abandoned += one is None
        assert fast.getstate() == reference.getstate()
        assert fast.random() == reference.random()
    assert abandoned and abandoned < compared


@pytest.mark.skipif(programs._compiled is None, reason="sinergy.gp._programs is not built")
def test_the_compiled_programs_draw_past_the_generators_624_words_and_from_any_index():
    """Python's Mersenne Twister refills its 624 words every 624 draws: trees of every size,
    started at every index of the state, still match the reference."""
    encoding = load(str(shared_path("ipc/gripper/domain.pddl")), str(shared_path("ipc/gripper/prob01.pddl"))).encoding
    fast, reference = random.Random(7), random.Random(7)
    for skip in range(0, 700, 37):
        fast.getrandbits(32 * skip + 1)  # moves the index by skip + 1 words
        reference.getrandbits(32 * skip + 1)
        one = _grown(programs._grown_compiled, fast, encoding, 8, skip % 2 == 0, 5000)
        assert one == _grown(random_program_reference, reference, encoding, 8, skip % 2 == 0, 5000)
        assert fast.getstate() == reference.getstate()


def test_random_programs_of_another_generator_are_the_references():
    """A subclass overriding ``random`` draws ``randrange`` from it, not from ``getrandbits``: it
    gets the reference itself (its programs differ from a plain generator's)."""

    class Floats(random.Random):
        def random(self) -> float:
            return super().random()

    encoding = load("briefcase", "fig3").encoding
    programs = [random_program(Floats(seed), encoding, 6, full=False) for seed in range(5)]
    assert programs == [random_program_reference(Floats(seed), encoding, 6, full=False) for seed in range(5)]
    assert programs != [random_program(random.Random(seed), encoding, 6, full=False) for seed in range(5)]


def test_past_two_to_the_32_terminals_a_tree_grows_as_the_reference_does():
    """The C grower draws 32-bit words: an encoding with more terminals (types of many prime
    sizes, whose least common multiple passes 2^32) grows inline, the reference's programs."""
    encoding = load("briefcase", "fig3").encoding
    huge = copy.copy(encoding)
    huge.n_terminals = (1 << 40) + 7
    for seed in range(5):
        fast, reference = random.Random(seed), random.Random(seed)
        for depth, full in ((6, False), (8, True)):
            one = _grown(random_program, fast, huge, depth, full, 5000)
            assert one == _grown(random_program_reference, reference, huge, depth, full, 5000)
        assert fast.getstate() == reference.getstate()


def test_ci_builds_the_compiled_programs():
    """In CI the extension must have been built by `pip install -e .`, so that the comparisons
    above test the C."""
    if os.environ.get("CI") != "true":
        pytest.skip("CI only (outside CI an install without a compiler falls back to Python)")
    assert programs._compiled is not None

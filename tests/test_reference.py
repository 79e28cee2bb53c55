"""The fast simulator against the plain reference simulator (property tests).

The fast path — integer-coded state, compiled operators (PDDL schemas and the Python domains'
own ``compile``), checkpoints resumed by crossover children, the evaluation cache — must give
the plan and fitness the reference gives from scratch, on any program.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sinergy.check.reference import ReferenceSimulator
from sinergy.compile import compile_task
from sinergy.gp.encoding import make_encoding
from sinergy.gp.programs import random_program
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.io.pddl import read_domain

from .conftest import shared_path

CASES = [
    ("briefcase", "BP-4", "paper"),
    ("briefcase", "BP-7", "typed"),
    ("robot", "RNP-3", "prog2"),
    ("robot", "RNP-8", "chain"),
    ("robot", "RNP-2", "binary"),
    ("two-robots", "2RNP-4", "paper"),
    ("two-robots", "2RNP-5", "argument"),
    ("robot", "DRNP-3", "prog2"),  # mobile blocks: the compiled process and bodies against the plain ones
    ("robot", "DRNP-corridor", "chain"),
    ("two-robots", "data/d2rnp.map", "paper"),
    ("two-robots", "data/d2rnp.map", "argument"),
    ("brnp", "BRNP-small", "prog2"),  # hierarchical BRNP: its lowest level, compiled put-in/take-out
    ("brnp-delivery", "BRNP-medium", "paper"),  # and its delivery level (costs), abstracted from the start
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl", None),
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f2-0.pddl", None),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-4.pddl", None),
    ("data/gripper_user.py", "data/gripper-user-4.pddl", None),  # a user's unary Python domain, no hooks
]

_ENCODINGS: dict[tuple[tuple[str, str, str | None], str], object] = {}


def encoding_of(case, binding="applicable"):
    key = (case, binding)
    if key not in _ENCODINGS:
        domain_name, problem, enc = case
        if domain_name == "brnp-delivery":
            from sinergy.domains import brnp

            base = compile_task(brnp.domain, load_instance(problem, brnp.domain))
            top = brnp.delivery_problem(base.world(), base.problem)
            _ENCODINGS[key] = make_encoding(compile_task(brnp.delivery, top, infer_types=False), enc, binding=binding)
            return _ENCODINGS[key]
        if domain_name.endswith(".pddl"):
            domain = read_domain(shared_path(domain_name))
            problem = str(shared_path(problem))
        else:
            here = Path(__file__).parent
            domain = load_domain(str(here / domain_name) if domain_name.startswith("data/") else domain_name)
            if problem.startswith("data/"):  # a problem of the tests' own
                problem = str(here / problem)
        _ENCODINGS[key] = make_encoding(compile_task(domain, load_instance(problem, domain)), enc, binding=binding)
    return _ENCODINGS[key]


def _ids(case):
    return f"{case[0].split('/')[-2] if '/' in case[0] else case[0]}-{case[1].split('/')[-1]}-{case[2]}"


# applicable binding on the cases whose refused calls the reference can enumerate quickly (it
# tries every instantiation of a refused call, in order, on its slow world)
APPLICABLE = [c for c in CASES if c[1] in ("BP-4", "2RNP-4", "BRNP-small", "BRNP-medium") or c[2] is None]
CONFIGS = [(c, "paper") for c in CASES] + [(c, "applicable") for c in APPLICABLE]


def _config_ids(config):
    return f"{_ids(config[0])}-{config[1]}"


@pytest.mark.parametrize("config", CONFIGS, ids=_config_ids)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), depth=st.integers(1, 9), full=st.booleans())
def test_fast_and_reference_simulation_agree_on_random_programs(config, seed, depth, full):
    """Both bindings: under applicable binding the fast path's successor generators (PDDL) and
    probes (Python) against the reference's plain enumeration of every instantiation."""
    case, binding = config
    enc = encoding_of(case, binding)
    program = random_program(random.Random(seed), enc, depth, full=full)
    fast, ref = Simulator(enc), ReferenceSimulator(enc)
    evaluation, plan, _ = ref.run(program)
    assert fast.evaluate(program) == evaluation
    assert fast.plan(program) == plan


# (the corridor's programs stay too short for checkpoints to be resumed)
@pytest.mark.parametrize(
    "config",
    [c for c in CONFIGS if "RNP-8" not in c[0][1] and "2RNP-5" not in c[0][1] and "corridor" not in c[0][1]],
    ids=_config_ids,
)
def test_evolved_populations_agree_with_the_reference_from_scratch(config):
    """Crossover children resumed from their parents' checkpoints and cache hits give what
    the reference computes for each program from the initial state."""
    case, binding = config
    enc = encoding_of(case, binding)
    ref = ReferenceSimulator(enc)
    seen = []
    # the reference measures the goals' own fitness; local search (on by default) writes
    # programs back into the population, which are checked like the others; with growth (on by
    # default) a program starts after the committed steps, so the reference runs those first
    run = Run(enc, Settings(population=30, generations=6, seed=5, max_size=400, fitness="goals"))
    original = run.evaluate

    def spy(program, parent=None, shared=0):
        ev, cps = original(program, parent, shared)
        whole = run.growth.full(program) if run.growth is not None else list(program)
        seen.append((whole, ev, parent is not None and shared > 0))
        return ev, cps

    run.evaluate = spy  # type: ignore[method-assign]
    run.run()
    assert any(resumed for *_, resumed in seen), "no child resumed from its parent"
    for program, ev, _ in seen:
        assert ref.evaluate(program) == ev

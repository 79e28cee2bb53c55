"""Fuzzing the command line with mutated real inputs (:mod:`tests.fuzzing`): every case loads
and solves, or exits 2 with one line; no traceback, no hang. A small budget here; the long
run is ``benchmarks/fuzz.py``."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzzing import KINDS, cases, run_case


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(data=st.data())
def test_mutated_inputs_solve_or_exit_2_with_one_line(kind, data, tmp_path_factory):
    case = data.draw(cases(kind))
    outcome = run_case(case, tmp_path_factory.mktemp("case"))
    assert outcome.failure is None, f"{case.args}\n{outcome.failure}"

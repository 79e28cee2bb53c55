"""Sections 4–5: functions, terminals and convert_to (Table 2); program runs (Table 3)."""

from __future__ import annotations

import json

import pytest

from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.io.instances import load_instance


def test_table2_convert_to_mapping_exactly(fig3):
    assert fig3.n_terminals == 6
    table = {
        v + 1: tuple(fig3.task.names[fig3.convert_to(v, t)] for t in ("location", "obj", "briefcase")) for v in range(6)
    }
    assert table == {
        1: ("l1", "o1", "b1"),
        2: ("l2", "o2", "b1"),
        3: ("l3", "o1", "b1"),
        4: ("l1", "o2", "b1"),
        5: ("l2", "o1", "b1"),
        6: ("l3", "o2", "b1"),
    }


def test_functions_and_terminals_of_briefcase(fig3):
    names = sorted(fig3.operators[c].name for c in fig3.functions)
    assert names == ["move-briefcase", "put-in", "take-out"]
    assert fig3.op_terminals == []  # no 0-ary operator in the briefcase domain
    real = fig3.operators[: fig3.n_real_ops]
    assert {op.name: op.arity for op in real} == {"move-briefcase": 2, "put-in": 2, "take-out": 1}
    # prog2 is there to sequence what local search writes back, but random programs do not grow it
    assert fig3.operators[fig3.sequence].name == "prog2" and fig3.sequence not in fig3.functions


TABLE3 = {
    "P1": (
        "(take-out (put-in t1 t2))",
        ["(put-in t1 t2)", "(take-out t1)"],
        [("(put-in o1 b1)", True), ("(take-out o1)", True)],
        1,
    ),
    "P2": (
        "(move-briefcase (take-out t2) t2)",
        ["(take-out t2)", "(move-briefcase t2 t2)"],
        [("(take-out o2)", False), ("(move-briefcase b1 l2)", True)],
        1,
    ),
    "C1": (
        "(take-out (take-out t2))",
        ["(take-out t2)", "(take-out t2)"],
        [("(take-out o2)", False), ("(take-out o2)", False)],
        1,
    ),
    "C2": (
        "(move-briefcase (put-in t1 t2) t2)",
        ["(put-in t1 t2)", "(move-briefcase t1 t2)"],
        [("(put-in o1 b1)", True), ("(move-briefcase b1 l2)", True)],
        0,
    ),
}


@pytest.mark.parametrize("row", sorted(TABLE3))
def test_table3_rows_exactly(run_cli, row):
    program, calls, steps, fitness = TABLE3[row]
    code, out, _ = run_cli("program", "briefcase", "fig3", program, "--json")
    assert code == 0
    result = json.loads(out)
    assert result["calls"] == calls
    assert [(s["action"], s["applied"]) for s in result["steps"]] == steps
    assert result["plan"] == [a for a, applied in steps if applied]
    assert result["fitness"] == fitness


def test_table3_paper_notation_with_parenthesised_terminals(fig3):
    assert fig3.parse_program("(move-briefcase (put-in (t1) (t2)) (t2))") == fig3.parse_program(
        "(move-briefcase (put-in t1 t2) t2)"
    )
    assert fig3.program_text(fig3.parse_program("(take-out (put-in (t1) (t2)))")) == "(take-out (put-in t1 t2))"


def test_program_text_output_lists_calls_and_steps(run_cli):
    code, out, _ = run_cli("program", "briefcase", "fig3", "(move-briefcase (take-out t2) t2)")
    assert code == 0
    assert "1: (take-out t2)" in out and "2: (move-briefcase t2 t2)" in out
    assert "(take-out o2)  skipped" in out and "(move-briefcase b1 l2)  applied" in out
    assert "fitness: 1" in out


@pytest.mark.parametrize(
    "program, message",
    [
        ("(put-in t1)", "put-in takes 2 argument(s), got 1"),
        ("(fly t1 t2)", "unknown operator fly"),
        ("(take-out t7)", "terminal t7 is out of range t1..t6"),
        ("(take-out t1", "missing ')'"),
        ("(take-out t1) t2", "unexpected text"),
    ],
)
def test_bad_programs_exit_2_with_one_line(run_cli, program, message):
    code, out, err = run_cli("program", "briefcase", "fig3", program)
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_terminal_count_is_lcm_and_never_materialised(briefcase):
    from tests.conftest import shared_path

    # BP-6: 10 objects, 10 locations, 5 briefcases -> lcm 10
    enc = Encoding(compile_task(briefcase, load_instance(str(shared_path("paper/bp-adl/bp-6.pddl")), briefcase)))
    assert enc.n_terminals == 10
    # every object of a concept gets the same number of terminals
    for t in ("obj", "location", "briefcase"):
        counts: dict[int, int] = {}
        for v in range(enc.n_terminals):
            o = enc.convert_to(v, t)
            counts[o] = counts.get(o, 0) + 1
        assert len(set(counts.values())) == 1


def test_huge_lcm_is_just_a_number(briefcase, tmp_path):
    # 7 locations, 11 objects, 13 briefcases: lcm = 1001 -- and with more primes it grows fast;
    # the encoding only stores the number.
    objs = " ".join(f"o{i}" for i in range(11))
    locs = " ".join(f"l{i}" for i in range(7))
    bcs = " ".join(f"b{i}" for i in range(13))
    init = " ".join(f"(at o{i} l{i % 7})" for i in range(11)) + " " + " ".join(f"(at b{i} l0)" for i in range(13))
    text = f"""(define (problem big) (:domain briefcase)
      (:objects {objs} - obj {locs} - location {bcs} - briefcase)
      (:init {init}) (:goal (and (at o1 l2))))"""
    p = tmp_path / "big.pddl"
    p.write_text(text)
    enc = Encoding(compile_task(briefcase, load_instance(str(p), briefcase)))
    assert enc.n_terminals == 1001
    assert enc.task.names[enc.convert_to(1000, "obj")] == f"o{1000 % 11}"

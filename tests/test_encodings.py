"""The named encodings: typed values, turn-bound robots, chain and binary composition, and
that the fast simulator (with and without resuming from checkpoints) agrees with the trace."""

from __future__ import annotations

import random

import pytest

from sinergy.compile import compile_task
from sinergy.domains.grid import grid_problem
from sinergy.errors import InputError
from sinergy.gp.encoding import Encoding, make_encoding
from sinergy.gp.programs import random_program
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.io.maps import parse_map


def grid_encoding(domain_name: str, map_text: str, encoding: str | None = None, binding: str = "paper") -> Encoding:
    """The paper's binding unless asked: these tests check the encodings' own semantics."""
    domain = load_domain(domain_name)
    task = compile_task(domain, grid_problem(parse_map(map_text, name="t"), domain_name))
    return make_encoding(task, encoding, binding=binding)


def steps(enc: Encoding, program: str) -> list[tuple[str, bool]]:
    trace = Simulator(enc).trace(enc.parse_program(program))
    return [(enc.action_text(s.code, s.objects), s.applied) for s in trace.steps]


# -- two robots, the paper's encoding: the robot is bound by turn ----------------------
TWO = "....\n..SG\nR..H\n"  # R at (0,0) -> G (3,1); S at (2,1) -> H (3,0)


def test_paper_encoding_alternates_robots_by_call_even_when_a_call_is_refused():
    enc = grid_encoding("two-robots", TWO)
    assert enc.arity[enc.code_of["move-north"]] == 0  # the robot is not a GP argument
    program = "(prog2 (prog2 (move-south) (move-east)) (prog2 (move-north) (move-east)))"
    assert steps(enc, program) == [
        ("(move-south r)", False),  # call 0: robot 1, refused at the south edge: it waits
        ("(move-east s)", True),  # call 1: robot 2
        ("(move-north r)", True),  # call 2: robot 1 again
        ("(move-east s)", False),  # call 3: robot 2, at the east edge
    ]


def test_argument_encoding_takes_the_robot_from_the_terminal():
    enc = grid_encoding("two-robots", TWO, "argument")
    assert enc.n_terminals == 2 and enc.arity[enc.code_of["move-north"]] == 1
    assert steps(enc, "(prog2 (move-east t2) (move-east (move-east t1)))") == [
        ("(move-east s)", True),
        ("(move-east r)", True),
        ("(move-east r)", True),
    ]


def test_robots_block_each_other_and_never_push_each_other():
    enc = grid_encoding("two-robots", "RS.\nGH.\n", "argument")
    assert steps(enc, "(push-east t1)") == [("(push-east r)", False)]  # S is no block
    assert steps(enc, "(move-east t1)") == [("(move-east r)", False)]
    applicable = grid_encoding("two-robots", "RS.\nGH.\n", "argument", binding="applicable")
    assert steps(applicable, "(move-east t1)") == [("(move-east s)", True)]  # r is blocked: s, the other robot, moves
    assert steps(enc, "(move-west t2)") == [("(move-west s)", False)]
    enc = grid_encoding("two-robots", "R#S\nG.H\n", "argument")
    assert steps(enc, "(push-east t1)") == [("(push-east r)", False)]  # the robot behind the block


def test_two_robot_fitness_is_the_sum_of_both_distances():
    enc = grid_encoding("two-robots", TWO, "argument")
    sim = Simulator(enc)
    assert sim.evaluate(enc.parse_program("(move-east t1)")).fitness == 3 + 1 + 1  # R: 2+1, S: 1+1
    done = "(prog2 (move-south (move-east t2)) (move-east (move-east (move-east (move-north t1)))))"
    assert sim.evaluate(enc.parse_program(done)).solved


def test_the_robot_domain_refuses_a_two_robot_map(tmp_path, run_cli):
    path = tmp_path / "two.map"
    path.write_text(TWO)
    code, _, err = run_cli("solve", "robot", str(path), "--generations", "2")
    assert code == 2 and str(path) in err and "two-robots" in err


# -- one robot: chain and binary composition -------------------------------------------
def test_chain_and_binary_compositions():
    chain = grid_encoding("robot", "R..G\n", "chain")
    assert chain.arity[chain.code_of["move-east"]] == 1 and chain.n_terminals == 1
    assert steps(chain, "(move-east (move-east t1))") == [("(move-east)", True)] * 2
    binary = grid_encoding("robot", "R..G\n", "binary")
    codes = [c for c, op in enumerate(binary.operators) if op.name == "move-east"]
    assert sorted(binary.arity[c] for c in codes) == [0, 2]
    assert steps(binary, "(move-east (move-east) (move-west))") == [
        ("(move-east)", True),
        ("(move-west)", True),
        ("(move-east)", True),
    ]
    assert binary.program_text(binary.parse_program("(move-east (move-east) (move-west))")) == (
        "(move-east (move-east) (move-west))"
    )


def test_unknown_encoding_names_the_known_ones():
    with pytest.raises(InputError, match="encodings: prog2, chain, binary"):
        grid_encoding("robot", "R.G\n", "typed")


# -- briefcase: typed values ----------------------------------------------------------
def test_typed_values_move_the_briefcase_just_loaded():
    domain = load_domain("briefcase")
    task = compile_task(domain, load_instance("demo", domain))
    paper, typed = make_encoding(task, "paper"), make_encoding(task, "typed")
    program = "(move-briefcase (put-in t3 t2) t5)"
    names = task.names
    put_in = Simulator(paper).trace(paper.parse_program(program)).steps[0]
    loaded = names[put_in.objects[1]]
    moved_paper = Simulator(paper).trace(paper.parse_program(program)).steps[1].objects[0]
    moved_typed = Simulator(typed).trace(typed.parse_program(program)).steps[1].objects[0]
    assert names[moved_typed] == loaded
    assert names[moved_paper] == names[paper.convert_to(2, "briefcase")]  # t3 as a briefcase
    assert names[moved_paper] != loaded  # the coupling the typed encoding removes


# -- the fast path agrees with the trace, from scratch and resumed ----------------------
def _encodings() -> list[tuple[str, Encoding]]:
    out = []
    for name in ("prog2", "chain", "binary"):
        out.append((f"robot/{name}", grid_encoding("robot", "R.#..\n.#.#.\n...#G\n", name)))
    for name in ("paper", "argument"):
        out.append((f"two-robots/{name}", grid_encoding("two-robots", "R.#.H\n.#.#.\nS..#G\n", name)))
    domain = load_domain("briefcase")
    task = compile_task(domain, load_instance("demo", domain))
    for name in ("paper", "typed"):
        out.append((f"briefcase/{name}", make_encoding(task, name)))
    return out


@pytest.mark.parametrize("label, enc", _encodings(), ids=lambda v: v if isinstance(v, str) else "")
def test_fast_resumed_and_traced_evaluations_agree_on_random_programs(label, enc):
    sim = Simulator(enc)
    sim.checkpoint_every = 7  # many checkpoints in small programs
    rng = random.Random(label)
    for _ in range(60):
        program = random_program(rng, enc, rng.randrange(3, 9), full=rng.random() < 0.5)
        checkpoints: list = []
        full = sim.evaluate(program, checkpoints=checkpoints)
        assert full == sim.trace(program).evaluation
        assert full.length == len(sim.plan(program))
        for cp in checkpoints:
            assert sim.evaluate(program, resume=cp) == full

"""Text maps: the shared benchmark maps read and agree with meta.json; every bad map is one clear line."""

from __future__ import annotations

import dataclasses
import json

import pytest

from sinergy.errors import InputError
from sinergy.io.maps import GridMap, format_map, parse_map, read_map
from tests.conftest import shared_path

MAP_NAMES = (
    [f"rnp-{i}" for i in range(1, 9)]
    + [f"2rnp-{i}" for i in range(1, 6)]
    + [f"rnp-{kind}{n}" for kind in "ep" for n in (10, 20, 30, 50, 75, 100, 150, 200)]
)


@pytest.fixture(scope="module")
def meta():
    return json.loads(shared_path("paper/meta.json").read_text())


def meta_key(name: str) -> str:
    return ("2rnp/" if name.startswith("2rnp") else "rnp/") + name


def test_every_shared_map_is_listed():
    assert {p.stem for p in shared_path("paper/maps").glob("*.map")} == set(MAP_NAMES)


@pytest.mark.parametrize("name", MAP_NAMES)
def test_shared_map_agrees_with_meta(name, meta):
    m = read_map(shared_path(f"paper/maps/{name}.map"))
    entry = meta[meta_key(name)]
    # meta.json: "start"/"goal" for one robot, "starts"/"goals" for two; [x, y] with y from the south.
    starts = [tuple(c) for c in entry["starts"]] if "starts" in entry else [tuple(entry["start"])]
    goals = [tuple(c) for c in entry["goals"]] if "goals" in entry else [tuple(entry["goal"])]
    assert m.name == name
    assert m.source == str(shared_path(f"paper/maps/{name}.map"))
    assert (m.width, m.height) == (entry["grid"], entry["grid"])
    assert list(m.starts) == starts
    assert list(m.goals) == goals
    assert m.blocks == frozenset(tuple(b) for b in entry["blocks"])
    assert m.robots == (2 if name.startswith("2rnp") else 1)
    assert m.manhattan() == entry["manhattan"]


@pytest.mark.parametrize("name", ["rnp-3", "rnp-8", "2rnp-3", "2rnp-5"])
def test_shared_map_round_trips(name):
    m = read_map(shared_path(f"paper/maps/{name}.map"))
    assert parse_map(format_map(m), name=m.name) == dataclasses.replace(m, source=None)


def test_rnp8_corners_and_orientation():
    m = read_map(shared_path("paper/maps/rnp-8.map"))
    assert m.starts == ((0, 0),) and m.goals == ((99, 99),)
    assert (1, 0) in m.blocks and (0, 1) in m.blocks  # walled in at the start (bottom-left)


def test_coordinates_north_is_the_first_line():
    m = parse_map("G.#\n...\nR..\n")
    assert (m.width, m.height) == (3, 3)
    assert m.starts == ((0, 0),) and m.goals == ((0, 2),) and m.blocks == {(2, 2)}
    assert m.in_bounds(2, 2) and not m.in_bounds(3, 0) and not m.in_bounds(0, -1)
    assert m.manhattan() == 2


def test_comments_blank_lines_and_destination_lines():
    text = "; two robots\n\nS..\n; inside\n...\nR..\n\n; destinations\nG 0 2\nH 0 0\n"
    m = parse_map(text, file="x/two.map")
    assert m.name == "two" and m.source == "x/two.map"
    assert m.starts == ((0, 0), (0, 2)) and m.goals == ((0, 2), (0, 0)) and m.robots == 2
    assert parse_map(format_map(m), name="two") == dataclasses.replace(m, source=None)
    assert format_map(m).splitlines()[-2:] == ["G 0 2", "H 0 0"]


def test_destination_line_for_a_free_cell_and_on_own_start():
    assert parse_map("R..\nG 2 0\n").goals == ((2, 0),)
    m = parse_map("R..\nG 0 0\n")
    assert m.starts == m.goals == ((0, 0),)
    assert parse_map(format_map(m), name=m.name) == m
    assert parse_map("R..\r\n.G.\r\n").goals == ((1, 0),)  # CRLF


def test_round_trip_of_a_built_map():
    m = GridMap("built", 4, 3, frozenset({(1, 1), (3, 0)}), ((0, 0), (3, 2)), ((3, 2), (2, 0)))
    text = format_map(m)
    assert text.splitlines() == ["; built: 4x3, 2 blocks, 2 robots", "...S", ".#..", "R.H#", "G 3 2"]
    assert parse_map(text, name="built") == m


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", 1, "empty map"),
        ("; only a comment\n\n", 1, "empty map"),
        ("R..\n..\n..G\n", 2, "width 2"),
        ("R.x\n..G\n", 1, "'x' in column 3"),
        ("...\n..G\n", 1, "no robot start 'R'"),
        ("R..\n...\n", 1, "no destination 'G'"),
        ("R.R\n..G\n", 1, "duplicate 'R' in column 3"),
        ("R.G\n.G.\n", 2, "duplicate 'G'"),
        ("R.S\nG.H\n.S.\n", 3, "duplicate 'S'"),
        ("R.S\nH.G\nH..\n", 3, "duplicate 'H'"),
        ("R.G\n...\nG 1 1\n", 3, "duplicate destination 'G'"),
        ("R..\n...\nG 1 1\nG 2 1\n", 4, "duplicate destination 'G'"),
        ("R.S\n..G\n", 1, "'S' has no destination 'H'"),
        ("R.H\n..G\n", 1, "'H' without a robot 'S'"),
        ("R..\n...\nG 1\n", 3, "malformed destination line"),
        ("R..\n...\nG one 2\n", 3, "malformed destination line"),
        ("R..\n...\nX 1 1\n", 3, "malformed destination line"),
        ("R..\n...\nG 3 0\n", 3, "outside the 3x2 grid"),
        ("R..\n...\nG 0 -1\n", 3, "outside the 3x2 grid"),
        ("R.#\n...\nG 2 1\n", 3, "on a block"),
        ("R..\nG 1 1\n...\n", 3, "grid row after the destination lines"),
        ("S.R\n...\nG 0 1\nH 0 1\n", 4, "share the cell"),
        (" R.\n..G\n", 1, "' ' in column 1"),
    ],
)
def test_bad_maps_give_file_and_line(text, line, words):
    with pytest.raises(InputError) as caught:
        parse_map(text, file="bad.map")
    error = caught.value
    assert error.line == line
    assert str(error).startswith(f"bad.map:{line}:")
    assert words in error.message


def test_unknown_character_carries_the_column():
    with pytest.raises(InputError) as caught:
        parse_map("R..\n.?G\n", file="f.map")
    assert str(caught.value).startswith("f.map:2:2: unknown character '?' in column 2")


def test_unreadable_file(tmp_path):
    missing = tmp_path / "missing.map"
    with pytest.raises(InputError) as caught:
        read_map(missing)
    assert caught.value.file == str(missing) and caught.value.line is None
    assert str(caught.value).startswith(f"{missing}: cannot read the map")
    binary = tmp_path / "binary.map"
    binary.write_bytes(b"\xff\xfe\x00R")
    with pytest.raises(InputError):
        read_map(binary)


def test_read_map_errors_name_the_file(tmp_path):
    path = tmp_path / "ragged.map"
    path.write_text("; x\nR..\n.G\n")
    with pytest.raises(InputError) as caught:
        read_map(path)
    assert str(caught.value).startswith(f"{path}:3: row of width 2")


def test_gridmap_checks_its_invariants():
    with pytest.raises(ValueError):
        GridMap("m", 2, 2, frozenset({(0, 0)}), ((0, 0),), ((1, 1),))  # start on a block
    with pytest.raises(ValueError):
        GridMap("m", 2, 2, frozenset(), ((0, 0),), ((2, 1),))  # goal off the grid
    with pytest.raises(ValueError):
        GridMap("m", 2, 2, frozenset(), ((0, 0),), ())  # no goal

"""Plan pictures: a PNG for one and two robots, and for a 100x100 grid."""

from __future__ import annotations

import pytest

from sinergy.app.draw import draw_plan
from sinergy.check.gridsearch import replay, search
from sinergy.io.maps import parse_map, read_map
from tests.conftest import shared_path

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", ["rnp-3", "2rnp-3", "rnp-8"])
def test_draws_an_optimal_plan(name, tmp_path):
    m = read_map(shared_path(f"paper/maps/{name}.map"))
    paths, blocks_after = replay(m, search(m).steps)
    assert blocks_after != m.blocks  # the plan pushes: the picture shows moved blocks
    out = tmp_path / f"{name}.png"
    draw_plan(m, paths, blocks_after, out, title=f"{name}: optimal plan")
    data = out.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000


def test_draws_a_plan_that_stops_short(tmp_path):
    m = parse_map("..G\n...\nR..\n")
    out = tmp_path / "short.png"
    draw_plan(m, [[(0, 0), (1, 0)]], m.blocks, str(out))
    assert out.read_bytes().startswith(PNG_MAGIC)


def test_checks_its_arguments(tmp_path):
    m = parse_map("R.G\n")
    with pytest.raises(ValueError, match="paths"):
        draw_plan(m, [], [], tmp_path / "x.png")
    with pytest.raises(ValueError, match="outside"):
        draw_plan(m, [[(0, 0), (0, 1)]], [], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()

"""BRNP problem files (the hierarchical briefcase-on-a-grid domain, :mod:`sinergy.domains.brnp`).

A ``.brnp`` file is a text map (``.`` free, ``#`` block, ``R`` the robot), then one line per
object, ``NAME at X Y to X Y`` (its cell and its destination, coordinates as in
:mod:`sinergy.io.maps`); ``;`` starts a comment line.

>>> m = parse_brnp("R..\\n.#.\\no1 at 2 0 to 0 0")
>>> m.objects, sorted(m.grid.blocks)
((('o1', (2, 0), (0, 0)),), [(1, 0)])
>>> parse_brnp(format_brnp(m)) == m
True
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from .maps import GridMap, cell_text, check_size, coordinate, read_text

__all__ = ["BriefcaseMap", "format_brnp", "parse_brnp", "read_brnp"]

Cell = tuple[int, int]


@dataclass(frozen=True, slots=True)
class BriefcaseMap:
    """A BRNP instance: the grid (its goal is unused: the robot has none) and the objects, each
    ``(name, cell, destination)``."""

    grid: GridMap
    objects: tuple[tuple[str, Cell, Cell], ...]


_OBJECT = re.compile(r"^([a-z][a-z0-9_-]*)\s+at\s+([0-9]+)\s+([0-9]+)\s+to\s+([0-9]+)\s+([0-9]+)$")


def parse_brnp(text: str, *, file: str | None = None, name: str | None = None) -> BriefcaseMap:
    """Read a ``.brnp`` text (see the module docstring); errors name the file and line."""
    if name is None:
        name = Path(file).stem if file is not None else "brnp"
    rows: list[tuple[int, str]] = []
    objects: list[tuple[str, Cell, Cell, int]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if " " not in line and "\t" not in line:
            if objects:
                raise InputError("grid row after the object lines", file=file, line=number)
            bad = next((i for i, ch in enumerate(line) if ch not in ".#R"), None)
            if bad is not None:
                raise InputError(
                    f"unknown character {line[bad]!r} in column {bad + 1} (expected . # R)",
                    file=file,
                    line=number,
                    column=bad + 1,
                )
            if rows and len(line) != len(rows[0][1]):
                raise InputError(
                    f"row of width {len(line)}, but the first row (line {rows[0][0]}) has width {len(rows[0][1])}",
                    file=file,
                    line=number,
                )
            rows.append((number, line))
            continue
        match = _OBJECT.match(line)
        if match is None:
            raise InputError(
                f"malformed object line {line[:40]!r} (expected 'NAME at X Y to X Y')", file=file, line=number
            )
        obj, x, y, dx, dy = match.group(1), *map(coordinate, match.groups()[1:])
        if any(obj == o[0] for o in objects):
            raise InputError(f"object {obj} is given twice", file=file, line=number)
        objects.append((obj, (x, y), (dx, dy), number))
    if not rows:
        raise InputError("empty BRNP file: no grid rows", file=file, line=1)
    width, height = len(rows[0][1]), len(rows)
    check_size(width, height, file, rows[0][0])
    blocks = frozenset((x, height - 1 - r) for r, (_, row) in enumerate(rows) for x, ch in enumerate(row) if ch == "#")
    starts = [(x, height - 1 - r, n) for r, (n, row) in enumerate(rows) for x, ch in enumerate(row) if ch == "R"]
    if len(starts) != 1:
        at = starts[1][2] if starts else rows[0][0]
        raise InputError(f"a BRNP map has one robot 'R', this one has {len(starts)}", file=file, line=at)
    robot = (starts[0][0], starts[0][1])
    if not objects:
        raise InputError("no object lines ('NAME at X Y to X Y')", file=file, line=rows[-1][0])
    for obj, cell, dest, number in objects:
        for what, (x, y) in (("cell", cell), ("destination", dest)):
            if not (0 <= x < width and 0 <= y < height):
                raise InputError(
                    f"object {obj}: {what} {cell_text(x, y)} outside the {width}x{height} grid", file=file, line=number
                )
            if (x, y) in blocks:
                raise InputError(f"object {obj}: {what} ({x}, {y}) is on a block", file=file, line=number)
    grid_map = GridMap(name, width, height, blocks, (robot,), (robot,), source=file)
    return BriefcaseMap(grid_map, tuple((o, c, d) for o, c, d, _ in objects))


def read_brnp(path: str | Path) -> BriefcaseMap:
    return parse_brnp(read_text(path, "BRNP file"), file=str(path))


def format_brnp(m: BriefcaseMap, comment: str | None = None) -> str:
    """The text of a BRNP instance (``parse_brnp(format_brnp(m))`` gives ``m`` back)."""
    g = m.grid
    rows = [["."] * g.width for _ in range(g.height)]
    for x, y in g.blocks:
        rows[g.height - 1 - y][x] = "#"
    rx, ry = g.starts[0]
    rows[g.height - 1 - ry][rx] = "R"
    head = comment or f"{g.name}: {g.width}x{g.height}, {len(g.blocks)} blocks, {len(m.objects)} objects"
    lines = [f"; {head}", *("".join(r) for r in rows)]
    lines += [f"{o} at {c[0]} {c[1]} to {d[0]} {d[1]}" for o, c, d in m.objects]
    return "\n".join(lines) + "\n"

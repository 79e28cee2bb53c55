"""Text maps of the robot-navigation domains (the paper's RNP and 2RNP).

A map is an m×n grid of cells with blocks and one or two robots, each with a start and a
destination. Coordinates are ``(x, y)``: ``x`` the column counted from 0 at the west edge, ``y`` the
row counted from 0 at the south edge, so the bottom-left cell is ``(0, 0)``; north is ``y + 1``, east
``x + 1``.

The text format, one line per row, the first line being the north edge:

* ``.`` a free cell, ``#`` a block, ``R`` robot 1's start and ``G`` its destination, ``S`` robot 2's
  start and ``H`` its destination (R goes to G, S to H);
* a destination that shares its cell with a start (its own robot's or the other one's) is given
  below the grid as a line ``G x y`` (or ``H x y``); such a line may be used for any destination;
* lines whose first non-blank character is ``;`` are comments (anywhere in the file); blank lines
  are ignored (one may separate the grid from the destination lines); trailing whitespace is
  ignored.

A grid row is a line without inner whitespace; a line with inner whitespace is a destination
line. Every problem is an :class:`~sinergy.errors.InputError` naming the 1-based line.

>>> m = parse_map('''
... ; a comment
... .#G
... R..
... ''')
>>> m.width, m.height, sorted(m.blocks), m.starts, m.goals
(3, 2, [(1, 1)], ((0, 0),), ((2, 1),))
>>> print(format_map(m), end="")
; map: 3x2, 1 block, 1 robot
.#G
R..
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

__all__ = ["GridMap", "format_map", "parse_map", "read_map"]

Cell = tuple[int, int]

_GRID_CHARS = ".#RGSH"
_DESTINATION = re.compile(r"^([GH])\s+([+-]?\d+)\s+([+-]?\d+)$")


@dataclass(frozen=True, slots=True)
class GridMap:
    """A robot-navigation instance.

    ``starts`` and ``goals`` hold one cell per robot, in robot order: ``(R,)`` and ``(G,)`` for one
    robot, ``(R, S)`` and ``(G, H)`` for two. ``blocks`` are the cells holding a block at the start.
    ``source`` is the file the map was read from (``None`` for text), not part of the instance.

    The constructor checks the invariants (raising :class:`ValueError`): positive sizes, one or two
    robots with as many goals, every cell inside the grid, no start or goal on a block, distinct
    starts, distinct goals.
    """

    name: str
    width: int
    height: int
    blocks: frozenset[Cell]
    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]
    source: str | None = None

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"grid size must be positive, not {self.width}x{self.height}")
        if not 1 <= len(self.starts) <= 2 or len(self.goals) != len(self.starts):
            raise ValueError(f"need 1 or 2 robots with one goal each: starts {self.starts}, goals {self.goals}")
        for kind, cells in (("block", self.blocks), ("start", self.starts), ("goal", self.goals)):
            for x, y in cells:
                if not self.in_bounds(x, y):
                    raise ValueError(f"{kind} ({x}, {y}) outside the {self.width}x{self.height} grid")
        for kind, cells in (("start", self.starts), ("goal", self.goals)):
            if any(cell in self.blocks for cell in cells):
                raise ValueError(f"a {kind} on a block: {cells}")
            if len(set(cells)) != len(cells):
                raise ValueError(f"two robots share a {kind}: {cells}")

    @property
    def robots(self) -> int:
        """The number of robots (1 or 2)."""
        return len(self.starts)

    def in_bounds(self, x: int, y: int) -> bool:
        """Whether ``(x, y)`` is a cell of the grid: ``0 <= x < width`` and ``0 <= y < height``."""
        return 0 <= x < self.width and 0 <= y < self.height

    def manhattan(self) -> int:
        """The sum over the robots of the Manhattan distance from start to goal (a lower bound)."""
        return sum(abs(sx - gx) + abs(sy - gy) for (sx, sy), (gx, gy) in zip(self.starts, self.goals))


def parse_map(text: str, *, file: str | None = None, name: str | None = None) -> GridMap:
    """Read a map in the text format (see the module docstring).

    ``name`` defaults to the stem of ``file``, else ``"map"``; ``file`` goes into the errors and
    into ``GridMap.source``. Raises :class:`InputError` (with the 1-based line) for: an empty map,
    ragged rows, an unknown character (with its column), a grid row after the destination lines,
    a malformed destination line, a destination outside the grid or on a block, a missing or
    duplicated ``R``/``G``/``S``/``H``, ``S`` without ``H`` or ``H`` without ``S``, and two
    destinations in one cell.
    """
    if name is None:
        name = Path(file).stem if file is not None else "map"
    rows: list[tuple[int, str]] = []  # (line number, row), north first
    # symbol -> ((x, y) in grid coordinates, or (column, row index) before the height is known; line)
    grid_marks: dict[str, tuple[Cell, int]] = {}
    line_marks: dict[str, tuple[Cell, int]] = {}
    first_destination_line: int | None = None

    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip()
        stripped = line.lstrip()
        if not stripped or stripped.startswith(";"):
            continue
        if len(stripped.split()) > 1:
            match = _DESTINATION.match(stripped)
            if match is None:
                raise InputError(
                    f"malformed destination line {stripped!r} (expected 'G x y' or 'H x y', x and y integers)",
                    file=file,
                    line=number,
                )
            symbol, x, y = match.group(1), int(match.group(2)), int(match.group(3))
            if symbol in line_marks or symbol in grid_marks:
                earlier = (line_marks.get(symbol) or grid_marks[symbol])[1]
                raise InputError(
                    f"duplicate destination {symbol!r} (already given at line {earlier})", file=file, line=number
                )
            line_marks[symbol] = ((x, y), number)
            if first_destination_line is None:
                first_destination_line = number
            continue
        if first_destination_line is not None:
            raise InputError(
                f"grid row after the destination lines (which start at line {first_destination_line})",
                file=file,
                line=number,
            )
        if line != stripped:
            raise InputError(
                "unknown character ' ' in column 1 (a grid row starts with a cell)", file=file, line=number, column=1
            )
        if rows and len(line) != len(rows[0][1]):
            raise InputError(
                f"row of width {len(line)}, but the first row (line {rows[0][0]}) has width {len(rows[0][1])}",
                file=file,
                line=number,
            )
        for column, char in enumerate(line, start=1):
            if char not in _GRID_CHARS:
                raise InputError(
                    f"unknown character {char!r} in column {column} (expected one of . # R G S H)",
                    file=file,
                    line=number,
                    column=column,
                )
            if char in ".#":
                continue
            if char in grid_marks:
                raise InputError(
                    f"duplicate {char!r} in column {column} (already at line {grid_marks[char][1]})",
                    file=file,
                    line=number,
                    column=column,
                )
            grid_marks[char] = ((column - 1, len(rows)), number)
        rows.append((number, line))

    if not rows:
        raise InputError("empty map: no grid rows", file=file, line=1)
    width, height = len(rows[0][1]), len(rows)
    first_row = rows[0][0]
    # row index (north first) -> y (south first)
    cells = {symbol: ((x, height - 1 - r), number) for symbol, ((x, r), number) in grid_marks.items()}
    blocks = frozenset(
        (x, height - 1 - r) for r, (_, row) in enumerate(rows) for x, char in enumerate(row) if char == "#"
    )
    for symbol, ((x, y), number) in line_marks.items():
        if not (0 <= x < width and 0 <= y < height):
            raise InputError(
                f"destination {symbol} ({x}, {y}) outside the {width}x{height} grid "
                f"(x from 0 to {width - 1}, y from 0 to {height - 1})",
                file=file,
                line=number,
            )
        if (x, y) in blocks:
            raise InputError(f"destination {symbol} ({x}, {y}) is on a block", file=file, line=number)
        cells[symbol] = ((x, y), number)

    if "R" not in cells:
        raise InputError("no robot start 'R' in the map", file=file, line=first_row)
    if "G" not in cells:
        raise InputError("no destination 'G' for robot R in the map", file=file, line=first_row)
    if "S" in cells and "H" not in cells:
        raise InputError("robot 'S' has no destination 'H'", file=file, line=cells["S"][1])
    if "H" in cells and "S" not in cells:
        raise InputError("destination 'H' without a robot 'S'", file=file, line=cells["H"][1])
    two = "S" in cells
    if two and cells["G"][0] == cells["H"][0]:
        later = max(cells["G"][1], cells["H"][1])
        raise InputError(f"destinations G and H share the cell {cells['G'][0]}", file=file, line=later)
    starts = (cells["R"][0], cells["S"][0]) if two else (cells["R"][0],)
    goals = (cells["G"][0], cells["H"][0]) if two else (cells["G"][0],)
    return GridMap(name, width, height, blocks, starts, goals, source=file)


def read_map(path: str | Path) -> GridMap:
    """Read a map file (UTF-8); its name is the file's stem. Unreadable files raise :class:`InputError`."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
        raise InputError(f"cannot read the map: {reason}", file=str(path)) from error
    return parse_map(text, file=str(path), name=Path(path).stem)


def format_map(m: GridMap) -> str:
    """The text of ``m``: a comment line, the grid, then the destination lines that are needed.

    A destination is written in the grid unless its cell holds a start, then as ``G x y`` /
    ``H x y`` below. ``parse_map(format_map(m), name=m.name)`` equals ``m`` apart from ``source``
    (the name is not part of the text: it comes from the file name).
    """
    grid = [["."] * m.width for _ in range(m.height)]

    def put(cell: Cell, char: str) -> None:
        grid[m.height - 1 - cell[1]][cell[0]] = char

    for cell in m.blocks:
        put(cell, "#")
    for cell, char in zip(m.starts, "RS"):
        put(cell, char)
    extra = []
    for cell, char in zip(m.goals, "GH"):
        if cell in m.starts:
            extra.append(f"{char} {cell[0]} {cell[1]}")
        else:
            put(cell, char)
    count = len(m.blocks)
    header = (
        f"; {m.name}: {m.width}x{m.height}, {count} block{'s' * (count != 1)}, {m.robots} robot{'s' * (m.robots != 1)}"
    )
    return "\n".join([header, *("".join(row) for row in grid), *extra]) + "\n"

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

**Mobile blocks** (dynamic environments, :mod:`sinergy.domains.grid`): a lowercase letter
``a`` … ``z`` in the grid marks the start cell of a mobile block of that name; each one needs a
trajectory line below the grid, in any order with the destination lines:

* ``a line X Y``: back and forth along its row or column between its start and ``(X, Y)``: from
  start ``(1, 0)`` to ``(3, 0)`` the route is (1,0) (2,0) (3,0) (2,0), then again from (1,0);
* ``a cycle X1 Y1 X2 Y2 …``: the route is the start followed by these cells, then back to the
  start; consecutive cells (the last and the start included) must be 4-neighbours or the same
  cell (a pause of one step);
* ``a stay``: the block never leaves its start (an obstacle that cannot be pushed; what
  :meth:`GridMap.frozen` makes of every mobile block).

Route cells may be any cells of the grid (a block or a robot on one makes the mobile block wait
there). Example: a corridor that block ``a`` crosses north-south, R going to G::

    ##.##
    R.a.G
    ##.##
    a line 2 0

>>> parse_map("##.##\\nR.a.G\\n##.##\\na line 2 0").mobiles
(Mobile(name='a', route=((2, 1), (2, 0))),)

A grid row is a line without inner whitespace; a line with inner whitespace is a destination or
trajectory line. Every problem is an :class:`~sinergy.errors.InputError` naming the 1-based line
(and the column for a character of the grid).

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
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError
from .files import check_input

__all__ = [
    "MAX_CELLS",
    "GridMap",
    "Mobile",
    "cell_text",
    "check_size",
    "coordinate",
    "format_map",
    "line_route",
    "parse_map",
    "read_map",
    "read_text",
]

Cell = tuple[int, int]

_GRID_CHARS = ".#RGSH"
_MOBILE_CHARS = "abcdefghijklmnopqrstuvwxyz"
_DESTINATION = re.compile(r"^([GH])\s+([+-]?[0-9]+)\s+([+-]?[0-9]+)$")
_TRAJECTORY = re.compile(r"^([a-z])\s+(\S+)((?:\s+\S+)*)$")
_INTEGER = re.compile(r"^[+-]?[0-9]+$")  # ASCII digits (\d takes any script's)
_FAR = 10**9
"""Coordinates are read up to this size; a larger one is as far outside every grid."""


def coordinate(word: str) -> int:
    """An integer coordinate as written (ASCII digits, a sign); beyond :data:`_FAR` it is read
    as ``±_FAR`` (``int`` refuses 4,300 digits, and any such cell is outside the grid)."""
    digits = word.lstrip("+-").lstrip("0")
    if len(digits) > 10:
        return -_FAR if word.startswith("-") else _FAR
    return int(word)


def cell_text(x: int, y: int) -> str:
    """``(x, y)``, a coordinate as far as :data:`_FAR` shown as ``...``."""
    return f"({'...' if abs(x) >= _FAR else x}, {'...' if abs(y) >= _FAR else y})"


MAX_CELLS = 500 * 500
"""The largest map read, in cells. A map's state is small (a byte per cell and robot, far
under :data:`~sinergy.compile.task.MAX_STATE_BYTES`), but its instance is not: every cell is an
object with six static facts, their indexes and the validator's copies, about 8 KB a cell in all
(500×500: 2.0 GB peak, ``benchmarks/results/scale``). Past this size the memory, not the state,
is what runs out (1000×1000 passed 4 GB), so larger maps are refused before anything is built."""


def check_size(width: int, height: int, file: str | None, line: int | None = None) -> None:
    """Refuse a grid of more than :data:`MAX_CELLS` cells."""
    if width * height > MAX_CELLS:
        raise InputError(
            f"the map is {width}x{height}, {width * height:,} cells; sinergy reads at most {MAX_CELLS:,}"
            " (each cell takes about 8 KB: a 500x500 map about 2 GB)",
            file=file,
            line=line,
        )


def _short(text: str, most: int = 40) -> str:
    """``text`` cut to ``most`` characters (a message is one line)."""
    return text if len(text) <= most else text[: most - 3] + "..."


def _adjacent_or_equal(a: Cell, b: Cell) -> bool:
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 1


def line_route(start: Cell, end: Cell) -> tuple[Cell, ...]:
    """The route of ``a line X Y``: from ``start`` to ``end`` along their shared row or column and
    back, without repeating the ends — (1,0) to (3,0) gives (1,0) (2,0) (3,0) (2,0). Raises
    :class:`ValueError` when the two cells are equal or share neither a row nor a column."""
    (sx, sy), (ex, ey) = start, end
    if start == end or (sx != ex and sy != ey):
        raise ValueError(f"a line needs two distinct cells of one row or column, not {start} and {end}")
    n = abs(ex - sx) + abs(ey - sy)
    dx, dy = (ex > sx) - (ex < sx), (ey > sy) - (ey < sy)
    forth = [(sx + i * dx, sy + i * dy) for i in range(n + 1)]
    return tuple(forth + forth[-2:0:-1])


@dataclass(frozen=True, slots=True)
class Mobile:
    """A mobile block: its name (a lowercase letter of the map) and its cyclic route, starting
    at its start cell. After every plan step it tries to go to the next cell of the route
    (:mod:`sinergy.domains.grid` gives the exact rule)."""

    name: str
    route: tuple[Cell, ...]

    @property
    def start(self) -> Cell:
        return self.route[0]

    def trajectory_text(self) -> str:
        """Its trajectory line: ``a stay``, ``a line X Y`` when the route is one, else ``a cycle …``."""
        if len(self.route) == 1:
            return f"{self.name} stay"
        if len(self.route) % 2 == 0:
            end = self.route[len(self.route) // 2]
            try:
                if line_route(self.start, end) == self.route:
                    return f"{self.name} line {end[0]} {end[1]}"
            except ValueError:
                pass
        return f"{self.name} cycle " + " ".join(f"{x} {y}" for x, y in self.route[1:])


@dataclass(frozen=True, slots=True)
class GridMap:
    """A robot-navigation instance.

    ``starts`` and ``goals`` hold one cell per robot, in robot order: ``(R,)`` and ``(G,)`` for one
    robot, ``(R, S)`` and ``(G, H)`` for two. ``blocks`` are the cells holding a block at the start.
    ``source`` is the file the map was read from (``None`` for text), not part of the instance.

    ``mobiles`` are the mobile blocks (:class:`Mobile`), sorted by name: the order in which they
    move after each step.

    The constructor checks the invariants (raising :class:`ValueError`): positive sizes, one or two
    robots with as many goals, every cell inside the grid, no start or goal on a block, distinct
    starts, distinct goals; mobile blocks named by distinct lowercase letters, with non-empty routes
    of cells inside the grid, consecutive cells (cyclically) neighbours or equal, starting on no
    block, robot start or other mobile block's start.
    """

    name: str
    width: int
    height: int
    blocks: frozenset[Cell]
    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]
    source: str | None = None
    mobiles: tuple[Mobile, ...] = ()  # mobile blocks, kept in name order (the map order)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mobiles", tuple(sorted(self.mobiles, key=lambda mobile: mobile.name)))
        self._check_grid()
        self._check_mobiles()

    def _check_mobiles(self) -> None:
        names = [mobile.name for mobile in self.mobiles]
        if len(set(names)) != len(names):
            raise ValueError(f"two mobile blocks share a name: {names}")
        taken: dict[Cell, str] = {}
        for mobile in self.mobiles:
            if len(mobile.name) != 1 or mobile.name not in _MOBILE_CHARS:
                raise ValueError(f"mobile block name {mobile.name!r} is not a lowercase letter")
            if not mobile.route:
                raise ValueError(f"mobile block {mobile.name} has an empty route")
            for x, y in mobile.route:
                if not self.in_bounds(x, y):
                    raise ValueError(
                        f"mobile block {mobile.name}: cell ({x}, {y}) outside the {self.width}x{self.height} grid"
                    )
            for a, b in zip(mobile.route, mobile.route[1:] + mobile.route[:1]):
                if not _adjacent_or_equal(a, b):
                    raise ValueError(f"mobile block {mobile.name}: route cells {a} and {b} are not neighbours")
            start = mobile.start
            if start in self.blocks or start in self.starts:
                raise ValueError(f"mobile block {mobile.name} starts on a block or a robot: {start}")
            if start in taken:
                raise ValueError(f"mobile blocks {taken[start]} and {mobile.name} share the start {start}")
            taken[start] = mobile.name

    def frozen(self) -> GridMap:
        """This map with every mobile block frozen at its start (route of one cell): the static
        world a plan made without knowing the trajectories assumes."""
        return replace(self, mobiles=tuple(Mobile(mobile.name, (mobile.start,)) for mobile in self.mobiles))

    def _check_grid(self) -> None:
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
    read = _MapText(file)
    for number, raw in enumerate(text.splitlines(), start=1):
        read.line(number, raw)
    if not read.rows:
        raise InputError("empty map: no grid rows", file=file, line=1)
    width, height = len(read.rows[0][1]), len(read.rows)
    check_size(width, height, file, read.rows[0][0])
    blocks = frozenset(
        (x, height - 1 - r) for r, (_, row) in enumerate(read.rows) for x, char in enumerate(row) if char == "#"
    )
    cells = read.cells(width, height, blocks)
    starts, goals = _robots(cells, file, read.rows[0][0])
    mobiles = _mobiles(cells, read.mobile_columns, read.trajectories, width, height, file)
    return GridMap(name, width, height, blocks, starts, goals, source=file, mobiles=mobiles)


class _MapText:
    """A map's text as read so far, line by line: the grid rows, then the destination and
    trajectory lines; each line's errors raised as it is read."""

    def __init__(self, file: str | None) -> None:
        self.file = file
        self.rows: list[tuple[int, str]] = []  # (line number, row), north first
        # symbol -> ((x, y) in grid coordinates, or (column, row index) before the height is known; line)
        self.grid_marks: dict[str, tuple[Cell, int]] = {}
        self.line_marks: dict[str, tuple[Cell, int]] = {}
        self.mobile_columns: dict[str, int] = {}  # letter -> its column in the grid
        self.first_destination_line: int | None = None
        self.trajectories: dict[str, tuple[str, list[str], int]] = {}  # letter -> (kind, arguments, line)

    def line(self, number: int, raw: str) -> None:
        """Line ``number``: blank or a comment, a destination or trajectory line (several
        words), else a grid row."""
        line = raw.rstrip()
        stripped = line.lstrip()
        if not stripped or stripped.startswith(";"):
            return
        if len(stripped.split()) > 1:
            if self.first_destination_line is None:
                self.first_destination_line = number
            trajectory = _TRAJECTORY.match(stripped)
            if trajectory is not None:
                self._trajectory(number, trajectory)
            else:
                self._destination(number, stripped)
            return
        if self.first_destination_line is not None:
            raise InputError(
                f"grid row after the destination lines (which start at line {self.first_destination_line})",
                file=self.file,
                line=number,
            )
        if line != stripped:
            raise InputError(
                "unknown character ' ' in column 1 (a grid row starts with a cell)",
                file=self.file,
                line=number,
                column=1,
            )
        self._row(number, line)

    def _trajectory(self, number: int, trajectory: re.Match[str]) -> None:
        letter = trajectory.group(1)
        if letter in self.trajectories:
            raise InputError(
                f"duplicate trajectory for mobile block {letter!r} (already given at line"
                f" {self.trajectories[letter][2]})",
                file=self.file,
                line=number,
            )
        self.trajectories[letter] = (trajectory.group(2), trajectory.group(3).split(), number)

    def _destination(self, number: int, stripped: str) -> None:
        match = _DESTINATION.match(stripped)
        if match is None:
            raise InputError(
                f"malformed destination line {_short(stripped)!r} (expected 'G x y' or 'H x y', x and y integers;"
                " or a mobile block's trajectory 'a line X Y', 'a cycle X1 Y1 ...', 'a stay')",
                file=self.file,
                line=number,
            )
        symbol, x, y = match.group(1), coordinate(match.group(2)), coordinate(match.group(3))
        if symbol in self.line_marks or symbol in self.grid_marks:
            earlier = (self.line_marks.get(symbol) or self.grid_marks[symbol])[1]
            raise InputError(
                f"duplicate destination {symbol!r} (already given at line {earlier})", file=self.file, line=number
            )
        self.line_marks[symbol] = ((x, y), number)

    def _row(self, number: int, line: str) -> None:
        rows = self.rows
        if rows and len(line) != len(rows[0][1]):
            raise InputError(
                f"row of width {len(line)}, but the first row (line {rows[0][0]}) has width {len(rows[0][1])}",
                file=self.file,
                line=number,
            )
        for column, char in enumerate(line, start=1):
            if char not in _GRID_CHARS and char not in _MOBILE_CHARS:
                raise InputError(
                    f"unknown character {char!r} in column {column} (expected one of . # R G S H,"
                    " or a letter a-z for a mobile block)",
                    file=self.file,
                    line=number,
                    column=column,
                )
            if char in ".#":
                continue
            if char in self.grid_marks:
                raise InputError(
                    f"duplicate {char!r} in column {column} (already at line {self.grid_marks[char][1]})",
                    file=self.file,
                    line=number,
                    column=column,
                )
            self.grid_marks[char] = ((column - 1, len(rows)), number)
            if char in _MOBILE_CHARS:
                self.mobile_columns[char] = column
        rows.append((number, line))

    def cells(self, width: int, height: int, blocks: frozenset[Cell]) -> dict[str, tuple[Cell, int]]:
        """Every symbol's cell in grid coordinates (y south first) with its line: those of the
        grid, then the destinations given on lines of their own, each inside the grid and off
        the blocks."""
        # row index (north first) -> y (south first)
        cells = {symbol: ((x, height - 1 - r), number) for symbol, ((x, r), number) in self.grid_marks.items()}
        for symbol, ((x, y), number) in self.line_marks.items():
            if not (0 <= x < width and 0 <= y < height):
                raise InputError(
                    f"destination {symbol} {cell_text(x, y)} outside the {width}x{height} grid "
                    f"(x from 0 to {width - 1}, y from 0 to {height - 1})",
                    file=self.file,
                    line=number,
                )
            if (x, y) in blocks:
                raise InputError(f"destination {symbol} ({x}, {y}) is on a block", file=self.file, line=number)
            cells[symbol] = ((x, y), number)
        return cells


def _robots(
    cells: dict[str, tuple[Cell, int]], file: str | None, first_row: int
) -> tuple[tuple[Cell, ...], tuple[Cell, ...]]:
    """The robots' starts and goals, ``(R,), (G,)`` or ``(R, S), (G, H)``: each robot with its
    destination, the two destinations apart."""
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
    return starts, goals


def _mobiles(
    cells: dict[str, tuple[Cell, int]],
    columns: dict[str, int],
    trajectories: dict[str, tuple[str, list[str], int]],
    width: int,
    height: int,
    file: str | None,
) -> tuple[Mobile, ...]:
    """The mobile blocks of a parsed map: each letter of the grid with its trajectory line."""
    for letter, (_, _, number) in sorted(trajectories.items(), key=lambda item: item[1][2]):
        if letter not in columns:
            raise InputError(
                f"trajectory for mobile block {letter!r}, but there is no {letter!r} in the grid",
                file=file,
                line=number,
            )
    mobiles = []
    for letter in sorted(columns):
        start, grid_line = cells[letter]
        if letter not in trajectories:
            raise InputError(
                f"mobile block {letter!r} in column {columns[letter]} has no trajectory line below the grid"
                f" ('{letter} line X Y', '{letter} cycle X1 Y1 ...' or '{letter} stay')",
                file=file,
                line=grid_line,
                column=columns[letter],
            )
        kind, words, number = trajectories[letter]

        def fail(message: str, number: int = number, letter: str = letter) -> InputError:
            return InputError(f"mobile block {letter}: {message}", file=file, line=number)

        bad = [w for w in words if not _INTEGER.match(w)]
        if bad:
            raise fail(f"{_short(bad[0])!r} is not an integer coordinate")
        numbers = [coordinate(w) for w in words]
        points = list(zip(numbers[0::2], numbers[1::2]))
        for x, y in points:
            if not (0 <= x < width and 0 <= y < height):
                raise fail(
                    f"cell {cell_text(x, y)} outside the {width}x{height} grid"
                    f" (x from 0 to {width - 1}, y from 0 to {height - 1})"
                )
        if kind == "stay":
            if numbers:
                raise fail("'stay' takes no coordinates")
            route: tuple[Cell, ...] = (start,)
        elif kind == "line":
            if len(numbers) != 2:
                raise fail(f"'line' takes one cell X Y, got {len(numbers)} number(s)")
            end = points[0]
            if end == start:
                raise fail(f"the line's end ({end[0]}, {end[1]}) is its start (use '{letter} stay')")
            if end[0] != start[0] and end[1] != start[1]:
                raise fail(f"the line's end {end} is in neither the row nor the column of its start {start}")
            route = line_route(start, end)
        elif kind == "cycle":
            if not numbers or len(numbers) % 2:
                raise fail(f"'cycle' takes cells X1 Y1 X2 Y2 ..., got {len(numbers)} number(s)")
            route = (start, *points)
            for a, b in zip(route, route[1:] + route[:1]):
                if not _adjacent_or_equal(a, b):
                    raise fail(
                        f"route cells {a} and {b} are not neighbours (consecutive cells, the last and the start"
                        " included, must be 4-neighbours or equal)"
                    )
        else:
            raise fail(f"unknown trajectory {kind!r} (expected 'line', 'cycle' or 'stay')")
        mobiles.append(Mobile(letter, route))
    return tuple(mobiles)


def read_text(path: str | Path, what: str) -> str:
    """The text of a UTF-8 file (a byte-order mark is skipped); an unreadable one raises
    :class:`InputError` ("cannot read the ``what``: reason", naming the file)."""
    check_input(path, what)
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
        raise InputError(f"cannot read the {what}: {reason}", file=str(path)) from error


def read_map(path: str | Path) -> GridMap:
    """Read a map file (UTF-8); its name is the file's stem. Unreadable files raise :class:`InputError`."""
    return parse_map(read_text(path, "map"), file=str(path), name=Path(path).stem)


def format_map(m: GridMap) -> str:
    """The text of ``m``: a comment line, the grid, then the destination lines that are needed.

    A destination is written in the grid unless its cell holds a start (a robot's or a mobile
    block's), then as ``G x y`` / ``H x y`` below; the mobile blocks' trajectory lines follow.
    ``parse_map(format_map(m), name=m.name)`` equals ``m`` apart from ``source`` (the name is not
    part of the text: it comes from the file name).
    """
    grid = [["."] * m.width for _ in range(m.height)]

    def put(cell: Cell, char: str) -> None:
        grid[m.height - 1 - cell[1]][cell[0]] = char

    for cell in m.blocks:
        put(cell, "#")
    for cell, char in zip(m.starts, "RS"):
        put(cell, char)
    for mobile in m.mobiles:
        put(mobile.start, mobile.name)
    extra = []
    mobile_starts = {mobile.start for mobile in m.mobiles}
    for cell, char in zip(m.goals, "GH"):
        if cell in m.starts or cell in mobile_starts:
            extra.append(f"{char} {cell[0]} {cell[1]}")
        else:
            put(cell, char)
    extra += [mobile.trajectory_text() for mobile in m.mobiles]
    count = len(m.blocks)
    header = (
        f"; {m.name}: {m.width}x{m.height}, {count} block{'s' * (count != 1)}, {m.robots} robot{'s' * (m.robots != 1)}"
    )
    if m.mobiles:
        header += f", {len(m.mobiles)} mobile block{'s' * (len(m.mobiles) != 1)}"
    return "\n".join([header, *("".join(row) for row in grid), *extra]) + "\n"

"""Pictures of robot-navigation plans (PNG, matplotlib's Agg backend; GIF with PillowWriter).

matplotlib is imported inside the drawing functions, so importing sinergy does not load it.

* :func:`draw_plan`: the map and the robots' whole paths in one PNG (static maps);
* :func:`draw_frames`: the state after sampled plan steps — the robots with their trail so far,
  the blocks, the mobile blocks (with their routes dashed) — as an animated GIF, or as a PNG strip
  of frames; at most :data:`MAX_FRAMES` (GIF) / :data:`STRIP_FRAMES` (PNG) frames, sampled evenly
  with the first and the last state always in.

:func:`draw_actions` picks: a GIF when the file name ends in ``.gif``, a strip for a map with
mobile blocks, else :func:`draw_plan` (today's picture).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ..io.maps import Cell, GridMap

_ROBOTS = {"r": 0, "s": 1}

__all__ = ["MAX_FRAMES", "STRIP_FRAMES", "draw_actions", "draw_frames", "draw_plan", "grid_steps", "sample_frames"]

#: One colour per robot (R, S).
ROBOT_COLOURS = ("tab:blue", "tab:red")
_BLOCK_BEFORE = "0.55"
_BLOCK_AFTER = "darkorange"
_MOBILE = "tab:purple"

MAX_FRAMES = 100
"""At most this many frames in an animated GIF (the plan's states are sampled evenly)."""
STRIP_FRAMES = 8
"""At most this many frames in a PNG strip."""


def _squares(cells: Iterable[Cell], inset: float) -> list[list[tuple[float, float]]]:
    """The corners of each cell's square (cell ``(x, y)`` spans ``x ± 0.5``, ``y ± 0.5``), shrunk by ``inset``."""
    a = 0.5 - inset
    return [[(x - a, y - a), (x + a, y - a), (x + a, y + a), (x - a, y + a)] for x, y in cells]


def draw_plan(
    m: GridMap,
    paths: Sequence[Sequence[Cell]],
    blocks_after: Iterable[Cell],
    out: str | Path,
    *,
    title: str | None = None,
) -> None:
    """Draw ``m`` and a plan on it into the PNG file ``out``.

    ``paths[i]`` is robot ``i``'s sequence of cells (normally its start, then one cell per move;
    it may be empty), ``blocks_after`` the blocks at the end of the plan. The picture shows the
    grid with south at the bottom (cell ``(x, y)`` centred on ``(x, y)``), the blocks at the start
    filled grey and the blocks at the end outlined in orange (a block that did not move is both;
    one that moved leaves a plain grey cell and an orange outline elsewhere), each robot's path as a
    line through the cell centres in its colour with its start (circle) and destination (star)
    from the map, a cross where a path ends off its destination, and a legend. The title defaults
    to the map's name and size. Raises :class:`ValueError` if there is not one path per robot or a
    cell is off the grid.
    """
    paths = [list(path) for path in paths]
    after = sorted(set(blocks_after))
    _check_cells(m, paths, after)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells_across = max(m.width, m.height)
    side = 7.0
    cell_points = side * 72 / cells_across  # one cell's size in points
    fig, ax = plt.subplots(figsize=(side * m.width / cells_across + 2.6, side * m.height / cells_across + 0.8))
    try:
        _grid_axes(ax, m)
        handles = _draw_blocks(ax, m, after, cell_points)
        # With two robots, shift the paths apart a little so shared stretches stay visible.
        offsets = (0.0,) if m.robots == 1 else (-0.12, 0.12)
        for i, path in enumerate(paths):
            handles += _draw_robot(ax, m, i, path, offsets[i], cell_points)
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
        ax.set_title(title if title is not None else f"{m.name} ({m.width}x{m.height})", fontsize=10)
        fig.savefig(out, format="png", dpi=150, bbox_inches="tight")
    finally:
        plt.close(fig)


def _check_cells(m: GridMap, paths: Sequence[Sequence[Cell]], after: Sequence[Cell]) -> None:
    """One path per robot, and every cell of them and of ``after`` on the grid (else ValueError)."""
    if len(paths) != m.robots:
        raise ValueError(f"{len(paths)} paths for {m.robots} robot(s)")
    for cell in [c for path in paths for c in path] + list(after):
        if not m.in_bounds(*cell):
            raise ValueError(f"cell {cell} outside the {m.width}x{m.height} grid")


def _grid_axes(ax: Any, m: GridMap) -> None:
    """The axes of ``m``'s grid: cell ``(x, y)`` centred on ``(x, y)``, borders and ticks while
    the grid is small enough for them to show."""
    cells_across = max(m.width, m.height)
    ax.set_xlim(-0.5, m.width - 0.5)
    ax.set_ylim(-0.5, m.height - 0.5)
    ax.set_aspect("equal")
    ax.set_facecolor("white")
    if cells_across <= 40:  # cell borders; on larger grids they would only grey the picture
        ax.set_xticks([x - 0.5 for x in range(m.width + 1)], minor=True)
        ax.set_yticks([y - 0.5 for y in range(m.height + 1)], minor=True)
        ax.grid(which="minor", color="0.85", linewidth=0.6)
        ax.tick_params(which="minor", length=0)
    if cells_across <= 20:
        ax.set_xticks(range(m.width))
        ax.set_yticks(range(m.height))
    ax.tick_params(labelsize=8)
    ax.set_xlabel("x (east)")
    ax.set_ylabel("y (north)")


def _draw_blocks(ax: Any, m: GridMap, after: Sequence[Cell], cell_points: float) -> list[Any]:
    """The blocks at the start (filled grey) and at the end (outlined in orange); their legend entries."""
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    edge = min(2.0, max(0.4, cell_points / 8))
    ax.add_collection(
        PolyCollection(_squares(sorted(m.blocks), 0.04), facecolors=_BLOCK_BEFORE, edgecolors="none", zorder=1)
    )
    ax.add_collection(
        PolyCollection(
            _squares(after, 0.04 + edge / cell_points / 2),
            facecolors="none",
            edgecolors=_BLOCK_AFTER,
            linewidths=edge,
            zorder=2,
        )
    )
    return [
        Patch(facecolor=_BLOCK_BEFORE, edgecolor="none", label=f"block at start ({len(m.blocks)})"),
        Patch(facecolor="none", edgecolor=_BLOCK_AFTER, linewidth=1.5, label=f"block at end ({len(after)})"),
    ]


def _marker_entry(marker: str, colour: str, label: str, **style: Any) -> Any:
    """A legend entry of one marker (black-edged) in ``colour``."""
    from matplotlib.lines import Line2D

    return Line2D([], [], marker=marker, linestyle="none", color=colour, markeredgecolor="black", label=label, **style)


def _draw_robot(ax: Any, m: GridMap, i: int, path: Sequence[Cell], shift: float, cell_points: float) -> list[Any]:
    """Robot ``i``'s path (shifted by ``shift``), its start and destination, a cross where the
    path ends off the destination; their legend entries."""
    from matplotlib.lines import Line2D

    line_width = min(2.5, max(0.8, cell_points / 6))
    marker = min(14.0, max(5.0, cell_points * 0.7))
    colour, (name, dest) = ROBOT_COLOURS[i], ("R", "G") if i == 0 else ("S", "H")
    moves = max(len(path) - 1, 0)
    if path:
        ax.plot(
            [x + shift for x, _ in path],
            [y + shift for _, y in path],
            color=colour,
            linewidth=line_width,
            alpha=0.85,
            solid_capstyle="round",
            zorder=3,
        )
    (sx, sy), (gx, gy) = m.starts[i], m.goals[i]
    # Stars under circles: a destination on a start cell still shows its points around the circle.
    ax.plot(gx, gy, "*", color=colour, markersize=marker * 1.7, markeredgecolor="black", zorder=4)
    ax.plot(sx, sy, "o", color=colour, markersize=marker * 0.8, markeredgecolor="black", zorder=5)
    handles = [
        Line2D([], [], color=colour, linewidth=2, label=f"robot {name}: {moves} move{'s' * (moves != 1)}"),
        _marker_entry("o", colour, f"{name} start {m.starts[i]}"),
        _marker_entry("*", colour, f"{dest} destination {m.goals[i]}", markersize=10),
    ]
    if path and tuple(path[-1]) != m.goals[i]:
        ex, ey = path[-1]
        ax.plot(ex, ey, "X", color=colour, markersize=marker, markeredgecolor="black", zorder=6)
        handles.append(_marker_entry("X", colour, f"{name} ends at {tuple(path[-1])}"))
    return handles


def grid_steps(actions: Iterable[tuple[str, Sequence[str]]]) -> list[Any]:
    """A robot-domain plan (``("move-north", ())``, ``("push-west", ("s",))``, ``("wait", ())``)
    as :class:`sinergy.check.gridsearch.Step` s. Raises :class:`ValueError` on another operator."""
    from ..check.gridsearch import DIRECTIONS, WAIT, Step

    steps = []
    for name, args in actions:
        kind, _, direction = name.partition("-")
        if name == WAIT:
            kind, direction = WAIT, WAIT
        elif kind not in ("move", "push") or direction not in DIRECTIONS:
            raise ValueError(f"({' '.join((name, *args))}) is not a robot-navigation step")
        if len(args) > 1:
            raise ValueError(f"({' '.join((name, *args))}) is not a robot-navigation step")
        robot = _ROBOTS.get(args[0], -1) if args else 0
        if robot < 0:
            raise ValueError(f"({' '.join((name, *args))}): unknown robot {args[0]}")
        steps.append(Step(robot, direction, kind == "push"))
    return steps


def sample_frames(n_states: int, limit: int) -> list[int]:
    """At most ``limit`` (≥ 2) indexes of ``n_states`` states, evenly spread, first and last included."""
    if n_states <= limit:
        return list(range(n_states))
    return sorted({round(i * (n_states - 1) / (limit - 1)) for i in range(limit)})


def draw_frames(m: GridMap, steps: Sequence[Any], out: str | Path, *, gif: bool, title: str | None = None) -> int:
    """Draw the states of plan ``steps`` (:class:`sinergy.check.gridsearch.Step` s) on ``m``: an
    animated GIF (``gif``, one frame per sampled state, at most :data:`MAX_FRAMES`) or a PNG
    strip of at most :data:`STRIP_FRAMES` frames. Each frame shows the grid, the blocks (grey),
    the mobile blocks (purple, lettered on small grids) with their routes dashed, each robot with
    its trail so far and its destination. Returns the number of frames. Raises
    :class:`ValueError` at an inapplicable step (:func:`sinergy.check.gridsearch.states`)."""
    from ..check.gridsearch import WAIT, states

    all_states = states(m, steps)
    # each robot's trail after each step (a cell per move, as replay gives)
    trails: list[list[list[Cell]]] = [[[c] for c in m.starts]]
    for step, state in zip(steps, all_states[1:]):
        last = [list(t) for t in trails[-1]]
        if step.direction != WAIT:
            last[step.robot].append(state.robots[step.robot])
        trails.append(last)
    chosen = sample_frames(len(all_states), MAX_FRAMES if gif else STRIP_FRAMES)
    heading = title if title is not None else f"{m.name} ({m.width}x{m.height}): plan of {len(steps)} steps"

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells_across = max(m.width, m.height)
    if gif:
        from matplotlib.animation import FuncAnimation, PillowWriter

        side = 5.0
        fig, ax = plt.subplots(figsize=(side * m.width / cells_across + 0.6, side * m.height / cells_across + 0.9))
        try:
            _frame_axes(ax, m)
            artists = _FrameArtists(ax, m, side * 72 / cells_across)

            def show(i: int) -> list[Any]:
                k = chosen[i]
                artists.update(all_states[k], trails[k])
                ax.set_title(f"{heading}\nstep {k} of {len(steps)}", fontsize=9)
                return []

            animation = FuncAnimation(fig, show, frames=len(chosen), blit=False, repeat=False)
            fps = max(2, min(10, len(chosen) // 8))
            animation.save(str(out), writer=PillowWriter(fps=fps), dpi=max(40, min(100, 8000 // cells_across)))
        finally:
            plt.close(fig)
        return len(chosen)
    columns = min(4, len(chosen))
    rows = -(-len(chosen) // columns)
    side = 3.0
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(columns * side * m.width / cells_across + 0.4, rows * (side * m.height / cells_across + 0.5) + 0.4),
        squeeze=False,
    )
    try:
        for i, ax in enumerate(axes.flat):
            if i >= len(chosen):
                ax.set_axis_off()
                continue
            k = chosen[i]
            _frame_axes(ax, m)
            _FrameArtists(ax, m, side * 72 / cells_across).update(all_states[k], trails[k])
            ax.set_title(f"step {k}", fontsize=8)
        fig.suptitle(heading, fontsize=10)
        fig.savefig(out, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return len(chosen)


def _frame_axes(ax: Any, m: GridMap) -> None:
    ax.set_xlim(-0.5, m.width - 0.5)
    ax.set_ylim(-0.5, m.height - 0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if max(m.width, m.height) <= 40:
        for x in range(m.width + 1):
            ax.axvline(x - 0.5, color="0.88", linewidth=0.5, zorder=0)
        for y in range(m.height + 1):
            ax.axhline(y - 0.5, color="0.88", linewidth=0.5, zorder=0)


class _FrameArtists:
    """The artists of one frame, drawn once and updated per state (fast animations)."""

    def __init__(self, ax: Any, m: GridMap, cell_points: float) -> None:
        from matplotlib.collections import PolyCollection

        self.m = m
        small = max(m.width, m.height) <= 30
        for mobile in m.mobiles:  # the routes, dashed
            xs = [x for x, _ in mobile.route] + [mobile.route[0][0]]
            ys = [y for _, y in mobile.route] + [mobile.route[0][1]]
            ax.plot(xs, ys, linestyle="--", color=_MOBILE, alpha=0.35, linewidth=1, zorder=1)
        self.blocks = PolyCollection([], facecolors=_BLOCK_BEFORE, edgecolors="none", zorder=2)
        self.mobiles = PolyCollection([], facecolors=_MOBILE, edgecolors="black", linewidths=0.5, zorder=3)
        ax.add_collection(self.blocks)
        ax.add_collection(self.mobiles)
        self.letters = [
            ax.text(0, 0, mobile.name, ha="center", va="center", color="white", fontsize=8, zorder=4)
            for mobile in (m.mobiles if small else ())
        ]
        marker = min(12.0, max(3.0, cell_points * 0.7))
        width = min(2.0, max(0.6, cell_points / 6))
        self.trails = []
        self.robots = []
        for i, (gx, gy) in enumerate(m.goals):
            colour = ROBOT_COLOURS[i]
            ax.plot(gx, gy, "*", color=colour, markersize=marker * 1.5, markeredgecolor="black", zorder=5)
            (trail,) = ax.plot([], [], color=colour, linewidth=width, alpha=0.7, zorder=5)
            (robot,) = ax.plot([], [], "o", color=colour, markersize=marker, markeredgecolor="black", zorder=6)
            self.trails.append(trail)
            self.robots.append(robot)

    def update(self, state: Any, trails: Sequence[Sequence[Cell]]) -> None:
        self.blocks.set_verts(_squares(sorted(state.blocks), 0.04))
        cells = state.mobile_cells(self.m)
        self.mobiles.set_verts(_squares(cells, 0.08))
        for text, (x, y) in zip(self.letters, cells):
            text.set_position((x, y))
        for i, cell in enumerate(state.robots):
            self.trails[i].set_data([x for x, _ in trails[i]], [y for _, y in trails[i]])
            self.robots[i].set_data([cell[0]], [cell[1]])


def draw_actions(m: GridMap, actions: Iterable[tuple[str, Sequence[str]]], out: str | Path) -> None:
    """Draw a robot-domain plan on ``m``. For ``out`` ending in ``.gif``, an animation of its states
    (:func:`draw_frames`); on a map with mobile blocks, a PNG strip of frames; else replays it
    (:func:`sinergy.check.gridsearch.replay`) and :func:`draw_plan` with the paths and the blocks at the
    end, titled with the plan's length."""
    from ..check.gridsearch import replay

    steps = grid_steps(actions)
    if str(out).lower().endswith(".gif") or m.mobiles:
        draw_frames(m, steps, out, gif=str(out).lower().endswith(".gif"))
        return
    paths, blocks = replay(m, steps)
    draw_plan(m, paths, blocks, out, title=f"{m.name} ({m.width}x{m.height}): plan of {len(steps)} steps")

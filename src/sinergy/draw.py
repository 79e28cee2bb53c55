"""Pictures of robot-navigation plans (PNG, matplotlib's Agg backend).

matplotlib is imported inside :func:`draw_plan`, so importing sinergy does not load it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .maps import Cell, GridMap

_ROBOTS = {"r": 0, "s": 1}

__all__ = ["draw_actions", "draw_plan", "grid_steps"]

#: One colour per robot (R, S).
ROBOT_COLOURS = ("tab:blue", "tab:red")
_BLOCK_BEFORE = "0.55"
_BLOCK_AFTER = "darkorange"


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
    if len(paths) != m.robots:
        raise ValueError(f"{len(paths)} paths for {m.robots} robot(s)")
    for cell in [c for path in paths for c in path] + after:
        if not m.in_bounds(*cell):
            raise ValueError(f"cell {cell} outside the {m.width}x{m.height} grid")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.artist import Artist
    from matplotlib.collections import PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    cells_across = max(m.width, m.height)
    side = 7.0
    cell_points = side * 72 / cells_across  # one cell's size in points
    fig, ax = plt.subplots(figsize=(side * m.width / cells_across + 2.6, side * m.height / cells_across + 0.8))
    try:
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

        handles: list[Artist] = [
            Patch(facecolor=_BLOCK_BEFORE, edgecolor="none", label=f"block at start ({len(m.blocks)})"),
            Patch(facecolor="none", edgecolor=_BLOCK_AFTER, linewidth=1.5, label=f"block at end ({len(after)})"),
        ]
        # With two robots, shift the paths apart a little so shared stretches stay visible.
        offsets = (0.0,) if m.robots == 1 else (-0.12, 0.12)
        line_width = min(2.5, max(0.8, cell_points / 6))
        marker = min(14.0, max(5.0, cell_points * 0.7))
        for i, path in enumerate(paths):
            colour, shift, (name, dest) = ROBOT_COLOURS[i], offsets[i], ("R", "G") if i == 0 else ("S", "H")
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
            handles += [
                Line2D([], [], color=colour, linewidth=2, label=f"robot {name}: {moves} move{'s' * (moves != 1)}"),
                Line2D(
                    [],
                    [],
                    marker="o",
                    linestyle="none",
                    color=colour,
                    markeredgecolor="black",
                    label=f"{name} start {m.starts[i]}",
                ),
                Line2D(
                    [],
                    [],
                    marker="*",
                    linestyle="none",
                    markersize=10,
                    color=colour,
                    markeredgecolor="black",
                    label=f"{dest} destination {m.goals[i]}",
                ),
            ]
            if path and tuple(path[-1]) != m.goals[i]:
                ex, ey = path[-1]
                ax.plot(ex, ey, "X", color=colour, markersize=marker, markeredgecolor="black", zorder=6)
                handles.append(
                    Line2D(
                        [],
                        [],
                        marker="X",
                        linestyle="none",
                        color=colour,
                        markeredgecolor="black",
                        label=f"{name} ends at {tuple(path[-1])}",
                    )
                )
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
        ax.set_title(title if title is not None else f"{m.name} ({m.width}x{m.height})", fontsize=10)
        fig.savefig(out, format="png", dpi=150, bbox_inches="tight")
    finally:
        plt.close(fig)


def grid_steps(actions: Iterable[tuple[str, Sequence[str]]]) -> list[Any]:
    """A robot-domain plan (``("move-north", ())``, ``("push-west", ("s",))``) as
    :class:`sinergy.gridsearch.Step` s. Raises :class:`ValueError` on another operator."""
    from .gridsearch import DIRECTIONS, Step

    steps = []
    for name, args in actions:
        kind, _, direction = name.partition("-")
        if kind not in ("move", "push") or direction not in DIRECTIONS or len(args) > 1:
            raise ValueError(f"({' '.join((name, *args))}) is not a robot-navigation step")
        robot = _ROBOTS.get(args[0], -1) if args else 0
        if robot < 0:
            raise ValueError(f"({' '.join((name, *args))}): unknown robot {args[0]}")
        steps.append(Step(robot, direction, kind == "push"))
    return steps


def draw_actions(m: GridMap, actions: Iterable[tuple[str, Sequence[str]]], out: str | Path) -> None:
    """Draw a robot-domain plan on ``m``: replays it (:func:`sinergy.gridsearch.replay`), then
    :func:`draw_plan` with the paths and the blocks at the end, titled with the plan's length."""
    from .gridsearch import replay

    steps = grid_steps(actions)
    paths, blocks = replay(m, steps)
    draw_plan(m, paths, blocks, out, title=f"{m.name} ({m.width}x{m.height}): plan of {len(steps)} steps")

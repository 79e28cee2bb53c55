"""Write the built-in BRNP instances (``src/sinergy/instances/brnp-*.brnp``), reproducibly.

    python benchmarks/make_brnp.py            # rewrites the three files (seeded: same bytes)

* ``BRNP-small``: 8x8, 3 objects, 6 blocks;
* ``BRNP-medium``: 20x20, 5 objects, 60 blocks (15 %);
* ``BRNP-large``: 100x100, 10 objects, the 18 blocks of RNP-8 (``shared/benchmarks/paper/maps/
  rnp-8.map``): the robot starts walled in at (0, 0) and must push its way out, and one object
  goes to (99, 99), walled in the same way.

Objects and destinations are drawn at random (seeded) among the free cells the robot can reach
without pushing (from outside the start's wall for the large one), so that every instance is
solvable; the small and medium grids are checked to leave every cell connected.
"""

from __future__ import annotations

import random
import sys
from collections import deque
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from sinergy.domains.brnp import BriefcaseMap, format_brnp  # noqa: E402
from sinergy.io.instances import find_shared  # noqa: E402
from sinergy.io.maps import GridMap, read_map  # noqa: E402

OUT = HERE.parent / "src" / "sinergy" / "instances"
Cell = tuple[int, int]


def reachable(width: int, height: int, blocks: frozenset[Cell], start: Cell) -> set[Cell]:
    seen, todo = {start}, deque([start])
    while todo:
        x, y = todo.popleft()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            c = (nx, ny)
            if 0 <= nx < width and 0 <= ny < height and c not in blocks and c not in seen:
                seen.add(c)
                todo.append(c)
    return seen


def random_grid(name: str, side: int, n_blocks: int, rng: random.Random) -> GridMap:
    """A grid with ``n_blocks`` random blocks that leave every free cell connected, robot at (0, 0)."""
    while True:
        cells = [(x, y) for x in range(side) for y in range(side) if (x, y) != (0, 0)]
        blocks = frozenset(rng.sample(cells, n_blocks))
        if len(reachable(side, side, blocks, (0, 0))) == side * side - n_blocks:
            return GridMap(name, side, side, blocks, ((0, 0),), ((0, 0),))


def place(m: GridMap, count: int, rng: random.Random, free: set[Cell]) -> tuple[tuple[str, Cell, Cell], ...]:
    cells = sorted(free - {m.starts[0]})
    picked = rng.sample(cells, 2 * count)
    return tuple((f"o{i + 1}", picked[2 * i], picked[2 * i + 1]) for i in range(count))


def main() -> None:
    rng = random.Random(6)
    small = random_grid("brnp-small", 8, 6, rng)
    medium = random_grid("brnp-medium", 20, 60, rng)
    shared = find_shared()
    if shared is None:
        sys.exit("no shared benchmarks folder: set SINERGY_SHARED")
    rnp8 = read_map(shared / "paper" / "maps" / "rnp-8.map")
    large = GridMap("brnp-large", rnp8.width, rnp8.height, rnp8.blocks, rnp8.starts, rnp8.starts)
    instances = []
    for m, count, comment in (
        (small, 3, "BRNP-small: 8x8, 6 blocks, 3 objects"),
        (medium, 5, "BRNP-medium: 20x20, 60 blocks, 5 objects"),
    ):
        free = reachable(m.width, m.height, m.blocks, m.starts[0])
        instances.append((m, place(m, count, rng, free), comment))
    # the large one: outside the start's wall, plus one object for the walled-in corner (99, 99)
    outside = reachable(large.width, large.height, large.blocks, (50, 50))
    objects = list(place(large, 9, rng, outside))
    objects.append(("o10", rng.choice(sorted(outside)), rnp8.goals[0]))
    instances.append((large, tuple(objects), "BRNP-large: 100x100, the 18 blocks of RNP-8, 10 objects"))
    for m, objs, comment in instances:
        path = OUT / f"{m.name}.brnp"
        path.write_text(format_brnp(BriefcaseMap(m, objs), comment))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()

"""Merge the output folders of several ``sinergy experiments`` invocations into one report.

    python benchmarks/merge_experiments.py DIR [DIR ...] --out OUT [--title TEXT] [--note TEXT]

The paper's full protocol (10 seeds × 1000 generations × 200 individuals) takes hours on the
100 × 100 grids, so it runs instance by instance (``--instances``), each into its own folder.
This writes ``OUT/results.csv`` and ``OUT/convergence.csv`` (the folders' rows, in the order
given), ``OUT/report.md`` (the folders' table rows under one heading per table, with each
folder's settings line) and ``OUT/convergence.png``, drawn from the merged medians with the
panels of ``sinergy experiments``. Nothing is re-run or re-computed: every figure is the
folder's own.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from pathlib import Path

from sinergy.app.experiments import draw_panels


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def tables(report: str) -> dict[str, tuple[list[str], list[str]]]:
    """The report's tables: heading -> (the header and rule lines, the row lines)."""
    out: dict[str, tuple[list[str], list[str]]] = {}
    heading = None
    for line in report.splitlines():
        if line.startswith("## "):
            heading = line
            out[heading] = ([], [])
        elif heading is not None and line.startswith("|"):
            head, rows = out[heading]
            (head if len(head) < 2 else rows).append(line)
    return out


def settings_line(report: str) -> str:
    """The report's line that says what was run (``200 individuals × …``)."""
    for line in report.splitlines():
        if re.match(r"\d+ individuals ×", line):
            return line
    return ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", type=Path, metavar="DIR")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--title", default="SINERGY's Section 6 experiments, regenerated")
    ap.add_argument("--note", default="", help="a paragraph under the title (how the folders were made)")
    args = ap.parse_args()
    for d in args.dirs:
        for name in ("results.csv", "report.md"):
            if not (d / name).is_file():
                raise SystemExit(f"{d}: no {name}")
    args.out.mkdir(parents=True, exist_ok=True)

    header, results = None, []
    conv_header, conv = None, []
    merged: dict[str, tuple[list[str], list[str]]] = {}
    lines = []
    for d in args.dirs:
        h, rows = read_csv(d / "results.csv")
        if header is not None and h != header:
            raise SystemExit(f"{d}/results.csv: columns differ from the first folder's")
        header = h
        results += rows
        if (d / "convergence.csv").is_file():
            ch, crows = read_csv(d / "convergence.csv")
            conv_header = conv_header or ch
            conv += crows
        report = (d / "report.md").read_text()
        lines.append(f"* `{d.name}`: {settings_line(report)}")
        for heading, (head, rows) in tables(report).items():
            if heading not in merged:
                merged[heading] = (head, [])
            merged[heading][1].extend(rows)
    assert header is not None
    with (args.out / "results.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(results)
    text = [f"# {args.title}", ""]
    if args.note:
        text += [args.note, ""]
    text += [f"Merged by `benchmarks/merge_experiments.py` from {len(args.dirs)} folders, {len(results)} runs:", ""]
    text += lines
    text += [
        "",
        "Generations count from 1 (the initial population). Lengths and times are medians over the solved runs;"
        " 'median s' is the whole run. Peers: `shared/benchmarks/paper/RESULTS.md` (Fast Downward lama-first,"
        " pyperplan gbf+hFF; time / length, 120 s limit).",
        "",
    ]
    for heading, (head, rows) in merged.items():
        text += ["", heading, "", *head, *rows]
    if conv_header is not None:
        with (args.out / "convergence.csv").open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(conv_header)
            writer.writerows(conv)
        text += ["", "![median best and mean fitness per generation](convergence.png)"]
        draw(conv_header, conv, results, header, args.out / "convergence.png")
    (args.out / "report.md").write_text("\n".join(text) + "\n")
    print(f"wrote {args.out}/report.md, results.csv ({len(results)} runs), convergence.csv, convergence.png")
    return 0


def draw(
    conv_header: list[str], conv: list[list[str]], results: list[list[str]], header: list[str], path: Path
) -> None:
    """One panel per instance and encoding, as ``sinergy experiments`` draws them (from the medians
    per generation: the generations of a group are 1, 2, … in order)."""
    col = {name: i for i, name in enumerate(conv_header)}
    rc = {name: i for i, name in enumerate(header)}
    seeds: dict[tuple[str, str], int] = {}
    for r in results:
        key = (r[rc["instance"]], r[rc["encoding"]])
        seeds[key] = seeds.get(key, 0) + 1
    groups: dict[tuple[str, str], tuple[list[float], list[float]]] = {}
    for r in conv:
        best, mean = groups.setdefault((r[col["instance"]], r[col["encoding"]]), ([], []))
        best.append(float(r[col["median_best_fitness"]]))
        mean.append(float(r[col["median_mean_fitness"]]))
    panels = [(f"{i} ({e}), {seeds.get((i, e), 0)} seeds", b, m) for (i, e), (b, m) in groups.items()]
    draw_panels(panels, path)


if __name__ == "__main__":
    sys.exit(main())

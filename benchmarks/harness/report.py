"""The report of a sweep: ``report.md`` with, per suite, coverage per domain, every instance, and two PNGs
beside it (a log-log scatter of time to the first plan, sinergy against each peer, and a cactus plot).

Every report starts with what made it: the command, the commit, the machine (CPU model, cores),
the load at the runs' starts and the date; then what each planner row ran, exactly. A run's time
to its first plan is the modification time of its first plan file minus its launch, on the wall
clock (the whole process: interpreter start-up, parsing, grounding included), for every planner.
"""

from __future__ import annotations

import datetime
import json
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

SOLVED = "solved"


def _num(x: str | None) -> float | None:
    try:
        return float(x) if x not in (None, "") else None
    except ValueError:
        return None


def fmt_s(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.2f}" if x < 10 else (f"{x:.1f}" if x < 100 else f"{x:.0f}")


def _instances(rows: Sequence[dict[str, str]]) -> list[tuple[str, str, str]]:
    """(domain, problem, formulation) in order, each instance's Python formulation beside its PDDL one."""
    seen: dict[tuple[str, str, str], None] = {}
    for r in rows:
        seen.setdefault((r["domain"], r["problem"], r["formulation"]), None)
    return sorted(seen, key=lambda k: (k[0], _natural(k[1]), k[2] != "python"))


def _natural(name: str) -> tuple[Any, ...]:
    import re

    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def _cell(rs: list[dict[str, str]]) -> str:
    """One planner on one instance: solved seeds, median time to the first plan and plan length, or why not."""
    if not rs:
        return ""
    if rs[0]["status"] == "missing":
        return "missing"
    ok = [r for r in rs if r["status"] == SOLVED]
    if not ok:
        statuses = sorted({r["status"] for r in rs})
        return "/".join(statuses)
    t = statistics.median(_num(r["first_plan_s"]) or 0.0 for r in ok)
    first = statistics.median(int(r["first_length"]) for r in ok)
    final = statistics.median(int(r["final_length"]) for r in ok)
    seeds = f"{len(ok)}/{len(rs)} " if len(rs) > 1 else ""
    lengths = f"{first:g}" if final == first else f"{first:g}→{final:g}"
    bad = sum(r["status"] == "invalid" for r in rs)
    return f"{seeds}{fmt_s(t)} s / {lengths}" + (f" ({bad} invalid)" if bad else "")


def coverage_table(rows: Sequence[dict[str, str]], planners: Sequence[str]) -> list[str]:
    """Instances solved per domain and formulation (a seeded planner: by more than half its seeds)."""
    lines = ["| domain | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    groups: dict[tuple[str, str], list[tuple[str, str, str]]] = {}
    for inst in _instances(rows):
        groups.setdefault((inst[0], inst[2]), []).append(inst)
    totals = dict.fromkeys(planners, 0)
    total = 0
    for (domain, form), insts in groups.items():
        cells = []
        for p in planners:
            solved, ran = 0, 0
            for inst in insts:
                rs = [r for r in rows if (r["domain"], r["problem"], r["formulation"]) == inst and r["planner"] == p]
                if not rs:
                    continue
                ran += 1
                if rs[0]["status"] == "missing":
                    ran = -1
                    break
                solved += sum(r["status"] == SOLVED for r in rs) * 2 > len(rs)
            cells.append("missing" if ran < 0 else (f"{solved}/{ran}" if ran else ""))
            totals[p] += max(solved, 0) if ran > 0 else 0
        total += len(insts)
        lines.append(f"| {domain} ({form}) | " + " | ".join(cells) + " |")
    lines.append(f"| **all** ({total}) | " + " | ".join(str(totals[p]) for p in planners) + " |")
    return lines


def instance_table(rows: Sequence[dict[str, str]], planners: Sequence[str]) -> list[str]:
    lines = ["| instance | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    for inst in _instances(rows):
        cells = [
            _cell([r for r in rows if (r["domain"], r["problem"], r["formulation"]) == inst and r["planner"] == p])
            for p in planners
        ]
        lines.append(f"| {inst[0]}/{inst[1]} ({inst[2]}) | " + " | ".join(cells) + " |")
    return lines


def memory_table(rows: Sequence[dict[str, str]], planners: Sequence[str]) -> list[str]:
    """Per instance and planner: the median peak RSS of the run's largest process (MB), solved or not."""
    lines = ["| instance | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    for inst in _instances(rows):
        cells = []
        for p in planners:
            rs = [r for r in rows if (r["domain"], r["problem"], r["formulation"]) == inst and r["planner"] == p]
            mbs = [x for x in (_num(r.get("peak_mb")) for r in rs) if x is not None]
            cells.append(f"{statistics.median(mbs):.0f}" if mbs else "")
        lines.append(f"| {inst[0]}/{inst[1]} ({inst[2]}) | " + " | ".join(cells) + " |")
    return lines


def unchecked_lines(rows: Sequence[dict[str, str]]) -> list[str]:
    """What VAL did not check, said: the runs whose plans ``sinergy validate`` checked because VAL's parser
    cannot read the problem file, and any plan left unchecked."""
    by_validate = [r for r in rows if r.get("val", "").startswith("unchecked: VAL's parser")]
    other = [r for r in rows if r.get("val", "").startswith("unchecked") and r not in by_validate]
    lines = []
    if by_validate:
        names = sorted({r["problem"] for r in by_validate}, key=_natural)
        valid = sum(r["val"].endswith("sinergy validate: valid") for r in by_validate)
        lines += [
            f"Not checked by VAL: its parser cannot read the problem files of {', '.join(names)}; the plans of"
            f" those {len(by_validate)} runs were checked by `sinergy validate` instead (the project's own"
            f" step-by-step check of the plan against the same PDDL, not its simulator): {valid} valid"
            + (", the others invalid and counted so." if valid < len(by_validate) else "."),
            "",
        ]
    lines += [
        f"- unchecked: {r['domain']}/{r['problem']} ({r['formulation']}) {r['planner']}: {r['val']}" for r in other
    ]
    return lines + ([""] if other else [])


def _first_times(rows: Sequence[dict[str, str]], planner: str) -> dict[tuple[str, str, str], float | None]:
    """Per instance: the median time to the first plan over the runs (None: not solved by most runs)."""
    out: dict[tuple[str, str, str], list[dict[str, str]]] = {}
    for r in rows:
        if r["planner"] == planner and r["status"] != "missing":
            out.setdefault((r["domain"], r["problem"], r["formulation"]), []).append(r)
    times: dict[tuple[str, str, str], float | None] = {}
    for k, rs in out.items():
        ts = sorted((_num(r["first_plan_s"]) or 0.0) if r["status"] == SOLVED else float("inf") for r in rs)
        t = statistics.median(ts)
        times[k] = None if t == float("inf") else t
    return times


def plots(rows: Sequence[dict[str, str]], planners: Sequence[str], limit: float, folder: Path, stem: str) -> list[str]:
    """The scatter and cactus PNGs of one suite; their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []
    ours = [p for p in planners if p.startswith("sinergy")]
    peers = [
        p
        for p in planners
        if not p.startswith("sinergy") and any(r["status"] != "missing" for r in rows if r["planner"] == p)
    ]
    if ours and peers:
        mine = _first_times(rows, ours[0])
        fig, ax = plt.subplots(figsize=(6, 6))
        fail = limit * 2
        for i, peer in enumerate(peers):
            colour = f"C{i % 10}"
            theirs = _first_times(rows, peer)
            keys = [k for k in theirs if k[2] == "pddl" and k in mine]
            xs = [theirs[k] or fail for k in keys]
            ys = [mine[k] or fail for k in keys]
            ax.scatter(xs, ys, label=f"{peer} (sinergy on the PDDL)", alpha=0.75, s=28, color=colour)
            twins = [k for k in theirs if k[2] == "pddl" and (k[0], k[1], "python") in mine]
            if twins:  # the same instance, sinergy on its Python domain: shown beside, never instead
                xs = [theirs[k] or fail for k in twins]
                ys = [mine[(k[0], k[1], "python")] or fail for k in twins]
                ax.scatter(
                    xs, ys, label=f"{peer} (sinergy on the Python domain)", alpha=0.75, s=36, marker="x", color=colour
                )
        lo = 0.05
        ax.plot([lo, fail * 1.2], [lo, fail * 1.2], color="grey", lw=0.8)
        ax.axhline(limit, color="red", lw=0.6, ls=":")
        ax.axvline(limit, color="red", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lo, fail * 1.2)
        ax.set_ylim(lo, fail * 1.2)
        ax.set_xlabel("peer: seconds to first plan (whole process)")
        ax.set_ylabel(f"{ours[0]}: seconds to first plan (whole process, median over seeds)")
        ax.text(0.04, 0.96, "above the diagonal: the peer was faster", transform=ax.transAxes, fontsize=7, va="top")
        ax.text(0.96, 0.04, "below: sinergy was faster", transform=ax.transAxes, fontsize=7, ha="right")
        ax.set_title(f"{stem}: time to first plan (unsolved at {fail:g} s; limit {limit:g} s dotted)", fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
        name = f"{stem}-scatter.png"
        fig.savefig(folder / name, dpi=110, bbox_inches="tight")
        plt.close(fig)
        made.append(name)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    most = 0
    for p in planners:
        found = _first_times(rows, p)
        most = max(most, len(found))
        times = sorted(t for t in found.values() if t is not None)
        if times:  # from 0 solved at the first time, a step up at each, on to the limit
            xs, ys = [times[0], *times, limit], [0, *range(1, len(times) + 1), len(times)]
            ax.step(xs, ys, where="post", marker=".", label=f"{p} ({len(times)} of {len(found)})")
    ax.set_ylim(0, most + 0.5)
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_xscale("log")
    ax.set_xlabel("seconds to first plan (whole process)")
    ax.set_ylabel("instances solved")
    ax.set_title(f"{stem}: cactus plot (limit {limit:g} s)", fontsize=9)
    if ax.get_lines():
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    name = f"{stem}-cactus.png"
    fig.savefig(folder / name, dpi=110, bbox_inches="tight")
    plt.close(fig)
    made.append(name)
    return made


def head(meta: dict[str, Any], rows: Sequence[dict[str, str]], labels: dict[str, str], note: str) -> list[str]:
    m = meta.get("machine", {})
    cfg = meta.get("config", {})
    loads = [x for x in (_num(r.get("load_start")) for r in rows) if x is not None]
    loaded = sum(r.get("loaded") == "True" for r in rows)
    redone = sum(int(r.get("attempts") or 1) - 1 for r in rows)
    load = (
        f"min {min(loads):.2f}, median {statistics.median(loads):.2f}, max {max(loads):.2f}"
        if loads
        else "not recorded"
    )
    lines = [
        f"Command: `{meta.get('command', '?')}`",
        "",
        f"Commit: `{cfg.get('commit', '?')}` · sweep `{meta.get('sweep', '?')}` · started {meta.get('started', '?')},"
        f" reported {datetime.datetime.now().isoformat(timespec='seconds')}",
        "",
        f"Machine: {m.get('cpu', '?')}, {m.get('cores', '?')} cores, {m.get('memory', '?')}, {m.get('os', '?')},"
        f" Python {m.get('python', '?')}",
        "",
        f"Limits: {cfg.get('seconds', '?')} s wall and {cfg.get('memory_mb', '?')} MB address space per run, one run at"
        f" a time pinned to core(s) {cfg.get('cpus', '?')} (the all-cores row: every core); sinergy"
        f" {cfg.get('seeds', '?')} seed(s).",
        "",
        f"Load (1-minute average at each run's start): {load}; runs redone because they started above"
        f" {cfg.get('max_load', '?')}: {redone}; rows whose last attempt still started above it: {loaded}/{len(rows)}.",
        "",
    ]
    if note:
        lines += [note, ""]
    lines += ["Planners (each a subprocess; time = whole process, to its first plan file):", ""]
    versions = meta.get("versions", {})
    lines += [f"- `{k}`: {v}" + (f" — {versions[k]}" if versions.get(k) else "") for k, v in labels.items()]
    lines += [
        "",
        "Cells: seeds solved (sinergy) · median seconds to the first plan / its length (→ the final plan's length for"
        " anytime rows); otherwise the status (timeout, memory, unsolvable, unsolved, unsupported, crash, invalid"
        " = a plan VAL rejected, missing = not installed here). Every plan of every run was checked by VAL, but"
        " where a suite's section says VAL could not read the problem file (those were checked by"
        " `sinergy validate`).",
        "",
    ]
    return lines


def write_report(folder: Path, rows: Sequence[dict[str, str]], labels: dict[str, str], note: str = "") -> Path:
    meta = json.loads((folder / "sweep.json").read_text())
    limit = float(meta.get("config", {}).get("seconds", 60))
    planners = [p for p in labels if any(r["planner"] == p for r in rows)]
    lines = ["# Harness sweep", "", *head(meta, rows, labels, note)]
    for suite in sorted({r["suite"] for r in rows}):
        sr = [r for r in rows if r["suite"] == suite]
        here = [p for p in planners if any(r["planner"] == p for r in sr)]
        lines += [f"## {suite}", "", "Coverage (instances solved):", "", *coverage_table(sr, here), ""]
        lines += ["Every instance:", "", *instance_table(sr, here), ""]
        lines += unchecked_lines(sr)
        lines += ["Peak memory (MB: the run's largest process, median over seeds):", "", *memory_table(sr, here), ""]
        for name in plots(sr, here, limit, folder, suite):
            lines += [f"![{name}]({name})", ""]
        bad = [r for r in sr if r["status"] in ("invalid", "crash")]
        if bad:
            lines += ["Invalid plans and crashes:", ""]
            lines += [
                f"- {r['domain']}/{r['problem']} ({r['formulation']}) {r['planner']}: {r['status']}: {r['note']}"
                for r in bad
            ]
            lines.append("")
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path

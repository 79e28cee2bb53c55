"""What a solve shows and writes: the live progress, the plan text, the summary line, the files.

The plan goes to stdout in IPC format (and to ``--plan-file``), the one-line summary to stderr,
and with ``--json`` the result beside the plan and its verdict. :class:`Outputs` says where,
independently of how the options were given (the command line, ``sinergy demo``).
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..gp.fitness import WORST
from ..gp.run import GenerationStats, Result
from ..model.plan import Action, format_plan
from ..solving.hierarchy import HierarchySolution

__all__ = ["Outputs", "Progress", "levels_text", "plan_text", "summary", "write_outputs"]


@dataclass(frozen=True, slots=True)
class Outputs:
    """Where a solve's outputs go besides stdout and stderr, and whether progress is shown."""

    plan_file: str | None = None
    json: str | None = None
    progress: bool = True


def fmt(x: float) -> str:
    if x == WORST:
        return "inf"
    return str(int(x)) if float(x).is_integer() else f"{x:.4g}"


class Progress:
    """A live progress display on stderr (tqdm): generation, best fitness, length, evals/s."""

    def __init__(self, total: int | None, enabled: bool) -> None:
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, file=sys.stderr, unit="gen", dynamic_ncols=True, leave=False)
        self._last = 0

    def __call__(self, stats: GenerationStats) -> None:
        if self.bar is None:
            return
        self.bar.update(stats.generation - self._last)
        self._last = stats.generation
        rate = stats.evaluations / stats.seconds if stats.seconds > 0 else 0.0
        self.bar.set_postfix_str(
            f"best {fmt(stats.best_fitness)}{' solved' if stats.best_solved else ''}"
            f" len {stats.best_length} {rate:,.0f} evals/s",
            refresh=False,
        )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def summary(result: Result, plan: list[Action], confirmed: bool, why: str | None, cost: float | None = None) -> str:
    tail = (
        f"{result.evaluations:,} evaluations, {result.generations} generations, {result.seconds:.2f} s"
        f" (stopped: {result.stopped})"
    )
    if confirmed:
        return (
            f"solved: first solution at generation {result.first_solution_generation}"
            f" (length {result.first_solution_length}), best plan length {len(plan)}"
            f"{'' if cost is None else f', cost {fmt(cost)}'}; {tail}"
        )
    return f"not solved: best fitness {fmt(result.evaluation.fitness)}, plan length {len(plan)}; {tail}" + (
        f"; {why}" if why and result.solved else ""
    )


def plan_text(plan: list[Action], confirmed: bool, result: Result, cost: float | None = None) -> str:
    text = format_plan(plan, cost)
    if not confirmed:
        text = f"; not a solution: best fitness {fmt(result.evaluation.fitness)} (goals not all reached)\n" + text
    return text


def write_outputs(
    outputs: Outputs,
    label: tuple[str, str],
    text: str,
    summary: str,
    plan: list[Action],
    confirmed: bool,
    cost: float,
    json_fields: dict[str, Any],
) -> None:
    """A solve's outputs: the plan text on stdout (and ``plan_file``), the summary on stderr,
    and with ``json`` the result (``json_fields`` beside the plan and the verdict)."""
    sys.stdout.write(text)
    sys.stdout.flush()
    if outputs.plan_file:
        Path(outputs.plan_file).write_text(text)
    print(summary, file=sys.stderr)
    if outputs.json:
        payload = {
            "domain": label[0],
            "problem": label[1],
            "validated": confirmed,
            "plan": ["(" + " ".join((n, *a)) + ")" for n, a in plan],
            **json_fields,
            "plan_cost": cost,
            "solved": confirmed,
        }
        Path(outputs.json).write_text(json.dumps(payload, indent=1) + "\n")


def levels_text(solution: HierarchySolution) -> str:
    """``--show-levels``: every plan made above the lowest level, and which lowest-level steps
    refine which step, as IPC comment lines (the output stays a valid plan file)."""
    names = solution.levels
    lines = [f"; levels: {' > '.join(names)} (the plan below is at level {names[-1]})"]
    for p in solution.plans:
        again = "" if p.attempt == 0 else f", re-planned from step {p.at + 1}"
        lines.append(f"; {names[p.level]} plan {p.attempt + 1}{again}: {len(p.actions)} steps")
        lines += [f";   {i}. {a}" for i, a in enumerate(p.actions, 1)]
    lines.append(f"; which {names[-1]} steps refine which step:")
    width = max((len(s.step) + 2 * s.level for s in solution.segments), default=0)
    for s in solution.segments:
        span = f"step {s.start + 1}" if s.end == s.start + 1 else f"steps {s.start + 1}-{s.end}"
        if s.end == s.start:
            span = "no step"
        label = ("  " * s.level + s.step).ljust(width)
        lines.append(f";   {label}  {names[s.level]} plan {s.attempt + 1}: {span}{'' if s.done else ' (failed)'}")
    return "\n".join(lines) + "\n"

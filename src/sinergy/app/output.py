"""What a solve shows and writes: the live progress, the plan text, the summary line, the files.

The plan goes to stdout in IPC format (and to ``--plan-file``), the one-line summary to stderr,
and with ``--json`` the result beside the plan and its verdict. :class:`Outputs` says where,
independently of how the options were given (the command line, ``sinergy demo``).

The files (``--plan-file``, ``--json``, ``--draw``) are checked before the run
(:func:`prepare_outputs`: a folder that exists, a path that is not a folder nor an input, a
folder that takes a new file), and a file an earlier run left there is removed then: a file
present after the command was written by it. With ``--anytime`` the plan file's numbered
siblings ``PLAN.1``, ``PLAN.2``, … are removed too, and written again as the run finds better
plans (:class:`AnytimePlans`). Each is written whole or not at all
(:func:`write_atomically`: a temporary file beside it, renamed over it), before stdout, and
whatever happens to stdout (a closed pipe: ``sinergy solve … | head -1``).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import stat
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..api import Improvement
from ..errors import InputError
from ..gp.fitness import WORST
from ..gp.run import GenerationStats, Result
from ..model.plan import Action, format_plan
from ..solving.hierarchy import HierarchySolution

__all__ = [
    "AnytimePlans",
    "Outputs",
    "Progress",
    "levels_text",
    "numbered_plans",
    "plan_text",
    "prepare_outputs",
    "stdout_for_the_plan",
    "summary",
    "write_atomically",
    "write_outputs",
]


@dataclass(frozen=True, slots=True)
class Outputs:
    """Where a solve's outputs go besides stdout and stderr, and whether progress is shown."""

    plan_file: str | None = None
    json: str | None = None
    progress: bool = True
    draw: str | None = None
    anytime: bool = False  # also PLAN.1, PLAN.2, … beside plan_file (:class:`AnytimePlans`)

    def files(self) -> list[tuple[str, str]]:
        """(option, path) of every file asked for."""
        named = (("--plan-file", self.plan_file), ("--json", self.json), ("--draw", self.draw))
        return [(option, path) for option, path in named if path]


def _is_special(path: Path) -> bool:
    """An existing path that is not a regular file (``/dev/null``, a FIFO): written in place."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def prepare_outputs(outputs: Outputs, inputs: Iterable[str] = ()) -> None:
    """Before a run: check that every output file can be written, and remove the ones an
    earlier run left (see the module's docstring). A bad path is an :class:`InputError`
    naming the option and the path: a missing folder, a folder, an input file (``inputs``:
    the domain and problem arguments, for those that are files), two options on one path, or
    a folder that refuses a new file."""
    given = [Path(i) for i in inputs]
    inputs_real = {os.path.realpath(i) for i in given if i.is_file()}
    seen: dict[str, str] = {}
    for option, name in outputs.files():
        path = Path(name)
        real = os.path.realpath(path)
        if path.is_dir():
            raise InputError(f"{option}: {name} is a folder, not a file")
        if real in inputs_real:
            raise InputError(f"{option}: {name} is an input of this command: it would be overwritten")
        if real in seen:
            raise InputError(f"{option}: {name} is also the file of {seen[real]}")
        seen[real] = option
        if _is_special(path):
            continue
        folder = Path(real).parent
        if not folder.exists():
            raise InputError(f"{option}: {name}: no such folder {folder}")
        if not folder.is_dir():
            raise InputError(f"{option}: {name}: {folder} is not a folder")
        try:
            probe = _temporary(Path(real))
            os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
            os.unlink(probe)
        except OSError as error:
            raise InputError(f"{option}: cannot write {name}: {error.strerror}") from None
    numbered = numbered_plans(outputs.plan_file) if outputs.anytime and outputs.plan_file else []
    for path in numbered:
        if os.path.realpath(path) in inputs_real:
            raise InputError(f"--anytime: {path} is an input of this command: PLAN.N files would overwrite it")
    for _, name in outputs.files():
        path = Path(os.path.realpath(name))
        if not _is_special(path):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()  # an earlier run's: never left to be read as this run's
    for path in numbered:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()  # an earlier anytime run's PLAN.N: this run numbers from 1 again


def numbered_plans(plan_file: str) -> list[Path]:
    """The files ``PLAN.1``, ``PLAN.2``, … beside ``plan_file`` (any number, in order)."""
    base = Path(os.path.realpath(plan_file))
    pattern = re.compile(re.escape(base.name) + r"\.([0-9]+)")
    try:
        found = [(int(m.group(1)), p) for p in base.parent.iterdir() if (m := pattern.fullmatch(p.name))]
    except OSError:
        return []
    return [p for _, p in sorted(found) if not p.is_dir()]


class AnytimePlans:
    """``--anytime``: each improvement (a solution re-simulated from the initial state, strictly
    better than the one before: cost, then length) written to ``PLAN.N``, N = 1, 2, …, whole or
    not at all (:func:`write_atomically`), as it is found; :attr:`written` lists them as the JSON
    log does (the improvement's fields, its file and its plan)."""

    def __init__(
        self, plan_file: str, has_costs: bool, guard: Callable[[], contextlib.AbstractContextManager[Any]] | None = None
    ) -> None:
        self.plan_file = plan_file
        self.has_costs = has_costs
        self.guard = guard or contextlib.nullcontext  # the command line's: no signal cuts a write short
        self.written: list[dict[str, Any]] = []

    def __call__(self, found: Improvement) -> None:
        path = f"{self.plan_file}.{len(self.written) + 1}"
        plan = ["(" + " ".join((n, *a)) + ")" for n, a in found.plan]
        with self.guard():
            _write_text(path, format_plan(found.plan, found.cost if self.has_costs else None))
            self.written.append({**found.to_json(), "plan_file": path, "plan": plan})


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


def _temporary(path: Path) -> Path:
    """A fresh name beside ``path``, with its suffix (a writer may choose its format by it)."""
    return path.with_name(f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}")


def write_atomically(path: str | Path, write: Callable[[Path], None]) -> None:
    """``write(temporary)`` a file beside ``path``, then rename it to ``path``: readers see the
    old file (or none) or the whole new one, never half of it. A path that is not a regular
    file (``/dev/null``) is written in place; a symbolic link's target is replaced."""
    target = Path(os.path.realpath(path))
    if _is_special(target):
        write(target)
        return
    temporary = _temporary(target)
    try:
        write(temporary)
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise


def _write_text(path: str | Path, text: str) -> None:
    def write(file: Path) -> None:
        with open(file, "w", encoding="utf-8") as out:
            out.write(text)
            out.flush()
            if stat.S_ISREG(os.fstat(out.fileno()).st_mode):
                os.fsync(out.fileno())  # on disk before it takes the name

    write_atomically(path, write)


def emit(stream: Any, text: str) -> bool:
    """Write ``text`` to stdout or stderr; False when its reader is gone (a closed pipe). A
    stream found closed is pointed at the null device, so that nothing fails on it later."""
    try:
        stream.write(text)
        stream.flush()
        return True
    except (BrokenPipeError, ValueError):  # the reader closed the pipe; stream closed
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
        return False


def write_outputs(
    outputs: Outputs,
    label: tuple[str, str],
    text: str,
    summary: str,
    plan: list[Action],
    confirmed: bool,
    cost: float,
    json_fields: dict[str, Any],
    stdout: Any = None,
) -> None:
    """A solve's outputs: ``plan_file`` and with ``json`` the result (``json_fields`` beside the
    plan and the verdict), each written atomically; then the plan text on ``stdout`` (None:
    ``sys.stdout``) and the summary on stderr (a closed stdout or stderr loses only what went there)."""
    if outputs.plan_file:
        _write_text(outputs.plan_file, text)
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
        _write_text(outputs.json, json.dumps(payload, indent=1) + "\n")
    emit(stdout or sys.stdout, text)
    emit(sys.stderr, summary + "\n")


@contextlib.contextmanager
def stdout_for_the_plan() -> Iterator[Any]:
    """A stream to stdout for the plan alone: meanwhile whatever else is written to stdout
    (``sys.stdout``, or file descriptor 1 by a library's threads and child processes: Ray's
    ``(raylet) A worker died …``) goes to stderr. Restored at the end."""
    saved = sys.stdout
    try:
        fd = saved.fileno()
        err = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (captured): Python-level only
        sys.stdout = sys.stderr
        try:
            yield saved
        finally:
            sys.stdout = saved
        return
    with contextlib.suppress(OSError, ValueError):
        saved.flush()
    kept = os.dup(fd)
    os.dup2(err, fd)
    plan = os.fdopen(os.dup(kept), "w", encoding=getattr(saved, "encoding", None) or "utf-8")
    sys.stdout = sys.stderr
    try:
        yield plan
    finally:
        with contextlib.suppress(OSError, ValueError):
            plan.close()
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.flush()
        os.dup2(kept, fd)
        os.close(kept)
        sys.stdout = saved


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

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
(:func:`write_atomically`: a temporary file beside it, renamed over it, never over a FIFO or
a device). The plan is printed first, then the files are written: whatever fails (a full
stdout or disk, a file-size limit, a folder removed during the run) loses only what went
there, and each failure is one line naming the stream or the file (:func:`write_outputs`);
the command's exit status is then 4 (:mod:`sinergy.app.cli`).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import stat
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..gp.fitness import WORST
from ..gp.run import GenerationStats, Result
from ..io.files import check_output, is_null_device, kind_of, replace_checked
from ..model.plan import Action, format_plan

if TYPE_CHECKING:  # a hierarchy's run imports it; a plain one need not (4 ms of the start)
    from ..solving.hierarchy import HierarchySolution

if TYPE_CHECKING:
    from ..api import Improvement  # the type only: writing plans needs none of the library

__all__ = [
    "AnytimePlans",
    "Outputs",
    "Progress",
    "levels_text",
    "numbered_plans",
    "plan_text",
    "prepare_outputs",
    "print_failure",
    "report_failures",
    "standard_streams",
    "stdout_for_the_plan",
    "summary",
    "write_atomically",
    "write_file",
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
    """An existing path that is not a regular file nor a folder (the null device, once checked)."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def prepare_outputs(outputs: Outputs, inputs: Iterable[str] = ()) -> None:
    """Before a run: check that every output file can be written, and remove the ones an
    earlier run left (see the module's docstring). A bad path is an :class:`InputError`
    naming the option and the path (:func:`~sinergy.io.files.check_output`: a folder, a FIFO,
    a device but the null device, a missing folder, a folder that refuses a new file), an
    input file (``inputs``: the domain and problem arguments, for those that are files), two
    options on one path, or with ``--anytime`` a ``PLAN.N`` that is not a regular file."""
    given = [Path(i) for i in inputs]
    inputs_real = {os.path.realpath(i) for i in given if i.is_file()}
    seen: dict[str, str] = {}
    for option, name in outputs.files():
        real = str(check_output(option, name))
        if real in inputs_real:
            raise InputError(f"{option}: {name} is an input of this command: it would be overwritten")
        if real in seen:
            raise InputError(f"{option}: {name} is also the file of {seen[real]}")
        seen[real] = option
    numbered = numbered_plans(outputs.plan_file, every_kind=True) if outputs.anytime and outputs.plan_file else []
    for path in numbered:
        if os.path.realpath(path) in inputs_real:
            raise InputError(f"--anytime: {path} is an input of this command: PLAN.N files would overwrite it")
        if not path.is_file():
            what = "a folder" if path.is_dir() else kind_of(path.stat().st_mode)
            raise InputError(f"--anytime: {path} is {what}: PLAN.N files would be written there")
    for _, name in outputs.files():
        path = Path(os.path.realpath(name))
        if not _is_special(path):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()  # an earlier run's: never left to be read as this run's
    for path in numbered:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()  # an earlier anytime run's PLAN.N: this run numbers from 1 again


def numbered_plans(plan_file: str, every_kind: bool = False) -> list[Path]:
    """The files ``PLAN.1``, ``PLAN.2``, … beside ``plan_file`` (any number, in order; with
    ``every_kind`` folders and other paths of those names too)."""
    base = Path(os.path.realpath(plan_file))
    pattern = re.compile(re.escape(base.name) + r"\.([0-9]+)")
    try:
        found = [(int(m.group(1)), p) for p in base.parent.iterdir() if (m := pattern.fullmatch(p.name))]
    except OSError:
        return []
    return [p for _, p in sorted(found) if every_kind or not p.is_dir()]


class AnytimePlans:
    """``--anytime``: each improvement (a solution re-simulated from the initial state, strictly
    better than the one before: cost, then length) written to ``PLAN.N``, N = 1, 2, …, whole or
    not at all (:func:`write_atomically`), as it is found; :attr:`written` lists them as the JSON
    log does (the improvement's fields, its file and its plan). A file that cannot be written
    (a full disk) does not stop the run: :attr:`failures` names it, and the command's exit
    status says so; :attr:`offered` counts the improvements handled, written or not."""

    def __init__(
        self, plan_file: str, has_costs: bool, guard: Callable[[], contextlib.AbstractContextManager[Any]] | None = None
    ) -> None:
        self.plan_file = plan_file
        self.has_costs = has_costs
        self.guard = guard or contextlib.nullcontext  # the command line's: no signal cuts a write short
        self.written: list[dict[str, Any]] = []
        self.failures: list[str] = []
        self.offered = 0

    def __call__(self, found: Improvement) -> None:
        self.offered += 1
        path = f"{self.plan_file}.{len(self.written) + 1}"
        plan = ["(" + " ".join((n, *a)) + ")" for n, a in found.plan]
        with self.guard():
            failure = write_file("--anytime", path, format_plan(found.plan, found.cost if self.has_costs else None))
            if failure is None:
                self.written.append({**found.to_json(), "plan_file": path, "plan": plan})
            else:
                self.failures.append(failure)


def fmt(x: float) -> str:
    """A number as the summary shows it (a Python int exactly: an exact plan cost)."""
    if isinstance(x, int):
        return str(x)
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
    # os.urandom(4).hex() is secrets.token_hex(4), without importing secrets (and hmac, base64)
    return path.with_name(f".{path.stem}.{os.getpid()}-{os.urandom(4).hex()}.tmp{path.suffix}")


def write_atomically(path: str | Path, write: Callable[[Path], None]) -> None:
    """``write(temporary)`` a file beside ``path``, then rename it to ``path``: readers see the
    old file (or none) or the whole new one, never half of it. The null device is written in
    place; any other path that is not a regular file is never replaced (an :class:`OSError`:
    :func:`~sinergy.io.files.replace_checked`); a symbolic link's target is replaced."""
    target = Path(os.path.realpath(path))
    if is_null_device(target):
        write(target)
        return
    temporary = _temporary(target)
    try:
        write(temporary)
        replace_checked(temporary, target)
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


def write_file(option: str, path: str, text: str) -> str | None:
    """Write ``text`` to ``path`` (atomically); None, or the failure in one line naming the
    option and the path (a full disk, a file-size limit, a folder removed or made read-only
    since the run began)."""
    try:
        _write_text(path, text)
    except OSError as error:
        return f"{option} {path}: cannot write it ({error.strerror or error})"
    return None


class _Closed(io.TextIOWrapper):
    """A standard stream that was closed when the command started (``>&-``): on the null
    device, so that nothing fails on it, and known as lost (:func:`print_failure`)."""


class _Guarded:
    """A standard stream that never fails its writer: when a write fails (``>/dev/full``,
    ``2>/dev/full``) the stream is pointed at the null device, the rest is dropped, and
    :attr:`failure` says why (the command's exit status then says so, for stdout); a closed
    pipe's ``BrokenPipeError`` still reaches the writer (its reader left on purpose)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self.failure: str | None = None

    def write(self, text: str) -> int:
        self._pass(text)
        return len(text)

    def flush(self) -> None:
        self._pass("")

    def _pass(self, text: str) -> None:
        if self.failure is not None:
            return
        try:
            self._stream.write(text)
            self._stream.flush()
        except BrokenPipeError:
            raise
        except (OSError, ValueError):
            self.failure = print_failure(self._stream, text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def standard_streams() -> None:
    """The command's own process, first thing: a standard stream closed when it started (fd 0,
    1 or 2: ``>&-``, ``2>&-``) is opened on the null device — else the first file opened would
    take its number, and what is meant for stdout would go into it — and ``sys.stdout`` then
    says it is lost (:class:`_Closed`); stdout and stderr become :class:`_Guarded`."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
            if fd == 1:
                sys.stdout = _Closed(open(1, "wb", closefd=False), encoding="utf-8")  # noqa: SIM115
            elif fd == 2:
                sys.stderr = _Closed(open(2, "wb", closefd=False), encoding="utf-8", line_buffering=True)  # noqa: SIM115
    if not isinstance(sys.stdout, _Closed | _Guarded):
        sys.stdout = _Guarded(sys.stdout)
    if not isinstance(sys.stderr, _Guarded):
        sys.stderr = _Guarded(sys.stderr)


def emit(stream: Any, text: str) -> bool:
    """Write ``text`` to stdout or stderr; False when it could not be written (its reader
    closed the pipe, a full device, a closed stream). A stream that failed is pointed at the
    null device, so that nothing fails on it later (its buffer included, at exit)."""
    return print_failure(stream, text) is None


def print_failure(stream: Any, text: str) -> str | None:
    """Write ``text`` to ``stream`` as :func:`emit` does; None when written or when the
    stream's reader is gone (a closed pipe: ``sinergy solve … | head -1``, deliberate), else why
    it failed (``No space left on device``, ``closed``)."""
    if stream is None:
        return "closed"
    if isinstance(stream, _Closed):
        with contextlib.suppress(OSError, ValueError):
            stream.write(text)  # to the null device: a later flush has nothing left to fail on
        return "closed"
    try:
        stream.write(text)
        stream.flush()
        return getattr(stream, "failure", None)
    except (BrokenPipeError, ValueError, OSError) as error:  # reader gone; stream closed; full, I/O error
        with contextlib.suppress(OSError, ValueError, AttributeError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
        with contextlib.suppress(OSError, ValueError):
            stream.flush()  # what the buffer still holds goes to the null device now
        if isinstance(error, BrokenPipeError):
            return None
        if isinstance(error, ValueError):
            return "closed"
        return error.strerror or str(error)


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
) -> list[str]:
    """A solve's outputs, the plan first: the plan text on ``stdout`` (None: ``sys.stdout``),
    then ``plan_file`` and with ``json`` the result (``json_fields`` beside the plan and the
    verdict), each written atomically, then the summary on stderr; the failures, one line each
    naming the stream or the file (also on stderr, after the summary). Nothing that fails
    stops the rest: a full stdout still leaves the plan file, a full disk the printed plan."""
    failures: list[str | None] = []
    printed = print_failure(sys.stdout if stdout is None else stdout, text)
    if printed is not None:
        failures.append(f"stdout: cannot print the plan ({printed})")
    if outputs.plan_file:
        failures.append(write_file("--plan-file", outputs.plan_file, text))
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
        failures.append(write_file("--json", outputs.json, json.dumps(payload, indent=1) + "\n"))
    emit(sys.stderr, summary + "\n")
    return report_failures(failures)


def report_failures(failures: Iterable[str | None]) -> list[str]:
    """The failures (None: none there), each also on stderr as ``sinergy: error: …``."""
    found = [f for f in failures if f is not None]
    for failure in found:
        emit(sys.stderr, f"sinergy: error: {failure}\n")
    return found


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

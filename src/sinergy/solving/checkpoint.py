"""Checkpoints: a long run's state in a file, and a run that goes on from it.

A run given a :class:`Checkpoints` writes its state to ``path`` every ``every`` generations
and when it ends, however it ends — interrupted (SIGINT, SIGTERM), its time limit, a dead
worker, its budget — but by SIGKILL. A run given ``resume`` (a file read by :func:`read`)
goes on from there to exactly the result the run would have given uninterrupted: the same
best plan, after the same evaluations and generations.

What is saved is the state at a point the seed alone decides:

* one population (:class:`~sinergy.gp.run.Run`): the end of the last generation that was over
  (one the time limit cut into is not a point: its end depends on the clock), everything its
  future depends on — population, random generator, the cache of evaluations (a hit is not
  counted as one), best so far, first solution, local search's widening and climbed states,
  growth's segments and re-opened states, the statistics;
* islands: each island at the end of one of its epochs (a migration), the islands at
  different epochs if need be, with the reports of theirs the schedule still needs
  (:mod:`sinergy.parallel.islands`) — so it does not matter which worker ran which island, how
  many there were, or which of them died.

The file is ``sinergy-checkpoint VERSION SHA256 LENGTH`` on a line, then a pickle of the
identity of the task (domain, problem, encoding, binding, and a digest of the compiled task),
the settings and the state. It is written beside ``path`` and renamed over it (atomically). A
file of another version, another problem or other settings is refused
(:class:`~sinergy.errors.InputError`, one line naming the file and what differs), and so is a
truncated or corrupted one. The budgets (generations, evaluations, time limit, stopping at
the first solution or after it) may differ: they do not change the run, only where it stops;
the time limit of a resumed run counts from the resume. Pickles run code when read: resume
only checkpoints you wrote.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import math
import os
import pickle
import stat
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError, SinergyWarning
from ..gp.encoding import Encoding
from ..gp.settings import Settings
from ..io.files import MAX_INPUT_BYTES, check_input, check_output, replace_checked

__all__ = ["BUDGETS", "DEFAULT_EVERY", "VERSION", "Checkpoints", "Saved", "check_path", "identity_of", "read"]

VERSION = 1
"""The checkpoint format this sinergy writes and reads."""

MAGIC = b"sinergy-checkpoint"

DEFAULT_EVERY = 50
"""Generations between two checkpoints (with islands: the first migration at or after them)."""

BUDGETS = frozenset({"generations", "evaluations", "time_limit", "stop_at_first", "after_first"})
"""Settings that only say where a run stops: a resumed run may have other ones."""


@dataclass(frozen=True, slots=True)
class Saved:
    """A checkpoint as read: its kind (``run``: one population in this process; ``islands``),
    the generation it is at, and the state."""

    path: str
    kind: str
    generation: int
    state: Any
    seconds: float  # the run's time before the checkpoint
    identity: dict[str, str]  # identity_of the run's encoding
    settings: dict[str, Any]  # the run's settings, as a dict


@dataclass(slots=True)
class Checkpoints:
    """Where a run writes its checkpoints (``path``; None: nowhere), every how many
    generations, and the checkpoint it goes on from (``resume``)."""

    path: str | None = None
    every: int = DEFAULT_EVERY
    resume: Saved | None = None
    identity: dict[str, str] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    written: int = 0  # checkpoints written
    failed: bool = False  # a write failed (warned once)

    def __post_init__(self) -> None:
        if type(self.every) is not int:
            raise InputError(f"checkpoint_every must be a whole number of generations, not {self.every!r}")
        if self.every < 1:
            raise InputError(f"--checkpoint-every must be at least 1, not {self.every}")

    def bind(self, encoding: Encoding, settings: Settings) -> None:
        """The run these checkpoints are of; a checkpoint to resume must be of the same."""
        self.identity = identity_of(encoding)
        self.settings = dataclasses.asdict(settings)
        if self.resume is not None:
            _check_compatible(self.resume, self.identity, self.settings)
            _try_state(self.resume, encoding, settings)

    def write(self, kind: str, generation: int, state: Any, seconds: float) -> None:
        """Write a checkpoint (atomically); a failure is a warning, once, and the run goes on."""
        if self.path is None:
            return
        payload = pickle.dumps(
            {
                "identity": self.identity,
                "settings": self.settings,
                "kind": kind,
                "generation": generation,
                "seconds": seconds,
                "state": state,
            },
            protocol=pickle.HIGHEST_PROTOCOL,
        )
        header = b"%s %d %s %d\n" % (MAGIC, VERSION, hashlib.sha256(payload).hexdigest().encode(), len(payload))
        try:
            _write_atomically(Path(self.path), header + payload)
        except OSError as error:
            if not self.failed:
                self.failed = True
                warnings.warn(
                    f"--checkpoint {self.path}: cannot write it ({error.strerror or error}); the run goes on",
                    SinergyWarning,
                    stacklevel=2,
                )
            return
        self.written += 1


def read(path: str) -> Saved:
    """The checkpoint at ``path``, to resume (``Checkpoints.resume``); an :class:`InputError`
    in one line when it is missing, of another format version, truncated or corrupted."""
    check_input(path, "checkpoint")
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"--resume {path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"--resume {path}: a folder, not a checkpoint") from None
    except OSError as error:
        raise InputError(f"--resume {path}: cannot read it ({error.strerror or error})") from None
    head, newline, payload = data.partition(b"\n")
    parts = head.split(b" ")
    if not newline or len(parts) != 4 or parts[0] != MAGIC:
        raise InputError(f"{path}: not a sinergy checkpoint")
    if parts[1] != b"%d" % VERSION:
        version = parts[1].decode("ascii", "replace")
        raise InputError(f"{path}: a checkpoint of format version {version}; this sinergy reads version {VERSION}")
    if not parts[3].isdigit() or len(payload) != int(parts[3]):
        expected = parts[3].decode("ascii", "replace")
        raise InputError(f"{path}: truncated checkpoint ({len(payload)} of {expected} bytes)")
    if hashlib.sha256(payload).hexdigest().encode() != parts[2]:
        raise InputError(f"{path}: corrupted checkpoint (its checksum does not match)")
    try:
        saved = pickle.loads(payload)
        found = Saved(
            path,
            saved["kind"],
            saved["generation"],
            saved["state"],
            saved["seconds"],
            dict(saved["identity"]),
            dict(saved["settings"]),
        )
    except Exception as error:  # the checksum matched: written by another sinergy, or by hand
        raise InputError(f"{path}: unreadable checkpoint ({type(error).__name__}: {error})") from None
    _check_shape(found)
    return found


def _check_shape(saved: Saved) -> None:
    """The fields of a checkpoint read are of the kinds a sinergy writes (a file with a right
    checksum may still have been written by hand): else an :class:`InputError`. The state
    itself is tried when the run is known (:meth:`Checkpoints.bind`)."""
    state = saved.state
    checks = (
        saved.kind in ("run", "islands"),
        type(saved.generation) is int and saved.generation >= 0,
        isinstance(saved.seconds, int | float) and math.isfinite(saved.seconds) and saved.seconds >= 0,
        all(isinstance(k, str) and isinstance(v, str) for k, v in saved.identity.items()),
        all(isinstance(k, str) for k in saved.settings),
        isinstance(state, dict),
        saved.kind != "islands"
        or (
            isinstance(state, dict)
            and isinstance(state.get("islands"), dict)
            and all(
                type(i) is int
                and isinstance(v, tuple)
                and len(v) == 2
                and type(v[0]) is int
                and isinstance(v[1], bytes)
                for i, v in state["islands"].items()
            )
            and "reports" in state
        ),
    )
    if not all(checks):
        raise InputError(f"{saved.path}: unreadable checkpoint (its fields are not a sinergy checkpoint's)")


def identity_of(encoding: Encoding) -> dict[str, str]:
    """What a checkpoint says it is of: domain, problem, encoding and binding by name, and a
    digest of the compiled task (objects, initial state, static facts, goal, operators)."""
    task = encoding.task
    digest = hashlib.sha256()
    for part in (
        task.domain.name,
        task.problem.name,
        task.names,
        task.object_type,
        task.init,
        sorted(task.static_facts),
        _goal_key(task.goal),
        [(op.name, op.arity) for op in encoding.operators],
        encoding.n_terminals,
    ):
        digest.update(repr(part).encode())
        digest.update(b"\0")
    return {
        "domain": task.domain.name,
        "problem": task.problem.name,
        "encoding": str(encoding.name),
        "binding": str(encoding.binding),
        "task": digest.hexdigest(),
        "sources": _sources_digest(encoding),
    }


def _sources_digest(encoding: Encoding) -> str:
    """A digest of the text of the files the domain's operators were read from (a PDDL domain
    file, a Python domain's file): the compiled task holds the problem's content but only the
    operators' names, and an action's effect edited in its file is another run."""
    files = {encoding.task.domain.source} | {op.source.rpartition(":")[0] for op in encoding.operators if op.source}
    digest = hashlib.sha256()
    for name in sorted(f for f in files if f):
        try:
            if os.path.isfile(name) and os.path.getsize(name) <= MAX_INPUT_BYTES:
                digest.update(hashlib.sha256(Path(name).read_bytes()).digest())
        except OSError:
            digest.update(b"unreadable")
    return digest.hexdigest()


def _goal_key(goal: Any) -> tuple[Any, ...]:
    """A compiled goal (:class:`~sinergy.compile.task.GoalSet`) as fact ids, the same in every
    process (a formula's ``repr`` may hold sets, whose order is the process's)."""
    return (
        [fids for _, _, fids in goal.groups],
        [fid for _, fid in goal.negative],
        [[_goal_key(alternative) for alternative in choice] for choice in goal.choices],
        goal.constant_false,
    )


def _try_state(saved: Saved, encoding: Encoding, settings: Settings) -> None:
    """A checkpoint's state restored into a throwaway run first: a state a run cannot take (a
    file written by hand with a right checksum) is an :class:`InputError`, not a crash later."""
    from ..gp.run import Run  # the engine: only when a run resumes

    try:
        if saved.kind == "run":
            Run(encoding, settings).restore(saved.state)
        else:
            single = dataclasses.replace(settings, islands=1)
            for _, blob in saved.state["islands"].values():
                Run(encoding, single).restore(pickle.loads(blob)["run"])
    except Exception as error:
        raise InputError(f"{saved.path}: unreadable checkpoint state ({type(error).__name__}: {error})") from None


def _check_compatible(saved: Saved, identity: dict[str, str], settings: dict[str, Any]) -> None:
    path, theirs = saved.path, saved.identity
    for key, what in (("domain", "domain"), ("problem", "problem"), ("encoding", "encoding"), ("binding", "binding")):
        if theirs.get(key) != identity[key]:
            raise InputError(f"{path}: a checkpoint of {what} {theirs.get(key)}, not {identity[key]}")
    if theirs.get("task") != identity["task"]:
        raise InputError(
            f"{path}: a checkpoint of another problem {identity['problem']} (the same name, another content)"
        )
    if "sources" in theirs and theirs["sources"] != identity["sources"]:  # (checkpoints before it: not told)
        raise InputError(
            f"{path}: a checkpoint of another domain {identity['domain']} (the same name, its file edited since)"
        )
    differ = [
        f"{name} {saved.settings.get(name)!r} (this run: {value!r})"
        for name, value in settings.items()
        if name not in BUDGETS and saved.settings.get(name) != value
    ]
    if differ:
        raise InputError(f"{path}: a checkpoint of a run with other settings: {', '.join(differ)}")


def check_path(path: str, inputs: Iterable[str] = ()) -> None:
    """Before a run: ``--checkpoint PATH`` can be written (an :class:`InputError` if not: a
    name ending in ``/``, an existing path that is not a regular file — the null device too,
    a FIFO, a device, a folder —, a missing folder, one of the inputs, a folder that refuses a
    new file: :func:`~sinergy.io.files.check_output`)."""
    target = check_output("--checkpoint", path, null_ok=False)
    if any(Path(i).is_file() and os.path.realpath(i) == str(target) for i in inputs):
        raise InputError(f"--checkpoint: {path} is an input of this command: it would be overwritten")


def _temporary(target: Path) -> Path:
    return target.with_name(f".{target.stem}.{os.getpid()}-{id(target):x}.tmp{target.suffix}")


def _write_atomically(path: Path, data: bytes) -> None:
    """``data`` into a file beside ``path``, on disk, then renamed to ``path``."""
    target = Path(os.path.realpath(path))
    temporary = _temporary(target)
    try:
        with open(temporary, "wb") as out:
            out.write(data)
            out.flush()
            if stat.S_ISREG(os.fstat(out.fileno()).st_mode):
                os.fsync(out.fileno())
        replace_checked(temporary, target)  # never over a FIFO or a device made since the check
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise

"""The planners the harness runs, each as a command, with how its exit is read.

Every planner is a process (the peers are GPL and optional: never imported, only run): its
command for a task, the plan files it writes, and :meth:`Planner.interpret`, which turns the
exit into one status:

``solved``       a plan file was written (VAL may still turn it into ``invalid``)
``unsolvable``   the planner proved there is no plan
``unsolved``     its search ended without a plan and without a proof (an incomplete search)
``timeout``      killed at the deadline, or stopped at its own time limit, with no plan
``memory``       ran out of memory (the address-space limit), with no plan
``unsupported``  the planner refused the input (a PDDL feature it does not take)
``crash``        any other exit without a plan (the note has the last line it printed)
``invalid``      a plan VAL rejected (set after the run, by the sweep)
``missing``      the planner is not installed here: never run, never a timeout
"""

from __future__ import annotations

import compileall
import importlib.metadata
import importlib.util
import os
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

from benchmarks._peers import fd_driver

from .runner import Limits, Outcome
from .tasks import Task

MEMORY_MARKS = ("MemoryError", "std::bad_alloc", "bad_alloc", "Memory limit has been reached", "out of memory")


def dist_version(name: str) -> str:
    try:
        return f"{name} {importlib.metadata.version(name)}"
    except importlib.metadata.PackageNotFoundError:
        return f"{name} not installed"


def last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:160] if lines else ""


def _generic(o: Outcome, plans: list[Path]) -> tuple[str, str]:
    """The status any planner gets from its plans, deadline and memory marks, before its own exit codes."""
    if plans:
        return "solved", ""
    if o.timed_out:
        return "timeout", f"killed at the deadline ({o.wall:.1f} s)"
    text = o.stdout[-4000:] + o.stderr[-4000:]
    if any(mark in text for mark in MEMORY_MARKS):
        return "memory", last_line(o.stderr) or last_line(o.stdout)
    return "", ""


def _crash(o: Outcome) -> tuple[str, str]:
    if o.signal is not None:
        return "crash", f"killed by signal {o.signal}"
    why = last_line(o.stderr) or last_line(o.stdout)
    if o.returncode == 0:
        return "crash", "exit 0 but no plan file"
    return "crash", f"exit {o.returncode}: {why}"


@dataclass(frozen=True)
class Planner:
    """A planner as the harness runs it: ``key`` names its rows, ``label`` says exactly what ran."""

    key: str
    label: str
    mode: str = "first"  # "first": its first plan ends the run; "anytime": improves until the deadline
    formulations: tuple[str, ...] = ("pddl",)
    plan_patterns: tuple[str, ...] = ("plan",)
    seeded: bool = False  # sinergy: one run per seed; the peers are deterministic and run once
    argv: tuple[str, ...] = field(default=(), compare=False)  # a generic command (tests' fake peers)

    def missing(self) -> str | None:
        """Why this planner cannot run here (not installed), or None."""
        return None

    def version(self) -> str:
        """What version of the planner runs (for the report's head)."""
        return ""

    def prepare(self) -> None:
        """Done once before a sweep's first run (nothing, for most planners)."""

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        """The command line; ``{domain}``, ``{problem}`` and ``{seconds}`` are filled into a generic one."""
        values = {"domain": task.domain_arg, "problem": task.problem_arg, "seconds": f"{limits.seconds:g}"}
        return [part.format(**values) for part in self.argv]

    def plans(self, outcome: Outcome) -> list[tuple[Path, float]]:
        """The plan files in the order they were written: (path, seconds after launch)."""
        return [(p, t) for p, t in outcome.plans if p.stat().st_size > 0]

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        return (status, note) if status else _crash(outcome)


# ---------------------------------------------------------------- sinergy


def write_bytecode(package: Path) -> bool:
    """Compile ``package``'s modules to their ``__pycache__``, as ``pip install`` does: a source tree
    run with ``PYTHONDONTWRITEBYTECODE`` set (or a fresh copy) compiles every module at every start,
    0.2-0.3 s of a trivial problem's whole-process time (more under load) that an installed
    package, or Fast Downward's translator from its wheel, never pays. Python still reads a
    module from its source when that is newer than its bytecode."""
    return bool(compileall.compile_dir(str(package), quiet=1, workers=1))


def sinergy_command() -> list[str]:
    """``sinergy`` as a user runs it: the console script beside this Python, else ``python -m sinergy``."""
    script = Path(sys.executable).parent / "sinergy"
    return [str(script)] if script.is_file() and os.access(script, os.X_OK) else [sys.executable, "-m", "sinergy"]


@dataclass(frozen=True)
class Sinergy(Planner):
    """``sinergy solve``: ``--workers 1`` (one island) unless ``workers`` says otherwise; its JSON says why it
    stopped."""

    workers: int = 1
    extra: tuple[str, ...] = ()

    def version(self) -> str:
        import sinergy

        return f"sinergy {sinergy.__version__} from {Path(sinergy.__file__).parent}"

    def prepare(self) -> None:
        """Its bytecode written (:func:`write_bytecode`) to the tree the runs import."""
        import sinergy

        write_bytecode(Path(sinergy.__file__).parent)

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        stop = ["--stop-at-first"] if self.mode == "first" else ["--anytime"]
        return [
            *sinergy_command(),
            "solve",
            task.domain_arg,
            task.problem_arg,
            "--seed",
            str(seed),
            "--time-limit",
            f"{limits.seconds:g}",
            "--workers",
            str(self.workers),
            *stop,
            "--no-progress",
            "--json",
            "run.json",
            "--plan-file",
            "plan",
            *self.extra,
        ]

    def plans(self, outcome: Outcome) -> list[tuple[Path, float]]:
        """The numbered improvements (``--anytime``), else the one plan file (``--stop-at-first``)."""
        found = super().plans(outcome)
        numbered = [(p, t) for p, t in found if p.name != "plan"]
        return numbered or found

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        if status:
            return status, note
        if outcome.returncode == 1:
            said = (workdir / "run.json").read_text() if (workdir / "run.json").exists() else ""
            m = re.search(r'"stopped": "([^"]+)"', said)
            stopped = m.group(1) if m else "?"
            if stopped == "time-limit":
                return "timeout", "stopped at its own time limit"
            return "unsolved", f"stopped: {stopped}"
        if outcome.returncode == 2:
            return "unsupported", last_line(outcome.stderr)
        return _crash(outcome)


# ---------------------------------------------------------------- Fast Downward (the up-fast-downward wheel)

FD_STATUS = {
    10: ("unsolvable", "translator: unsolvable"),
    11: ("unsolvable", "search: unsolvable"),
    12: ("unsolved", "search: incomplete, no plan"),
    20: ("memory", "translator out of memory"),
    21: ("timeout", "translator out of time"),
    22: ("memory", "search out of memory"),
    23: ("timeout", "search out of time"),
    24: ("memory", "search out of memory and time"),
    34: ("unsupported", "search: unsupported"),
    37: ("unsupported", "driver: unsupported"),
}


@dataclass(frozen=True)
class FastDownward(Planner):
    """Fast Downward's driver with an alias: ``lama-first`` (one plan) or ``seq-sat-lama-2011`` (LAMA, anytime)."""

    alias: str = "lama-first"

    def missing(self) -> str | None:
        return None if fd_driver() else "up-fast-downward not installed (pip install -e '.[peers]')"

    def version(self) -> str:
        return dist_version("up-fast-downward")

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        driver = fd_driver()
        assert driver is not None
        return [sys.executable, str(driver), "--plan-file", "sas_plan", "--alias", self.alias] + [
            task.domain_arg,
            task.problem_arg,
        ]

    def plans(self, outcome: Outcome) -> list[tuple[Path, float]]:
        found = super().plans(outcome)
        return sorted(found, key=lambda pt: (len(pt[0].name), pt[0].name))  # sas_plan.1 < ... < sas_plan.10

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        if status:
            return status, note
        if outcome.returncode in FD_STATUS:
            return FD_STATUS[outcome.returncode]
        return _crash(outcome)


# ---------------------------------------------------------------- Powerlifted (built by build_powerlifted.py)

POWERLIFTED_STATUS = {11: FD_STATUS[11], 12: FD_STATUS[12], 22: FD_STATUS[22], 23: FD_STATUS[23], 34: FD_STATUS[34]}


def powerlifted_script() -> Path | None:
    """``powerlifted.py`` of a built checkout: ``$POWERLIFTED``, else ``/work/peers/powerlifted``."""
    where = Path(os.environ.get("POWERLIFTED", "/work/peers/powerlifted/powerlifted.py"))
    if where.is_dir():
        where = where / "powerlifted.py"
    binary = where.parent / "builds" / "release" / "search" / "search"
    return where if where.is_file() and binary.is_file() else None


@dataclass(frozen=True)
class Powerlifted(Planner):
    """Powerlifted (lifted: never grounds): ``search`` and ``evaluator`` with the Yannakakis successor generator."""

    search: str = "alt-bfws1"
    evaluator: str = "ff"

    def missing(self) -> str | None:
        if powerlifted_script() is None:
            return "Powerlifted not built (python benchmarks/harness/build_powerlifted.py; or set $POWERLIFTED)"
        return None

    def version(self) -> str:
        script = powerlifted_script()
        commit = script.parent / "COMMIT" if script else None
        built = commit.read_text().strip()[:10] if commit and commit.exists() else "commit unknown"
        return f"Powerlifted {built} at {script.parent if script else '-'}"

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        script = powerlifted_script()
        assert script is not None
        return [
            sys.executable,
            str(script),
            "-d",
            task.domain_arg,
            "-i",
            task.problem_arg,
            "-s",
            self.search,
            "-e",
            self.evaluator,
            "-g",
            "yannakakis",
            "--unit-cost",
            "--plan-file",
            "plan",
        ]

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        if status:
            return status, note
        if outcome.returncode in POWERLIFTED_STATUS:
            return POWERLIFTED_STATUS[outcome.returncode]
        if "Error during preprocessing/translation" in outcome.stderr:
            said = [line for line in outcome.stderr.splitlines() if line.startswith("ERROR")]
            return "unsupported", "translator: " + (said[0][:150] if said else last_line(outcome.stdout))
        return _crash(outcome)


# ---------------------------------------------------------------- LAPKT (pip install lapkt; Tarski needs gringo)


def lapkt_script() -> Path | None:
    """LAPKT's ``lapkt_cmd.py`` beside this Python (the ``lapkt`` wheel installs it), or on the PATH."""
    beside = Path(sys.executable).parent / "lapkt_cmd.py"
    if beside.is_file():
        return beside
    found = shutil.which("lapkt_cmd.py")
    return Path(found) if found else None


@dataclass(frozen=True)
class Lapkt(Planner):
    """LAPKT's BFWS (``search_type``, DUAL-BFWS by default) on Tarski's grounding (which runs ``gringo``)."""

    search_type: str = "DUAL-BFWS"

    def missing(self) -> str | None:
        if lapkt_script() is None:
            return "lapkt not installed (pip install -e '.[peers]')"
        if shutil.which("gringo") is None:
            return "gringo not installed (apt-get install gringo): LAPKT's Tarski grounder needs it"
        return None

    def version(self) -> str:
        return f"{dist_version('lapkt')}, {dist_version('tarski')}"

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        if status:
            return status, note
        refused = [line for line in outcome.stderr.splitlines() if re.search(r"tarski\.\S*(Error|Unsupported)", line)]
        if refused:  # Tarski's reader or grounder does not take the task (a PDDL feature it lacks)
            return "unsupported", refused[-1].strip()[:160]
        return _crash(outcome)

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        script = lapkt_script()
        assert script is not None
        return [
            sys.executable,
            str(script),
            "BFWS",
            "-d",
            task.domain_arg,
            "-p",
            task.problem_arg,
            "--search_type",
            self.search_type,
            "--plan_file",
            "plan.ipc",
        ]


# ---------------------------------------------------------------- pyperplan


@dataclass(frozen=True)
class Pyperplan(Planner):
    """pyperplan ``-s gbf -H hff``: run on links named domain.pddl and problem.pddl (it writes PROBLEM.soln)."""

    def missing(self) -> str | None:
        return None if importlib.util.find_spec("pyperplan") else "pyperplan not installed (pip install -e '.[peers]')"

    def version(self) -> str:
        return dist_version("pyperplan")

    def command(self, task: Task, workdir: Path, limits: Limits, seed: int) -> list[str]:
        for name, target in (("domain.pddl", task.domain_arg), ("problem.pddl", task.problem_arg)):
            link = workdir / name
            if not link.exists():
                link.symlink_to(Path(target).resolve())
        return [sys.executable, "-m", "pyperplan", "-s", "gbf", "-H", "hff", "domain.pddl", "problem.pddl"]

    def interpret(self, outcome: Outcome, workdir: Path) -> tuple[str, str]:
        status, note = _generic(outcome, [p for p, _ in self.plans(outcome)])
        if status:
            return status, note
        if outcome.returncode == 0 and "No solution could be found" in outcome.stderr + outcome.stdout:
            return "unsolvable", "gbf exhausted its search space"
        refused = [line for line in outcome.stderr.splitlines() if re.match(r"pyperplan\.pddl\.\S*(Error)", line)]
        if refused:  # its PDDL reader does not take the task (ADL: imply, forall, ...)
            return "unsupported", refused[-1].strip()[:160]
        return _crash(outcome)


def catalogue(cores: int) -> dict[str, Planner]:
    """Every planner the harness knows, by key; ``cores``: the all-cores sinergy row's workers."""
    both = ("pddl", "python")
    planners: list[Planner] = [
        Sinergy("sinergy", "sinergy solve --workers 1 --stop-at-first", "first", both, ("plan",), True),
        Sinergy(
            "sinergy-anytime",
            "sinergy solve --workers 1 --anytime (improves until the limit)",
            "anytime",
            both,
            ("plan", "plan.*"),
            True,
        ),
        Sinergy(
            "sinergy-all-cores",
            f"sinergy solve --workers {cores} --stop-at-first (all {cores} cores, {cores} islands)",
            "first",
            both,
            ("plan",),
            True,
            workers=cores,
        ),
        *(
            Sinergy(
                f"sinergy-{name}",
                f"sinergy solve --workers 1 --stop-at-first --search {name}",
                "first",
                both,
                ("plan",),
                True,
                extra=("--search", name),
            )
            for name in ("ehc", "lama", "ehc-lama", "alt-bfws")
        ),
        FastDownward("fd-lama-first", "FD --alias lama-first", "first", plan_patterns=("sas_plan",)),
        FastDownward(
            "fd-lama",
            "FD --alias seq-sat-lama-2011 (LAMA, anytime)",
            "anytime",
            plan_patterns=("sas_plan", "sas_plan.*"),
            alias="seq-sat-lama-2011",
        ),
        Powerlifted("pl-alt-bfws1-ff", "Powerlifted -s alt-bfws1 -e ff -g yannakakis --unit-cost"),
        Powerlifted("pl-gbfs-ff", "Powerlifted -s gbfs -e ff -g yannakakis --unit-cost", search="gbfs"),
        Lapkt("lapkt-dual-bfws", "LAPKT BFWS --search_type DUAL-BFWS (Tarski grounder)", plan_patterns=("plan.ipc",)),
        Pyperplan("pyperplan", "pyperplan -s gbf -H hff", plan_patterns=("problem.pddl.soln",)),
    ]
    return {p.key: p for p in planners}

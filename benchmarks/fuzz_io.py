"""A hostile campaign against the command line's outputs, paths, signals, flag values and input
files (issue 29's classes on the command line's side; ``benchmarks/fuzz.py`` mutates the inputs'
text). Each case runs ``sinergy`` in a process of its own, as a user's shell would: streams
closed or full, a file-size limit, a folder removed during the run, FIFOs, device nodes and
sockets as outputs, a signal at a random moment, malformed flag values, devices and huge files as
inputs.

    python benchmarks/fuzz_io.py [--cases 400] [--seed 0] [--hang 60] [--classes output,path,...]

Prints, per class of cases: the cases, their exit statuses, the internal errors (exit 3 or a
traceback), the hangs (a case still running after ``--hang`` s: killed), the lost plans (a
solution found and neither printed nor in its file where one of them could be written), the
wrong statuses (another than the class allows), and the peak memory (max RSS) of the cases.
Exit status 1 when any case failed. The device nodes written to are made in the campaign's own
temporary folder (root only; else those cases use FIFOs): no real ``/dev`` node is written.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import os
import random
import resource
import shutil
import signal
import socket
import stat
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SINERGY = [sys.executable, "-m", "sinergy"]
SMALL = ["--workers", "1", "--no-progress", "--generations", "30"]
"""fig3 solved in 30 generations (a plan of two steps), whatever the seed tried here."""

PLAN_LINE = "(move-briefcase b1 l2)"
"""A line of every plan the small solve finds."""


@dataclass
class Case:
    """One command: its arguments, what to do in the child before it runs (close a stream, set
    a limit), what to do while it runs (remove a folder, send a signal), and what it may end with."""

    kind: str
    args: list[str]
    allowed: set[int]
    before: Callable[[], None] | None = None
    during: Callable[[subprocess.Popen[bytes]], None] | None = None
    stdout: object = subprocess.PIPE
    stderr: object = subprocess.PIPE
    plan_file: Path | None = None  # where the plan should be (for lost plans)
    stdout_ok: bool = True  # the plan can be printed
    plan_file_ok: bool = True  # the plan file can be written
    check: Callable[[], str | None] | None = None  # a further check after the run (a node left alone)
    label: str = ""
    solves: bool = True  # a status 0 or 4 means a plan was found: it must be where it could go
    close: list[int] = field(default_factory=list)  # the parent's ends of the child's streams


@dataclass
class Outcome:
    status: int | None
    stdout: str
    stderr: str
    seconds: float
    max_rss_mb: float
    hang: bool = False
    failures: list[str] = field(default_factory=list)


def _child(before: Callable[[], None] | None) -> Callable[[], None]:
    def run() -> None:
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(signum, signal.SIG_DFL)
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))  # a reader gone astray fails, not the machine
        if before is not None:
            before()

    return run


def run(case: Case, hang: float) -> Outcome:
    """Run ``case``; its status, output, time and peak memory (``wait4``'s ``ru_maxrss``)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
    start = time.perf_counter()
    proc = subprocess.Popen(
        case.args,
        stdout=case.stdout,  # type: ignore[arg-type]
        stderr=case.stderr,  # type: ignore[arg-type]
        preexec_fn=_child(case.before),
        start_new_session=True,
        env=env,
    )
    killed = threading.Event()

    def kill() -> None:
        killed.set()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)

    timer = threading.Timer(hang, kill)
    timer.start()
    out: list[bytes] = []
    err: list[bytes] = []
    readers = [
        threading.Thread(target=lambda s=s, into=into: into.append(s.read()))
        for s, into in ((proc.stdout, out), (proc.stderr, err))
        if s is not None
    ]
    for reader in readers:
        reader.start()
    try:
        if case.during is not None:
            case.during(proc)
        _, status, usage = os.wait4(proc.pid, 0)
    finally:
        timer.cancel()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # whatever it left behind
    proc.returncode = os.waitstatus_to_exitcode(status)
    for reader in readers:
        reader.join(30)
    seconds = time.perf_counter() - start
    text = b"".join(out).decode(errors="replace"), b"".join(err).decode(errors="replace")
    return Outcome(proc.returncode, *text, seconds, usage.ru_maxrss / 1024, hang=killed.is_set())


def _text(path: Path) -> str:
    try:
        return path.read_text(errors="replace") if path.is_file() else ""
    except OSError:
        return ""


def judge(case: Case, outcome: Outcome) -> list[str]:
    """What is wrong with the outcome of ``case`` (nothing: an empty list)."""
    wrong = []
    if outcome.hang:
        return ["hang"]
    if outcome.status == 3 or "Traceback" in outcome.stderr or "internal error" in outcome.stderr:
        wrong.append("internal error")
    if outcome.status not in case.allowed:
        wrong.append(f"wrong status {outcome.status} (allowed {sorted(case.allowed)})")
    if outcome.status == 2:
        lines = [x for x in outcome.stderr.splitlines() if not x.startswith("sinergy: warning:")]
        if len(lines) != 1 or not lines[0].startswith("sinergy: error: "):
            wrong.append("exit 2 without exactly one error line")
    if outcome.status in (0, 4) and case.solves:
        printed = PLAN_LINE in outcome.stdout
        written = case.plan_file is not None and PLAN_LINE in _text(case.plan_file)
        if (case.stdout_ok and not printed) or (case.plan_file is not None and case.plan_file_ok and not written):
            wrong.append("lost plan")
        if outcome.status == 4 and "cannot" not in outcome.stderr:
            wrong.append("status 4 with nothing failed")
    if case.check is not None and (why := case.check()):
        wrong.append(why)
    return wrong


# -- the classes of cases -----------------------------------------------------------------------
# Each is a function (rng, folder) -> Case, kept apart from the domain-code classes of
# benchmarks/fuzz.py so that each campaign can grow on its own.


def _device(path: Path, major: int, minor: int) -> bool:
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(major, minor))
    except (OSError, AttributeError):
        return False
    return True


def output_fault(rng: random.Random, folder: Path) -> Case:
    """A failing output: a file-size limit, a folder removed during the run, stdout or stderr
    closed or full or its reader gone."""
    out = folder / "out"
    out.mkdir()
    plan, log = out / "plan.txt", out / "run.json"
    solve = [*SINERGY, "solve", "briefcase", "fig3", *SMALL, "--seed", str(rng.randrange(50))]
    fault = rng.choice(
        ["fsize", "removed", "stdout-closed", "stdout-full", "stdout-gone", "stderr-closed", "stderr-full"]
    )
    files = ["--plan-file", str(plan), "--json", str(log)]
    if fault == "fsize":
        limit = rng.choice([64, 512, 1024, 4096, 1 << 16])

        def before() -> None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

        return Case(fault, [*solve, *files], {0, 4}, before=before, plan_file=plan, plan_file_ok=limit > 200,
                    label=f"fsize {limit}")  # fmt: skip
    if fault == "removed":
        delay = rng.uniform(0.0, 1.5)
        args = [*SINERGY, "solve", "briefcase", "fig3", "--workers", "1", "--no-progress", "--time-limit", "1.5"]

        def remove(proc: subprocess.Popen[bytes]) -> None:
            time.sleep(delay)
            shutil.rmtree(out, ignore_errors=True)

        return Case(fault, [*args, *files, "--anytime"], {0, 2, 4}, during=remove, label=f"after {delay:.2f} s")
    if fault == "stdout-closed":
        return Case(
            fault, [*solve, *files], {4}, before=lambda: os.close(1), stdout=None, plan_file=plan, stdout_ok=False
        )
    if fault == "stdout-gone":  # the reader reads nothing and leaves (`| head -0`)
        r, w = os.pipe()
        os.close(r)
        return Case(fault, [*solve, *files], {0}, stdout=w, plan_file=plan, stdout_ok=False, close=[w])
    if fault == "stderr-closed":
        return Case(fault, [*solve, *files], {0}, before=lambda: os.close(2), stderr=None, plan_file=plan)
    full = os.open("/dev/full", os.O_WRONLY)  # the child's stream: opened, never replaced
    if fault == "stdout-full":
        return Case(fault, [*solve, *files], {4}, stdout=full, plan_file=plan, stdout_ok=False, close=[full])
    return Case(fault, [*solve, *files], {0}, stderr=full, plan_file=plan, close=[full])


def path_kind(rng: random.Random, folder: Path) -> Case:
    """An output path of a kind sinergy must refuse up front (or, the null device, write in place)."""
    option = rng.choice(["--plan-file", "--json", "--checkpoint", "--out"])
    kind = rng.choice(
        ["fifo", "folder", "slash", "missing", "null", "zero", "socket", "link-to-fifo", "through-file", "unwritable"]
    )
    path = folder / "target"
    name = str(path)
    node_kind: Callable[[int], bool] | None = None
    if kind == "fifo":
        os.mkfifo(path)
        node_kind = stat.S_ISFIFO
    elif kind == "folder":
        path.mkdir()
    elif kind == "slash":
        name += "/"
    elif kind == "missing":
        name = str(folder / "no" / "such" / "target")
    elif kind in ("null", "zero"):
        if not _device(path, 1, 3 if kind == "null" else 5):
            os.mkfifo(path)
            kind += "(fifo)"
            node_kind = stat.S_ISFIFO
        else:
            node_kind = stat.S_ISCHR
    elif kind == "socket":
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(path))
        node_kind = stat.S_ISSOCK
    elif kind == "link-to-fifo":
        os.mkfifo(folder / "fifo")
        path.symlink_to(folder / "fifo")
        node_kind = stat.S_ISFIFO
    elif kind == "through-file":
        path.write_text("a file\n")
        name = str(path / "plan.txt")
    else:
        name = "/proc/self/target" if os.geteuid() == 0 else name
        if os.geteuid() != 0:
            folder.chmod(0o555)
    if option == "--out":
        if kind in ("null", "zero", "fifo", "socket", "link-to-fifo") or kind.endswith("(fifo)"):
            # a node where a result file goes
            inner = folder / "exp"
            inner.mkdir()
            (inner / "results.csv").symlink_to(path)
            name = str(inner)
        args = [*SINERGY, "experiments", "--table", "6", "--instances", "BP-1", "--seeds", "1",
                "--generations", "2", "--workers", "1", "--out", name]  # fmt: skip
        allowed = {2} if kind not in ("folder", "slash", "missing") else {0, 1}
    else:
        args = [*SINERGY, "solve", "briefcase", "fig3", *SMALL, option, name]
        allowed = {0} if kind == "null" and option != "--checkpoint" else {2}

    def left_alone() -> str | None:
        real = folder / "fifo" if kind == "link-to-fifo" else path
        if node_kind is not None and not node_kind(os.lstat(real).st_mode):
            return f"{kind} replaced"
        return None

    return Case(f"{kind} {option}", args, allowed, check=left_alone, solves=False)


def signal_at_random(rng: random.Random, folder: Path) -> Case:
    """SIGINT, SIGTERM or SIGHUP at a random moment of a solve, from its imports to its end."""
    signum = rng.choice([signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
    delay = rng.uniform(0.05, 2.0)
    plan = folder / "plan.txt"
    args = [*SINERGY, "solve", "briefcase", "fig3", "--workers", str(rng.choice([1, 2])), "--no-progress",
            "--time-limit", "2", "--plan-file", str(plan)]  # fmt: skip

    def send(proc: subprocess.Popen[bytes]) -> None:
        time.sleep(delay)
        with contextlib.suppress(ProcessLookupError):
            os.kill(proc.pid, signum)

    allowed = {0, 1, 128 + signum, -signum}  # -signum: killed by it during the interpreter's own start
    return Case(signal.Signals(signum).name, args, allowed, during=send, plan_file=plan, label=f"at {delay:.2f} s")


FLAGS = {
    "--time-limit": ["nan", "inf", "-inf", "1e308", "-1", "0", "1e-9", "x", "", "1e999", "\u0663"],
    "--population": ["-5", "0", "1", "x", "1e3", "99999999999999999999", "\u0663"],
    "--generations": ["0", "-1", "2.5", "x", "9" * 30],
    "--seed": ["-1", "1.5", "x", "9" * 40],
    "--workers": ["0", "-1", "x", "100000"],
    "--islands": ["0", "-3", "x"],
    "--max-replans": ["-1", "x"],
    "--checkpoint-every": ["0", "-1", "x"],
    "--crossover-rate": ["2", "-0.5", "nan", "x"],
    "--mutation-rate": ["inf", "nan"],
    "--tournament-size": ["0", "100000000"],
    "--evaluations": ["0", "-1", "x"],
    "--migrants": ["-1", "1000"],
    "--address": ["auto", "10.0.0.1:6379"],
    "--backend": ["thread", ""],
    "--binding": ["nope"],
    "--fitness": ["nope"],
}


def flag_value(rng: random.Random, folder: Path) -> Case:
    """A malformed (or odd) value of a flag: one line and exit 2, or a run."""
    flags = rng.sample(sorted(FLAGS), rng.choice([1, 1, 2]))
    args = [*SINERGY, "solve", "briefcase", "fig3", *SMALL]
    for flag in flags:
        args += [flag, rng.choice(FLAGS[flag])]
    if "--checkpoint-every" in flags:
        args += ["--checkpoint", str(folder / "run.ckpt")]
    if "--time-limit" not in flags:  # a huge --generations, asked for, is not a hang
        args += ["--time-limit", "10"]
    return Case(" ".join(flags), args, {0, 1, 2}, solves=False)


def device_input(rng: random.Random, folder: Path) -> Case:
    """An input that is a device, a FIFO, a huge or sparse file: refused or read within bounds."""
    what = rng.choice(["problem", "domain", "plan", "resume"])
    kind = rng.choice(["/dev/zero", "/dev/urandom", "fifo", "fifo-written", "sparse-2g", "zeros-8m", "empty"])
    path = folder / ("input.pddl" if what != "resume" else "run.ckpt")
    during = None
    if kind.startswith("fifo"):
        os.mkfifo(path)
        if kind == "fifo-written":

            def during(proc: subprocess.Popen[bytes]) -> None:  # a writer that never ends its data
                def write() -> None:
                    with contextlib.suppress(OSError), open(path, "wb") as f:
                        for _ in range(2000):
                            f.write(b"(define " * 1000)

                threading.Thread(target=write, daemon=True).start()

        name = str(path)
    elif kind == "sparse-2g":
        with open(path, "wb") as f:
            f.truncate(2 << 30)
        name = str(path)
    elif kind == "zeros-8m":
        path.write_bytes(b"\0" * (8 << 20))
        name = str(path)
    elif kind == "empty":
        path.write_bytes(b"")
        name = str(path)
    else:
        name = kind  # read only: nothing is written to these
    if what == "problem":
        args = [*SINERGY, "solve", "briefcase", name, *SMALL]
    elif what == "domain":
        args = [*SINERGY, "solve", name, "fig3", *SMALL]
    elif what == "plan":
        args = [*SINERGY, "validate", "briefcase", "fig3", name]
    else:
        args = [*SINERGY, "solve", "briefcase", "fig3", *SMALL, "--resume", name]
    allowed = {1, 2} if kind == "empty" and what == "plan" else {2}  # an empty plan reaches no goal: invalid
    return Case(f"{what} {kind}", args, allowed, during=during, solves=False)


CLASSES: dict[str, Callable[[random.Random, Path], Case]] = {
    "output": output_fault,
    "path": path_kind,
    "signal": signal_at_random,
    "flag": flag_value,
    "device": device_input,
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=400, help="cases in all, shared by the classes (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hang", type=float, default=60.0, help="a case still running after this long is a hang")
    ap.add_argument("--classes", default=",".join(CLASSES), help="comma-separated classes (default: all)")
    args = ap.parse_args()
    chosen = [c.strip() for c in args.classes.split(",") if c.strip()]
    rng = random.Random(args.seed)
    statuses: dict[str, collections.Counter[int | None]] = {c: collections.Counter() for c in chosen}
    counts: dict[str, collections.Counter[str]] = {c: collections.Counter() for c in chosen}
    memory: dict[str, list[float]] = {c: [] for c in chosen}
    failures: list[tuple[str, Case, Outcome, list[str]]] = []
    start = time.perf_counter()
    for i in range(args.cases):
        name = chosen[i % len(chosen)]
        with tempfile.TemporaryDirectory(prefix="sinergy-fuzz-io-") as tmp:
            case = CLASSES[name](rng, Path(tmp))
            try:
                outcome = run(case, args.hang)
            finally:
                for fd in case.close:
                    os.close(fd)
            wrong = judge(case, outcome)
            with contextlib.suppress(OSError):
                Path(tmp).chmod(0o755)
        statuses[name][outcome.status] += 1
        memory[name].append(outcome.max_rss_mb)
        counts[name]["cases"] += 1
        for why in wrong:
            key = "wrong status" if why.startswith("wrong status") else why
            counts[name][key] += 1
        if wrong:
            failures.append((name, case, outcome, wrong))
    wall = time.perf_counter() - start
    print(f"cases: {args.cases} in {wall:.0f} s (seed {args.seed}); load: {os.getloadavg()[0]:.1f}")
    header = f"{'class':8} {'cases':>5} {'internal':>8} {'hangs':>5} {'lost':>4} {'wrong':>5}"
    header += "  peak RSS MB (median / max)  statuses"
    print(header)
    for name in chosen:
        c, mem = counts[name], memory[name]
        shown = ", ".join(f"{k}: {v}" for k, v in sorted(statuses[name].items(), key=lambda kv: str(kv[0])))
        print(
            f"{name:8} {c['cases']:5} {c['internal error']:8} {c['hang']:5} {c['lost plan']:4} {c['wrong status']:5}"
            f"  {statistics.median(mem):7.0f} / {max(mem):5.0f}              {shown}"
        )
    others = collections.Counter(
        w for _, _, _, ws in failures for w in ws if not w.startswith(("wrong status", "internal", "hang", "lost"))
    )
    if others:
        print("other failures:", dict(others))
    for name, case, outcome, wrong in failures[:20]:
        print(f"\n--- {name} {case.kind} {case.label}: {'; '.join(wrong)}\n$ {' '.join(case.args[2:])}")
        print(f"exit {outcome.status} after {outcome.seconds:.1f} s; stderr:\n{outcome.stderr[-1500:]}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

"""Fetch and build Powerlifted (Corrêa et al.'s lifted planner) outside the repository, for the harness.

    python benchmarks/harness/build_powerlifted.py [--source CHECKOUT | --git-dir BARE.git]
        [--dest /work/peers/powerlifted]

Powerlifted is GPL-3.0: it is only ever built and run as a process, never imported, and never
copied into this repository. The source is, in this order: ``--source`` (an existing checkout,
copied to DEST), ``--git-dir`` (a bare clone: its HEAD is archived into DEST), or a fresh
``git clone`` of github.com/abcorrea/powerlifted into DEST. Then its own ``build.py`` runs in DEST
(CMake and a C++17 compiler), niced, as it would be by hand; ``DEST/COMMIT`` records the commit
built (the harness's reports name it). The harness finds the result through
``--powerlifted DEST/powerlifted.py`` or ``$POWERLIFTED``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

URL = "https://github.com/abcorrea/powerlifted"


def checkout(dest: Path, source: Path | None, git_dir: Path | None) -> None:
    """Put a source tree in ``dest`` (left as it is when it already holds ``build.py``)."""
    if (dest / "build.py").is_file():
        return
    dest.parent.mkdir(parents=True, exist_ok=True)
    if source is not None:
        shutil.copytree(source, dest, ignore=shutil.ignore_patterns(".git", "builds"))
    elif git_dir is not None:
        dest.mkdir(parents=True, exist_ok=True)
        archive = subprocess.Popen(["git", f"--git-dir={git_dir}", "archive", "HEAD"], stdout=subprocess.PIPE)
        subprocess.run(["tar", "-x", "-C", str(dest)], stdin=archive.stdout, check=True)
        if archive.wait() != 0:
            raise SystemExit(f"git archive of {git_dir} failed")
        head = subprocess.run(["git", f"--git-dir={git_dir}", "rev-parse", "HEAD"], capture_output=True, text=True)
        (dest / "COMMIT").write_text(head.stdout.strip() + "\n")
    else:
        subprocess.run(["git", "clone", "--depth", "1", URL, str(dest)], check=True)
        head = subprocess.run(["git", "-C", str(dest), "rev-parse", "HEAD"], capture_output=True, text=True)
        (dest / "COMMIT").write_text(head.stdout.strip() + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--source", type=Path, help="an existing Powerlifted checkout to copy")
    ap.add_argument("--git-dir", type=Path, help="a bare git clone of Powerlifted (its HEAD is archived)")
    ap.add_argument("--dest", type=Path, default=Path("/work/peers/powerlifted"), help="where to build it")
    args = ap.parse_args()
    checkout(args.dest, args.source, args.git_dir)
    done = subprocess.run(["nice", "-n", "10", sys.executable, "build.py"], cwd=args.dest, check=False)
    if done.returncode != 0:
        print(f"Powerlifted's build.py failed (exit {done.returncode}) in {args.dest}", file=sys.stderr)
        return 1
    binary = args.dest / "builds" / "release" / "search" / "search"
    print(f"built: {args.dest / 'powerlifted.py'} (search binary {binary}, present: {binary.is_file()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Loading a domain: a built-in one by name, a Python domain file, or a PDDL domain file.

``BUILTIN`` maps a built-in domain's name to the module that defines it (:mod:`sinergy.domains`);
the CLI's choices come from it.
A domain file is an ordinary Python file that builds a :class:`sinergy.Domain`, by
convention named ``domain`` (or the only ``Domain`` it defines).
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import importlib.util
import os
import sys
import threading
from pathlib import Path
from types import ModuleType

from ..errors import InputError
from ..model.language import Domain, code_error, fatal
from .files import check_input
from .pddl import is_pddl_file, read_domain

__all__ = ["BUILTIN", "end_with_stray_threads", "load_domain", "load_domain_file"]

BUILTIN: dict[str, str] = {
    "blocks": "sinergy.domains.blocks",  # the README's "Writing a domain" example
    "briefcase": "sinergy.domains.briefcase",
    "brnp": "sinergy.domains.brnp",
    "robot": "sinergy.domains.robot",
    "two-robots": "sinergy.domains.two_robots",
}


def load_domain(name_or_path: str) -> Domain:
    """A built-in domain by name, the domain a Python file defines, or a PDDL domain file."""
    if name_or_path in BUILTIN:
        return _domain_of(importlib.import_module(BUILTIN[name_or_path]), name_or_path)
    path = Path(name_or_path)
    check_input(path, "domain file")  # a device or a FIFO: refused before anything reads it
    if path.suffix.lower() == ".pddl" or (path.is_file() and path.suffix != ".py" and is_pddl_file(path)):
        return read_domain(path)
    if path.suffix == ".py" or path.exists():
        return load_domain_file(path)
    known = ", ".join(sorted(BUILTIN))
    raise InputError(f"unknown domain {name_or_path!r}: give a built-in name ({known}), a Python file or a PDDL file")


def load_domain_file(path: Path) -> Domain:
    """Execute a domain file and return the domain it builds; errors name the file and line."""
    file = str(path)
    if not path.is_file():
        raise InputError("no such domain file", file=file)
    module_name = f"sinergy_user_domain_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise InputError("cannot be loaded as a Python file", file=file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as error:
        raise InputError(f"syntax error: {error.msg}", file=file, line=error.lineno, column=error.offset) from None
    except BaseException as error:  # the domain file raised: report where, in that file
        if isinstance(error, KeyboardInterrupt) and not fatal(error):
            raise  # Ctrl-C, or the time limit, while the file ran
        line = None
        resolved = str(path.resolve())
        import traceback  # (here: an error's path; 2-5 ms of every start otherwise)

        for frame in traceback.extract_tb(error.__traceback__):
            if frame.filename and str(Path(frame.filename).resolve()) == resolved:
                line = frame.lineno
        if isinstance(error, InputError):  # a domain-language error, e.g. an unknown concept
            message = error.message
        elif isinstance(error, SystemExit | KeyboardInterrupt):  # not the file's to end the command with
            message = code_error("domain file", error).message
        else:
            message = f"domain file raised {type(error).__name__}: {error}"
        raise InputError(message, file=file, line=line) from None
    finally:
        sys.modules.pop(module_name, None)
    return _domain_of(module, file)


def _domain_of(module: ModuleType, file: str) -> Domain:
    candidate = getattr(module, "domain", None)
    if isinstance(candidate, Domain):
        return candidate
    found = [v for v in vars(module).values() if isinstance(v, Domain)]
    if not found:
        raise InputError("defines no sinergy Domain (build one with `domain = sinergy.Domain(NAME)`)", file=file)
    if len(found) > 1:
        names = ", ".join(d.name for d in found)
        raise InputError(f"defines several domains ({names}); name the one to use `domain`", file=file)
    return found[0]


def end_with_stray_threads(status: int, *, exit_handlers: bool = True) -> None:
    """End this process now with ``status`` if a thread that is not a daemon is still running
    (one a domain file started): Python would wait for it at exit, forever if it never ends,
    after the plan was out. The exit handlers run and the output is flushed first; nothing else
    of sinergy's is left to do at that point (files are written and renamed, workers end with
    their coordinator). With no such thread, the process ends as usual. ``exit_handlers``
    False: a forked worker's (its handlers are its coordinator's)."""
    main = threading.main_thread()
    if not any(t.is_alive() and not t.daemon and t is not main for t in threading.enumerate()):
        return
    if exit_handlers:  # what Python would run at exit after the threads (Ray's shutdown, ...)
        atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):  # closed or gone: nothing can reach it
            stream.flush()
    os._exit(status)

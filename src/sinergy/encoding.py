"""Moved: :mod:`sinergy.gp.encoding`. This module re-exports it for one release."""

import warnings

from .compile.task import compile_task
from .gp.encoding import COMPOSE, CONNECTIVES, Encoding, make_encoding

__all__ = ["COMPOSE", "CONNECTIVES", "Encoding", "compile_task", "make_encoding"]

warnings.warn(
    "sinergy.encoding moved to sinergy.gp.encoding; this alias goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)

"""What the island driver needs of the checkpoints it writes and resumes from.

The checkpoints themselves (:class:`sinergy.solving.checkpoint.Checkpoints`) sit in the solving
layer above this one; :mod:`sinergy.parallel.islands` names them by this protocol, so the
parallel layer imports nothing from above it, not even for the type checker.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from ..gp.encoding import Encoding
    from ..gp.settings import Settings

__all__ = ["Checkpointing", "Resumed"]


class Resumed(Protocol):
    """A checkpoint as read: its file, its kind (``run``: one population in one process;
    ``islands``), the state a run goes on from and the run's time before it."""

    @property
    def path(self) -> str: ...

    @property
    def kind(self) -> str: ...

    @property
    def state(self) -> Any: ...

    @property
    def seconds(self) -> float: ...


class Checkpointing(Protocol):
    """Where a run writes its checkpoints (``path``; None: nowhere), every how many
    generations, and the checkpoint it goes on from (``resume``)."""

    @property
    def path(self) -> str | None: ...

    @property
    def every(self) -> int: ...

    @property
    def resume(self) -> Resumed | None: ...

    def bind(self, encoding: Encoding, settings: Settings) -> None:
        """The run these checkpoints are of; a checkpoint to resume must be of the same."""

    def write(self, kind: str, generation: int, state: Any, seconds: float) -> None:
        """Write a checkpoint; a failure is a warning and the run goes on."""

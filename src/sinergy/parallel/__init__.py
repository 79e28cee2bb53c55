"""Islands: sub-populations with ring migration (:mod:`.islands`, :mod:`.island`), run in turn, in
worker processes or in Ray actors (:mod:`.runners`), the same run whatever the workers; what
executes and watches a run, :class:`Context` (:mod:`.context`)."""

from .context import Context
from .island import Island, Report, island_seed
from .islands import BACKENDS, default_workers, evolve

__all__ = ["BACKENDS", "Context", "Island", "Report", "default_workers", "evolve", "island_seed"]

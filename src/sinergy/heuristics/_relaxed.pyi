from collections.abc import Iterable, Sequence
from typing import Any

class Core:
    def __init__(
        self, n_facts: int, n_actions: int, action: Any, pre_start: Any, pre: Any, add_start: Any, add: Any,
        consumer_start: Any, consumer: Any, free: Any, consumed: Any,
    ) -> None: ...  # fmt: skip
    def evaluate(
        self,
        facts: bytes | bytearray,
        goals: Sequence[int],
        kind: int = 0,
        helpful: set[int] | None = None,
        plan: set[int] | None = None,
    ) -> float: ...
    def applicable(self, facts: bytes | bytearray, actions: Iterable[int]) -> list[int]: ...
    def nbytes(self) -> int: ...

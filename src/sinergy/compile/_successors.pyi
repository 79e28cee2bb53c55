from collections.abc import Sequence
from typing import Any

class Generator:
    def __init__(
        self, steps: Sequence[Any], ground: Sequence[Any], static_facts: frozenset[int] | set[int]
    ) -> None: ...
    def candidates(self, facts: bytes | bytearray, start: Sequence[int], limit: int = ...) -> list[tuple[int, ...]]: ...

def grow(
    state: tuple[int, ...],
    functions: list[int],
    op_terminals: list[int],
    arity: list[int],
    n_terminals: int,
    n_ops: int,
    max_depth: int,
    full: bool,
    give_up: int,
    /,
) -> tuple[list[int] | None, tuple[int, ...]]: ...

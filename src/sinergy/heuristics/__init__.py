"""Domain-independent heuristics (the lifted delete relaxation: :mod:`.lifted`)."""

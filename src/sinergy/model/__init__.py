"""The domain language: concepts, predicates, operators and processes (:mod:`.language`), the
formulas of goals and preconditions with their one traversal (:mod:`.formulas`), problems
(:mod:`.problem`), PDDL action schemas as read (:mod:`.schema`) and plans (:mod:`.plan`).
The public names are exported by :mod:`sinergy` itself."""

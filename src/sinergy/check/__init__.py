"""Independent checks: plan validation on a plain reference world (:mod:`.validate`), the
reference simulator (:mod:`.reference`) and exact A* on the grid maps (:mod:`.gridsearch`)."""

"""Solving: the composition root (:mod:`.load`), flat GP with re-checked plans (:mod:`.planner`),
hierarchical solving (:mod:`.hierarchy`) and plan improvement (:mod:`.eliminate`)."""

"""Genetic programming on a compiled task: the encoding (:mod:`.encoding`), the simulator's hot
loop (:mod:`.simulator`), fitness (:mod:`.fitness`, :mod:`.heuristics`), programs
(:mod:`.programs`), selection (:mod:`.selection`), settings (:mod:`.settings`) and the run
(:mod:`.run`)."""

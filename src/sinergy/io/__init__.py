"""Readers and writers: PDDL (:mod:`.pddl`), text maps (:mod:`.maps`), BRNP files (:mod:`.brnp`),
domains by name or file (:mod:`.domains`) and the built-in instances (:mod:`.instances`)."""

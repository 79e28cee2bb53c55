"""The application: the command line (:mod:`.cli`), its outputs (:mod:`.output`), the paper's
experiments (:mod:`.experiments`) and drawing (:mod:`.draw`)."""

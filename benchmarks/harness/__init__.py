"""The peer harness (``python -m benchmarks.harness``): see ``__main__`` for the command, ``runner`` for how a
run is measured, ``planners`` for the planners and how their exits are read, ``tasks`` for the suites,
``sweep`` for the load policy, VAL and ``runs.csv``, ``report`` for the tables and plots."""

"""The experiments and performance figures of skiros, one module per experiment.

A harness above every layer (``skiros bench NAME``, registered by :mod:`benchmarks.plugin`): the
benchmarks build worlds, skills, simulations and task managers as a user would, time them, and
score their results — against the simulator's ground truth where there is one (skills and
primitives never see it). :mod:`benchmarks.common` holds what they share: timing, statistics,
tables, the JSON of metrics and plots. Nothing in ``skiros``, ``skills``, ``primitives`` or
``devices`` imports this package (an import-linter contract). Methods and metric names:
``docs/benchmarks.md``.
"""

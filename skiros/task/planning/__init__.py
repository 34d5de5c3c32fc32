"""Goal-state planning: PDDL from the ontology, a planner adapter, plans run with monitoring.

Import the submodules; this package imports unified-planning only where a model is built.
"""

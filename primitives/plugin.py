"""Entry point of the ``primitives`` plugin library: motion, device control and perception
primitives (the perception functions themselves are plain functions in ``primitives.perception``),
and the commands that prepare them (``skiros precompute``, ``skiros train-part``)."""

from __future__ import annotations

from skiros.plugins import CliCommand, hookimpl


@hookimpl
def skiros_primitives():
    # imported here: pinocchio, coal and OMPL take about a second to load
    from primitives.control import CONTROL_PRIMITIVES
    from primitives.motion import MOTION_PRIMITIVES
    from primitives.motion.library_motion import LibraryMotion
    from primitives.perception.services import PERCEPTION_PRIMITIVES as PART_PERCEPTION
    from primitives.perception.tomatoes import PERCEPTION_PRIMITIVES as TOMATO_PERCEPTION

    return [*MOTION_PRIMITIVES, LibraryMotion, *CONTROL_PRIMITIVES, *PART_PERCEPTION, *TOMATO_PERCEPTION]


@hookimpl
def skiros_cli_commands() -> list[CliCommand]:
    from primitives.cli import precompute, train_part

    return [CliCommand("precompute", precompute), CliCommand("train-part", train_part)]

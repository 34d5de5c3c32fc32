"""Entry point of the ``primitives`` plugin library: motion, device control and perception
primitives (the perception functions themselves are plain functions in ``primitives.perception``)."""

from __future__ import annotations

from skiros.plugins import hookimpl


@hookimpl
def skiros_primitives():
    # imported here: pinocchio, coal and OMPL take about a second to load
    from primitives.control import CONTROL_PRIMITIVES
    from primitives.motion import MOTION_PRIMITIVES
    from primitives.motion.library_motion import LibraryMotion
    from primitives.perception.services import PERCEPTION_PRIMITIVES as PART_PERCEPTION
    from primitives.perception.tomatoes import PERCEPTION_PRIMITIVES as TOMATO_PERCEPTION

    return [*MOTION_PRIMITIVES, LibraryMotion, *CONTROL_PRIMITIVES, *PART_PERCEPTION, *TOMATO_PERCEPTION]

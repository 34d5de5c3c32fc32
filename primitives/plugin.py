"""Entry point of the ``primitives`` plugin library: the motion primitives (perception
services are plain functions in ``primitives.perception``)."""

from __future__ import annotations

from skiros.plugins import hookimpl


@hookimpl
def skiros_primitives():
    # imported here: pinocchio, coal and OMPL take about a second to load
    from primitives.control import CONTROL_PRIMITIVES
    from primitives.motion import MOTION_PRIMITIVES

    return [*MOTION_PRIMITIVES, *CONTROL_PRIMITIVES]

"""skiros: a skill-based task framework for robots.

The layers, top down; each imports only the ones below it: :mod:`skiros.cli` (the command
line), :mod:`skiros.task` (task files, the task manager, goal planning, traces),
:mod:`skiros.skill` (skill descriptions, conditions, behaviour trees, skill managers),
:mod:`skiros.primitive` and :mod:`skiros.device` (the managers and interfaces; concrete
primitives, devices and simulators are plugins), :mod:`skiros.world` (the world model) and
:mod:`skiros.core` (clocks and the root error, :class:`SkirosError`). Plugin libraries register
through the hooks of :mod:`skiros.plugins`. ``docs/architecture.md`` says how it fits together.
"""

from skiros.core.errors import SkirosError

__version__ = "0.1.0"

__all__ = ["SkirosError", "__version__"]

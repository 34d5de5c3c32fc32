"""skiros: a skill-based task framework for robots."""

from skiros.core.errors import SkirosError

__version__ = "0.1.0"

__all__ = ["SkirosError", "__version__"]

"""skiros: a skill-based task framework for robots."""

__version__ = "0.1.0"

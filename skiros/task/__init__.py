"""Task layer: the task manager, YAML tasks and goal planning (issues [SKILLS], [PLANNING])."""

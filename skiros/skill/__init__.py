"""Skill layer: skill descriptions, implementations, conditions and skill managers (issue [SKILLS])."""

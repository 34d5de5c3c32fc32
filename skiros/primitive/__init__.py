"""Primitive layer: the primitive interface and the primitive manager (issue [SKILLS])."""

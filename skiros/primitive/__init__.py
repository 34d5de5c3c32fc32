"""Primitive layer: motion primitives and services behind the primitive manager."""

from skiros.primitive.manager import Primitive, PrimitiveError, PrimitiveManager

__all__ = ["Primitive", "PrimitiveError", "PrimitiveManager"]

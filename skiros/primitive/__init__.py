"""Primitive layer: motion primitives and services behind the primitive manager."""

from skiros.primitive.errors import PrimitiveError
from skiros.primitive.manager import Primitive, PrimitiveManager

__all__ = ["Primitive", "PrimitiveError", "PrimitiveManager"]

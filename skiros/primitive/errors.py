"""The primitive layer's error, apart from the manager so that skills can raise it without
depending on the device layer the manager is built on."""

from __future__ import annotations

from skiros.core.errors import SkirosError


class PrimitiveError(SkirosError, LookupError):
    """A primitive that is not there, two with one name, or one that cannot serve a request
    (no robot model, no arm); also a ``LookupError``."""

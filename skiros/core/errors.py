"""The root of skiros's errors.

Every error the framework raises on purpose derives from :class:`SkirosError`; each layer
has its own base below it (``WorldModelError``, ``DeviceError``, ``PrimitiveError``,
``SkillError``, ``TaskError``). A ``SkirosError`` says what is wrong and where (file, line,
key path or element), in words a user can act on: the command line prints its message and
exits with code 2. Any other exception reaching the command line is a bug.
"""

from __future__ import annotations


class SkirosError(Exception):
    """Base class of every error skiros raises on purpose: bad input, named and located."""

"""Errors of the world model across processes.

Every error of the world model's link is a :class:`~skiros.world.errors.WorldModelError`, so code
written for an in-process world (and the CLI's error handling) treats them like any other
world-model error; every error of a device link is a :class:`~skiros.device.manager.DeviceError`,
as a real driver's would be.
"""

from __future__ import annotations

from skiros.device.manager import DeviceError
from skiros.world.errors import WorldModelError


class RemoteError(WorldModelError):
    """A failure of the link to a world-model server (base class)."""


class ConflictError(RemoteError):
    """A transaction touched elements that another client changed since the version it read.

    Nothing was applied. ``version`` is the server's version when it refused; a retry
    (``for attempt in wm.transaction(retries=N)``) re-runs the block on a replica at least that fresh.
    """

    def __init__(self, message: str, elements: tuple[str, ...] = (), version: int | None = None) -> None:
        self.elements, self.version = elements, version
        super().__init__(message)


class ServerUnavailableError(RemoteError):
    """No world-model server answered within the timeout (not running, unreachable or gone)."""


class AccessDeniedError(RemoteError):
    """The server refused a request this client is not allowed to make (a tell from a read-only user)."""


class RequestError(RemoteError):
    """A request the server could not read: not JSON, wrong fields or types, too large, unknown key."""


class HistoryGoneError(RemoteError):
    """The server no longer keeps the changes asked for (the client re-syncs from a snapshot)."""


class ConfigurationError(RemoteError):
    """A server or client set up wrongly: a bad endpoint, a missing credentials file, an unknown user."""


class DeviceLinkError(DeviceError):
    """A failure between device proxies and a device server (``skiros sim serve``): base class.

    A :class:`~skiros.device.manager.DeviceError`, so a primitive or skill that handles device
    errors handles these too; a skill whose tick raises one ends with a typed EXECUTION failure.
    """


class SimulationUnavailableError(DeviceLinkError):
    """No device server answered within the timeout: not running, unreachable, gone or hanging."""


class DeviceRequestError(DeviceLinkError):
    """A device request the server could not read or serve: a bad payload, an unknown robot, device or operation."""


class DeviceAccessError(DeviceLinkError):
    """The device server's access control refused a request: a read-only user may read, not drive."""


class SkillManagerError(RemoteError):
    """A skill manager of another process that cannot be used: it does not answer, belongs to another
    robot, or offers a skill whose description differs from this process's ontology."""

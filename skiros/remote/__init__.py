"""The world model across processes, over Eclipse Zenoh (see ``docs/remote.md``).

* :class:`WorldServer` serves one world model under ``skiros/<world>/wm/…``
  (``skiros wm serve SCENE``);
* :class:`RemoteWorldModel` is a :class:`~skiros.world.WorldModel` backed by a local replica that
  follows the server: reads are local, transactions are tells. :func:`connect` opens one;
* :class:`WorldClient` sends single requests (server-side asks) without a replica.

Only this package imports zenoh; nothing below it in the layers knows there is a network.
"""

from skiros.remote.client import WorldClient
from skiros.remote.errors import (
    AccessDeniedError,
    ConfigurationError,
    ConflictError,
    HistoryGoneError,
    RemoteError,
    RequestError,
    ServerUnavailableError,
    SkillManagerError,
)
from skiros.remote.keys import WorldAddress, WorldKeys
from skiros.remote.replica import RemoteWorldModel
from skiros.remote.server import ServerLimits, WorldServer

connect = RemoteWorldModel.connect

__all__ = [
    "AccessDeniedError",
    "ConfigurationError",
    "ConflictError",
    "HistoryGoneError",
    "RemoteError",
    "RemoteWorldModel",
    "RequestError",
    "ServerLimits",
    "ServerUnavailableError",
    "SkillManagerError",
    "WorldAddress",
    "WorldClient",
    "WorldKeys",
    "WorldServer",
    "connect",
]

"""The Zenoh key space of a skiros world, and the ``zenoh://`` addresses that name one.

Everything of one world lives under ``skiros/<world>/``, one subtree per service so that
later services (skill managers, device servers) get their own without touching this one::

    skiros/<world>/alive/wm           liveliness token of the world-model server
    skiros/<world>/wm/ask/<kind>      queryables: element, instances_of, relations_of, pose_of,
                                      children, hypotheses, sparql, version
    skiros/<world>/wm/tell            queryable: one transaction per request
    skiros/<world>/wm/changes         publications: every commit, once, in sequence
    skiros/<world>/wm/log             queryable: the recent commits from a sequence number on
    skiros/<world>/wm/snapshot        queryable: the whole world at the current version
    skiros/<world>/wm/ontology        queryable: the ontology, prefixes and namespace
    skiros/<world>/wm/<iface>/tell/<op>   queryables of served interfaces (seed 003's generic, file,
    skiros/<world>/wm/<iface>/ask/<op>    physical, perception, decision; service providers)

A simulation's device server (``skiros sim serve``, :class:`SimKeys`) has its own subtree::

    skiros/<world>/alive/sim                              liveliness token of the device server
    skiros/<world>/sim/info                               queryable: the robots, their devices, the clock
    skiros/<world>/sim/clock                              publications: the simulated time after each advance
    skiros/<world>/sim/clock/advance                      queryable: step the simulation by a time
    skiros/<world>/sim/robots/<robot>/state               publications (and queryable): joint states, poses, motions
    skiros/<world>/sim/robots/<robot>/devices/<device>/<operation>   queryables: execute, open, capture, …

A task manager's runs (:mod:`skiros.remote.run_channel`) are announced under
``skiros/<world>/alive/runs/<run>`` and ``skiros/<world>/runs/<run>/…``.

Skill managers (``skiros skills serve``, :class:`SkillManagerKeys`)::

    skiros/<world>/alive/skills/<robot>/<subsystem>       liveliness token of a skill manager
    skiros/<world>/skills/<robot>/<subsystem>/describe    queryable: the manager and its skills
    skiros/<world>/skills/<robot>/<subsystem>/start       queryable: start a skill (one call)
    skiros/<world>/skills/<robot>/<subsystem>/control     queryable: pause, resume, preempt a call
    skiros/<world>/skills/<robot>/<subsystem>/status      publications: every call's reports

``docs/remote.md`` and ``docs/fleet.md`` document the payloads.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from urllib.parse import unquote, urlsplit

from skiros.remote.errors import RequestError

#: the kinds of ask a world-model server answers (``skiros/<world>/wm/ask/<kind>``)
ASK_KINDS = ("element", "instances_of", "relations_of", "pose_of", "children", "hypotheses", "sparql", "version")

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}$")
DEFAULT_PORT = 7447


def check_world_name(name: str, what: str = "world name") -> str:
    """``name`` if it can be one chunk of a key expression (letters, digits, ``_ . -``), else a RequestError."""
    if not _NAME.match(name):
        raise RequestError(
            f"{what} '{name}' must be 1-64 letters, digits, '_', '.' or '-' (it becomes a key-expression chunk)"
        )
    return name


def robot_key(robot: str) -> str:
    """The key chunk of a robot: the local name of its IRI (``…#robot_a`` -> ``robot_a``)."""
    local = robot.rsplit("#", 1)[-1].rsplit("/", 1)[-1].rsplit(":", 1)[-1]
    return check_world_name(local, "robot name")


@dataclass(frozen=True)
class WorldKeys:
    """The key expressions of one world."""

    world: str

    def __post_init__(self) -> None:
        check_world_name(self.world)

    @property
    def root(self) -> str:
        return f"skiros/{self.world}"

    @property
    def alive(self) -> str:
        """The world-model server's liveliness token."""
        return f"{self.root}/alive/wm"

    @property
    def wm(self) -> str:
        return f"{self.root}/wm"

    def ask(self, kind: str) -> str:
        return f"{self.wm}/ask/{kind}"

    @property
    def asks(self) -> str:
        """The one queryable that answers every ask kind (and names the unknown ones)."""
        return f"{self.wm}/ask/*"

    @property
    def tell(self) -> str:
        return f"{self.wm}/tell"

    @property
    def changes(self) -> str:
        return f"{self.wm}/changes"

    @property
    def log(self) -> str:
        return f"{self.wm}/log"

    @property
    def snapshot(self) -> str:
        return f"{self.wm}/snapshot"

    @property
    def ontology(self) -> str:
        return f"{self.wm}/ontology"

    def skill_managers(self, robot: str = "*") -> str:
        """The liveliness tokens of the skill managers of one robot (its key chunk), or of all."""
        return f"{self.root}/alive/skills/{robot}/*"

    @property
    def protected(self) -> list[str]:
        """What only the server may publish on or declare (access control, :mod:`skiros.remote.session`)."""
        return [f"{self.wm}/**", self.alive]

    @property
    def commands(self) -> list[str]:
        """What read-only users may not query: the tell, the tells of served interfaces, the
        control of the runs announced in the world, and the start and control of skills on the
        world's skill managers (they may still describe them and follow their reports)."""
        skills = f"{self.root}/skills/*/*"
        return [self.tell, f"{self.wm}/*/tell/*", f"{self.root}/runs/*/control", f"{skills}/start", f"{skills}/control"]

    def is_tell(self, key: str) -> bool:
        """True for the tell and the tells of served interfaces (what changes the world)."""
        if key == self.tell:
            return True
        parts = key.removeprefix(self.wm + "/").split("/")
        return key.startswith(self.wm + "/") and len(parts) == 3 and parts[1] == "tell"

    def interface(self, name: str, kind: str, operation: str) -> str:
        """An interface's operation (``…/wm/<interface>/<tell|ask>/<operation>``, :mod:`skiros.remote.interface_services`)."""
        return f"{self.wm}/{name}/{kind}/{operation}"


@dataclass(frozen=True)
class SkillManagerKeys:
    """The key expressions of one skill manager: ``robot`` and ``subsystem`` are key chunks."""

    world: str
    robot: str
    subsystem: str

    def __post_init__(self) -> None:
        check_world_name(self.world)
        check_world_name(self.robot, "robot name")
        check_world_name(self.subsystem, "subsystem name")

    @property
    def alive(self) -> str:
        return f"skiros/{self.world}/alive/skills/{self.robot}/{self.subsystem}"

    @property
    def root(self) -> str:
        return f"skiros/{self.world}/skills/{self.robot}/{self.subsystem}"

    @property
    def describe(self) -> str:
        return f"{self.root}/describe"

    @property
    def start(self) -> str:
        return f"{self.root}/start"

    @property
    def control(self) -> str:
        return f"{self.root}/control"

    @property
    def status(self) -> str:
        return f"{self.root}/status"

    @classmethod
    def from_token(cls, key: str) -> SkillManagerKeys | None:
        """The keys of the manager whose token is ``key`` (``skiros/<world>/alive/skills/<robot>/<subsystem>``)."""
        parts = key.split("/")
        if len(parts) != 6 or parts[0] != "skiros" or parts[2:4] != ["alive", "skills"]:
            return None
        try:
            return cls(parts[1], parts[4], parts[5])
        except RequestError:
            return None


@dataclass(frozen=True)
class SimKeys:
    """The key expressions of the simulation (the device server) of one world.

    Devices are named per robot (``robots/<robot>/devices/<device>/…``), so the devices of
    several robots in one simulated hall never share a key.
    """

    world: str

    def __post_init__(self) -> None:
        check_world_name(self.world)

    @property
    def root(self) -> str:
        return f"skiros/{self.world}/sim"

    @property
    def alive(self) -> str:
        """The device server's liveliness token (its readiness signal)."""
        return f"skiros/{self.world}/alive/sim"

    @property
    def served(self) -> str:
        """The one queryable that answers every request under :attr:`root` (and names the unknown ones)."""
        return f"{self.root}/**"

    @property
    def info(self) -> str:
        return f"{self.root}/info"

    @property
    def clock(self) -> str:
        return f"{self.root}/clock"

    @property
    def advance(self) -> str:
        return f"{self.root}/clock/advance"

    def state(self, robot: str) -> str:
        return f"{self.root}/robots/{check_name(robot, 'robot')}/state"

    @property
    def states(self) -> str:
        """Every robot's state publications."""
        return f"{self.root}/robots/*/state"

    def device(self, robot: str, device: str, operation: str) -> str:
        return f"{self.root}/robots/{check_name(robot, 'robot')}/devices/{check_name(device, 'device')}/{operation}"

    @property
    def operations(self) -> str:
        """Every device operation."""
        return f"{self.root}/robots/*/devices/**"

    @property
    def protected(self) -> list[str]:
        """What only the device server may publish on or declare (access control)."""
        return [f"{self.root}/**", self.alive]

    @property
    def commands(self) -> list[str]:
        """What read-only users may not query: the clock and the devices (they may read info and streams)."""
        return [self.advance, self.operations]


def check_name(name: str, what: str) -> str:
    """``name`` if it can be one chunk of a key expression, else a RequestError naming ``what`` it is."""
    if not _NAME.match(name):
        raise RequestError(
            f"{what} name '{name}' must be 1-64 letters, digits, '_', '.' or '-' (a key-expression chunk)"
        )
    return name


#: address scheme -> Zenoh link protocol
SCHEMES = {"zenoh": "tcp", "zenoh+tcp": "tcp", "zenoh+tls": "tls", "zenoh+quic": "quic"}


@dataclass(frozen=True)
class WorldAddress:
    """Where a world is served: ``zenoh://[user[:password]@]host[:port]/world``.

    ``zenoh+tls://`` and ``zenoh+quic://`` connect over TLS or QUIC (certificates in a Zenoh
    configuration file, see ``docs/remote.md``).
    """

    host: str
    port: int
    world: str
    user: str | None = None
    password: str | None = None
    protocol: str = "tcp"

    @property
    def endpoint(self) -> str:
        """The Zenoh endpoint to connect to (``tcp/host:port``)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.protocol}/{host}:{self.port}"

    @property
    def keys(self) -> WorldKeys:
        return WorldKeys(self.world)

    def __str__(self) -> str:
        user = f"{self.user}@" if self.user else ""
        scheme = "zenoh" if self.protocol == "tcp" else f"zenoh+{self.protocol}"
        return f"{scheme}://{user}{self.host}:{self.port}/{self.world}"

    @classmethod
    def parse(cls, url: str) -> WorldAddress:
        """Read a ``zenoh://`` address; a RequestError says what is wrong with it."""
        parts = urlsplit(url)
        if parts.scheme not in SCHEMES:
            raise RequestError(f"'{url}': a world address starts with zenoh:// (zenoh://HOST:PORT/WORLD)")
        try:
            port = parts.port or DEFAULT_PORT
        except ValueError:
            raise RequestError(f"'{url}': the port is not a number in 1-65535") from None
        if not parts.hostname:
            raise RequestError(f"'{url}': no host (zenoh://HOST:PORT/WORLD)")
        world = parts.path.strip("/")
        if not world:
            raise RequestError(f"'{url}': no world name after the host (zenoh://HOST:PORT/WORLD)")
        check_world_name(world)
        user = unquote(parts.username) if parts.username else None
        password = unquote(parts.password) if parts.password else None
        return cls(parts.hostname, port, world, user, password, SCHEMES[parts.scheme])

"""Zenoh sessions for world-model servers and clients: loopback by default, opened on request.

A server is a Zenoh *peer* that listens (default ``tcp/127.0.0.1:7447``); clients are Zenoh
*clients* connected to it, so the server also routes between them (what a skill manager and a
task manager will need). Multicast and gossip scouting are off: nothing is discovered or
announced on the network, every connection is one that was configured.

With ``auth`` (a Zenoh user/password dictionary, ``user:password`` per line) a client must
authenticate to connect at all, and the server's Zenoh access control enforces, per
authenticated user name (which a client cannot forge without the password):

* nobody but the server itself publishes on, or declares a queryable or token under, the
  world model's keys (no forged changes, no fake tell queryable);
* ``read_only`` users cannot query ``…/wm/tell`` (they ask and subscribe, they do not tell).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Protocol

import zenoh

from skiros.remote.errors import ConfigurationError, ServerUnavailableError
from skiros.remote.keys import WorldAddress

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
#: where a client looks for its password when the address carries only the user name
PASSWORD_ENV = "SKIROS_ZENOH_PASSWORD"
#: a Zenoh JSON5 configuration file merged under skiros's settings (TLS, for one)
CONFIG_ENV = "SKIROS_ZENOH_CONFIG"


def base_config(mode: str, extra: str | os.PathLike[str] | None = None) -> zenoh.Config:
    """A Zenoh configuration in ``mode`` with scouting off, on top of the ``extra`` file if given."""
    if extra is not None:
        try:
            config = zenoh.Config.from_file(str(extra))
        except (zenoh.ZError, OSError, ValueError) as exc:
            raise ConfigurationError(f"{extra}: not a Zenoh configuration file: {_text(exc)}") from None
    else:
        config = zenoh.Config()
    _insert(config, "mode", mode)
    _insert(config, "scouting/multicast/enabled", False)
    _insert(config, "scouting/gossip/enabled", False)
    return config


def _insert(config: zenoh.Config, key: str, value: object) -> None:
    try:
        config.insert_json5(key, json.dumps(value))
    except zenoh.ZError as exc:
        raise ConfigurationError(f"Zenoh setting {key} = {value!r} refused: {_text(exc)}") from None


def _text(exc: Exception) -> str:
    """A Zenoh error without the Rust source location it ends with."""
    return str(exc).split(" at /", 1)[0].strip()


_ENDPOINT = re.compile(r"^[a-z][a-z0-9+-]*/\S+$")


def check_endpoints(endpoints: Iterable[str], option: str) -> list[str]:
    """``endpoints`` if each looks like ``protocol/address`` (``tcp/127.0.0.1:7447``), else a ConfigurationError."""
    result = list(endpoints)
    for endpoint in result:
        if not _ENDPOINT.match(endpoint):
            raise ConfigurationError(f"{option} '{endpoint}' is not a Zenoh endpoint (like tcp/127.0.0.1:7447)")
    return result


def read_users(path: str | os.PathLike[str]) -> list[str]:
    """The user names of a Zenoh user/password dictionary (``user:password`` per line)."""
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ConfigurationError(f"{path}: cannot read the user/password file: {exc.strerror or exc}") from None
    users = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        user, sep, password = line.partition(":")
        if not sep or not user or not password:
            raise ConfigurationError(f"{path}:{number}: expected 'user:password'")
        users.append(user)
    if not users:
        raise ConfigurationError(f"{path}: no 'user:password' lines")
    return users


class ServedKeys(Protocol):
    """The keys of a served service (:class:`~skiros.remote.keys.WorldKeys`, :class:`~skiros.remote.keys.SimKeys`)."""

    @property
    def protected(self) -> list[str]:
        """Key expressions only the server may put on, declare queryables or tokens under."""
        ...

    @property
    def commands(self) -> list[str]:
        """Key expressions read-only users may not query (they change the served state)."""
        ...


def access_rules(keys: ServedKeys, users: Sequence[str], read_only: Sequence[str]) -> dict[str, object]:
    """Zenoh access control for a service served to authenticated ``users`` (``read_only`` ones may not query
    its commands: a world's tell, a simulation's clock and devices)."""
    rules: list[dict[str, object]] = [
        {
            "id": "only-the-server-speaks-for-the-world",
            "messages": ["put", "delete", "declare_queryable", "liveliness_token"],
            "flows": ["ingress"],
            "permission": "deny",
            "key_exprs": keys.protected,
        }
    ]
    subjects: list[dict[str, object]] = [{"id": "users", "usernames": list(users)}]
    policies: list[dict[str, object]] = [{"rules": ["only-the-server-speaks-for-the-world"], "subjects": ["users"]}]
    if read_only:
        rules.append(
            {
                "id": "no-tell",
                "messages": ["query"],
                "flows": ["ingress"],
                "permission": "deny",
                "key_exprs": keys.commands,
            }
        )
        subjects.append({"id": "read-only", "usernames": list(read_only)})
        policies.append({"rules": ["no-tell"], "subjects": ["read-only"]})
    return {
        "enabled": True,
        "default_permission": "allow",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def server_config(
    keys: ServedKeys,
    *,
    listen: Iterable[str] = (DEFAULT_LISTEN,),
    connect: Iterable[str] = (),
    auth: str | os.PathLike[str] | None = None,
    read_only: Sequence[str] = (),
    extra: str | os.PathLike[str] | None = None,
) -> zenoh.Config:
    """The configuration of a server's session (see the module docstring): a world-model server's, or a
    simulation's device server's (``keys`` says which keys are its own and which are commands)."""
    config = base_config("peer", extra)
    _insert(config, "listen/endpoints", check_endpoints(listen, "--listen"))
    connect = check_endpoints(connect, "--connect")
    if connect:
        _insert(config, "connect/endpoints", connect)
    if read_only and auth is None:
        raise ConfigurationError(
            "read-only users need --auth: the server tells users apart by their Zenoh user name and password"
        )
    if auth is not None:
        users = read_users(auth)
        unknown = [u for u in read_only if u not in users]
        if unknown:
            raise ConfigurationError(f"read-only user(s) {', '.join(unknown)} not in {auth}")
        _insert(config, "transport/auth/usrpwd", {"dictionary_file": str(Path(auth).resolve())})
        _insert(config, "access_control", access_rules(keys, users, read_only))
    return config


def client_config(address: WorldAddress, *, extra: str | os.PathLike[str] | None = None) -> zenoh.Config:
    """The configuration of a client of the world at ``address`` (credentials from it or the environment)."""
    config = base_config("client", extra)
    _insert(config, "connect/endpoints", [address.endpoint])
    if address.user:
        password = address.password or os.environ.get(PASSWORD_ENV)
        if not password:
            raise ConfigurationError(
                f"{address}: user '{address.user}' needs a password (in the address or ${PASSWORD_ENV})"
            )
        _insert(config, "transport/auth/usrpwd", {"user": address.user, "password": password})
    return config


def open_session(config: zenoh.Config, what: str) -> zenoh.Session:
    """``zenoh.open(config)`` with an error that says what could not be reached and why it may be."""
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        text = _text(exc)
        if "Unable to connect" in text:
            raise ServerUnavailableError(
                f"cannot connect to {what}: no server listens there, or it refused this client's credentials ({text})"
            ) from None
        if "bind" in text.lower() or "address" in text.lower():
            raise ConfigurationError(f"cannot listen for {what}: {text} (port in use?)") from None
        raise ConfigurationError(f"cannot open a Zenoh session for {what}: {text}") from None


def undeclare(entities: list[Any]) -> None:
    """Undeclare Zenoh entities (queryables, tokens, subscribers), the last declared first, and forget them."""
    for entity in reversed(entities):
        try:
            entity.undeclare()
        except zenoh.ZError:  # its session is closed already
            pass
    entities.clear()

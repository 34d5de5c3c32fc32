"""Who may reach the monitor: the address it listens on and the token every request carries.

The monitor listens on loopback (127.0.0.1) unless told otherwise; listening elsewhere is
allowed only with a token. A token is made for every server (other users of a machine reach
its loopback too): the URL printed once carries it (``?token=…``), and every websocket,
image, mesh, state and trace request must present it, in the URL or in the ``X-Skiros-Token``
header. Tokens are compared in constant time.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from collections.abc import Mapping

LOOPBACK = "127.0.0.1"
TOKEN_HEADER = "x-skiros-token"


def new_token() -> str:
    return secrets.token_urlsafe(18)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def token_ok(expected: str, query: Mapping[str, str], headers: Mapping[str, str]) -> bool:
    """True when the request presents ``expected`` (in ``?token=`` or the header)."""
    given = query.get("token") or headers.get(TOKEN_HEADER) or ""
    return hmac.compare_digest(given.encode(), expected.encode())

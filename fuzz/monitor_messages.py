"""Fuzz target: the monitor's websocket messages (a text frame through
:func:`~skiros.monitor.messages.parse_request`)."""

from __future__ import annotations

from fuzz.harness import Check, Target, fuzz, refused


def setup() -> Check:
    from skiros.monitor.messages import parse_request

    def check(data: bytes) -> None:
        try:
            parse_request(data)
        except Exception as exc:
            refused(exc)

    return check


TARGET = Target("monitor_messages", setup)

if __name__ == "__main__":
    fuzz(TARGET)

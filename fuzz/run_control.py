"""Fuzz target: the run channel's control payloads (``…/runs/<run>/control`` served by
:class:`~skiros.remote.run_channel.RunPublisher`, answered by
:class:`~skiros.monitor.run_announcer.RunAnnouncer`'s control handler on a real
:class:`~skiros.task.run_control.RunControl`)."""

from __future__ import annotations

from types import SimpleNamespace

from fuzz.harness import Check, FakeQuery, Target, fuzz


def setup() -> Check:
    from skiros.monitor.run_announcer import RunAnnouncer
    from skiros.remote.run_channel import RunKeys, RunPublisher
    from skiros.task.run_control import RunControl

    keys = RunKeys("lab", "kitting-1")
    posted: list[object] = []
    announcer = SimpleNamespace(
        tm=SimpleNamespace(control=RunControl()),
        publisher=SimpleNamespace(post=posted.append),
        operators=[],
        run=keys.run,
    )

    def control(request: object) -> object:
        return RunAnnouncer._control(announcer, request)  # type: ignore[arg-type]

    publisher = RunPublisher(None, keys, control=control)  # type: ignore[arg-type]  # never started

    def check(data: bytes) -> None:
        query = FakeQuery(keys.control, data or None)
        publisher._serve_control(query)  # type: ignore[arg-type]
        query.check_answer()
        posted.clear()

    return check


TARGET = Target("run_control", setup)

if __name__ == "__main__":
    fuzz(TARGET)

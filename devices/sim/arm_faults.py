"""Arm faults, injected in what the arm device does and answers.

- :class:`ArmSilentOnce` ("arm not answering", a device timeout): the ``nth`` trajectory sent to
  the arm (default the second) is accepted and never heard of again — the arm does not move and
  its motion handle stays ``running`` for ever, as a driver whose command was lost. Only a
  watchdog above the device can notice (:class:`primitives.motion.watchdog.MotionWatchdog`).
- :class:`TrackingErrorOnce`: the first time a motion is a third done, the shoulder and elbow
  drives lose their torque for a moment (a current limit tripping); the arm sags under gravity
  and its own tracking check fails the motion, as a real controller's does.
- :class:`DriverErrorOnce` (a skill raising an exception): the ``nth`` trajectory sent to the arm
  raises ``RuntimeError`` from inside the driver, so the skill that sent it raises.
"""

from __future__ import annotations

from typing import Any

from skiros.device.interfaces import Motion


class _ArmCommands:
    """Wraps ``sim.arm.execute``: counts the trajectories sent and keeps the last motion handle."""

    def __init__(self, sim: Any) -> None:
        self.sim, self.sent, self.fired = sim, 0, False
        self.motion: Motion | None = None
        self._execute = sim.arm.execute
        sim.arm.execute = self._faulty_execute

    def _faulty_execute(self, trajectory: Any, **options: Any) -> Motion:
        self.sent += 1
        self.motion = self.command(trajectory, options)
        return self.motion

    def command(self, trajectory: Any, options: dict[str, Any]) -> Motion:
        return self._execute(trajectory, **options)

    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        pass


class _NthCommand(_ArmCommands):
    """The ``nth`` trajectory goes to :meth:`misbehave` instead of the arm."""

    def __init__(self, sim: Any, nth: int = 2) -> None:
        super().__init__(sim)
        self.nth = nth

    def command(self, trajectory: Any, options: dict[str, Any]) -> Motion:
        if self.fired or self.sent != self.nth:
            return super().command(trajectory, options)
        self.fired = True
        return self.misbehave()

    def misbehave(self) -> Motion:
        raise NotImplementedError


class ArmSilentOnce(_NthCommand):
    """The ``nth`` trajectory is swallowed: a motion handle that stays running, an arm that stays put."""

    def misbehave(self) -> Motion:
        return Motion()  # running, and nobody will ever update it


class DriverErrorOnce(_NthCommand):
    """The ``nth`` trajectory raises ``RuntimeError`` in the driver."""

    def misbehave(self) -> Motion:
        raise RuntimeError(f"{self.sim.arm.name} driver: connection reset while sending a trajectory")


class TrackingErrorOnce(_ArmCommands):
    """The first motion to reach ``progress`` loses the torque of its shoulder and elbow drives
    (``weak`` of their effort) until it fails, at most ``seconds``; then the torque comes back."""

    def __init__(self, sim: Any, progress: float = 0.35, weak: float = 0.01, seconds: float = 1.0) -> None:
        super().__init__(sim)
        self.progress, self.weak, self.seconds = progress, weak, seconds
        self.since: float | None = None
        self.effort = sim.arm.effort.copy()
        self.message = ""

    def after_step(self, t: float) -> None:
        motion = self.motion
        if self.since is None:
            if not self.fired and motion is not None and not motion.done and motion.progress >= self.progress:
                self.fired, self.since = True, t
                self.sim.arm.effort[1:3] = self.effort[1:3] * self.weak
            return
        if self.since >= 0 and (motion is None or motion.done or t - self.since > self.seconds):
            self.sim.arm.effort[:] = self.effort
            self.message = motion.message if motion is not None else ""
            self.since = -1.0
            if motion is None or motion.done:  # the failed motion left the arm held with weak drives
                self.sim.arm.stop()


__all__ = ["ArmSilentOnce", "DriverErrorOnce", "TrackingErrorOnce"]

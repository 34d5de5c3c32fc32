"""``skiros launch``: start the processes of a deployment, show their output, stop them together.

:class:`Launcher` runs a checked :class:`~skiros.remote.deployment.Deployment`:

1. components start by rank (the world-model server, then the simulation, the skill managers,
   the monitor, the tasks), the components of one rank together; each must print the line its
   kind says it is ready with (``serving world …``, ``serving skills …``) within its start timeout;
2. every line a component prints is shown prefixed with its name, in its colour;
3. the deployment ends when every task has ended (exit code 0 if all succeeded, else 1 naming the
   task that failed), when a component dies (1, naming it: "component 'arm' (skills) died with
   exit code -9") — unless it may be started again (a skill manager's ``restarts``: it comes back,
   and the task managers use it again) —, when one fails to start (1, naming it, with its last
   lines), or on Ctrl-C or SIGTERM (130);
4. then every process still running is stopped, in the reverse order of their start: SIGTERM to
   its process group, SIGKILL after the deployment's ``stop_timeout``. Nothing is left running.

Components run in the launcher's working folder (the deployment's paths are made absolute), in
process groups of their own, so a Ctrl-C at the terminal reaches the launcher
only, and the launcher stops them in order (the tasks before the skill managers before the
world-model server).
"""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from skiros.remote.deployment import COMPONENT_KINDS, Component, Deployment
from skiros.remote.serve import stop_on_sigterm

COLOURS = ("cyan", "magenta", "green", "yellow", "blue", "bright_red", "bright_cyan", "bright_magenta")
#: exit code of a deployment stopped by Ctrl-C or SIGTERM
EXIT_INTERRUPTED = 130
#: exit code of a deployment whose task failed or whose component died or did not start
EXIT_FAILED = 1

#: ``echo(component, colour, line)``: show one line a component printed
Echo = Callable[[str, str, str], None]


@dataclass
class _Process:
    """A started component: its process, its output's last lines, whether it said it is ready."""

    component: Component
    colour: str
    popen: subprocess.Popen[str]
    ready: threading.Event = field(default_factory=threading.Event)
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=15))
    reader: threading.Thread | None = None
    #: how many times it was started again after it died (at most its component's ``restarts``)
    restarted: int = 0

    @property
    def name(self) -> str:
        return self.component.name

    @property
    def what(self) -> str:
        return f"component '{self.name}' ({self.component.kind})"

    def exit_code(self) -> int | None:
        return self.popen.poll()


@dataclass(frozen=True)
class LaunchResult:
    """How a deployment ended: its exit code and why."""

    code: int
    message: str


class Launcher:
    """Runs a deployment (see the module docstring)."""

    def __init__(
        self,
        deployment: Deployment,
        *,
        echo: Echo,
        say: Callable[[str], None],
        python: str = sys.executable,
        env: dict[str, str] | None = None,
    ) -> None:
        self.deployment = deployment
        self.echo, self.say = echo, say
        self.python = python
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200", **(env or {})}
        self.processes: list[_Process] = []
        self._stop = threading.Event()

    def command(self, component: Component) -> list[str]:
        """The command line that starts ``component``."""
        kind = COMPONENT_KINDS[component.kind]
        return [self.python, "-m", "skiros", *kind.command(component, self.deployment)]

    def stop(self) -> None:
        """Ask a running :meth:`run` to end (a signal handler, another thread)."""
        self._stop.set()

    def run(self) -> LaunchResult:
        """Start, supervise and stop the deployment; never leaves a process running."""
        previous = stop_on_sigterm(self._stop)
        try:
            result = self._start_all() or self._supervise()
        except KeyboardInterrupt:
            result = LaunchResult(EXIT_INTERRUPTED, "interrupted (Ctrl-C): stopping every component")
        finally:
            try:
                self._stop_all()
            finally:
                previous()
        return result

    # -- starting -----------------------------------------------------------------------
    def _start_all(self) -> LaunchResult | None:
        ranks = sorted({COMPONENT_KINDS[c.kind].rank for c in self.deployment.components})
        for rank in ranks:
            group = [c for c in self.deployment.components if COMPONENT_KINDS[c.kind].rank == rank]
            started = [self._start(c) for c in group]
            for process in started:
                failed = self._wait_ready(process)
                if failed is not None:
                    return failed
        return None

    def _start(self, component: Component, colour: str | None = None) -> _Process:
        colour = colour or COLOURS[len(self.processes) % len(COLOURS)]
        popen = subprocess.Popen(
            self.command(component),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=self.env,
            start_new_session=True,  # its own process group: Ctrl-C reaches the launcher only
        )
        process = _Process(component, colour, popen)
        ready = COMPONENT_KINDS[component.kind].ready
        if ready is None:
            process.ready.set()
        process.reader = threading.Thread(
            target=self._read, args=(process, popen.stdout, re.compile(ready) if ready else None), daemon=True
        )
        process.reader.start()
        self.processes.append(process)
        self.say(f"started {process.what}: pid {popen.pid}")
        return process

    def _restart(self, process: _Process) -> bool:
        """Start a component that died again if its ``restarts`` allow (a skill manager coming back)."""
        allowed = int(process.component.get("restarts", 0))
        if process.restarted >= allowed:
            return False
        self.say(
            f"{process.what} died with exit code {process.exit_code()}: starting it again "
            f"({process.restarted + 1} of {allowed})"
        )
        if process.reader is not None:
            process.reader.join(timeout=2)
        index = self.processes.index(process)
        self.processes.remove(process)
        again = self._start(_next_life(process.component, process.restarted + 1), process.colour)
        again.restarted = process.restarted + 1
        self.processes.remove(again)
        self.processes.insert(index, again)  # its place in the stop order
        return True

    def _read(self, process: _Process, stream: IO[str] | None, ready: re.Pattern[str] | None) -> None:
        if stream is None:
            return
        for raw in stream:
            line = raw.rstrip("\n")
            process.tail.append(line)
            self.echo(process.name, process.colour, line)
            if ready is not None and not process.ready.is_set() and ready.search(line):
                process.ready.set()

    def _wait_ready(self, process: _Process) -> LaunchResult | None:
        deadline = time.monotonic() + process.component.start_timeout
        while not process.ready.wait(0.05):
            if self._stop.is_set():
                return LaunchResult(EXIT_INTERRUPTED, "stopped while starting: stopping every component")
            code = process.exit_code()
            if code is not None:
                if process.reader is not None:
                    process.reader.join(timeout=2)  # its last lines say why
                return LaunchResult(
                    EXIT_FAILED, f"{process.what} failed to start: it exited with code {code}{_tail(process)}"
                )
            died = self._died(exclude=process)
            if died is not None:
                return died
            if time.monotonic() > deadline:
                return LaunchResult(
                    EXIT_FAILED,
                    f"{process.what} did not say it is ready within {process.component.start_timeout:g} s{_tail(process)}",
                )
        return None

    # -- running ------------------------------------------------------------------------
    def _died(self, exclude: _Process | None = None) -> LaunchResult | None:
        """A component that is not a task and ended on its own: the deployment cannot go on."""
        for process in self.processes:
            if process is exclude or COMPONENT_KINDS[process.component.kind].task:
                continue
            code = process.exit_code()
            if code is not None:
                return LaunchResult(EXIT_FAILED, f"{process.what} died with exit code {code}{_tail(process)}")
        return None

    def _supervise(self) -> LaunchResult:
        tasks = [p for p in self.processes if COMPONENT_KINDS[p.component.kind].task]
        if tasks:
            self.say(f"running: {len(tasks)} task(s); Ctrl-C stops every component")
        else:
            self.say("running; Ctrl-C stops every component")
        while not self._stop.wait(0.1):
            for process in list(self.processes):
                if not COMPONENT_KINDS[process.component.kind].task and process.exit_code() is not None:
                    self._restart(process)
            died = self._died()
            if died is not None:
                return died
            codes = [p.exit_code() for p in tasks]
            if tasks and all(code is not None for code in codes):
                failed = [p for p, code in zip(tasks, codes, strict=True) if code != 0]
                if failed:
                    names = ", ".join(f"'{p.name}' (exit code {p.exit_code()})" for p in failed)
                    return LaunchResult(EXIT_FAILED, f"task(s) {names} failed; stopping every component")
                return LaunchResult(0, "every task succeeded; stopping every component")
        return LaunchResult(EXIT_INTERRUPTED, "stopped: stopping every component")

    # -- stopping -----------------------------------------------------------------------
    def _stop_all(self) -> None:
        for process in reversed(self.processes):
            if process.exit_code() is None:
                _signal(process, signal.SIGTERM)
                try:
                    process.popen.wait(self.deployment.stop_timeout)
                except subprocess.TimeoutExpired:
                    self.say(f"{process.what} did not stop within {self.deployment.stop_timeout:g} s: killed")
                    _signal(process, signal.SIGKILL)
                    process.popen.wait(10)
            # the rest of its group (a component's own children), if any is left
            _signal(process, signal.SIGKILL)
            if process.reader is not None:
                process.reader.join(timeout=2)


def _next_life(component: Component, n: int) -> Component:
    """The component as started again the ``n``-th time: its trace in a file of its own (``arm.1.jsonl``)."""
    trace = component.get("trace")
    if trace is None:
        return component
    path = Path(trace)
    return dataclasses.replace(
        component, options={**component.options, "trace": str(path.with_stem(f"{path.stem}.{n}"))}
    )


def _signal(process: _Process, sig: signal.Signals) -> None:
    try:
        os.killpg(process.popen.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _tail(process: _Process) -> str:
    lines = [line for line in process.tail if line.strip()]
    return (":\n    " + "\n    ".join(lines[-6:])) if lines else ""


__all__ = ["COLOURS", "EXIT_FAILED", "EXIT_INTERRUPTED", "LaunchResult", "Launcher"]

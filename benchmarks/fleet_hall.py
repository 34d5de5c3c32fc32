"""Runs of the fleet hall (``ontology/scenes/fleet_hall.ttl``): its robots' kitting orders, each process real.

:func:`run_hall` writes a deployment like ``deploy/fleet.yaml`` — the world-model server, the hall's
simulation, each robot's arm and base skill managers on its served devices, each robot's order — for
the robots asked for, on free loopback ports and with the traces in a folder of its own, and runs it
with :class:`~skiros.remote.launch.Launcher` (what ``skiros launch`` runs). Optionally it kills one
component (SIGKILL) once a robot's order has run for a while, as a crash would.

What a run shows comes from what the processes wrote, never from the simulator's ground truth:

* the simulated time the hall's clock moved (the simulation's summary line when it stops: it moves only
  while a skill manager ticks a skill, and the managers of both robots drive the one clock together);
* per robot, the parts its order fetched and the parts it placed into its kit (the ``skill_end`` events of
  ``ks:FetchPart`` and ``ks:PlacePart`` in its trace), and whether its goal was reached;
* ``double_claims``: parts that two robots' orders both fetched.

``fleet_throughput_ratio`` (:mod:`benchmarks.fleet`) is the parts kitted per hour of simulated time of
the two robots on the hall over that of robot A alone on the same hall and order.

Every skill manager writes its own trace too (``arm_a.jsonl``…, ``arm_b.1.jsonl`` once started again):
the skills below each dispatched step, on the hall's clock.
"""

from __future__ import annotations

import math
import re
import signal
import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from skiros.remote.deployment import load_deployment
from skiros.remote.launch import Launcher, LaunchResult
from skiros.task.trace import read_trace

REPO = Path(__file__).resolve().parents[1]
WORLD = "fleet_hall"
#: what each robot's skill managers offer (as deploy/fleet.yaml)
OFFERS = {"arm": "[ks:FetchPart, ks:PlacePart]", "base": "[ks:DriveTo]"}
SIMULATED = re.compile(r"^stopped: ([0-9.]+) s of simulated time")


@dataclass(frozen=True)
class Kill:
    """Kill ``component`` (SIGKILL) ``after`` wall seconds of ``order``'s run (counted from its first plan)."""

    component: str
    order: str
    after: float


@dataclass
class HallRun:
    """What one run of the hall did (see the module docstring)."""

    result: LaunchResult
    #: the simulated seconds the hall's clock moved while it served
    simulated: float
    #: robot letter → the parts its order fetched, and those it placed (in order)
    fetched: dict[str, list[str]] = field(default_factory=dict)
    placed: dict[str, list[str]] = field(default_factory=dict)
    #: robot letter → its order's last output lines (the goal's report)
    reports: dict[str, list[str]] = field(default_factory=dict)
    #: every line each component printed
    lines: dict[str, list[str]] = field(default_factory=dict)
    #: when a component was killed: its name, else None
    killed: str | None = None

    @property
    def kitted(self) -> int:
        return sum(len(parts) for parts in self.placed.values())

    @property
    def double_claims(self) -> int:
        """Parts that more than one robot's order fetched."""
        seen: dict[str, int] = {}
        for parts in self.fetched.values():
            for part in set(parts):
                seen[part] = seen.get(part, 0) + 1
        return sum(n > 1 for n in seen.values())

    def reached(self, robot: str) -> bool:
        return any("goal: reached" in line for line in self.reports.get(robot, []))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def hall_deployment(folder: Path, robots: Sequence[str], *, restarts: int = 1) -> Path:
    """A deployment file of the hall for ``robots`` (letters: ``a``, ``b``) in ``folder``; its path."""
    folder = folder.resolve()
    wm_port, sim_port = free_port(), free_port()
    tasks = {r: REPO / "tasks" / f"hall_order_{r}.yaml" for r in robots}
    lines = [
        f"name: fleet hall, robots {', '.join(robots)}",
        f"world: zenoh://127.0.0.1:{wm_port}/{WORLD}",
        "components:",
        "  wm: {kind: wm, scene: fleet_hall.ttl}",
        f"  sim: {{kind: sim, task: '{REPO / 'tasks' / 'hall_order_a.yaml'}', port: {sim_port}}}",
    ]
    for r in robots:
        for subsystem, offer in OFFERS.items():
            lines.append(
                f"  {subsystem}_{r}: {{kind: skills, robot: ':robot_{r}', subsystem: {subsystem}, "
                f"task: '{tasks[r]}', sim: sim, offer: {offer}, restarts: {restarts}, "
                f"trace: '{folder / f'{subsystem}_{r}.jsonl'}'}}"
            )
    for r in robots:
        lines.append(f"  order_{r}: {{kind: task, task: '{tasks[r]}', trace: '{folder / f'order_{r}.jsonl'}'}}")
    path = folder / "hall.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def run_hall(
    folder: Path,
    robots: Sequence[str] = ("a", "b"),
    *,
    kill: Kill | None = None,
    echo: Callable[[str, str], None] | None = None,
    timeout: float = 900.0,
) -> HallRun:
    """Run the hall's orders of ``robots`` (see the module docstring); ``echo(component, line)`` sees every line."""
    folder = folder.resolve()
    folder.mkdir(parents=True, exist_ok=True)
    deployment = load_deployment(hall_deployment(folder, robots))
    lines: dict[str, list[str]] = {}
    planned: dict[str, float] = {}

    def on_line(component: str, colour: str, line: str) -> None:
        lines.setdefault(component, []).append(line)
        if component.startswith("order_") and "plan 1 " in line:
            planned.setdefault(component, time.monotonic())
        if echo is not None:
            echo(component, line)

    launcher = Launcher(deployment, echo=on_line, say=lambda line: on_line("launch", "", line))
    killed: list[str] = []
    done = threading.Event()

    def supervise() -> None:
        deadline = time.monotonic() + timeout
        while not done.wait(0.2):
            if time.monotonic() > deadline:
                on_line("launch", "", f"the hall ran longer than {timeout:g} s: stopped")
                launcher.stop()
                return
            if kill is None or killed or time.monotonic() - planned.get(kill.order, math.inf) < kill.after:
                continue
            victim = next((p for p in launcher.processes if p.name == kill.component), None)
            if victim is not None and victim.exit_code() is None:
                victim.popen.send_signal(signal.SIGKILL)
                killed.append(kill.component)
                on_line("launch", "", f"killed component '{kill.component}' (SIGKILL)")

    watcher = threading.Thread(target=supervise, name="hall-supervisor", daemon=True)
    watcher.start()
    try:
        result = launcher.run()
    finally:
        done.set()
        watcher.join(5)
    simulated = next((float(m.group(1)) for line in lines.get("sim", []) if (m := SIMULATED.match(line))), float("nan"))
    run = HallRun(result, simulated, lines=lines, killed=killed[0] if killed else None)
    for r in robots:
        trace = folder / f"order_{r}.jsonl"
        events = read_trace(trace) if trace.is_file() else []
        ends = [e for e in events if e.get("event") == "skill_end" and e.get("status") == "success"]
        run.fetched[r] = [str(e["params"].get("part")) for e in ends if e.get("skill") == "ks:FetchPart"]
        run.placed[r] = [str(e["params"].get("part")) for e in ends if e.get("skill") == "ks:PlacePart"]
        run.reports[r] = lines.get(f"order_{r}", [])[-6:]
    return run


__all__ = ["HallRun", "Kill", "hall_deployment", "run_hall"]

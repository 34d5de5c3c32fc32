"""``skiros bench fleet``: skill managers in their own processes, on loopback (issue 13).

One world-model server (``skiros wm serve``, ``ontology/scenes/shared_pallet.ttl``) and skill managers
of its two robots (``skiros skills serve``), each in its own process; the task managers run in this
one, each with its own replica. Every figure is compute (wall) time on this machine, noisy on a
shared one (median and spread are printed):

* ``fleet_dispatch_s`` — a task manager dispatches a skill (``common:Wait``, 0 s) to a skill manager
  of another process until the manager's first report is back here: the start request, the
  manager's tick (grounding, pre-conditions, the skill's first tick) and the reply. Median (goal ≤ 5 ms);
* ``fleet_tick_overhead`` — the task manager's tick of a 100-node tree (a parallel of 100 running
  waits) whose skills run on a skill manager of another process, over the same tree run in this
  process; medians (goal ≤ 2). The manager over there ticks them as it would in-process, on its own
  core, every period: ``fleet_remote_manager_tick_s`` is not measured apart;
* ``fleet_lost_detect_s`` — a skill manager killed (SIGKILL) while one of its skills runs, until the
  task's step has failed as "skill manager lost". Median (goal ≤ 1 s). ``fleet_lost_frozen_s``: the
  same for a manager frozen (SIGSTOP, as behind a cut network), noticed when its Zenoh lease (0.8 s)
  runs out;
* ``fleet_double_claims`` — over ``--races`` rounds two robots' task managers both plan to fetch
  the same part (both plan before either acts) and race for it: parts that entered both robots'
  grippers (goal 0). ``fleet_race_winners`` counts rounds with exactly one winner.

* ``fleet_throughput_ratio`` — the fleet hall (:mod:`benchmarks.fleet_hall`, ``deploy/fleet.yaml``: every
  component its own process) runs both robots' kitting orders at once, then robot A's alone on the same
  hall: parts kitted per hour of simulated time, two robots over one (goal ≥ 1.8; ``--hall`` runs each
  way, the median ratio). The hall's runs count in ``fleet_double_claims`` too (parts both robots'
  orders fetched); ``fleet_hall_orders`` is the orders that reached their goal over the orders run.
"""

from __future__ import annotations

import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path

from py_trees.common import Status as PtStatus
from rich.console import Console

from benchmarks.common import BenchError, Stat, bench_console, format_seconds, table, verdict, write_metrics
from benchmarks.fleet_hall import HallRun, run_hall
from benchmarks.remote import served
from skiros.core.clock import WallClock
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.remote import RemoteWorldModel
from skiros.remote.skill_discovery import SkillManagerDiscovery
from skiros.remote.skill_proxy import LOST, RemoteSkillCall, RemoteSkillManager
from skiros.skill import SkillManager, parallel, skill
from skiros.task import Task, TaskManager
from skiros.task.planning.executor import GoalHandle, GoalStatus, PlanningOptions, achieve
from skiros.world import OntologyCatalog, WorldModel
from skiros.world.changes import ChangeSet
from skiros.world.scene_io import scene_path

SCENE = "shared_pallet.ttl"
WAIT = "http://skiros.dev/ontology/skills/common.owl#Wait"
START_TIMEOUT = 120.0
CONTAIN = "http://skiros.dev/ontology/skiros.owl#contain"

#: metric -> (goal text, test of the figure)
GOALS: dict[str, tuple[str, Callable[[float], bool]]] = {
    "fleet_dispatch_s": ("≤ 5 ms median", lambda v: v <= 5e-3),
    "fleet_tick_overhead": ("≤ 2", lambda v: v <= 2.0),
    "fleet_lost_detect_s": ("≤ 1 s median", lambda v: v <= 1.0),
    "fleet_double_claims": ("0", lambda v: v == 0),
    "fleet_throughput_ratio": ("≥ 1.8", lambda v: v >= 1.8),
}


@contextmanager
def skill_manager(url: str, robot: str, subsystem: str) -> Iterator[subprocess.Popen[str]]:
    """``skiros skills serve`` in its own process; yields it once it says it serves; stopped after."""
    command = [sys.executable, "-m", "skiros", "skills", "serve", "--robot", robot, "--subsystem", subsystem]
    process = subprocess.Popen([*command, "--wm", url], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    ready = threading.Event()
    lines: list[str] = []

    def read() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line)
            if line.startswith("serving skills"):
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not ready.wait(0.1):
            if process.poll() is not None or time.monotonic() > deadline:
                raise BenchError("a skill manager did not start:\n" + "".join(lines[-10:]))
        yield process
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGCONT)
            process.terminate()
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)


def _manager(wm: RemoteWorldModel, robot: str, subsystem: str) -> tuple[SkillManagerDiscovery, RemoteSkillManager]:
    discovery = SkillManagerDiscovery(wm, robot)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        found = [m for m in discovery.wait(5) if m.subsystem == subsystem and m.available]
        if found:
            return discovery, found[0]
    discovery.close()
    raise BenchError(f"no skill manager {robot}/{subsystem} described itself within 30 s")


def _until(condition: Callable[[], bool], timeout: float, what: str, step: float = 0.0005) -> float:
    """Poll ``condition``; the monotonic time it first held. A BenchError after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise BenchError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(step)
    return time.monotonic()


def _reported(call: RemoteSkillCall) -> bool:
    return call.first_report_at is not None


def _started(call: RemoteSkillCall) -> bool:
    return call.update().started


def _done(call: RemoteSkillCall) -> bool:
    return call.done


# -- the measurements ---------------------------------------------------------------------------
def bench_dispatch(manager: RemoteSkillManager, samples: int) -> list[float]:
    """Dispatch → first report back, per call (a 0 s wait: its first report is its end)."""
    times = []
    for _ in range(samples):
        call = manager.dispatch(WAIT, {"duration": 0.0})
        _until(partial(_reported, call), 10, "a first report")
        assert call.first_report_at is not None
        times.append(call.first_report_at - call.dispatched_at)
        _until(partial(_done, call), 10, "the call to end")
    return times


def _tick_times(tm: TaskManager, task: Task, ticks: int, ready: Callable[[], bool]) -> list[float]:
    built = tm.build(task)
    root = built.root
    root.tick_once()  # starts (or dispatches) the 100 waits
    _until(ready, 60, "the 100 waits to start")
    times = []
    for _ in range(ticks):
        started = time.perf_counter()
        root.tick_once()
        times.append(time.perf_counter() - started)
        time.sleep(0.002)
    root.stop(PtStatus.INVALID)
    return times


def bench_tick(
    wm: RemoteWorldModel, manager: RemoteSkillManager, local: WorldModel, ticks: int
) -> dict[str, list[float]]:
    """The task manager's tick of 100 running waits: run elsewhere vs in this process."""
    tree = parallel(*(skill("common:Wait", duration=600.0) for _ in range(100)))
    remote_tm = TaskManager(wm, [manager], clock=WallClock(), trace=False)

    def remote_started() -> bool:
        calls = list(manager._calls.values())
        return len(calls) == 100 and all(c.update().started for c in calls)

    remote = _tick_times(remote_tm, Task("100 waits elsewhere", tree=tree, clock="wall"), ticks, remote_started)
    _until(lambda: not manager._calls, 30, "the 100 waits over there to be preempted")
    pm = plugin_manager()
    here = SkillManager(local, manager.subsystem, robot=manager.robot, clock=WallClock())
    here.load_plugins(pm)
    local_tm = TaskManager(local, [here], clock=WallClock(), trace=False)
    inprocess = _tick_times(local_tm, Task("100 waits here", tree=tree, clock="wall"), ticks, lambda: True)
    return {"remote": remote, "inprocess": inprocess}


def bench_lost(url: str, wm: RemoteWorldModel, robot: str, kills: int, *, freeze: bool) -> list[float]:
    """A running wait's manager killed (or frozen) → its step failed here, per kill."""
    times = []
    for n in range(kills):
        subsystem = f"victim{n}" if not freeze else f"frozen{n}"
        with skill_manager(url, robot, subsystem) as process:
            discovery, manager = _manager(wm, robot, subsystem)
            try:
                call = manager.dispatch(WAIT, {"duration": 600.0})
                _until(partial(_started, call), 10, "the wait to start")
                killed = time.monotonic()
                os.kill(process.pid, signal.SIGSTOP if freeze else signal.SIGKILL)
                failed = _until(partial(_done, call), 10, "the step to fail")
                result = call.update().result
                if result is None or not result.message.startswith(LOST):
                    raise BenchError(f"the step ended otherwise: {result}")
                times.append(failed - killed)
            finally:
                discovery.close()
    return times


def bench_races(url: str, setup: RemoteWorldModel, rounds: int) -> dict[str, int]:
    """Two robots' task managers race for one new part per round (see the module docstring)."""
    runners = []
    discoveries = []
    for robot in ("a", "b"):
        wm = RemoteWorldModel.connect(url, timeout=10.0)
        discovery, manager = _manager(wm, f":robot_{robot}", "arm")
        discoveries.append(discovery)
        runners.append((TaskManager(wm, [manager], clock=WallClock(), trace=False), robot))
    grippers = {setup.iri(":gripper_a"), setup.iri(":gripper_b")}
    entered: dict[str, set[str]] = {}

    def watch(change: ChangeSet) -> None:  # every part that entered a gripper, and which
        for s, p, o in change.added:
            if p == CONTAIN and s in grippers and isinstance(o, str):
                entered.setdefault(o, set()).add(s)

    subscription = setup.subscribe(watch)
    winners = 0
    try:
        for n in range(rounds):
            with setup.transaction() as tx:
                part = tx.add_element("kit:Alternator", id=f":race_part_{n}", parent=":pallet")
            handles = _race(runners, part, setup)
            reached = [h for h in handles if h.status is GoalStatus.REACHED]
            winners += len(reached) == 1
        setup.sync()
    finally:
        subscription.cancel()
        for discovery in discoveries:
            discovery.close()
        for tm, _robot in runners:
            tm.wm.close()
    return {"double_claims": sum(len(g) > 1 for g in entered.values()), "winners": winners}


def _race(runners: list[tuple[TaskManager, str]], part: str, wm: WorldModel) -> list[GoalHandle]:
    both_planned = threading.Barrier(len(runners), timeout=120)
    handles: list[GoalHandle] = []
    short = wm.ns.compact(part)

    def order(tm: TaskManager, robot: str) -> None:
        goal = {"relation": "skiros:contain", "subject": f":compartment_{robot}", "object": short}
        task = Task(f"fetch {short}", goal=None, robot=f":robot_{robot}", clock="wall")
        first: list[object] = []
        assert isinstance(tm.wm, RemoteWorldModel)
        tm.wm.sync()  # the new part, made on another replica

        def on_plan(plan: object) -> None:
            if not first:
                first.append(plan)
                both_planned.wait()

        options = PlanningOptions(skills=["common:WmPick", "common:WmPlace"])
        handles.append(achieve(tm, goal, task=task, options=options, trace=False, on_plan=on_plan))

    threads = [threading.Thread(target=order, args=runner) for runner in runners]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(300)
    if len(handles) != len(runners):
        raise BenchError("a robot's order did not end")
    return handles


# -- the run ------------------------------------------------------------------------------------
def run_fleet_bench(
    *,
    samples: int = 200,
    ticks: int = 200,
    kills: int = 5,
    races: int = 5,
    hall: int = 1,
    json_out: Path | None = None,
    console: Console | None = None,
) -> dict[str, float]:
    """Run every measurement, print the table beside the goals, write ``{"metrics": {...}}``."""
    for name, value in (("--samples", samples), ("--ticks", ticks), ("--kills", kills), ("--races", races)):
        if value < 1:
            raise BenchError(f"{name} must be at least 1, got {value}")
    if hall < 0:
        raise BenchError(f"--hall must be at least 0, got {hall}")
    console = console or bench_console(160)
    scene = scene_path(SCENE)
    pm = plugin_manager()
    local = WorldModel.from_scene(str(scene), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm)))
    with served(scene, "fleet") as url:
        wm = RemoteWorldModel.connect(url, timeout=10.0)
        try:
            with skill_manager(url, ":robot_a", "arm"), skill_manager(url, ":robot_b", "arm"):
                discovery, arm = _manager(wm, ":robot_a", "arm")
                try:
                    console.print(f"[dim]dispatch → first report, {samples} calls…[/dim]")
                    dispatch = bench_dispatch(arm, samples)
                    console.print(f"[dim]the task manager's tick of 100 waits, {ticks} ticks each way…[/dim]")
                    tick = bench_tick(wm, arm, local, ticks)
                finally:
                    discovery.close()
                console.print(f"[dim]{races} races of two robots for one part…[/dim]")
                race = bench_races(url, wm, races)
            console.print(f"[dim]{kills} skill managers killed, then {kills} frozen, while a skill runs…[/dim]")
            lost = bench_lost(url, wm, ":robot_a", kills, freeze=False)
            frozen = bench_lost(url, wm, ":robot_a", kills, freeze=True)
        finally:
            wm.close()
    halls = bench_hall(hall, console)
    remote_tick, local_tick = statistics.median(tick["remote"]), statistics.median(tick["inprocess"])
    metrics = {
        "fleet_dispatch_s": statistics.median(dispatch),
        "fleet_tick_overhead": remote_tick / local_tick,
        "fleet_tick_remote_s": remote_tick,
        "fleet_tick_inprocess_s": local_tick,
        "fleet_lost_detect_s": statistics.median(lost),
        "fleet_lost_frozen_s": statistics.median(frozen),
        "fleet_double_claims": float(race["double_claims"] + sum(r.double_claims for r in halls["two"])),
        "fleet_race_winners": float(race["winners"]),
    }
    if hall:
        metrics.update(_hall_metrics(halls))
    _report(console, metrics, dispatch, tick, lost, frozen, races, halls)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def bench_hall(runs: int, console: Console) -> dict[str, list[HallRun]]:
    """``runs`` runs of the hall with both robots, and as many with robot A alone (see the module docstring)."""
    out: dict[str, list[HallRun]] = {"two": [], "one": []}
    with tempfile.TemporaryDirectory(prefix="skiros-bench-hall-") as tmp:
        for k in range(runs):
            for which, robots in (("two", ("a", "b")), ("one", ("a",))):
                console.print(f"[dim]the fleet hall, run {k + 1} of {runs}: robots {', '.join(robots)}…[/dim]")
                run = run_hall(Path(tmp) / f"{which}-{k}", robots)
                if not math.isfinite(run.simulated) or run.simulated <= 0:
                    raise BenchError(f"the hall's simulation did not say how long it ran: {run.result.message}")
                out[which].append(run)
    return out


def _throughput(run: HallRun) -> float:
    """Parts kitted per hour of simulated time."""
    return 3600.0 * run.kitted / run.simulated


def _hall_metrics(halls: dict[str, list[HallRun]]) -> dict[str, float]:
    two, one = halls["two"], halls["one"]
    ratios = [_throughput(t) / _throughput(o) if _throughput(o) > 0 else 0.0 for t, o in zip(two, one, strict=True)]
    orders = [run.reached(robot) for run in (*two, *one) for robot in run.placed]
    return {
        "fleet_throughput_ratio": statistics.median(ratios),
        "fleet_hall_two_parts_per_hour": statistics.median(_throughput(r) for r in two),
        "fleet_hall_one_parts_per_hour": statistics.median(_throughput(r) for r in one),
        "fleet_hall_two_simulated_s": statistics.median(r.simulated for r in two),
        "fleet_hall_one_simulated_s": statistics.median(r.simulated for r in one),
        "fleet_hall_orders": float(sum(orders)),
        "fleet_hall_orders_run": float(len(orders)),
    }


def _spread(values: list[float]) -> str:
    s = Stat.of(values)
    return f"{format_seconds(s.median)} (p10 {format_seconds(s.p10)}, p90 {format_seconds(s.p90)}, n {s.n})"


def _report(
    console: Console,
    metrics: dict[str, float],
    dispatch: list[float],
    tick: dict[str, list[float]],
    lost: list[float],
    frozen: list[float],
    races: int,
    halls: dict[str, list[HallRun]],
) -> None:
    t = table("skiros bench fleet — loopback, wall time on this machine", ["metric", "value", "spread", "goal", ""])
    rows: list[tuple[str, str, str]] = [
        ("fleet_dispatch_s", format_seconds(metrics["fleet_dispatch_s"]), _spread(dispatch)),
        (
            "fleet_tick_overhead",
            f"{metrics['fleet_tick_overhead']:.2f}",
            f"remote {_spread(tick['remote'])}; in-process {_spread(tick['inprocess'])}",
        ),
        ("fleet_lost_detect_s", format_seconds(metrics["fleet_lost_detect_s"]), _spread(lost)),
        (
            "fleet_double_claims",
            f"{metrics['fleet_double_claims']:.0f}",
            f"{races} races, {metrics['fleet_race_winners']:.0f} with one winner; {len(halls['two'])} two-robot hall runs",
        ),
    ]
    if halls["two"]:
        rows.append(
            (
                "fleet_throughput_ratio",
                f"{metrics['fleet_throughput_ratio']:.2f}",
                f"{metrics['fleet_hall_two_parts_per_hour']:.0f} parts/h in {metrics['fleet_hall_two_simulated_s']:.1f} s "
                f"simulated (2 robots) vs {metrics['fleet_hall_one_parts_per_hour']:.0f} in "
                f"{metrics['fleet_hall_one_simulated_s']:.1f} s (robot A alone); orders reached "
                f"{metrics['fleet_hall_orders']:.0f}/{metrics['fleet_hall_orders_run']:.0f}",
            )
        )
    for name, value, spread in rows:
        goal, ok = GOALS[name]
        t.add_row(name, value, spread, goal, verdict(ok(metrics[name])))
    t.add_row(
        "fleet_lost_frozen_s", format_seconds(metrics["fleet_lost_frozen_s"]), _spread(frozen), "(lease 0.8 s)", ""
    )
    if not halls["two"]:
        t.add_row("fleet_throughput_ratio", "—", "not measured (--hall 0)", GOALS["fleet_throughput_ratio"][0], "")
    console.print(t)


__all__ = ["run_fleet_bench"]

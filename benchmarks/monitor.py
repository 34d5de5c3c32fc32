"""``skiros bench monitor``: what the web monitor costs and how fast the page follows.

- ``monitor_update_latency_s``: a status change in the tree → visible in the page's DOM (headless
  Chromium), median over a run of 40 one-tick skills on a wall clock at 20 Hz: the time from the
  tick that changed a node's status (the trace's ``status`` event reaching the monitor) to the
  page writing the row's ``data-status`` (the page's ``performance.timeOrigin + now()``; both
  clocks are this machine's epoch clock). Goal ≤ 100 ms.
- ``monitor_remote_update_latency_s``: the same run on a world served by ``skiros wm serve`` in
  its own process, announced over Zenoh (:mod:`skiros.remote.run_channel`), shown by a monitor
  that follows it as ``skiros monitor --connect`` does (its own replica and Zenoh session); the
  run's batches add up to 20 ms. Goal ≤ 100 ms (as in-process).
- ``monitor_tick_overhead``: ticks per second of a 200-node tree (a sequence of 199 skills of two
  ticks each, simulated clock, as fast as possible) without a monitor over with a monitor and a
  connected page; alternating runs, medians. Goal ≤ 1.05.
- ``monitor_render_1000_s``: a 1000-node tree posted to the hub → its rows drawn by the page
  (websocket, JSON, layout, virtualized rows), median of 5. Goal ≤ 1 s.
- ``monitor_replay_seek_s``: a seek to a random instant of a 10-minute trace (20 Hz, a 200-node
  tree, status events every tick, a skill run with world-model changes every 2 s; written by the
  bench in the trace format), computing the state and encoding the snapshot a page receives;
  median of 50 seeks (the max is printed too). Goal ≤ 200 ms.

Wall-clock figures on a shared 2-core machine are noisy.
"""

from __future__ import annotations

import random
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import BenchError, bench_console, machine_summary, table, verdict, write_metrics
from skiros.monitor import Monitor
from skiros.monitor.hub import encode
from skiros.monitor.replay import TraceReplay
from skiros.monitor.world_view import WorldView
from skiros.task import TaskManager, parse_task

GOALS = {
    "monitor_update_latency_s": 0.100,
    "monitor_remote_update_latency_s": 0.100,
    "monitor_tick_overhead": 1.05,
    "monitor_render_1000_s": 1.0,
    "monitor_replay_seek_s": 0.200,
}

_SCENE = str(Path(__file__).resolve().parents[1] / "ontology" / "scenes" / "kitting_lab.ttl")


def _wait_task(steps: int, duration: float, clock: str, rate: float) -> str:
    lines = [f"name: monitor bench\nscene: {_SCENE}\nclock: {clock}\nrate: {rate}\nsequence:"]
    lines += [f"  - {{skill: common:Wait, params: {{duration: {duration}}}, label: step {i}}}" for i in range(steps)]
    return "\n".join(lines) + "\n"


def _browser(tmp: Path) -> Any:
    import os

    os.environ["SE_OFFLINE"] = "true"
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage",
                 "--window-size=1400,900", f"--user-data-dir={tmp / 'profile'}"):  # fmt: skip
        options.add_argument(flag)
    if not Path("/usr/bin/chromedriver").exists():
        raise BenchError("the monitor bench needs Debian's chromium and chromium-driver (.ci/setup installs them)")
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def _wait(condition: Any, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise BenchError(f"timed out waiting for {what}")
        time.sleep(0.02)


def update_latency(driver: Any, steps: int = 40) -> list[float]:
    """Status changes of a run of this process → the page's DOM (seconds each)."""
    tm, task = TaskManager(*_manager()), parse_task(_wait_task(steps, 0.05, "wall", 20))
    mon = Monitor(port=0)
    live = mon.attach(tm, task)
    return _page_latencies(driver, mon, lambda on_event: tm.run(task, on_event=on_event, trace=False), live.on_event)


def remote_update_latency(driver: Any, steps: int = 40) -> list[float]:
    """Status changes of a run on a served world, announced over Zenoh → the DOM of a page of
    ``skiros monitor --connect`` (its own replica and session; the server in its own process)."""
    from benchmarks.remote import served
    from skiros.monitor.run_announcer import RunAnnouncer
    from skiros.remote import RemoteWorldModel

    with served(Path(_SCENE), "bench") as url:
        wm = RemoteWorldModel.connect(url)
        tm, task = TaskManager(*_manager(wm)), parse_task(_wait_task(steps, 0.05, "wall", 20))
        announcer = RunAnnouncer(tm, wm.client, task.name)
        mon = Monitor(port=0)
        try:
            mon.connect(url, run=announcer.run)
            _wait(lambda: mon.controller.remote is not None and mon.controller.remote.run is not None, 20, "the run")
            run = lambda on_event: tm.run(task, on_event=on_event, trace=False)  # noqa: E731
            return _page_latencies(driver, mon, run, announcer.on_event)
        finally:
            announcer.close()
            tm.close()
            wm.close()


def _page_latencies(driver: Any, mon: Monitor, run: Any, forward: Any) -> list[float]:
    """Open ``mon``'s page, ``run(on_event)`` forwarding each event to ``forward``; the delays from
    each node status change to the page's DOM showing it."""
    driver.get(mon.start())
    try:
        _wait(
            lambda: driver.execute_script("return !!(window.monitor && window.monitor.ws.readyState === 1)"),
            20,
            "the page",
        )
        driver.execute_script("window.monitor.tree.statusLog = []")
        changed: dict[tuple[int, str], float] = {}

        def on_event(event: dict[str, Any]) -> None:
            if event["event"] == "status":
                now = time.time() * 1000
                for node, status in event["nodes"].items():
                    changed.setdefault((int(node), status), now)
            forward(event)

        run(on_event)
        time.sleep(0.5)
        log = driver.execute_script("return window.monitor.tree.statusLog")
    finally:
        mon.close()
    shown: dict[tuple[int, str], float] = {}
    for node, status, at in log:
        shown.setdefault((int(node), status), float(at))
    return [(shown[k] - t) / 1000 for k, t in changed.items() if k in shown and shown[k] >= t - 5]


def _manager(wm: Any = None) -> tuple[Any, list[Any]]:
    from skiros.cli.common import load_world
    from skiros.plugins import plugin_manager
    from skiros.skill import SkillManager

    wm = wm if wm is not None else load_world(_SCENE)
    manager = SkillManager(wm, "robot")
    manager.load_plugins(plugin_manager())
    return wm, [manager]


def tick_overhead(driver: Any, repeats: int = 5) -> tuple[float, float, float]:
    """(ratio, ticks/s without, ticks/s with a page)."""
    text = _wait_task(199, 0.05, "simulated", 20)
    without, with_page = [], []
    for _ in range(repeats):
        tm, task = TaskManager(*_manager(), trace=False), parse_task(text)
        report = tm.run(task)
        without.append(report.ticks / report.wall_seconds)
        tm, task = TaskManager(*_manager(), trace=False), parse_task(text)
        mon = Monitor(port=0)
        live = mon.attach(tm, task)
        driver.get(mon.start())
        try:
            _wait(
                lambda: driver.execute_script("return !!(window.monitor && window.monitor.ws.readyState === 1)"),
                20,
                "the page",
            )
            report = tm.run(task, on_event=live.on_event, on_tick=live.on_tick)
            with_page.append(report.ticks / report.wall_seconds)
        finally:
            mon.close()
    a, b = statistics.median(without), statistics.median(with_page)
    return a / b, a, b


def _synthetic_tree(n: int) -> list[dict[str, Any]]:
    nodes: list[dict[str, Any]] = [{"id": 0, "parent": None, "name": "root", "kind": "sequence"}]
    parent = 0
    for i in range(1, n):
        if (i - 1) % 10 == 0:
            nodes.append({"id": i, "parent": 0, "name": f"block {i}", "kind": "sequence"})
            parent = i
        else:
            nodes.append({"id": i, "parent": parent, "name": f"step {i}", "kind": "skill", "skill": f"bench:Step{i}",
                          "conditions": {"pre": ["a pre-condition"], "hold": [], "post": ["a post-condition"]}})  # fmt: skip
    return nodes


def render_tree(driver: Any, n: int = 1000, repeats: int = 5) -> list[float]:
    mon = Monitor(port=0)
    driver.get(mon.start())
    seconds = []
    try:
        _wait(
            lambda: driver.execute_script("return !!(window.monitor && window.monitor.ws.readyState === 1)"),
            20,
            "the page",
        )
        for _ in range(repeats):
            before = driver.execute_script("return window.monitor.tree.renderedAt || 0")
            posted = time.time() * 1000
            mon.hub.post({"event": "tree", "nodes": _synthetic_tree(n)})
            _wait(lambda b=before: (driver.execute_script("return window.monitor.tree.renderedAt || 0") or 0) > b
                  and driver.execute_script("return document.querySelectorAll('.node-row').length") > 10, 30, "the tree")  # fmt: skip
            seconds.append((driver.execute_script("return window.monitor.tree.renderedAt") - posted) / 1000)
    finally:
        mon.close()
    return seconds


def ten_minute_trace(minutes: float = 10.0, rate: float = 20.0, nodes: int = 200) -> list[dict[str, Any]]:
    """A trace of the format `skiros run` writes, of a long run (made here: a run of 10 minutes
    takes 10 minutes)."""
    tree = _synthetic_tree(nodes)
    events: list[dict[str, Any]] = [
        {"event": "task_start", "format": "skiros-trace", "version": 2, "task": "long", "scene": _SCENE, "robot": ":robot", "sim_time": 0.0},
        {"event": "tree", "nodes": tree, "sim_time": 0.0},
    ]  # fmt: skip
    ticks = int(minutes * 60 * rate)
    leaves = [n["id"] for n in tree if n["kind"] == "skill"]
    run = 0
    for tick in range(ticks):
        t = tick / rate
        node = leaves[(tick // 40) % len(leaves)]
        status = {str(node): "running" if tick % 40 else "success", "0": "running"}
        events.append({"event": "status", "nodes": status, "tick": tick, "sim_time": t})
        if tick % 40 == 0:
            run += 1
            x = round(random.uniform(-0.3, 0.3), 4)
            events.append(
                {
                    "event": "skill_start",
                    "id": run,
                    "tree_node": node,
                    "skill": "bench:Step",
                    "node": "step",
                    "params": {},
                    "depth": 1,
                    "sim_time": t,
                }
            )
            events.append({"event": "skill_end", "id": run, "tree_node": node, "skill": "bench:Step", "node": "step", "status": "success",
                           "message": "moved", "params": {}, "depth": 1, "sim_time": t + 0.05, "sim_duration": 0.05,
                           "changes": {"added": [[":alternator_1", "skiros:positionX", x]], "removed": []}, "summary": [":alternator_1: pose changed"]})  # fmt: skip
    events.append({"event": "task_end", "status": "success", "ticks": ticks, "sim_time": ticks / rate})
    return events


def replay_seek(seeks: int = 50) -> tuple[list[float], float, int]:
    from skiros.cli.common import load_world

    events = ten_minute_trace()
    t0 = time.perf_counter()
    replay = TraceReplay(events, WorldView.of_world(load_world(_SCENE)))
    index_seconds = time.perf_counter() - t0
    rng = random.Random(0)
    seconds = []
    for _ in range(seeks):
        t = rng.uniform(0, replay.duration)
        start = time.perf_counter()
        state = replay.state_at(t)
        encode({"type": "snapshot", "state": state.snapshot()})
        seconds.append(time.perf_counter() - start)
    return seconds, index_seconds, len(events)


def run_monitor_bench(json_out: Path | None = None) -> dict[str, float]:
    console = bench_console()
    console.print(machine_summary("starlette", "uvicorn", "selenium"))
    with tempfile.TemporaryDirectory() as folder:
        driver = _browser(Path(folder))
        try:
            latencies = update_latency(driver)
            remote_latencies = remote_update_latency(driver)
            ratio, without, with_page = tick_overhead(driver)
            renders = render_tree(driver)
        finally:
            driver.quit()
    seeks, index_seconds, n_events = replay_seek()
    if not latencies or not remote_latencies:
        raise BenchError("the page showed none of the run's status changes")
    metrics = {
        "monitor_update_latency_s": statistics.median(latencies),
        "monitor_remote_update_latency_s": statistics.median(remote_latencies),
        "monitor_tick_overhead": ratio,
        "monitor_render_1000_s": statistics.median(renders),
        "monitor_replay_seek_s": statistics.median(seeks),
    }
    spread = {
        "monitor_update_latency_s": f"p90 {sorted(latencies)[int(0.9 * (len(latencies) - 1))] * 1000:.0f} ms over {len(latencies)} changes",
        "monitor_remote_update_latency_s": f"p90 {sorted(remote_latencies)[int(0.9 * (len(remote_latencies) - 1))] * 1000:.0f} ms over {len(remote_latencies)} changes",
        "monitor_tick_overhead": f"{without:.0f} ticks/s without, {with_page:.0f} with a page",
        "monitor_render_1000_s": f"{min(renders) * 1000:.0f}–{max(renders) * 1000:.0f} ms",
        "monitor_replay_seek_s": f"max {max(seeks) * 1000:.0f} ms; {n_events} events indexed in {index_seconds:.1f} s",
    }
    t = table("skiros bench monitor (wall time, noisy on a shared machine)", ["metric", "value", "goal", "", "spread"])
    for name, value in metrics.items():
        goal = GOALS[name]
        shown = f"{value:.3f}" if name == "monitor_tick_overhead" else f"{value * 1000:.1f} ms"
        goal_shown = f"≤ {goal:.2f}" if name == "monitor_tick_overhead" else f"≤ {goal * 1000:.0f} ms"
        t.add_row(name, shown, goal_shown, verdict(value <= goal), spread[name])
    console.print(t)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


__all__ = ["GOALS", "run_monitor_bench", "ten_minute_trace"]

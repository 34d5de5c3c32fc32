"""``skiros bench remote``: the world model across processes, on loopback, beside the same work in-process.

A world of ``size`` elements (``skiros bench wm``'s generator: a tree five deep) is saved as a
scene and served by ``skiros wm serve`` in its own process; replicas and writers run in this
process and in worker processes (``python -m benchmarks.remote worker …``). Every figure is
compute (wall) time on this machine, median and 99th percentile, noisy on a shared machine:

* ``remote_ask_local_s`` — ``instances_of`` + ``pose_of`` on a replica (goal: within 2× in-process);
* ``remote_ask_server_s`` — a server-side ``pose_of`` ask, round trip (goal: ≤ 0.5 ms median);
* ``remote_tell_s`` — a one-element transaction, round trip to the new version on the replica
  (goal: ≤ 1 ms median);
* ``remote_change_latency_s`` — commit on the server → applied on all of 4 replicas in 4
  processes (server and replica wall clocks of this one machine; goal: ≤ 2 ms p99);
* ``remote_tells_per_s`` — 4 writers in 4 processes, disjoint elements (goal: ≥ 1000);
* ``remote_lost``, ``remote_divergent`` — 4 writers × ``tells`` increments on 8 shared elements,
  retried on conflicts: increments missing on the server, and replicas whose fingerprint differs
  from the server's at the end (goal: 0 and 0).
"""

from __future__ import annotations

import json
import queue
import random
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from benchmarks.wm import generate_world
from skiros.remote import ConflictError, RemoteWorldModel
from skiros.remote.replica import fingerprint
from skiros.world import Pose, WorldModel
from skiros.world import namespaces as ns

#: metric -> (goal text, test of the figure)
GOALS: dict[str, tuple[str, Callable[[float, float | None], bool]]] = {
    "remote_ask_local_s": ("≤ 2× in-process", lambda v, ref: ref is not None and v <= 2 * ref),
    "remote_ask_server_s": ("≤ 0.5 ms median", lambda v, _: v <= 0.5e-3),
    "remote_tell_s": ("≤ 1 ms median", lambda v, _: v <= 1e-3),
    "remote_change_latency_s": ("≤ 2 ms p99", lambda v, _: v <= 2e-3),
    "remote_tells_per_s": ("≥ 1000", lambda v, _: v >= 1000),
    "remote_lost": ("0", lambda v, _: v == 0),
    "remote_divergent": ("0", lambda v, _: v == 0),
    "remote_kitting_wall_ratio": ("≤ 1.15", lambda v, _: v <= 1.15),
}
START_TIMEOUT = 120.0
WORKER_TIMEOUT = 600.0
SHARED_ELEMENTS = 8


@dataclass(frozen=True)
class Spread:
    """Median and 99th percentile of samples (seconds)."""

    median: float
    p99: float
    count: int

    @classmethod
    def of(cls, samples: list[float]) -> Spread:
        ordered = sorted(samples)
        return cls(statistics.median(ordered), ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))], len(ordered))


def timed(fn: Callable[[], object], samples: int) -> Spread:
    """Time ``fn`` ``samples`` times, one call per sample."""
    times = []
    for _ in range(samples):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return Spread.of(times)


def free_port() -> int:
    """A loopback TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def serving(command: list[str], ready: str, what: str, *, cwd: Path | None = None) -> Iterator[list[str]]:
    """Run a server command until the block ends (SIGTERM, then SIGKILL); yields its output lines, complete
    (the summary it prints when it stops included) once the block has ended. Ready once a line starts with ``ready``."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=cwd)
    started = threading.Event()
    lines: list[str] = []

    def read() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line)
            if line.startswith(ready):
                started.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not started.wait(0.1):
            if process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"{what} did not start:\n" + "".join(lines))
        yield lines
    finally:
        process.terminate()
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)
        reader.join(10)


@contextmanager
def served(scene: Path, world: str) -> Iterator[str]:
    """``skiros wm serve SCENE`` in its own process on a free loopback port; yields its address."""
    port = free_port()
    command = [sys.executable, "-m", "skiros", "wm", "serve", str(scene), "--world", world]
    command += ["--listen", f"tcp/127.0.0.1:{port}", "--history", "20000"]
    with serving(command, "serving world", "the world-model server"):
        yield f"zenoh://127.0.0.1:{port}/{world}"


class Workers:
    """Worker processes of this module, talking JSON lines over stdin / stdout; every wait is bounded."""

    def __init__(self, *argvs: list[str]) -> None:
        self.processes = [
            subprocess.Popen(
                [sys.executable, "-m", "benchmarks.remote", "worker", *argv],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            for argv in argvs
        ]
        self._lines: list[queue.Queue[str | None]] = [queue.Queue() for _ in self.processes]
        for process, lines in zip(self.processes, self._lines, strict=True):
            threading.Thread(target=self._pump, args=(process, lines), daemon=True).start()

    @staticmethod
    def _pump(process: subprocess.Popen[str], lines: queue.Queue[str | None]) -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.put(line)
        lines.put(None)

    def read(self, event: str, timeout: float = WORKER_TIMEOUT) -> list[dict[str, Any]]:
        """The next ``event`` line of every worker; a worker that ends or stays silent is an error."""
        deadline = time.monotonic() + timeout
        records = []
        for process, lines in zip(self.processes, self._lines, strict=True):
            while True:
                try:
                    line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
                except queue.Empty:
                    raise RuntimeError(f"no '{event}' from a benchmark worker within {timeout:g} s") from None
                if line is None:
                    raise RuntimeError(f"a benchmark worker ended (exit {process.wait(10)}) before '{event}'")
                record = json.loads(line)
                if record.get("event") == event:
                    records.append(record)
                    break
        return records

    def say(self, line: str) -> None:
        for process in self.processes:
            assert process.stdin is not None
            process.stdin.write(line + "\n")
            process.stdin.flush()

    def close(self) -> None:
        """Wait a little for the workers to end, then kill the ones that did not."""
        for process in self.processes:
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(10)


def _shift(tx: Any, wm: WorldModel, element: str, dx: float) -> None:
    pose = wm.local_pose(element)
    x, y, z = pose.position
    tx.set_pose(element, Pose((x + dx, y, z), pose.orientation))


# -- the measurements -------------------------------------------------------------------------
def bench_asks(local: WorldModel, replica: RemoteWorldModel, probes: list[str], samples: int) -> dict[str, Spread]:
    rng = random.Random(1)
    order = [rng.choice(probes) for _ in range(samples)]
    cls = ns.SKIROS + "PhysicalObject"

    def asks(wm: WorldModel) -> Callable[[], object]:
        it = iter(order * 2)
        return lambda: (wm.instances_of(cls), wm.pose_of(next(it)))

    client = replica.client
    it = iter(order * 2)
    return {
        "ask_local": timed(asks(replica), samples),
        "ask_local_inprocess": timed(asks(local), samples),
        "ask_server": timed(lambda: client.ask("pose_of", id=next(it)), samples),
        "ask_server_inprocess": timed(lambda: local.pose_of(next(it)), samples),
    }


def bench_tells(local: WorldModel, replica: RemoteWorldModel, element: str, samples: int) -> dict[str, Spread]:
    def tell(wm: WorldModel) -> Callable[[], object]:
        def once() -> None:
            with wm.transaction() as tx:
                _shift(tx, wm, element, 0.001)

        return once

    return {"tell": timed(tell(replica), samples), "tell_inprocess": timed(tell(local), samples)}


def bench_change_latency(url: str, replica: RemoteWorldModel, element: str, commits: int, replicas: int) -> Spread:
    """Commit → applied on every one of ``replicas`` replicas in their own processes, per commit."""
    workers = Workers(*[["follow", url, str(commits)] for _ in range(replicas)])
    try:
        workers.read("ready")
        for _ in range(commits):
            with replica.transaction() as tx:
                _shift(tx, replica, element, 0.001)
            time.sleep(0.002)  # a commit rate the replicas are not queued behind
        reports = workers.read("latencies")
    finally:
        workers.close()
    per_commit: dict[int, float] = {}
    for report in reports:
        for seq, latency in report["latencies"]:
            per_commit[seq] = max(per_commit.get(seq, 0.0), latency)
    return Spread.of(list(per_commit.values()))


def bench_throughput(url: str, parts: list[str], writers: int, tells: int) -> dict[str, float]:
    """``writers`` processes telling as fast as they can, each on its own elements."""
    groups = [parts[i::writers][:4] for i in range(writers)]
    workers = Workers(*[["write", url, str(tells), *group] for group in groups])
    try:
        workers.read("ready")
        workers.say("go")
        done = workers.read("done")
    finally:
        workers.close()
    start, end = min(d["start"] for d in done), max(d["end"] for d in done)
    total = sum(d["done"] for d in done)
    return {"tells_per_s": total / (end - start), "conflicts": sum(d["conflicts"] for d in done)}


def bench_consistency(
    url: str, observer: RemoteWorldModel, shared: list[str], writers: int, tells: int
) -> dict[str, float]:
    """``writers`` processes incrementing shared elements; lost increments and divergent replicas."""
    observer.sync()
    start = {e: observer.local_pose(e).position[0] for e in shared}
    workers = Workers(*[["increment", url, str(tells), str(seed), *shared] for seed in range(writers)])
    try:
        workers.read("ready")
        workers.say("go")
        done = workers.read("done")
        workers.say("report")
        finals = workers.read("final")
    finally:
        workers.close()
    observer.sync()
    fresh = RemoteWorldModel.connect(url, timeout=10.0)  # the server's state, from a snapshot
    try:
        truth = fingerprint(fresh)
        increments = sum(round((fresh.local_pose(e).position[0] - start[e]) * 1000) for e in shared)
    finally:
        fresh.close()
    prints = [f["fingerprint"] for f in finals] + [fingerprint(observer)]
    return {
        "lost": writers * tells - increments,
        "divergent": sum(p != truth for p in prints),
        "conflicts": sum(d["conflicts"] for d in done),
        "acknowledged": sum(d["done"] for d in done),
    }


# -- the report -------------------------------------------------------------------------------
def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3f} ms"


def run_remote_bench(
    *,
    size: int = 10_000,
    samples: int = 2000,
    commits: int = 300,
    tells: int = 1000,
    writers: int = 4,
    replicas: int = 4,
    kitting: bool = True,
    kitting_runs: int = 3,
    json_out: Path | None = None,
    console: Console | None = None,
) -> dict[str, float]:
    """Run every measurement, print the table beside the goals, write ``{"metrics": {...}}``.

    ``kitting``: also run the kitting lab ``kitting_runs`` times in one process and in three
    (:mod:`benchmarks.remote_kitting`, minutes)."""
    console = console or Console()
    with tempfile.TemporaryDirectory(prefix="skiros-bench-remote-") as tmp:
        console.print(f"[dim]generating a world of {size} elements…[/dim]")
        world = generate_world(size)
        scene = Path(tmp) / "world.ttl"
        world.wm.save(str(scene))
        local = WorldModel.from_scene(str(scene))
        parts = local.instances_of(ns.SKIROS + "Part")
        probes = random.Random(0).sample(parts, min(200, len(parts) // 2))
        with served(scene, "bench") as url:
            replica = RemoteWorldModel.connect(url, timeout=10.0)
            try:
                console.print("[dim]asks and tells…[/dim]")
                asks = bench_asks(local, replica, probes, samples)
                tellings = bench_tells(local, replica, probes[0], samples // 2)
                console.print(f"[dim]change latency to {replicas} replicas…[/dim]")
                latency = bench_change_latency(url, replica, probes[1], commits, replicas)
                console.print(f"[dim]{writers} writers, disjoint elements…[/dim]")
                throughput = bench_throughput(url, [p for p in parts if p not in probes[:2]], writers, tells)
                console.print(f"[dim]{writers} writers × {tells} tells on {SHARED_ELEMENTS} shared elements…[/dim]")
                consistency = bench_consistency(url, replica, probes[2 : 2 + SHARED_ELEMENTS], writers, tells)
            finally:
                replica.close()
    kitted = None
    if kitting:
        from benchmarks.remote_kitting import bench_kitting

        kitted = bench_kitting(kitting_runs, say=lambda line: console.print(f"[dim]{line}[/dim]"))
    metrics = {
        "remote_ask_local_s": asks["ask_local"].median,
        "remote_ask_local_p99_s": asks["ask_local"].p99,
        "remote_ask_local_inprocess_s": asks["ask_local_inprocess"].median,
        "remote_ask_server_s": asks["ask_server"].median,
        "remote_ask_server_p99_s": asks["ask_server"].p99,
        "remote_tell_s": tellings["tell"].median,
        "remote_tell_p99_s": tellings["tell"].p99,
        "remote_tell_inprocess_s": tellings["tell_inprocess"].median,
        "remote_change_latency_s": latency.p99,
        "remote_change_latency_median_s": latency.median,
        "remote_tells_per_s": throughput["tells_per_s"],
        "remote_lost": consistency["lost"],
        "remote_divergent": consistency["divergent"],
        "remote_conflicts": consistency["conflicts"],
    }
    if kitted is not None:
        metrics.update(
            remote_kitting_wall_ratio=kitted["ratio"],
            remote_kitting_wall_ratio_max=max(kitted["ratios"]),
            remote_kitting_wall_ratio_min=min(kitted["ratios"]),
            remote_kitting_inprocess_s=kitted["in_process_s"],
            remote_kitting_distributed_s=kitted["distributed_s"],
            remote_kitting_robot_s=kitted["sim_seconds"],
            remote_kitting_same_outcome=float(kitted["same_outcome"]),
        )
    rows = [
        ("remote_ask_local_s", asks["ask_local"], asks["ask_local_inprocess"]),
        ("remote_ask_server_s", asks["ask_server"], asks["ask_server_inprocess"]),
        ("remote_tell_s", tellings["tell"], tellings["tell_inprocess"]),
        ("remote_change_latency_s", latency, None),
    ]
    table = Table(title=f"skiros bench remote — {size} elements, loopback, wall time on this machine")
    table.add_column("metric", no_wrap=True)
    for column in ("median", "p99", "in-process median", "goal", ""):
        table.add_column(column)
    for name, spread, inprocess in rows:
        value = spread.p99 if name == "remote_change_latency_s" else spread.median
        reference = inprocess.median if inprocess else None
        goal, ok = GOALS[name]
        table.add_row(
            name,
            _ms(spread.median),
            _ms(spread.p99),
            _ms(reference) if reference else "—",
            goal,
            _verdict(ok(value, reference)),
        )
    for name, value, extra in (
        ("remote_tells_per_s", throughput["tells_per_s"], f"{writers} writers, {throughput['conflicts']} conflicts"),
        (
            "remote_lost",
            consistency["lost"],
            f"of {writers * tells} increments, {consistency['conflicts']} conflicts retried",
        ),
        ("remote_divergent", consistency["divergent"], f"of {writers + 1} replicas"),
    ):
        goal, ok = GOALS[name]
        table.add_row(name, f"{value:.0f}", "", extra, goal, _verdict(ok(value, None)))
    if kitted is not None:
        goal, ok = GOALS["remote_kitting_wall_ratio"]
        ratios = ", ".join(f"{r:.2f}" for r in kitted["ratios"])
        extra = (
            f"in one process {kitted['in_process_s']:.2f} s, in three {kitted['distributed_s']:.2f} s wall "
            f"(runs: {ratios}); robot time {kitted['sim_seconds']:.2f} s, "
            f"{'the same' if kitted['same_outcome'] else '[red]not the same[/red]'} ticks and outcome"
        )
        table.add_row(
            "remote_kitting_wall_ratio", f"{kitted['ratio']:.3f}", "", extra, goal, _verdict(ok(kitted["ratio"], None))
        )
    console.print(table)
    if kitted is not None:
        console.print(kitting_time_text(kitted))
    if json_out is not None:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps({"metrics": metrics}, indent=2) + "\n")
        console.print(f"[dim]metrics written to {json_out}[/dim]")
    return metrics


def kitting_time_text(kitted: dict[str, Any]) -> str:
    """Where a distributed kitting run's time went: the simulation's own work, requests, images, per advance."""
    local, remote = kitted["pairs"][-1]
    server = remote.server
    if not server:
        return "[dim]the simulation printed no summary: where the time went is not known[/dim]"
    extra = remote.wall_seconds - local.wall_seconds
    per_advance = extra / server["advances"] if server["advances"] else float("nan")
    return (
        f"[dim]where the time goes (last distributed run): the simulation process was busy {server['busy']:.2f} s of "
        f"the run's {remote.wall_seconds:.2f} s (physics, rendering, encoding; {server['served']}), sent "
        f"{server['mb']:.0f} MB of arrays; {extra:+.2f} s against one process, {per_advance * 1e3:+.2f} ms per "
        f"advance (one round trip per tick)[/dim]"
    )


def _verdict(ok: bool) -> str:
    return "[green]✓[/green]" if ok else "[red]✗ missed[/red]"


# -- worker processes -------------------------------------------------------------------------
def _say(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def worker(argv: list[str]) -> None:
    """``follow URL COUNT`` · ``write URL COUNT ELEMENT…`` · ``increment URL COUNT SEED ELEMENT…``."""
    mode, url, count = argv[0], argv[1], int(argv[2])
    wm = RemoteWorldModel.connect(url, timeout=10.0)
    try:
        if mode == "follow":
            _follow(wm, count)
        elif mode == "write":
            _write(wm, count, argv[3:])
        elif mode == "increment":
            _increment(wm, count, int(argv[3]), argv[4:])
        else:
            raise SystemExit(f"unknown worker mode {mode}")
    finally:
        wm.close()


def _follow(wm: RemoteWorldModel, count: int) -> None:
    """Record, for the next ``count`` commits, how long after the server's commit they were applied here."""
    latencies: list[tuple[int, float]] = []
    enough = threading.Event()

    def applied(change: Any) -> None:
        if wm.commit_time is not None:
            latencies.append((change.revision, time.time() - wm.commit_time))
        if len(latencies) >= count:
            enough.set()

    wm.subscribe(applied)
    _say(event="ready")
    enough.wait(WORKER_TIMEOUT)
    _say(event="latencies", latencies=latencies[:count])


def _write(wm: RemoteWorldModel, count: int, elements: list[str]) -> None:
    _say(event="ready")
    sys.stdin.readline()
    conflicts = 0
    start = time.time()
    for i in range(count):
        try:
            with wm.transaction() as tx:
                _shift(tx, wm, elements[i % len(elements)], 0.001)
        except ConflictError:
            conflicts += 1
    _say(event="done", done=count - conflicts, conflicts=conflicts, start=start, end=time.time())


def _increment(wm: RemoteWorldModel, count: int, seed: int, elements: list[str]) -> None:
    rng = random.Random(seed)
    _say(event="ready")
    sys.stdin.readline()
    conflicts = done = 0
    for _ in range(count):
        element = rng.choice(elements)
        for attempt in wm.transaction(retries=1000):
            with attempt as tx:
                _shift(tx, wm, element, 0.001)
            conflicts += attempt.conflict is not None
        done += 1
    _say(event="done", done=done, conflicts=conflicts)
    sys.stdin.readline()
    wm.sync()
    _say(event="final", version=wm.revision, fingerprint=fingerprint(wm))


if __name__ == "__main__":
    if sys.argv[1:2] == ["worker"]:
        worker(sys.argv[2:])
    else:
        raise SystemExit("usage: skiros bench remote (python -m benchmarks.remote worker … is for its workers)")

"""``make soak`` (``skiros bench soak``): a thousand kitting cycles in one process, and what grows.

One task manager, one world model and one simulation clear pallet after pallet (``ks:ClearPallet``
of ``parts`` alternators each, the simulated operator emptying the kit when it is full): when a
pallet is cleared the simulation loads the next (:func:`devices.sim.pallet_reload.reload_pallet`)
and the harness, standing in for the logistics system, tells the world model a new pallet has come
(it drops ``ks:reportedEmpty``). A kitting cycle is one part placed in the kit. After every pallet it
samples the process's resident memory (RSS, from ``/proc``), the PyBullet bodies, the open file
descriptors, the world model's size (elements and triples) and the trace's size on disk.

Every commit of the world model must reach every subscriber: two subscribers beside the
simulation's own follow the change stream and note each revision; a revision one of them did not
see, in order, is a lost change.

Metrics: ``soak_cycles``, ``soak_pallets``, ``soak_rss_growth_ratio`` (RSS at the end over RSS at the
first sample at or after a tenth of the cycles — cycle 100 of 1000; goal ≤ 1.05),
``soak_lost_changes`` (goal 0), ``soak_rss_start_mb``, ``soak_rss_end_mb``, ``soak_bodies_start``,
``soak_bodies_end``, ``soak_fds_start``, ``soak_fds_end``, ``soak_triples_start``, ``soak_triples_end``,
``soak_trace_mb``, ``soak_pallets_failed``, ``soak_wall_s``, ``soak_robot_s``.
"""

from __future__ import annotations

import gc
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from benchmarks.common import BenchError, bench_console, table, verdict, write_metrics

#: the goal of issue 16 item 5
RSS_GOAL = 1.05


def rss_mb() -> float:
    """The resident memory of this process (MB; Linux ``/proc``)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise BenchError("no VmRSS in /proc/self/status: the soak measures memory on Linux only")


def open_fds() -> int:
    """File descriptors this process has open."""
    return len(os.listdir("/proc/self/fd"))


class RevisionWatch:
    """A world-model subscriber that notes every revision it is told of; ``lost`` counts the
    revisions that did not reach it in order."""

    def __init__(self, wm: Any) -> None:
        self.wm, self.seen, self.lost = wm, 0, 0
        self.last = wm.revision
        self.subscription = wm.subscribe(self)

    def __call__(self, change: Any) -> None:
        self.seen += 1
        if change.revision != self.last + 1:
            self.lost += abs(change.revision - self.last - 1)
        self.last = change.revision

    def missing(self) -> int:
        """Lost revisions, including the ones after the last it heard of."""
        return self.lost + max(0, self.wm.revision - self.last)


@dataclass
class Sample:
    """The process after a pallet."""

    cycles: int
    rss_mb: float
    bodies: int
    fds: int
    elements: int
    triples: int
    trace_mb: float
    wall_s: float


@dataclass
class SoakResult:
    samples: list[Sample] = field(default_factory=list)
    pallets: int = 0
    pallets_failed: int = 0
    failures: list[str] = field(default_factory=list)
    lost_changes: int = 0
    commits: int = 0
    robot_s: float = 0.0


def _task_yaml(parts: int) -> str:
    from skiros.cli.common import scene_path

    return yaml.safe_dump(
        {
            "name": "soak: clear a pallet",
            "scene": str(scene_path("kitting_experiment.ttl")),
            "robot": ":robot",
            "simulation": {
                "robot": "ur10",
                "pallet_load": [{"template": "kit:alternator_model", "count": parts}],
                "operator": "auto",
            },
            "rate": 20,
            "sequence": [
                {
                    "skill": "ks:ClearPallet",
                    "params": {
                        "workspace_camera": ":camera_left",
                        "wrist_camera": ":wrist_camera",
                        "pallet": ":pallet",
                        "order": ":order",
                        "max_cycles": 3 * parts + 10,
                    },
                }
            ],
        },
        sort_keys=False,
    )


def soak(cycles: int, *, parts: int = 10, seed: int = 0, console: Any = None, folder: Path | None = None) -> SoakResult:
    """Clear pallets of ``parts`` parts until ``cycles`` parts were kitted; sample after each pallet."""
    from devices.sim.pallet_load import LoadItem, on_pallet, remove_part
    from devices.sim.pallet_reload import reload_pallet
    from skiros.task.task_manager import TaskManager

    console = console or bench_console()
    result = SoakResult()
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(folder) if folder is not None else Path(tmp)
        where.mkdir(parents=True, exist_ok=True)
        path, trace = where / "soak.yaml", where / "soak_trace.jsonl"
        path.write_text(_task_yaml(parts))
        tm, task = TaskManager.from_task_file(path, seed=seed, trace=trace)
        try:
            sim: Any = tm.simulation
            wm = tm.wm
            if sim is None:
                raise BenchError("the soak's task built no simulation")
            watches = [RevisionWatch(wm), RevisionWatch(wm)]
            revision0 = wm.revision
            kitted = 0

            def count(event: dict[str, Any]) -> None:
                nonlocal kitted
                ended = event.get("event") == "skill_end" and event.get("status") == "success"
                if ended and str(event.get("skill", "")).endswith("PlacePart"):
                    kitted += 1

            t0 = time.perf_counter()
            while kitted < cycles:
                report = tm.run(task, on_event=count, append_trace=result.pallets > 0)
                result.pallets += 1
                if not report.ok:
                    result.pallets_failed += 1
                    failure = report.failure
                    result.failures.append(failure.message if failure is not None else str(report.status))
                gc.collect()
                result.samples.append(
                    Sample(
                        kitted,
                        rss_mb(),
                        int(sim.world.bc.getNumBodies()),
                        open_fds(),
                        len(wm),
                        sum(1 for _ in wm.world_triples()),
                        trace.stat().st_size / 1e6 if trace.exists() else 0.0,
                        time.perf_counter() - t0,
                    )
                )
                s = result.samples[-1]
                console.print(
                    f"[dim]{s.wall_s:7.0f} s[/dim]  pallet {result.pallets}: {kitted}/{cycles} cycles, RSS {s.rss_mb:.1f} MB, "
                    f"{s.bodies} bodies, {s.fds} fds, {s.elements} elements / {s.triples} triples, trace {s.trace_mb:.1f} MB"
                    + ("" if report.ok else f" — [red]not cleared[/red]: {result.failures[-1][:100]}")
                )
                if kitted >= cycles:
                    break
                for part in on_pallet(sim.world, sim.pallet_parts, ":pallet"):
                    remove_part(sim.world, part)  # a pallet left uncleared: the trolley takes it away
                reload_pallet(sim, wm.iri(":pallet"), [LoadItem("kit:alternator_model", parts)])
                with wm.transaction() as tx:  # the logistics system: a new pallet has come
                    tx.set_property(":pallet", "ks:reportedEmpty", None)
            result.robot_s = float(sim.clock.now())
            result.commits = wm.revision - revision0
            result.lost_changes = sum(w.missing() for w in watches)
            for w in watches:
                w.subscription.cancel()
        finally:
            tm.close()
    return result


def growth_ratio(samples: list[Sample], cycles: int) -> float:
    """RSS of the last sample over the first sample at or after a tenth of ``cycles``."""
    if not samples:
        return float("nan")
    start = next((s for s in samples if s.cycles >= cycles / 10), samples[0])
    return samples[-1].rss_mb / start.rss_mb


def run_soak_bench(
    *, cycles: int = 1000, parts: int = 10, seed: int = 0, json_out: Path | None = None, console: Any = None
) -> dict[str, float]:
    """Run the soak, print its table, write the metrics."""
    console = console or bench_console(min_width=120)
    t0 = time.perf_counter()
    result = soak(cycles, parts=parts, seed=seed, console=console)
    first, last = result.samples[0], result.samples[-1]
    ratio = growth_ratio(result.samples, cycles)
    metrics = {
        "soak_cycles": float(last.cycles),
        "soak_pallets": float(result.pallets),
        "soak_pallets_failed": float(result.pallets_failed),
        "soak_rss_growth_ratio": round(ratio, 4),
        "soak_lost_changes": float(result.lost_changes),
        "soak_commits": float(result.commits),
        "soak_rss_start_mb": round(first.rss_mb, 1),
        "soak_rss_end_mb": round(last.rss_mb, 1),
        "soak_bodies_start": float(first.bodies),
        "soak_bodies_end": float(last.bodies),
        "soak_fds_start": float(first.fds),
        "soak_fds_end": float(last.fds),
        "soak_triples_start": float(first.triples),
        "soak_triples_end": float(last.triples),
        "soak_trace_mb": round(last.trace_mb, 2),
        "soak_wall_s": round(time.perf_counter() - t0, 1),
        "soak_robot_s": round(result.robot_s, 1),
    }
    t = table(
        f"soak: {int(last.cycles)} kitting cycles, {result.pallets} pallets of {parts} parts, one process",
        ["", "after the first pallet", "at the end", "goal"],
    )
    start = next((s for s in result.samples if s.cycles >= cycles / 10), first)
    t.add_row("RSS (MB)", f"{first.rss_mb:.1f}", f"{last.rss_mb:.1f}", "")
    t.add_row(
        f"RSS growth from cycle {start.cycles}",
        "1",
        f"{ratio:.3f}",
        f"≤ {RSS_GOAL} {verdict(ratio <= RSS_GOAL)}",
    )
    t.add_row("PyBullet bodies", str(first.bodies), str(last.bodies), "")
    t.add_row("open file descriptors", str(first.fds), str(last.fds), "")
    t.add_row(
        "world model (elements / triples)",
        f"{first.elements} / {first.triples}",
        f"{last.elements} / {last.triples}",
        "",
    )
    t.add_row("trace (MB)", f"{first.trace_mb:.2f}", f"{last.trace_mb:.2f}", "")
    t.add_row(
        "lost world-model changes",
        "",
        f"{result.lost_changes} of {result.commits} commits × 2 subscribers",
        f"0 {verdict(result.lost_changes == 0)}",
    )
    t.add_row("pallets not cleared", "", str(result.pallets_failed), "")
    console.print(t)
    for message in sorted(set(result.failures))[:5]:
        console.print(f"  [red]not cleared[/red]: {message}")
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


__all__ = ["RevisionWatch", "SoakResult", "growth_ratio", "rss_mb", "run_soak_bench", "soak"]

"""``skiros bench faults``: every fault of the catalogue injected into real runs, and what came of it.

Each fault of :mod:`devices.sim.faults` is asked for in the task file's ``simulation: faults:``
(as a user would) and run ``count`` times: the faults that need parts on a pallet on the kitting
lab (``ks:ClearPallet`` of two alternators and a wrong compressor, the simulated operator), the
others alternately on the kitting lab and on seed 000's truss scan (``ghskills:LocalizeTrusses``
on the mock plant). One fault is no device's: ``planner_timeout_once`` (the first motion plan of
the run comes back as a planner timeout) is installed by this harness on the motion primitives,
since a planner is not simulated. A run whose fault never fired (nothing to fire on) is not
counted as an injection. Each injected run is one of:

* **recovered** — the task succeeded (the pallet cleared; the scan concluded) and the world model
  agrees with the simulator;
* **reported** — the task ended in a typed failure (a skill's failure kind and message) and the
  world model agrees with the simulator;
* **inconsistent** — the world model disagrees with the simulator
  (:func:`devices.sim.agreement.disagreements`: what the robot holds, what is in the kit, where
  the perceived parts are; on the truss scan, a resolved truss that is not where the plant has it);
* **crashed** — an exception escaped the task manager, or the run did not end within its bound
  of simulated time (a hang).

Goal: inconsistent 0, crashed 0, recovered + reported = injected.
"""

from __future__ import annotations

import math
import tempfile
import time
import traceback
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from benchmarks.common import BenchError, bench_console, table, verdict, write_metrics

OUTCOMES = ("recovered", "reported", "inconsistent", "crashed")
#: the harness's own fault (a planner is not simulated; see the module doc)
PLANNER_TIMEOUT = "planner_timeout_once"
#: simulated seconds after which a run counts as hung
BOUND_S = {"kitting": 1500.0, "truss": 900.0}
KITTING_LOAD = [
    {"template": "kit:alternator_model", "count": 2},
    {"template": "kit:compressor_model", "count": 1, "right": False},
]


@dataclass
class FaultRun:
    """One run with one fault: where, with which seed, whether it fired and what came of it."""

    fault: str
    task: str
    seed: int
    fired: bool
    outcome: str
    detail: str = ""
    wall_s: float = 0.0


def fault_names() -> list[str]:
    """Every fault the bench can inject: the simulation's catalogue and the planner timeout."""
    from devices.sim.faults import FAULTS

    return [*FAULTS, PLANNER_TIMEOUT]


def tasks_of(fault: str) -> tuple[str, ...]:
    """The tasks a fault is injected on (a fault on parts in the fingers needs the kitting lab)."""
    from devices.sim.faults import CATALOGUE

    entry = CATALOGUE.get(fault)
    return ("kitting",) if entry is not None and entry.needs_parts else ("kitting", "truss")


def _task_file(task: str, fault: str, folder: Path) -> Path:
    from skiros.cli.common import scene_path

    faults = [] if fault == PLANNER_TIMEOUT else [fault]
    if task == "kitting":
        data: dict[str, Any] = {
            "name": f"kitting with {fault}",
            "scene": str(scene_path("kitting_experiment.ttl")),
            "robot": ":robot",
            "simulation": {"robot": "ur10", "pallet_load": KITTING_LOAD, "operator": "auto", "faults": faults},
            "rate": 20,
            "sequence": [
                {
                    "skill": "ks:ClearPallet",
                    "params": {
                        "workspace_camera": ":camera_left",
                        "wrist_camera": ":wrist_camera",
                        "pallet": ":pallet",
                        "order": ":order",
                        "max_cycles": 20,
                    },
                }
            ],
        }
    else:
        data = {
            "name": f"truss scan with {fault}",
            "scene": str(scene_path("greenhouse_3truss.ttl")),
            "robot": ":robot",
            "simulation": {"robot": "ur10", "plant": {"situation": "2.1", "realism": "clean"}, "faults": faults},
            "rate": 50,
            "sequence": [{"skill": "ghskills:LocalizeTrusses", "params": {"plant": ":plant", "mode": "mht"}}],
        }
    path = folder / f"{task}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


class PlannerTimeoutOnce:
    """Makes the first motion plan of a run come back as a planner timeout (every motion primitive's)."""

    def __init__(self, primitives: Any) -> None:
        self.fired = False
        for name in ("library_motion", "plan_to_pose", "plan_joint_motion"):
            try:
                prim = primitives.get(name)
            except LookupError:
                continue
            prim.plan = self._wrap(prim.plan)

    def _wrap(self, plan: Any) -> Any:
        from primitives.motion.planner import PlanFailure
        from primitives.motion.primitives import MotionPlan

        def timed_out_once(target: Any, **options: Any) -> Any:
            if self.fired:
                return plan(target, **options)
            self.fired = True
            import numpy as np

            timeout = options.get("timeout", 2.0)
            return MotionPlan(False, str(PlanFailure.TIMEOUT), f"no path found in {timeout} s", np.zeros((0, 0)))

        return timed_out_once


def _truss_disagreements(tm: Any) -> list[str]:
    """A truss the world model calls resolved that is not where the plant has it."""
    from benchmarks.truss import CORRECT, GH

    wm, plant = tm.wm, tm.simulation.plant
    found = []
    for element in wm.instances_of(GH + "Plant"):
        if wm.property(element, GH + "conclusion") != "resolved":
            continue
        by_order = {t.index: t.centre for t in plant.truth() if t.index > 0}
        for m in wm.instances_of(GH + "TrussMeasurement"):
            for truss in wm.related(m, "skiros:measurementOf"):
                order = wm.property(truss, GH + "trussOrder")
                true = by_order.get(int(order)) if order is not None else None
                if true is None or math.dist(wm.pose_of(m).position, true) > CORRECT:
                    found.append(f"{wm.ns.compact(truss)} resolved at {wm.ns.compact(m)}, not where the plant has it")
    return found


def run_one(fault: str, task: str, seed: int) -> FaultRun:
    """One run of ``task`` with ``fault`` asked for in its task file; classified (see the module doc)."""
    from devices.sim.agreement import disagreements
    from skiros.task.task_manager import TaskManager

    wall0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = _task_file(task, fault, Path(tmp))
        tm, parsed = TaskManager.from_task_file(path, seed=seed, trace=False)
        try:
            sim: Any = tm.simulation
            listeners = list(sim.faults)
            if fault == PLANNER_TIMEOUT:
                listeners.append(PlannerTimeoutOnce(tm.managers[0].ctx.primitives))
            try:
                report = tm.run(parsed, timeout=BOUND_S[task])
            except Exception as exc:  # an escape is what this bench counts
                fired = any(getattr(x, "fired", False) for x in listeners)
                last = traceback.extract_tb(exc.__traceback__)[-1]
                where = f"{Path(last.filename).name}:{last.lineno}"
                detail = f"{type(exc).__name__}: {exc} ({where})"
                return FaultRun(fault, task, seed, fired, "crashed", detail, time.perf_counter() - wall0)
            fired = any(getattr(x, "fired", False) for x in listeners)
            wrong = disagreements(sim, tm.wm) if task == "kitting" else _truss_disagreements(tm)
            failure = report.failure
            kind = failure.kind.value if failure is not None and failure.kind is not None else "?"
            message = failure.message if failure is not None else ""
            if kind == "preempted":
                outcome, detail = "crashed", f"no end within {BOUND_S[task]:.0f} s of robot time: {message}"
            elif wrong:
                outcome, detail = "inconsistent", "; ".join(wrong)
            elif report.ok:
                outcome, detail = "recovered", ""
            else:
                outcome, detail = "reported", f"{kind}: {message}"
        finally:
            tm.close()
    return FaultRun(fault, task, seed, fired, outcome, detail, time.perf_counter() - wall0)


def run_faults_bench(
    *,
    count: int = 20,
    faults: list[str] | None = None,
    seed: int = 0,
    json_out: Path | None = None,
    console: Any = None,
) -> dict[str, float]:
    """Inject each of ``faults`` (default: all) ``count`` times; print the table; write JSON."""
    console = console or bench_console(min_width=120)
    names = fault_names()
    chosen = faults or names
    unknown = [f for f in chosen if f not in names]
    if unknown:
        raise BenchError(f"--faults: unknown {', '.join(unknown)} (faults: {', '.join(names)})")
    runs: list[FaultRun] = []
    t0 = time.perf_counter()
    for fault in chosen:
        tasks = tasks_of(fault)
        for k in range(count):
            task = tasks[k % len(tasks)]
            run = run_one(fault, task, seed + k)
            runs.append(run)
            what = run.outcome if run.fired else "did not fire"
            console.print(
                f"[dim]{time.perf_counter() - t0:7.0f} s[/dim]  {fault} {k + 1}/{count} on {task} (seed {seed + k}): "
                f"{what} ({run.wall_s:.0f} s){' — ' + run.detail[:150] if run.detail else ''}"
            )
    metrics = _report(runs, chosen, count, console)
    metrics["faults_wall_s"] = round(time.perf_counter() - t0, 1)
    if json_out is not None:
        write_metrics(metrics, json_out, console)
    return metrics


def _report(runs: list[FaultRun], chosen: list[str], count: int, console: Any) -> dict[str, float]:
    t = table(
        f"faults: each injected up to {count} times (kitting lab, truss scan)",
        ["fault", "tasks", "runs", "injected", "recovered", "reported", "inconsistent", "crashed"],
    )
    totals: Counter[str] = Counter()
    for fault in chosen:
        mine = [r for r in runs if r.fault == fault]
        fired = [r for r in mine if r.fired]
        c = Counter(r.outcome for r in fired)
        totals.update(c)
        totals["injected"] += len(fired)
        t.add_row(
            fault,
            ", ".join(tasks_of(fault)),
            str(len(mine)),
            str(len(fired)),
            *(str(c[o]) for o in OUTCOMES[:2]),
            *(f"[red]{c[o]}[/red]" if c[o] else "0" for o in OUTCOMES[2:]),
        )
    console.print(t)
    bad = [r for r in runs if r.fired and r.outcome in ("inconsistent", "crashed")]
    for r in bad:
        console.print(f"  [red]{r.outcome}[/red] {r.fault} on {r.task} (seed {r.seed}): {r.detail}")
    injected = totals["injected"]
    ok = totals["inconsistent"] == 0 and totals["crashed"] == 0 and totals["recovered"] + totals["reported"] == injected
    console.print(
        f"goal: inconsistent 0, crashed 0, recovered + reported = injected — "
        f"{totals['recovered']} + {totals['reported']} of {injected}: {verdict(ok)}"
    )
    return {
        "faults_injected": float(injected),
        "faults_recovered": float(totals["recovered"]),
        "faults_reported": float(totals["reported"]),
        "faults_inconsistent": float(totals["inconsistent"]),
        "faults_crashed": float(totals["crashed"]),
        "faults_not_fired": float(sum(1 for r in runs if not r.fired)),
    }


__all__ = ["OUTCOMES", "FaultRun", "PlannerTimeoutOnce", "fault_names", "run_faults_bench", "run_one", "tasks_of"]

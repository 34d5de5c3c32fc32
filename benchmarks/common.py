"""What every benchmark shares: timing, statistics, tables, the JSON of metrics, plots.

One definition of each, so that a median, a p90 or a "metrics written to" line means the same in
every ``skiros bench …``:

- statistics: :func:`quantile` (linear interpolation, numpy's default) and :class:`Stat`, the
  summary of a list of samples (count, mean, std, min, p10, median, p90, max);
- timing: :func:`batch_size` and :func:`time_batched` for calls far under a millisecond (a sample is
  a batch of calls lasting at least :data:`BATCH_TARGET`), :func:`time_each` for one call per sample;
- output: :func:`bench_console`, :func:`table`, :func:`verdict`, :func:`format_seconds`,
  :func:`progress_printer`, :func:`machine_summary`, :func:`write_metrics` (``{"metrics": {…}}``),
  :func:`pyplot` and :func:`save_figure` (matplotlib, headless);
- :func:`one_core_pool`: a fresh process of one CPU and one thread per library pool;
- :func:`single_core`: whether this process is such a one-core worker;
- :class:`BenchError`: a benchmark cannot run as asked; the command line prints it and exits 2.

Every time here is compute (wall) time of ``time.perf_counter`` on the machine that runs the
benchmark; robot (simulated) time is measured by the benchmarks themselves, on their clocks.
"""

from __future__ import annotations

import gc
import json
import math
import multiprocessing
import multiprocessing.pool
import os
import platform
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Literal, TypeVar

from rich.console import Console
from rich.table import Table

T = TypeVar("T")

#: a sample of a fast operation is a batch of calls lasting at least this many seconds
BATCH_TARGET = 1e-3
#: the largest batch :func:`batch_size` tries
BATCH_LIMIT = 1 << 20

Justify = Literal["default", "left", "center", "right", "full"]


class BenchError(ValueError):
    """A benchmark cannot run as asked (a bad option, a missing input or library): the message
    says what; ``skiros bench`` prints it and exits with code 2."""


# -- statistics ---------------------------------------------------------------------------------
def quantile(values: Iterable[float], q: float) -> float:
    """The ``q`` quantile (0 ≤ q ≤ 1) of ``values`` by linear interpolation between the closest
    ranks (numpy's default method); NaN for no values."""
    v = sorted(values)
    if not v:
        return math.nan
    pos = q * (len(v) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


@dataclass(frozen=True)
class Stat:
    """Summary of samples (seconds, µs, metres … as given): ``std`` is the population standard
    deviation; ``batch`` is the number of calls each sample averages (1 unless timed in batches)."""

    n: int
    mean: float
    std: float
    min: float
    p10: float
    median: float
    p90: float
    max: float
    batch: int = 1

    @classmethod
    def of(cls, values: Iterable[float], *, batch: int = 1) -> Stat:
        """The summary of ``values``; every figure is NaN (and ``n`` 0) for no values."""
        v = sorted(float(x) for x in values)
        if not v:
            nan = math.nan
            return cls(0, nan, nan, nan, nan, nan, nan, nan, batch)
        mean = math.fsum(v) / len(v)
        std = math.sqrt(math.fsum((x - mean) ** 2 for x in v) / len(v))
        return cls(len(v), mean, std, v[0], quantile(v, 0.1), quantile(v, 0.5), quantile(v, 0.9), v[-1], batch)


def median(values: Iterable[float]) -> float:
    """The median of ``values`` (NaN for none)."""
    return quantile(values, 0.5)


# -- timing ---------------------------------------------------------------------------------
def batch_size(fn: Callable[[], object], *, target: float = BATCH_TARGET, limit: int = BATCH_LIMIT) -> int:
    """Calls of ``fn`` that last ``target`` seconds or more (doubling from 1, at most ``limit``)."""
    perf = time.perf_counter
    batch = 1
    while True:
        t0 = perf()
        for _ in range(batch):
            fn()
        if perf() - t0 >= target or batch >= limit:
            return batch
        batch *= 2


def time_batch(fn: Callable[[], object], batch: int) -> float:
    """Seconds per call of ``fn`` over one batch of ``batch`` calls."""
    perf = time.perf_counter
    t0 = perf()
    for _ in range(batch):
        fn()
    return (perf() - t0) / batch


def time_batched(
    fn: Callable[[], object], samples: int, *, target: float = BATCH_TARGET, limit: int = BATCH_LIMIT
) -> Stat:
    """Seconds per call of an operation far under a millisecond: a warm-up call, a batch size
    that makes one sample last ``target`` or more, a garbage collection, then ``samples`` batches."""
    fn()
    batch = batch_size(fn, target=target, limit=limit)
    gc.collect()
    return Stat.of((time_batch(fn, batch) for _ in range(samples)), batch=batch)


def time_each(fn: Callable[[], T], repeats: int) -> tuple[list[float], T]:
    """Seconds of ``repeats`` (≥ 1) calls of ``fn``, one call per sample, and the last call's result."""
    if repeats < 1:
        raise BenchError(f"repeats must be at least 1, got {repeats}")
    times: list[float] = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        last = fn()
        times.append(time.perf_counter() - t0)
    return times, last


# -- output ---------------------------------------------------------------------------------
def bench_console(min_width: int | None = None) -> Console:
    """A console for a benchmark's report; piped output (not a terminal) is at least
    ``min_width`` columns wide, so wide tables are not squeezed into 80."""
    console = Console(highlight=False, emoji=False)
    if min_width is not None and not console.is_terminal:
        console.width = max(console.width, min_width)
    return console


def table(
    title: str,
    columns: Sequence[str | tuple[str, Justify]],
    *,
    caption: str | None = None,
    **options: Any,
) -> Table:
    """A rich table with ``columns`` (a name, or a name and its justification; right-justified
    by default after the first, which is left-justified)."""
    t = Table(title=title, caption=caption, caption_justify="left", **options)
    for i, column in enumerate(columns):
        name, justify = column if isinstance(column, tuple) else (column, "left" if i == 0 else "right")
        t.add_column(name, justify=justify)
    return t


def verdict(ok: bool, passed: str = "PASS", missed: str = "MISS") -> str:
    """A goal's outcome, green when met and red when missed (rich markup)."""
    return f"[green]{passed}[/green]" if ok else f"[red]{missed}[/red]"


def format_seconds(seconds: float | None) -> str:
    """Seconds in the unit that reads best (ns, µs, ms, s); ``—`` for none."""
    if seconds is None or math.isnan(seconds):
        return "—"
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} µs"
    if seconds < 1:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.2f} s"


def progress_printer(console: Console, start: float | None = None) -> Callable[[str], None]:
    """A function printing a message after the (dim) seconds elapsed since ``start`` (default: now)."""
    t0 = time.perf_counter() if start is None else start

    def progress(message: str) -> None:
        console.print(f"[dim]{time.perf_counter() - t0:7.1f} s[/dim]  {message}")

    return progress


def machine_summary(*packages: str) -> str:
    """What the figures ran on: machine, CPUs, Python, and the versions of ``packages``."""
    parts = [platform.machine(), f"{os.cpu_count()} CPUs", f"Python {platform.python_version()}"]
    for package in packages:
        try:
            parts.append(f"{package} {version(package)}")
        except PackageNotFoundError:
            parts.append(f"{package} not installed")
    return ", ".join(parts)


def write_metrics(metrics: dict[str, float], path: Path | str, console: Console | None = None) -> Path:
    """Write ``{"metrics": metrics}`` as JSON to ``path`` (folders created), and say so on ``console``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"metrics": metrics}, indent=2) + "\n", encoding="utf-8")
    if console is not None:
        console.print(f"metrics written to {path}")
    return path


def pyplot() -> Any:
    """matplotlib's ``pyplot`` on the headless Agg backend; :class:`BenchError` without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise BenchError(f"plots need matplotlib: {exc}") from exc
    return plt


def save_figure(fig: Any, path: Path | str, *, dpi: int = 120) -> Path:
    """Lay out ``fig``, save it as ``path`` (folders created) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


#: the thread-pool sizes a one-core process is started with
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def one_core_pool(preload: Sequence[str] = ()) -> multiprocessing.pool.Pool:
    """A pool of one fresh (spawned) process on one CPU with one thread per library pool.

    numpy's OpenBLAS and open3d's TBB size their pools when they load and cannot be resized
    afterwards, so the process is started with ``OMP/OPENBLAS/MKL_NUM_THREADS = 1`` and a CPU
    affinity of one core, which its pools see when they load (timing one thread; and a TBB pool
    of one thread runs open3d's parallel RANSAC in a fixed order, so a seeded run repeats). The
    caller's environment and affinity are restored; use the pool in a ``with`` block.

    With ``preload`` (module names) the process is forked from a server that imported those
    modules once — started, the first time, on one CPU with one thread per pool, and only
    importing, so no pool or random stream was started before the fork — instead of spawned
    and importing them each time (seconds per process on a loaded machine).
    """
    ctx: Any = multiprocessing.get_context("forkserver" if preload else "spawn")
    if preload:
        ctx.set_forkserver_preload(list(preload))
    saved_env = {k: os.environ.get(k) for k in THREAD_VARS}
    saved_mask = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    try:
        os.environ.update(dict.fromkeys(THREAD_VARS, "1"))
        if saved_mask is not None:
            cpus = sorted(saved_mask)  # benchmarks running side by side land on different CPUs
            os.sched_setaffinity(0, {cpus[os.getpid() % len(cpus)]})
        return ctx.Pool(1)  # spawned now: inherits the environment and the one-CPU mask
    finally:
        for k, v in saved_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        if saved_mask is not None:
            os.sched_setaffinity(0, saved_mask)


def single_core() -> bool:
    """Whether this process runs on one CPU with one thread per pool (see :func:`one_core_pool`)."""
    one_cpu = hasattr(os, "sched_getaffinity") and len(os.sched_getaffinity(0)) == 1
    return one_cpu and all(os.environ.get(k) == "1" for k in THREAD_VARS)

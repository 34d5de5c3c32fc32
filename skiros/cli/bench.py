"""``skiros bench ...``: benchmarks that print their table beside a baseline and write JSON."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(no_args_is_help=True, help="Benchmarks (compute time on this machine).")


@app.command("wm")
def bench_wm(
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: seconds}} here.")] = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated world sizes (elements).")] = "1000,10000",
    repeats: Annotated[int, typer.Option(help="Timed repetitions per operation.")] = 200,
    baseline: Annotated[
        bool, typer.Option("--baseline/--no-baseline", help="Also time the rdflib + SPARQL baseline.")
    ] = True,
) -> None:
    """World-model operations on generated worlds (trees 5 deep), ours vs rdflib + SPARQL."""
    from skiros.bench.wm import run_wm_bench

    run_wm_bench([int(s) for s in sizes.split(",") if s.strip()], repeats=repeats, json_out=json_out, baseline=baseline)


@app.command("bt")
def bench_bt(
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated leaf counts of the flat shape.")] = "10,100,1000",
    conditions: Annotated[str, typer.Option(help="Comma-separated hold-condition counts (1-20).")] = "5,20",
    repeats: Annotated[int, typer.Option(help="Timed samples per shape.")] = 60,
) -> None:
    """Skill-layer overhead per tick against raw py_trees on the same shapes."""
    from skiros.bench.bt import run_bt_bench

    run_bt_bench(
        [int(s) for s in sizes.split(",") if s.strip()],
        [int(c) for c in conditions.split(",") if c.strip()],
        repeats=repeats,
        json_out=json_out,
    )

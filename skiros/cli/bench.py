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


@app.command("motion")
def bench_motion(
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    moves: Annotated[int, typer.Option(help="Random pick-like moves.")] = 200,
    scene: Annotated[str, typer.Option(help="Scene file (or the name of a shipped scene).")] = "kitting_lab.ttl",
    robot: Annotated[str, typer.Option(help="Robot model: ur10 or panda.")] = "ur10",
    library_dir: Annotated[
        Path, typer.Option("--library-dir", help="Folder of the stored trajectory libraries.")
    ] = Path("out/motion_library"),
    seed: Annotated[int, typer.Option(help="Seed of the random targets.")] = 0,
) -> None:
    """Planning time per move from scratch (RRTConnect + toppra) vs the trajectory library + residual."""
    from rich.markup import escape

    from skiros.bench.motion import MotionPrimitivesMissing, run_motion_bench
    from skiros.cli.common import EXIT_BAD_INPUT, err_console, load_world

    try:
        run_motion_bench(
            load_world(scene), moves=moves, json_out=json_out, robot=robot, library_dir=library_dir, seed=seed
        )
    except (MotionPrimitivesMissing, ValueError, FileNotFoundError) as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc

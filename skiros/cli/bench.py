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


@app.command("truss")
def bench_truss(
    tests: Annotated[
        int | None, typer.Option(help="Tests per situation (default: the paper's, 60 for 1 and 20 for the others).")
    ] = None,
    situations: Annotated[str, typer.Option(help="Comma-separated situations.")] = "1,2.1,2.2,2.3,3.1,3.2,3.3",
    seed: Annotated[int, typer.Option(help="Seed of the drawn plants (test i uses seed·10000 + i).")] = 0,
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write Fig. 9 (conclusions) as a PNG here.")] = None,
    gnn: Annotated[bool, typer.Option("--gnn/--no-gnn", help="Also run the global-nearest-neighbour baseline.")] = True,
) -> None:
    """Seed 000's Table I and Fig. 9: truss localization with MHT (and GNN) on the simulated mock plant."""
    from rich.markup import escape

    from skiros.bench.truss import TrussBenchError, run_truss_bench
    from skiros.cli.common import EXIT_BAD_INPUT, err_console

    try:
        run_truss_bench(
            tests=tests,
            situations=[s.strip() for s in situations.split(",") if s.strip()],
            seed=seed,
            json_out=json_out,
            plot=plot,
            gnn=gnn,
        )
    except TrussBenchError as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc


@app.command("planning")
def bench_planning(
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated part counts of the generated worlds.")] = "10,32,100",
    repeats: Annotated[int, typer.Option(help="Timed samples per size.")] = 5,
    baseline: Annotated[
        bool, typer.Option("--baseline/--no-baseline", help="Also time SkiROS2-style problem generation.")
    ] = True,
) -> None:
    """World → PDDL → validated plan on generated worlds (Fast Downward, pyperplan), vs SkiROS2's way."""
    from skiros.bench.planning import run_planning_bench

    run_planning_bench(
        [int(s) for s in sizes.split(",") if s.strip()], repeats=repeats, json_out=json_out, baseline=baseline
    )


@app.command("kitting")
def bench_kitting(
    runs: Annotated[int, typer.Option(help="Runs, each a freshly randomized pallet.")] = 10,
    scene: Annotated[str, typer.Option(help="Scene file (or the name of a shipped scene).")] = "kitting_experiment.ttl",
    seed: Annotated[int, typer.Option(help="Seed of the first run (run k uses seed + k).")] = 0,
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write box plots of the four rows here (PNG).")] = None,
    right_count: Annotated[int, typer.Option("--right", help="Right parts per pallet.")] = 10,
    peers: Annotated[bool, typer.Option("--peers/--no-peers", help="Also run the Open3D / ICP peers.")] = True,
) -> None:
    """Seed 002's kitting experiment (Fig. 7): clear pallets of right and wrong parts in the simulated lab."""
    import importlib

    from rich.markup import escape

    from skiros.cli.common import EXIT_BAD_INPUT, err_console

    try:
        bench = importlib.import_module("benchmarks.kitting")
        bench.run_kitting_bench(
            runs=runs, scene=scene, seed=seed, json_out=json_out, plot=plot, right_count=right_count, peers=peers
        )
    except (ValueError, FileNotFoundError) as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc


@app.command("remote")
def bench_remote(
    json_out: Annotated[Path | None, typer.Option("--json", help="Write {'metrics': {name: value}} here.")] = None,
    size: Annotated[int, typer.Option(help="Elements of the served world.")] = 10_000,
    samples: Annotated[int, typer.Option(help="Timed asks per kind (tells: half as many).")] = 2000,
    commits: Annotated[int, typer.Option(help="Commits timed to the replicas.")] = 300,
    tells: Annotated[int, typer.Option(help="Tells per writer process.")] = 1000,
) -> None:
    """The world model across processes over Zenoh on loopback: asks, tells, change latency, throughput, consistency."""
    import importlib

    bench = importlib.import_module("benchmarks.remote")
    bench.run_remote_bench(size=size, samples=samples, commits=commits, tells=tells, json_out=json_out)

"""``skiros bench …``: every benchmark as a command; each prints its table beside a baseline and
writes ``{"metrics": {name: value}}`` with ``--json OUT`` (the names: ``docs/benchmarks.md``).

Registered by the ``benchmarks`` plugin (:mod:`benchmarks.plugin`). A benchmark module is imported
when its command runs, so ``skiros --help`` does not pay for pybullet, pinocchio or open3d. Bad
options and inputs print ``error: …`` and exit with code 2.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from benchmarks.common import BenchError
from skiros.cli.common import EXIT_BAD_INPUT, err_console, load_world, new_output_file, output_folder

app = typer.Typer(no_args_is_help=True, help="Benchmarks (compute time on this machine).")
#: the scene of the kitting experiment (seed 002's lab, no parts known to the world model)
KITTING_SCENE = "kitting_experiment.ttl"

JsonOption = Annotated[
    Path | None,
    typer.Option("--json", dir_okay=False, callback=new_output_file, help="Write {'metrics': {name: value}} here."),
]
PlotOption = Annotated[
    Path | None, typer.Option("--plot", dir_okay=False, callback=new_output_file, help="Write the figure here (PNG).")
]


@contextmanager
def bad_input(*errors: type[Exception]) -> Iterator[None]:
    """Turn a :class:`~benchmarks.common.BenchError` (and ``errors``) into ``error: …`` on stderr and exit code 2."""
    caught: tuple[type[Exception], ...] = (BenchError, *errors)
    try:
        yield
    except caught as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc


def parse_ints(text: str, option: str) -> list[int]:
    """The comma-separated whole numbers of ``option`` (``"10,100"`` → ``[10, 100]``)."""
    values = []
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        try:
            values.append(int(item))
        except ValueError:
            raise BenchError(f"{option}: {item!r} is not a whole number (give comma-separated numbers)") from None
    return values


@app.command("wm")
def bench_wm(
    json_out: JsonOption = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated world sizes (elements).")] = "1000,10000",
    repeats: Annotated[int, typer.Option(help="Timed repetitions per operation.")] = 200,
    baseline: Annotated[
        bool, typer.Option("--baseline/--no-baseline", help="Also time the rdflib + SPARQL baseline.")
    ] = True,
) -> None:
    """World-model operations on generated worlds (trees 5 deep), ours vs rdflib + SPARQL."""
    with bad_input():
        from benchmarks.wm import run_wm_bench

        run_wm_bench(parse_ints(sizes, "--sizes"), repeats=repeats, json_out=json_out, baseline=baseline)


@app.command("bt")
def bench_bt(
    json_out: JsonOption = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated leaf counts of the flat shape.")] = "10,100,1000",
    conditions: Annotated[str, typer.Option(help="Comma-separated hold-condition counts (1-20).")] = "5,20",
    repeats: Annotated[int, typer.Option(help="Timed samples per shape.")] = 60,
) -> None:
    """Skill-layer overhead per tick against raw py_trees on the same shapes."""
    with bad_input():
        from benchmarks.bt import run_bt_bench

        leaves = parse_ints(sizes, "--sizes")
        if not leaves:
            raise BenchError("--sizes names no leaf count (give comma-separated numbers)")
        run_bt_bench(leaves, parse_ints(conditions, "--conditions"), repeats=repeats, json_out=json_out)


@app.command("motion")
def bench_motion(
    json_out: JsonOption = None,
    moves: Annotated[int, typer.Option(help="Random pick-like moves.")] = 200,
    scene: Annotated[str, typer.Option(help="Scene file (or the name of a shipped scene).")] = "kitting_lab.ttl",
    robot: Annotated[str, typer.Option(help="Robot model: ur10 or panda.")] = "ur10",
    library_dir: Annotated[
        Path, typer.Option("--library-dir", callback=output_folder, help="Folder of the stored trajectory libraries.")
    ] = Path("out/motion_library"),
    seed: Annotated[int, typer.Option(min=0, help="Seed of the random targets.")] = 0,
) -> None:
    """Planning time per move from scratch (RRTConnect + toppra) vs the trajectory library + residual."""
    with bad_input(ValueError, FileNotFoundError):  # no arm in the scene, an unknown robot, a missing URDF
        from benchmarks.motion import run_motion_bench

        run_motion_bench(
            load_world(scene), moves=moves, json_out=json_out, robot=robot, library_dir=library_dir, seed=seed
        )


@app.command("truss")
def bench_truss(
    tests: Annotated[
        int | None, typer.Option(help="Tests per situation (default: the paper's, 60 for 1 and 20 for the others).")
    ] = None,
    situations: Annotated[str, typer.Option(help="Comma-separated situations.")] = "1,2.1,2.2,2.3,3.1,3.2,3.3",
    seed: Annotated[int, typer.Option(min=0, help="Seed of the drawn plants (test i uses seed·10000 + i).")] = 0,
    json_out: JsonOption = None,
    plot: PlotOption = None,
    gnn: Annotated[bool, typer.Option("--gnn/--no-gnn", help="Also run the global-nearest-neighbour baseline.")] = True,
    scene: Annotated[
        str, typer.Option(help="Prior-knowledge scene (a file, or a shipped scene): its plant type is drawn.")
    ] = "greenhouse_3truss.ttl",
    realism: Annotated[
        str, typer.Option(help="Comma-separated levels of the mock plant: clean (the paper's mock-up), realistic.")
    ] = "clean,realistic",
    trusses: Annotated[
        int | None, typer.Option(help="Trusses of the drawn plant (must be the scene's count).", min=1)
    ] = None,
    spacing: Annotated[
        float | None, typer.Option(help="Mean inter-truss distance of the drawn plant (m).", min=0.01)
    ] = None,
    leaves: Annotated[int | None, typer.Option(help="Leaves above the leaf-removal level.", min=0)] = None,
    partial_leaves: Annotated[
        int | None, typer.Option(help="Trusses a leaf half hides (realistic level; default 2).", min=0)
    ] = None,
    neighbour_distance: Annotated[
        float | None, typer.Option(help="In-row distance to the neighbour plants' stems (m; default 0.30).", min=0.05)
    ] = None,
    peduncle: Annotated[
        float | None, typer.Option(help="From the stem's axis to a truss's first tomato (m; default 0.035).", min=0.0)
    ] = None,
    tomatoes: Annotated[str | None, typer.Option(help="Tomatoes per truss, LOW,HIGH (default 5,7).")] = None,
) -> None:
    """Seed 000's Table I and Fig. 9: truss localization with MHT (and GNN) on the simulated mock plant,
    clean and realistic."""
    with bad_input():
        from benchmarks.truss import run_truss_bench

        plant: dict[str, object] = {
            k: v
            for k, v in (
                ("trusses", trusses),
                ("spacing", spacing),
                ("leaves", leaves),
                ("partial_leaves", partial_leaves),
                ("neighbour_distance", neighbour_distance),
                ("peduncle", peduncle),
            )
            if v is not None
        }
        if tomatoes is not None:
            counts = parse_ints(tomatoes, "--tomatoes")
            if len(counts) != 2:
                raise BenchError(f"--tomatoes: give LOW,HIGH (e.g. 5,7), got {tomatoes!r}")
            plant["tomatoes"] = counts
        run_truss_bench(
            tests=tests,
            situations=[s.strip() for s in situations.split(",") if s.strip()],
            seed=seed,
            json_out=json_out,
            plot=plot,
            gnn=gnn,
            scene=scene,
            realism=[r.strip() for r in realism.split(",") if r.strip()],
            plant=plant,
        )


@app.command("planning")
def bench_planning(
    json_out: JsonOption = None,
    sizes: Annotated[str, typer.Option(help="Comma-separated part counts of the generated worlds.")] = "10,32,100,1000",
    repeats: Annotated[int, typer.Option(help="Timed samples per size.")] = 5,
    baseline: Annotated[
        bool, typer.Option("--baseline/--no-baseline", help="Also time SkiROS2-style problem generation.")
    ] = True,
) -> None:
    """World → PDDL → validated plan on generated worlds (Fast Downward, pyperplan), vs SkiROS2's way."""
    with bad_input():
        from benchmarks.planning import run_planning_bench

        run_planning_bench(parse_ints(sizes, "--sizes"), repeats=repeats, json_out=json_out, baseline=baseline)


@app.command("kitting")
def bench_kitting(
    runs: Annotated[int, typer.Option(min=1, help="Runs, each a freshly randomized pallet.")] = 10,
    scene: Annotated[str, typer.Option(help="Scene file (or the name of a shipped scene).")] = KITTING_SCENE,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the first run (run k uses seed + k).")] = 0,
    json_out: JsonOption = None,
    plot: PlotOption = None,
    right_count: Annotated[int, typer.Option("--right", min=0, help="Right parts per pallet.")] = 10,
    peers: Annotated[bool, typer.Option("--peers/--no-peers", help="Also run the Open3D / ICP peers.")] = True,
    task: Annotated[
        Path | None,
        typer.Option(
            "--task", help="A task file whose scene and simulation: pallet_load: each run uses (your own parts)."
        ),
    ] = None,
    load: Annotated[
        list[str] | None,
        typer.Option("--load", help="Right parts on each pallet, TEMPLATE=COUNT (repeat; replaces the default load)."),
    ] = None,
    wrong: Annotated[
        list[str] | None, typer.Option("--wrong", help="Wrong parts on each pallet, TEMPLATE=COUNT (repeat).")
    ] = None,
) -> None:
    """Seed 002's kitting experiment (Fig. 7): clear pallets of right and wrong parts in the simulated lab.

    The parts of each pallet: ``--task FILE`` (its scene and ``simulation: pallet_load:``), or
    ``--load``/``--wrong`` TEMPLATE=COUNT, else ``--right`` alternators and one of each wrong part."""
    with bad_input(ValueError, FileNotFoundError):  # the task file of a run refused (its scene, the load)
        from benchmarks.kitting import pallet_load_of, parse_load, run_kitting_bench

        pallet = None
        if task is not None:
            task_scene, pallet = pallet_load_of(task)
            scene = scene if scene != KITTING_SCENE else task_scene
        if load or wrong:
            pallet = parse_load(load or [], right=True, option="--load") + parse_load(
                wrong or [], right=False, option="--wrong"
            )
        run_kitting_bench(
            runs=runs,
            scene=scene,
            seed=seed,
            json_out=json_out,
            plot=plot,
            right_count=right_count,
            peers=peers,
            load=pallet,
        )


@app.command("faults")
def bench_faults(
    json_out: JsonOption = None,
    count: Annotated[
        int, typer.Option(min=1, max=1000, help="Runs of each fault (kitting and truss alternately).")
    ] = 20,
    faults: Annotated[
        str | None, typer.Option(help="Comma-separated faults to inject (default: the whole catalogue).")
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of a fault's first run (run k uses seed + k).")] = 0,
) -> None:
    """Issue 16's fault catalogue: each fault injected COUNT times into the kitting lab and the truss scan;
    injected / recovered / reported / world model inconsistent / crashed."""
    with bad_input():
        from benchmarks.faults import run_faults_bench

        names = [f.strip() for f in faults.split(",") if f.strip()] if faults is not None else None
        run_faults_bench(count=count, faults=names, seed=seed, json_out=json_out)


@app.command("soak")
def bench_soak(
    json_out: JsonOption = None,
    cycles: Annotated[
        int, typer.Option(min=1, max=100000, help="Kitting cycles (parts kitted) in one process.")
    ] = 1000,
    parts: Annotated[int, typer.Option(min=1, max=12, help="Parts on each pallet.")] = 10,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the run (the pallets are drawn from it).")] = 0,
) -> None:
    """Issue 16's soak: kitting cycles in one process, pallets reloaded; RSS, bodies, file handles,
    world-model and trace size, and every world-model change seen by every subscriber."""
    with bad_input():
        from benchmarks.soak import run_soak_bench

        run_soak_bench(cycles=cycles, parts=parts, seed=seed, json_out=json_out)


@app.command("detection")
def bench_detection(
    json_out: JsonOption = None,
    frames: Annotated[int, typer.Option(help="Frames, each of a freshly loaded pallet.")] = 20,
    scene: Annotated[str, typer.Option(help="Scene file (or the name of a shipped scene).")] = "kitting_experiment.ttl",
    seed: Annotated[int, typer.Option(min=0, help="Seed of the first pallet (frame k uses seed + k).")] = 0,
    right_count: Annotated[int, typer.Option("--right", help="Right parts per pallet.")] = 10,
    repeats: Annotated[int, typer.Option(help="Timed runs of each detector per frame.")] = 3,
    camera: Annotated[str, typer.Option(help="The workspace camera (its local name).")] = "camera_left",
    peer: Annotated[bool, typer.Option("--peer/--no-peer", help="Also run the Open3D peer.")] = True,
) -> None:
    """Initial part detection on one core against its Open3D peer, on simulated frames of loaded pallets."""
    with bad_input(FileNotFoundError):
        from benchmarks.detection import run_detection_command

        run_detection_command(
            frames=frames,
            scene=scene,
            seed=seed,
            right_count=right_count,
            repeats=repeats,
            camera=camera,
            peer=peer,
            json_out=json_out,
        )


@app.command("localization")
def bench_localization(
    json_out: JsonOption = None,
    cases: Annotated[
        Path | None,
        typer.Option("--cases", dir_okay=False, help="Time the cases of this file (written by --save-cases)."),
    ] = None,
    save_cases: Annotated[
        Path | None,
        typer.Option("--save-cases", dir_okay=False, callback=new_output_file, help="Write the recorded cases here."),
    ] = None,
    runs: Annotated[int, typer.Option(min=1, max=100, help="Kitting runs to record the cases from.")] = 2,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the first kitting run (run k uses seed + k).")] = 0,
    repeats: Annotated[int, typer.Option(min=1, max=100, help="Timed runs per case.")] = 3,
    models: Annotated[
        Path | None,
        typer.Option(
            "--models", file_okay=False, help="Folder of the part models of --cases (default out/part_models)."
        ),
    ] = None,
) -> None:
    """Part localization + verification on one core, on the wrist-camera frames of seeded kitting runs."""
    with bad_input(FileNotFoundError):
        from benchmarks.localization import run_localization_command

        run_localization_command(
            cases=cases, save=save_cases, runs=runs, seed=seed, repeats=repeats, json_out=json_out, models=models
        )


@app.command("monitor")
def bench_monitor(json_out: JsonOption = None) -> None:
    """The web monitor: status → page latency, tick overhead with a page, 1000-node render, replay seek."""
    with bad_input(OSError):
        from benchmarks.monitor import run_monitor_bench

        run_monitor_bench(json_out)


@app.command("twin")
def bench_twin(
    json_out: JsonOption = None,
    trials: Annotated[int, typer.Option(help="Trials per task, each a freshly drawn tabletop.", min=1)] = 24,
    tasks: Annotated[str, typer.Option(help="Comma-separated tasks: banana, stack, cup.")] = "banana,stack,cup",
    seed: Annotated[int, typer.Option(help="Seed of the first trial (trial k uses seed + k).", min=0)] = 0,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", dir_okay=False, callback=new_output_file, help="Write the failure stages as a bar plot (PNG)."
        ),
    ] = None,
    baselines: Annotated[
        bool, typer.Option("--baselines/--no-baselines", help="Also run no-sim and random on the same trials.")
    ] = True,
) -> None:
    """Seed 004: simulate before you act — Tables 4.3, 4.5, 4.1, 4.4 on the simulated tabletop."""
    with bad_input():
        from benchmarks.twin import run_twin_bench

        run_twin_bench(
            trials=trials,
            tasks=[t.strip() for t in tasks.split(",") if t.strip()],
            seed=seed,
            json_out=json_out,
            plot=plot,
            baselines=baselines,
        )


@app.command("remote")
def bench_remote(
    json_out: JsonOption = None,
    size: Annotated[int, typer.Option(min=1, help="Elements of the served world.")] = 10_000,
    samples: Annotated[int, typer.Option(min=1, help="Timed asks per kind (tells: half as many).")] = 2000,
    commits: Annotated[int, typer.Option(min=1, help="Commits timed to the replicas.")] = 300,
    tells: Annotated[int, typer.Option(min=1, help="Tells per writer process.")] = 1000,
    kitting: Annotated[
        bool, typer.Option(help="Also run the kitting lab in one process and in three (minutes).")
    ] = True,
    kitting_runs: Annotated[int, typer.Option(help="Kitting runs of each kind (after a warm-up run).", min=1)] = 3,
) -> None:
    """The world model and devices across processes over Zenoh on loopback: asks, tells, change latency,
    throughput, consistency, and a distributed kitting run against an in-process one."""
    with bad_input(OSError):
        from benchmarks.remote import run_remote_bench

        run_remote_bench(
            size=size,
            samples=samples,
            commits=commits,
            tells=tells,
            kitting=kitting,
            kitting_runs=kitting_runs,
            json_out=json_out,
        )


@app.command("aimm")
def bench_aimm(
    json_out: JsonOption = None,
    rounds: Annotated[
        int, typer.Option(help="Rounds of the mission (1 ≈ the paper's size: ≈ 200 moves, ≈ 340 nodes).", min=1)
    ] = 1,
    seed: Annotated[int, typer.Option(help="Seed of the site, the truth and the noise.", min=0)] = 0,
    mode: Annotated[
        str,
        typer.Option(
            help="How the components run: 'processes' (each its own, over Zenoh), 'served' (this process, Zenoh) or 'local'."
        ),
    ] = "processes",
    bad: Annotated[int, typer.Option(help="Bad tells sent to the server.", min=0)] = 1000,
    checks: Annotated[int, typer.Option(help="Validity checks per motion-planner query.", min=1)] = 100,
    repeats: Annotated[
        int,
        typer.Option(
            help="Runs of each timed replay (alternating, after a warm-up), and queries per planner query.", min=1
        ),
    ] = 3,
    log_out: Annotated[
        Path | None,
        typer.Option(
            "--log", dir_okay=False, callback=new_output_file, help="Write the mission's call log (JSON lines) here."
        ),
    ] = None,
    camera: Annotated[
        str, typer.Option(help="Marker sightings: 'model' (noisy poses) or 'rendered' (PyBullet images, OpenCV aruco).")
    ] = "model",
) -> None:
    """Seed 003's Table II from the logged ARCHES-like mission: counted as the paper counts, and measured."""
    from missions.aimm.processes import ComponentStartError

    with bad_input(ComponentStartError):
        from benchmarks.aimm import run_aimm_bench

        run_aimm_bench(
            rounds=rounds,
            seed=seed,
            mode=mode,
            bad=bad,
            checks=checks,
            repeats=repeats,
            log_out=log_out,
            json_out=json_out,
            camera=camera,
        )


@app.command("fleet")
def bench_fleet(
    json_out: JsonOption = None,
    samples: Annotated[int, typer.Option(min=1, help="Dispatches timed.")] = 200,
    ticks: Annotated[int, typer.Option(min=1, help="Ticks of the 100-node tree timed, each way.")] = 200,
    kills: Annotated[
        int, typer.Option(min=0, help="Skill managers killed (and as many frozen) while a skill runs.")
    ] = 5,
    races: Annotated[int, typer.Option(min=0, help="Rounds of two robots racing for one part.")] = 5,
    hall: Annotated[
        int,
        typer.Option(
            min=0, max=10, help="Runs of the fleet hall each way (both robots, then robot A alone); 0 skips them."
        ),
    ] = 1,
) -> None:
    """Skill managers in their own processes over Zenoh on loopback: dispatch, tick overhead, loss, double claims,
    and the two-robot hall's throughput."""
    with bad_input(OSError):
        from benchmarks.fleet import run_fleet_bench

        run_fleet_bench(samples=samples, ticks=ticks, kills=kills, races=races, hall=hall, json_out=json_out)


@app.command("navigation")
def bench_navigation(
    runs: Annotated[
        int, typer.Option(help="Runs (scenarios), each command of Table 3's expansion at least once.", min=1)
    ] = 46,
    seed: Annotated[int, typer.Option(help="Seed of the scenarios (test towns and start poses).", min=0)] = 0,
    variants: Annotated[
        str, typer.Option(help="Comma-separated variants: ours, noprediction, labels, oracle.")
    ] = "ours,noprediction,labels,oracle",
    models: Annotated[
        Path,
        typer.Option(callback=output_folder, help="Folder of the learned models (trained there first when missing)."),
    ] = Path("out/navigation"),
    only: Annotated[
        str,
        typer.Option(help="Run only these scenarios (1-based numbers and ranges of the --runs ones: 2,18,24-25)."),
    ] = "",
    json_out: JsonOption = None,
    verbose: Annotated[bool, typer.Option("--verbose", help="Print every skill's end.")] = False,
) -> None:
    """Seed 001's Tables 1 and 2: navigation from spoken-style commands in held-out simulated towns, with baselines."""
    with bad_input():
        from benchmarks.navigation import run_navigation_bench

        run_navigation_bench(
            runs=runs,
            seed=seed,
            variants=[v.strip() for v in variants.split(",") if v.strip()],
            only=only,
            json_out=json_out,
            models=models,
            verbose=verbose,
        )


def train_nav(
    models: Annotated[Path, typer.Option(callback=output_folder, help="Folder to write the models to.")] = Path(
        "out/navigation"
    ),
    towns: Annotated[int, typer.Option(help="Training towns rendered.", min=1, max=500)] = 6,
    images: Annotated[int, typer.Option(help="Camera images per training town.", min=2, max=200)] = 10,
    examples: Annotated[int, typer.Option(help="Labelled examples per spatial relation.", min=100)] = 3000,
    seed: Annotated[int, typer.Option(help="Seed of the poses and examples.", min=0)] = 0,
) -> None:
    """Train the navigation models (scene classifier, spatial relations) on training towns only."""
    with bad_input(OSError):
        from benchmarks.navigation_training import train_models

        console = err_console
        train_models(
            models, towns=towns, per_town=images, relation_examples=examples, seed=seed, progress=console.print
        )
        console.print(f"models written to {models}")

"""The commands the ``primitives`` plugin adds to ``skiros``: the setup steps of its primitives.

- ``skiros precompute SCENE``: precompute (or reuse) the scene's trajectory library
  (:mod:`primitives.motion.lab_library`);
- ``skiros train-part PART``: train (or reuse) the multi-resolution surfel model of a part
  (:mod:`primitives.perception.part_models`).

Registered through the ``skiros_cli_commands`` hook (:mod:`primitives.plugin`). The motion and
perception modules take about a second to import, so they are imported when a command runs, not
when ``skiros --help`` lists it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, load_world, output_folder, plugins
from skiros.plugins import ontology_dirs, ontology_files
from skiros.world.ontology import Ontology, OntologyCatalog, core_ontology_dir
from skiros.world.scene_io import scene_path
from skiros.world.world_model import WorldModel

#: where ``skiros precompute`` stores the libraries (the motion primitive's default folder)
LIBRARY_DIR = Path("out/motion_library")


def precompute(
    scene: Annotated[str, typer.Argument(help="Scene file (or the name of a scene shipped with skiros).")],
    robot: Annotated[str, typer.Option(help="Robot model: ur10 or panda.")] = "ur10",
    out: Annotated[Path, typer.Option(callback=output_folder, help="Folder of the stored libraries.")] = LIBRARY_DIR,
) -> None:
    """Precompute the trajectory library of a scene (named poses, pose grids, trajectories
    between them), or reuse the stored one when robot, poses and static scene are unchanged."""
    wm = load_world(scene)
    try:
        precompute_world(wm, robot=robot, out=out, console=console)
    except (ValueError, FileNotFoundError) as exc:  # no arm in the scene, unknown robot, missing URDF
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc


def precompute_world(
    wm: WorldModel, robot: str = "ur10", out: str | Path = LIBRARY_DIR, console: Console | None = None
) -> dict[str, Any]:
    """Build or reuse the library of ``wm``'s scene, with a progress bar; returns the library's
    stats (``reused``, ``trajectories``, ``pairs``, ``poses``, ``seconds``) and its ``path``."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from primitives.motion.lab_library import lab_scene, open_library

    console = console or Console(highlight=False, emoji=False)
    scene = lab_scene(wm, robot)
    with Progress(
        TextColumn("planning"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.description}"),
        console=console,
        transient=True,
    ) as bar:
        task = bar.add_task("", total=None)

        def progress(done: int, total: int, label: str) -> None:
            bar.update(task, completed=done, total=total, description=label)

        lib, stats = open_library(scene, robot, out, progress=progress)
    path = Path(out) / lib.file_name(lib.key)
    n = len(lib.trajectories)
    if stats["reused"]:
        console.print(f"reused {n} trajectories from {path} ({stats['seconds']:.2f} s)")
    else:
        failed = int(stats["pairs"]) - n
        console.print(
            f"precomputed {n} trajectories between {len(lib.poses)} poses in {stats['seconds']:.1f} s"
            + (f" ({failed} pairs without a path)" if failed else "")
            + f" → {path}"
        )
    if lib.skipped:
        console.print(f"grid poses without a collision-free IK solution (left out): {', '.join(lib.skipped)}")
    return {**stats, "path": str(path)}


def _ontology(scene: str | None = None, extra: list[Path] | None = None) -> Ontology:
    """The ontology to find part templates in: with ``scene``, the scene's (everything it
    imports), else the shipped ones (core and domains); with every plugin's ontology files and
    the ``extra`` files."""
    pm = plugins()
    for path in extra or ():
        if not path.is_file():
            raise typer.BadParameter(f"{path} is not a file", param_hint="--ontology")
    files = [*ontology_files(pm), *(str(p) for p in extra or ())]
    catalog = OntologyCatalog([*ontology_dirs(pm), *(p.parent for p in extra or ())])
    if scene is not None:
        return WorldModel.from_scene(str(scene_path(scene)), ontologies=files, catalog=catalog).ontology
    shipped = sorted(str(p) for p in core_ontology_dir().glob("*.owl"))
    return Ontology.load([*shipped, *files], catalog=catalog, include_core=False)


def train_part(
    part: Annotated[
        str, typer.Argument(help="Part class or template, e.g. alternator, kit:Alternator, kit:alternator_model.")
    ],
    out: Annotated[Path, typer.Option(callback=output_folder, help="Folder of the stored part models.")] = Path(
        "out/part_models"
    ),
    views: Annotated[int, typer.Option(help="Rendered training views on the sphere cap.", min=1)] = 30,
    retrain: Annotated[bool, typer.Option("--retrain", help="Train even if a stored model matches.")] = False,
    scene: Annotated[
        str | None, typer.Option("--scene", help="Find the part among the templates this scene imports.")
    ] = None,
    ontology_files_: Annotated[
        list[Path] | None,
        typer.Option("--ontology", help="An ontology file with the part's template (repeat for several)."),
    ] = None,
) -> None:
    """Train the part's multi-resolution surfel model from rendered views of its mesh (the setup
    phase of part localization), or reuse the stored one when mesh and settings are unchanged.
    The part is a template of the shipped ontologies, of a plugin's, of ``--ontology`` files or of
    what ``--scene`` imports; its ``skiros:meshUri`` is found next to the file that names it."""
    from primitives.perception import part_models

    ontology = _ontology(scene, ontology_files_)
    try:
        spec = part_models.resolve_part(part, ontology)
    except (part_models.UnknownPartError, FileNotFoundError) as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc
    settings = part_models.TrainingSettings(views=views)
    path = part_models.model_path(spec, out, settings)
    model = part_models.load_part_model(
        spec, out, settings=settings, retrain=retrain, progress=lambda msg: console.print(escape(msg))
    )
    verb = "trained" if model.meta.get("trained") else "reused"
    levels = ", ".join(f"{len(lvl)} @ {lvl.resolution * 100:.3g} cm" for lvl in model.levels)
    console.print(f"{verb} {spec.name}: {escape(str(path))} ({levels})")

"""``skiros train-part PART``: train (or reuse) the multi-resolution surfel model of a part.

The training lives with the perception primitives (``primitives.perception.part_models``) and
renders with the simulator (``devices.sim.part_views``); the framework names no concrete plugin
(import-linter forbids ``skiros`` → ``primitives``, ``devices``), so the module is imported by
name at run time, as ``skiros precompute`` does, with a clear error when it is missing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.bench.motion import MotionPrimitivesMissing, load_plugin_module
from skiros.cli.common import EXIT_BAD_INPUT, console, err_console
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.world.ontology import Ontology, OntologyCatalog, core_ontology_dir

PART_MODELS_MODULE = "primitives.perception.part_models"


def _ontology() -> Ontology:
    """The shipped ontologies (core and domains) and every plugin's ontology files."""
    pm = plugin_manager()
    files = [*sorted(str(p) for p in core_ontology_dir().glob("*.owl")), *ontology_files(pm)]
    return Ontology.load(files, catalog=OntologyCatalog(ontology_dirs(pm)), include_core=False)


def train_part(
    part: Annotated[
        str, typer.Argument(help="Part class or template, e.g. alternator, kit:Alternator, kit:alternator_model.")
    ],
    out: Annotated[Path, typer.Option(help="Folder of the stored part models.")] = Path("out/part_models"),
    views: Annotated[int, typer.Option(help="Rendered training views on the sphere cap.", min=1)] = 30,
    retrain: Annotated[bool, typer.Option("--retrain", help="Train even if a stored model matches.")] = False,
) -> None:
    """Train the part's multi-resolution surfel model from rendered views of its mesh (the setup
    phase of part localization), or reuse the stored one when mesh and settings are unchanged."""
    try:
        module = load_plugin_module(PART_MODELS_MODULE)
    except MotionPrimitivesMissing as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc).replace('motion', 'perception'))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc
    ontology = _ontology()
    try:
        spec = module.resolve_part(part, ontology)
    except (module.UnknownPartError, FileNotFoundError) as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc
    settings = module.TrainingSettings(views=views)
    path = module.model_path(spec, out, settings)
    model = module.load_part_model(
        spec, out, settings=settings, retrain=retrain, progress=lambda msg: console.print(escape(msg))
    )
    verb = "trained" if model.meta.get("trained") else "reused"
    levels = ", ".join(f"{len(lvl)} @ {lvl.resolution * 100:.3g} cm" for lvl in model.levels)
    console.print(f"{verb} {spec.name}: {escape(str(path))} ({levels})")

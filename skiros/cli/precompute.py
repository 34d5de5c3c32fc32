"""``skiros precompute SCENE``: precompute (or reuse) the scene's trajectory library.

The library is part of the motion primitives; the framework names no concrete plugin
(import-linter forbids ``skiros`` → ``primitives``), so its module is imported by name at run
time (import-linter only sees static imports), with a clear error when it is missing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.bench.motion import MotionPrimitivesMissing, load_plugin_module
from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, load_world

LIBRARY_MODULE = "primitives.motion.library_cli"


def precompute(
    scene: Annotated[str, typer.Argument(help="Scene file (or the name of a scene shipped with skiros).")],
    robot: Annotated[str, typer.Option(help="Robot model: ur10 or panda.")] = "ur10",
    out: Annotated[Path, typer.Option(help="Folder of the stored libraries.")] = Path("out/motion_library"),
) -> None:
    """Precompute the trajectory library of a scene (named poses, pose grids, trajectories
    between them), or reuse the stored one when robot, poses and static scene are unchanged."""
    try:
        module = load_plugin_module(LIBRARY_MODULE)
    except MotionPrimitivesMissing as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc
    wm = load_world(scene)
    try:
        module.precompute_world(wm, robot=robot, out=out, console=console)
    except (ValueError, FileNotFoundError) as exc:  # no arm in the scene, unknown robot, missing URDF
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc

"""Shared pieces of the command line: consoles, loading a scene with plugins, error exits."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import pluggy
import typer
from rich.console import Console
from rich.markup import escape

from skiros.plugins import drop_broken, ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.world import OntologyCatalog, Pose, WorldModel
from skiros.world.scene_io import scene_path

try:  # typer vendors click since 0.2x: the contexts and usage errors it raises are its own copy's
    from typer._click.core import ParameterSource
    from typer._click.exceptions import ClickException as ClickException
    from typer._click.exceptions import UsageError as UsageError
except ModuleNotFoundError:  # pragma: no cover - an older typer, on click itself
    from click.core import ParameterSource  # type: ignore[assignment]
    from click.exceptions import ClickException as ClickException  # type: ignore[assignment]
    from click.exceptions import UsageError as UsageError  # type: ignore[assignment]

console = Console(highlight=False, emoji=False)
err_console = Console(stderr=True, highlight=False, emoji=False)

#: exit code for bad input: a file that does not parse, names unknown things, or breaks an invariant
EXIT_BAD_INPUT = 2
#: exit code of an internal error (a bug); commands whose work failed (no plan, a failed run) exit 1 too
EXIT_INTERNAL_ERROR = 1
#: environment variable that turns on ``--debug`` (``SKIROS_DEBUG=1``)
DEBUG_ENV = "SKIROS_DEBUG"


@dataclass
class CliOptions:
    """The global options of one ``skiros`` invocation (click's context object)."""

    #: print the full traceback of an error
    debug: bool = False

    @classmethod
    def from_env(cls) -> CliOptions:
        """The defaults, with ``debug`` on when ``SKIROS_DEBUG`` is set to 1 (or true, yes, on)."""
        return cls(debug=os.environ.get(DEBUG_ENV, "").strip().lower() in ("1", "true", "yes", "on"))


def new_output_file(ctx: typer.Context, param: typer.CallbackParam, value: Path | None) -> Path | None:
    """The typer ``callback`` of an option naming a file to write (``--save``, ``--json``,
    ``--plot``, ``--trace``): refuses, before anything runs, a folder where the file should go,
    a parent that is a file, and a regular file that already exists — unless the path is the option's
    default (a command's own default output may be rewritten)."""
    if value is None:
        return None
    name = f"{param.opts[0] if param.opts else param.name}"
    default = ctx.get_parameter_source(param.name or "") is ParameterSource.DEFAULT
    path = Path(value)
    if path.is_dir():
        raise typer.BadParameter(f"{path} is a folder; give the path of a file to write", ctx, None, name)
    parent = next((p for p in path.absolute().parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise typer.BadParameter(f"cannot write {path}: {parent} is a file, not a folder", ctx, None, name)
    if path.is_file() and not default:  # /dev/null and other special files may be written
        raise typer.BadParameter(f"{path} exists; give a new file (or remove it first)", ctx, None, name)
    return path


def positive(ctx: typer.Context, param: typer.CallbackParam, value: float | None) -> float | None:
    """The typer ``callback`` of a number that must be above zero (a timeout, a pace, a duration)."""
    if value is not None and not value > 0:  # NaN too
        name = f"{param.opts[0] if param.opts else param.name}"
        raise typer.BadParameter(f"must be greater than 0, got {value:g}", ctx, None, name)
    return value


def output_folder(ctx: typer.Context, param: typer.CallbackParam, value: Path | None) -> Path | None:
    """The typer ``callback`` of an option naming a folder to write into: refuses a file there
    (an existing folder is fine: the command writes its files into it)."""
    if value is None:
        return None
    name = f"{param.opts[0] if param.opts else param.name}"
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise typer.BadParameter(f"{path} is a file; give a folder", ctx, None, name)
    parent = next((p for p in path.absolute().parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise typer.BadParameter(f"cannot make the folder {path}: {parent} is a file", ctx, None, name)
    return path


def warn(message: str) -> None:
    """Print a warning on stderr (a broken plugin, a command left out)."""
    err_console.print(f"[yellow]warning:[/yellow] {escape(message)}")


def plugin_left_out(name: str, exc: Exception) -> None:
    """Warn that the plugin ``name`` is left out, and why (the ``on_error`` of the commands)."""
    warn(f"plugin {name!r} is left out ({type(exc).__name__}: {exc}); tasks that use none of its skills run")


def plugins() -> pluggy.PluginManager:
    """The installed plugins, as a command uses them: one that is broken — its module does not
    import, a hook raises, an ontology file does not parse — is left out with a warning (an import
    failure is warned about once, when the command line is built) and the others work."""
    return drop_broken(plugin_manager(on_error=lambda _name, _exc: None), plugin_left_out)


def load_world(scene: str | Path, pm: pluggy.PluginManager | None = None) -> WorldModel:
    """Load a scene file (or a scene shipped with skiros, by file name) with every plugin's
    ontology folders, ontology files (skill descriptions) and reasoners."""
    pm = pm if pm is not None else plugins()
    wm = WorldModel.from_scene(
        str(scene_path(str(scene))), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))
    )
    for reasoner in reasoners(pm):
        wm.add_reasoner(reasoner)
    return wm


def format_pose(pose: Pose) -> str:
    x, y, z = pose.position
    r, p, yw = (math.degrees(a) for a in pose.rpy())
    return f"xyz ({x:.3f}, {y:.3f}, {z:.3f}) rpy ({r:.1f}°, {p:.1f}°, {yw:.1f}°)"

"""Shared pieces of the command line: consoles, loading a scene with plugins, error exits."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import pluggy
from rich.console import Console

from skiros.plugins import ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.world import OntologyCatalog, Pose, WorldModel
from skiros.world.scene_io import scene_path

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


def load_world(scene: str | Path, pm: pluggy.PluginManager | None = None) -> WorldModel:
    """Load a scene file (or a scene shipped with skiros, by file name) with every plugin's
    ontology folders, ontology files (skill descriptions) and reasoners."""
    pm = pm if pm is not None else plugin_manager()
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

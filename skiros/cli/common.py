"""Shared pieces of the command line: consoles, loading a scene with plugins, error exits."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rich.console import Console

from skiros.plugins import ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.world import OntologyCatalog, Pose, WorldModel
from skiros.world.scene_io import scene_path

console = Console(highlight=False, emoji=False)
err_console = Console(stderr=True, highlight=False, emoji=False)

#: exit code for bad input: a file that does not parse, names unknown things, or breaks an invariant
EXIT_BAD_INPUT = 2


def load_world(scene: str | Path, pm: Any = None) -> WorldModel:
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

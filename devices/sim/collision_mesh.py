"""Collision shapes of meshes: a concave mesh collides as its convex parts, not as one hull.

PyBullet collides a dynamic body's mesh as the convex hull of its vertices: an L-shaped bracket
or a part with a pulley becomes a solid block, fingers close on air beside it and it jams in a
compartment it would fit. :func:`collision_file` runs PyBullet's built-in V-HACD (approximate
convex decomposition) on a mesh once and caches the result, keyed by the mesh's content and the
decomposition's settings: a mesh V-HACD splits into several convex parts collides as those parts
(PyBullet loads every object of the decomposed OBJ as one convex shape of a compound), a mesh it
leaves in one piece keeps its own file (its hull is already the right shape). The first
simulation of a new mesh pays the decomposition (about half a second for the shipped parts); the
next ones read the cache.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import pybullet as p

from devices.sim.quiet import quiet_output

#: V-HACD's settings (PyBullet's defaults, written out: they are part of the cache key)
VHACD_SETTINGS = {"resolution": 100_000, "concavity": 0.0025, "maxNumVerticesPerCH": 64, "depth": 20}
#: where decompositions are kept (beside the simulator's built robot models)
DEFAULT_CACHE = Path(tempfile.gettempdir()) / "skiros_sim_models" / "vhacd"


def collision_file(mesh: Path, cache_dir: Path | None = None) -> Path:
    """The file to build ``mesh``'s collision shape from: its convex decomposition when V-HACD
    splits it (the mesh is concave), else the mesh itself. Computed once per mesh content."""
    folder = cache_dir or DEFAULT_CACHE
    key = hashlib.sha256(mesh.read_bytes() + repr(sorted(VHACD_SETTINGS.items())).encode()).hexdigest()[:24]
    decomposed, convex = folder / f"{mesh.stem}-{key}.obj", folder / f"{mesh.stem}-{key}.convex"
    if convex.exists():
        return mesh
    if not decomposed.exists():
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder) as scratch:
            out = Path(scratch) / "out.obj"
            with quiet_output():  # V-HACD prints its progress from C
                p.vhacd(str(mesh), str(out), str(Path(scratch) / "vhacd.log"), **VHACD_SETTINGS)
            if not out.exists():  # a mesh V-HACD cannot read: collide as its hull, as PyBullet would
                return mesh
            if parts(out) <= 1:
                convex.touch()
                return mesh
            os.replace(out, decomposed)  # atomic: a parallel run sees the whole file or none
    return decomposed


def parts(obj: Path) -> int:
    """The number of objects (``o`` lines) of an OBJ file: a decomposition's convex parts."""
    with obj.open(encoding="utf-8", errors="replace") as lines:
        return sum(1 for line in lines if line.startswith("o "))

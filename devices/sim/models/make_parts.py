"""Generate the kitting part meshes (``parts/*.obj``) from merged open3d primitives.

Run ``python devices/sim/models/make_parts.py`` to rewrite them; the output is deterministic
(fixed tessellation, fixed number formatting), so the files only change when this script does.

Each part is a union of open3d cylinders and boxes (overlapping solids, not a boolean union:
PyBullet renders the full mesh and collides with its convex hull, so interior faces never show).
Every triangle is written with its own face normal (flat shading in TinyRenderer). The origin is
the centre of the bounding box, z up when the part rests on its flat side:

* ``alternator.obj`` (0.14 × 0.12 × 0.12 m) — the right part: a ribbed cylindrical body along x
  with a stepped rear housing, a V-belt pulley on the +x end, two mounting ears under the body
  (flat feet it rests on, bosses at their ends), a terminal box on top (off the axis) and a plug
  connector on the −y side (they fix the roll about the body axis).
* ``alternator_b.obj`` — a very similar wrong part: the same body and terminal box, a larger
  pulley (radius 4.2 cm instead of 3.0 cm, 0.5 cm longer) and the front ear moved 2.5 cm
  towards the middle.
* ``compressor.obj`` (0.16 × 0.10 × 0.10 m) — a very different part: a box-shaped crankcase,
  a finned cylinder head on top, a suction and a discharge fitting, a clutch boss on the −x end.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import open3d as o3d

PARTS_DIR = Path(__file__).resolve().parent / "parts"
#: segments around a cylinder
RESOLUTION = 32


def cylinder(radius: float, x0: float, x1: float, axis: str = "x", at: tuple[float, float] = (0.0, 0.0)):
    """A closed cylinder of ``radius`` from ``x0`` to ``x1`` along ``axis`` ('x' or 'z'), its
    axis through ``at`` (y, z for 'x'; x, y for 'z')."""
    mesh = o3d.geometry.TriangleMesh.create_cylinder(radius=radius, height=x1 - x0, resolution=RESOLUTION, split=1)
    mid = (x0 + x1) / 2.0
    if axis == "x":
        rot = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # z → x
        mesh.rotate(rot, center=(0.0, 0.0, 0.0))
        mesh.translate((mid, at[0], at[1]))
    elif axis == "z":
        mesh.translate((at[0], at[1], mid))
    else:
        raise ValueError(f"cylinder axis must be 'x' or 'z', got {axis!r}")
    return mesh


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]):
    """An axis-aligned box between corners ``lo`` and ``hi``."""
    size = np.subtract(hi, lo)
    mesh = o3d.geometry.TriangleMesh.create_box(width=size[0], height=size[1], depth=size[2])
    mesh.translate(lo)
    return mesh


def merge(parts: list) -> o3d.geometry.TriangleMesh:
    out = o3d.geometry.TriangleMesh()
    for part in parts:
        out += part
    return out


def _ear(x: float) -> list:
    """A mounting ear under the body at ``x``: a foot plate across y and bosses at its ends."""
    return [
        box((x - 0.012, -0.06, -0.06), (x + 0.012, 0.06, -0.044)),
        box((x - 0.012, -0.03, -0.05), (x + 0.012, 0.03, -0.03)),  # web to the body
        cylinder(0.009, x - 0.012, x + 0.012, at=(0.05, -0.051)),
        cylinder(0.009, x - 0.012, x + 0.012, at=(-0.05, -0.051)),
    ]


def _alternator_body() -> list:
    shapes = [
        cylinder(0.05, -0.045, 0.045),  # stator body
        cylinder(0.044, -0.06, -0.045),  # rear housing (stepped)
        cylinder(0.03, -0.06, -0.055),  # rear bearing cap
        cylinder(0.047, 0.045, 0.052),  # front flange
        cylinder(0.009, 0.052, 0.06),  # shaft
        box((-0.05, -0.01, 0.03), (0.0, 0.045, 0.055)),  # terminal box, off the top line
        cylinder(0.005, 0.055, 0.06, axis="z", at=(-0.015, 0.03)),  # terminal stud B+
        box((-0.06, -0.06, -0.012), (-0.028, -0.032, 0.03)),  # plug connector on the −y side
    ]
    shapes += [cylinder(0.054, x - 0.003, x + 0.003) for x in (-0.033, -0.0165, 0.0, 0.0165, 0.033)]  # cooling ribs
    return shapes


def _pulley(radius: float, x0: float, length: float) -> list:
    """A V-belt pulley: two flanges of ``radius`` and a groove 6 mm shallower between them."""
    flange = length / 4.0
    return [
        cylinder(radius, x0, x0 + flange),
        cylinder(radius - 0.006, x0 + flange, x0 + length - flange),
        cylinder(radius, x0 + length - flange, x0 + length),
    ]


def alternator() -> o3d.geometry.TriangleMesh:
    return merge([*_alternator_body(), *_pulley(0.03, 0.06, 0.02), *_ear(-0.03), *_ear(0.03)])


def alternator_b() -> o3d.geometry.TriangleMesh:
    return merge([*_alternator_body(), *_pulley(0.042, 0.06, 0.025), *_ear(-0.03), *_ear(0.005)])


def compressor() -> o3d.geometry.TriangleMesh:
    shapes = [
        box((-0.06, -0.05, -0.05), (0.06, 0.05, 0.02)),  # crankcase
        box((-0.045, -0.035, 0.02), (0.015, 0.035, 0.03)),  # head gasket plate
        cylinder(0.028, 0.03, 0.05, axis="z", at=(-0.015, 0.0)),  # cylinder head
        cylinder(0.008, 0.02, 0.05, axis="z", at=(0.04, 0.03)),  # suction fitting
        cylinder(0.012, 0.06, 0.08, at=(-0.02, -0.01)),  # discharge fitting
        cylinder(0.007, 0.06, 0.075, at=(0.025, -0.03)),  # service port
        cylinder(0.022, -0.08, -0.06, at=(0.0, -0.015)),  # clutch boss
    ]
    shapes += [cylinder(0.031, z - 0.0015, z + 0.0015, axis="z", at=(-0.015, 0.0)) for z in (0.036, 0.043)]  # fins
    return merge(shapes)


PARTS = {"alternator": alternator, "alternator_b": alternator_b, "compressor": compressor}


def centred(mesh: o3d.geometry.TriangleMesh) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (moved so the bounding-box centre is the origin) and triangles of ``mesh``."""
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2.0
    return vertices - centre, np.asarray(mesh.triangles, dtype=np.int64)


def obj_text(name: str, vertices: np.ndarray, triangles: np.ndarray) -> str:
    """Wavefront OBJ with one normal per face (``f v//n``)."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    normals = np.cross(b - a, c - a)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    size = vertices.max(axis=0) - vertices.min(axis=0)
    lines = [
        f"# {name}: generated by devices/sim/models/make_parts.py (do not edit by hand)",
        f"# bounding box {size[0]:.3f} x {size[1]:.3f} x {size[2]:.3f} m, origin at its centre, z up when resting",
    ]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices + 0.0]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals + 0.0]
    lines += [f"f {i + 1}//{k + 1} {j + 1}//{k + 1} {m + 1}//{k + 1}" for k, (i, j, m) in enumerate(triangles)]
    return "\n".join(lines) + "\n"


def write_parts(folder: Path = PARTS_DIR) -> dict[str, Path]:
    """Write every part's OBJ into ``folder``; returns name → path."""
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, make in PARTS.items():
        path = folder / f"{name}.obj"
        path.write_text(obj_text(name, *centred(make())))
        out[name] = path
    return out


if __name__ == "__main__":
    for name, path in write_parts(Path(sys.argv[1]) if len(sys.argv) > 1 else PARTS_DIR).items():
        print(f"{name}: {path}")

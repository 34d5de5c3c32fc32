"""Concave meshes collide as their convex parts (V-HACD, computed once and cached); a convex one
keeps its hull. A ball dropped into a cup stays inside it, where the cup's hull would hold it on
top of an invisible lid."""

from __future__ import annotations

from pathlib import Path

import pybullet as p
import pytest

from devices.sim.collision_mesh import collision_file, parts
from devices.sim.world import SimWorld
from skiros.world import WorldModel


def write_obj(path: Path, quads: list[tuple[tuple[float, float, float], ...]]) -> Path:
    """An OBJ of quads (each as two triangles), vertices written per face."""
    lines, n = [], 0
    for quad in quads:
        for v in quad:
            lines.append("v {:.4f} {:.4f} {:.4f}".format(*v))
        lines.append(f"f {n + 1} {n + 2} {n + 3}")
        lines.append(f"f {n + 1} {n + 3} {n + 4}")
        n += 4
    path.write_text("\n".join(lines) + "\n")
    return path


def box_quads(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> list[tuple]:
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return [
        ((x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0)),
        ((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)),
        ((x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)),
        ((x0, y1, z0), (x0, y1, z1), (x1, y1, z1), (x1, y1, z0)),
        ((x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)),
        ((x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1)),
    ]


def cup(path: Path, outer: float = 0.1, inner: float = 0.08, height: float = 0.1, floor: float = 0.02) -> Path:
    """A square cup: a floor and four walls, open at the top (one closed surface)."""
    a, b, h, f = outer, inner, height, floor
    ring = [(-a, -a), (a, -a), (a, a), (-a, a)]
    hole = [(-b, -b), (b, -b), (b, b), (-b, b)]
    quads = [((-a, -a, 0), (-a, a, 0), (a, a, 0), (a, -a, 0)), ((-b, -b, f), (b, -b, f), (b, b, f), (-b, b, f))]
    for i in range(4):
        (x0, y0), (x1, y1) = ring[i], ring[(i + 1) % 4]
        (u0, v0), (u1, v1) = hole[i], hole[(i + 1) % 4]
        quads.append(((x0, y0, 0), (x1, y1, 0), (x1, y1, h), (x0, y0, h)))  # outer wall
        quads.append(((u0, v0, f), (u0, v0, h), (u1, v1, h), (u1, v1, f)))  # inner wall
        quads.append(((x0, y0, h), (x1, y1, h), (u1, v1, h), (u0, v0, h)))  # rim
    return write_obj(path, quads)


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One decomposition cache for the module: the cup is decomposed once."""
    return tmp_path_factory.mktemp("vhacd")


@pytest.fixture(scope="module")
def cup_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return cup(tmp_path_factory.mktemp("meshes") / "cup.obj")


def test_a_concave_mesh_is_decomposed_once_and_a_convex_one_is_kept(
    tmp_path: Path, cache: Path, cup_file: Path
) -> None:
    decomposed = collision_file(cup_file, cache)
    assert decomposed != cup_file and decomposed.parent == cache and parts(decomposed) >= 3
    stamp = decomposed.stat().st_mtime_ns
    assert collision_file(cup_file, cache) == decomposed and decomposed.stat().st_mtime_ns == stamp  # cached
    block = write_obj(tmp_path / "block.obj", box_quads((-0.1, -0.1, 0.0), (0.1, 0.1, 0.1)))
    assert collision_file(block, cache) == block  # one convex part: the mesh itself
    assert len(list(cache.glob("block-*.convex"))) == 1  # and that is remembered too
    block.write_text(block.read_text() + "# changed\n")  # new content: decided afresh
    assert collision_file(block, cache) == block and len(list(cache.glob("block-*.convex"))) == 2


@pytest.fixture
def world() -> SimWorld:
    return SimWorld(WorldModel(), auto_sync=False)


def test_a_ball_dropped_into_a_cup_lands_inside_it(
    world: SimWorld, cache: Path, cup_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("devices.sim.collision_mesh.DEFAULT_CACHE", cache)  # the decomposition made above
    bc = world.bc
    cup_body = bc.createMultiBody(0.0, world.mesh_collision_shape(cup_file))
    ball = bc.createMultiBody(0.05, bc.createCollisionShape(p.GEOM_SPHERE, radius=0.015), -1, (0.0, 0.0, 0.2))
    for _ in range(480):  # 2 s
        bc.stepSimulation()
    (_, _, z), _ = bc.getBasePositionAndOrientation(ball)
    assert cup_body >= 0 and z < 0.05  # on the cup's floor (0.02 + 0.015), not on its hull's top (0.115)

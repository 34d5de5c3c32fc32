"""A small test cell built in code: a robot on a mobile base, a UR10-class arm, a table."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from devices.sim import SimRobot, build_sim
from skiros.world import Ontology, WorldModel
from skiros.world.pose import Pose
from tests.conftest import REPO

#: where the UR10's tool centre point is at its home configuration with the arm at ARM_POSE
ARM_POSE = Pose((0.0, 0.0, 0.6))
UR10_HOME_TCP = (0.688, 0.1639, 1.1371)


def cell(table_top: float | None = None, table_xy: tuple[float, float] = (0.688, 0.1639)) -> WorldModel:
    """A robot (mobile base, arm with ``ur10.urdf``, gripper) and optionally a table whose top
    is at ``table_top``."""
    wm = WorldModel(Ontology.load([REPO / "ontology" / "kitting.owl"]))
    with wm.transaction() as tx:
        r = tx.add_element("skiros:Robot", id=":robot", label="robot")
        size = {"skiros:sizeX": 0.6, "skiros:sizeY": 0.5, "skiros:sizeZ": 0.3}
        tx.add_element(
            "skiros:MobileBase", id=":base", parent=r, relation="skiros:hasA", pose=Pose((0, 0, 0.15)), properties=size
        )
        a = tx.add_element(
            "skiros:Arm",
            id=":arm",
            parent=r,
            relation="skiros:hasA",
            pose=ARM_POSE,
            properties={"skiros:modelUri": "ur10.urdf"},
        )
        tx.add_element("skiros:Gripper", id=":gripper", parent=a, relation="skiros:hasA")
        if table_top is not None:
            tx.add_element(
                "skiros:Table",
                id=":table",
                pose=Pose((table_xy[0], table_xy[1], table_top / 2)),
                properties={"skiros:sizeX": 0.4, "skiros:sizeY": 0.4, "skiros:sizeZ": table_top},
            )
    return wm


def add_box(
    wm: WorldModel,
    name: str,
    position: tuple[float, float, float],
    size: float,
    *,
    mass: float = 1.0,
    cls: str = "skiros:Part",
) -> str:
    props: dict[str, float] = {"skiros:sizeX": size, "skiros:sizeY": size, "skiros:sizeZ": size}
    if cls == "skiros:Part":
        props["skiros:mass"] = mass
    with wm.transaction() as tx:
        return tx.add_element(cls, id=f":{name}", pose=Pose(position), properties=props)


@pytest.fixture
def sim_cell() -> Iterator[SimRobot]:
    """The cell with a UR10, built in simulation."""
    sim = build_sim(cell())
    yield sim
    sim.close()

"""The predefined grasps of the kitting parts against the parts' meshes and the gripper's model."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from devices.sim.robot import build_urdf, robot_spec
from primitives.motion.kinematics import model_from_path
from primitives.perception.part_models import default_ontology, known_parts
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from skiros.world.transaction import pose_from_statements

#: the palm must stay this far (m) from the part it grasps
PALM_CLEARANCE = 0.005


def _box_in_tcp(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The box (corners, TCP frame) of the UR10 gripper's collision geometry ``name``."""
    import pinocchio as pin

    robot = model_from_path(str(build_urdf(robot_spec("ur10"), None)))
    full = robot.full_model or robot.model
    geom = pin.buildGeomFromUrdf(full, str(robot.urdf_path), pin.COLLISION, package_dirs=list(robot.package_dirs))
    data, gdata = full.createData(), pin.GeometryData(geom)
    pin.framesForwardKinematics(full, data, pin.neutral(full))
    pin.updateGeometryPlacements(full, data, geom, gdata)
    tcp = data.oMf[full.getFrameId("tcp")]
    g = geom.geometryObjects[geom.getGeometryId(name)]
    half = np.asarray(g.geometry.halfSide)
    placement = tcp.inverse() * gdata.oMg[geom.getGeometryId(name)]
    corners = np.array(
        [placement.rotation @ (half * s) + placement.translation for s in itertools.product((-1, 1), repeat=3)]
    )
    return corners.min(axis=0), corners.max(axis=0)


def _grasps() -> list[tuple[str, str, Path, Pose]]:
    onto = default_ontology()
    out = []
    for name, spec in known_parts(onto).items():
        for pred, obj, is_iri in onto.individual_statements(spec.template):
            if (
                is_iri
                and pred == ns.HAS_A
                and any(onto.is_subclass(c, ns.SKIROS + "Grasp") for c in onto.individual_types.get(obj, ()))
            ):
                out.append(
                    (name, obj.rsplit("#", 1)[-1], spec.mesh, pose_from_statements(onto.individual_statements(obj)))
                )
    return out


GRASPS = _grasps()


@pytest.mark.parametrize(("part", "grasp", "mesh", "pose"), GRASPS, ids=[g[1] for g in GRASPS])
def test_every_grasp_keeps_the_palm_off_the_part(part: str, grasp: str, mesh: Path, pose: Pose) -> None:
    # a palm resting on the part pins it to the pallet: the coupled fingers cannot centre it,
    # and the gripper senses one pad only (the alternator's top grasp on its terminal stud)
    lo, hi = _box_in_tcp("gripper_base_0")
    vertices = np.array(
        [[float(v) for v in line.split()[1:4]] for line in mesh.read_text().splitlines() if line.startswith("v ")]
    )
    for turn in (0.0, math.pi):  # a parallel gripper grasps turned about its approach axis alike
        tcp = np.asarray((pose * Pose.from_xyz_rpy(0.0, 0.0, 0.0, yaw=turn)).as_matrix())
        local = (vertices - tcp[:3, 3]) @ tcp[:3, :3]  # the part's vertices in the TCP frame (z: approach)
        under = local[np.all((local[:, :2] >= lo[:2]) & (local[:, :2] <= hi[:2]), axis=1)]
        clearance = float(under[:, 2].min() - hi[2]) if len(under) else math.inf
        assert clearance >= PALM_CLEARANCE, f"{part} {grasp}: the palm is {1000 * clearance:.1f} mm from the part"

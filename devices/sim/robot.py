"""Robot models for the simulator: which URDF, which joints, where the gripper goes.

A robot is one URDF loaded as one PyBullet multibody: the arm and its gripper together (the
UR10 of example-robot-data gets the parallel gripper of ``models/parallel_gripper.urdf`` on
its ``tool0`` flange; the Panda of pybullet_data keeps its own fingers). The URDF is written
to a cache folder with every mesh path made absolute, so that PyBullet and pinocchio (the
motion primitives read the arm's ``model_path``) load the same file without package lookups.
A URDF or mesh that is not there is an error naming the file.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pybullet_utils.bullet_client import BulletClient

MODELS_DIR = Path(__file__).resolve().parent / "models"
PARALLEL_GRIPPER_URDF = MODELS_DIR / "parallel_gripper.urdf"


class SimModelError(RuntimeError):
    """A robot or object model that cannot be built (the message names the file or element)."""


class MissingModelFileError(SimModelError, FileNotFoundError):
    """A URDF or mesh file that does not exist."""


def example_robot_data_share() -> Path:
    """The ``share`` folder of example-robot-data (the root of its ``package://`` URIs)."""
    spec = importlib.util.find_spec("pinocchio")
    if spec is not None and spec.origin:
        share = Path(spec.origin).resolve().parents[4] / "share"
        if (share / "example-robot-data").is_dir():
            return share
    raise MissingModelFileError("example-robot-data not found (pip install example-robot-data)")


def pybullet_data_dir() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath())


@dataclass(frozen=True)
class RobotSpec:
    """How to simulate one robot model.

    ``urdf`` is the arm's URDF; with ``attach_gripper`` the parallel gripper is fixed to
    ``flange_link``. ``arm_joints`` are the joints the Arm device drives (in order),
    ``finger_joints`` the two prismatic finger joints (value = that finger's distance from the
    centre), ``gripper_link`` the gripper frame (z along the approach) that wrist cameras follow,
    ``tool_frame`` the frame the motion primitives plan for.
    """

    name: str
    urdf: Path
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, str]
    finger_links: tuple[str, str]
    gripper_link: str
    tool_frame: str
    tcp_link: str
    flange_link: str = ""
    attach_gripper: bool = False
    package_dirs: tuple[Path, ...] = ()
    #: arm configuration at start (radians), None = all zeros
    home: tuple[float, ...] | None = None
    finger_friction: float = 1.5
    #: take link inertias from the URDF (else PyBullet derives them from the collision shapes:
    #: the UR10 file's upper-arm inertia is one PyBullet rejects and would zero)
    inertia_from_file: bool = True
    #: draw links with their collision meshes instead of COLLADA visuals (PyBullet parses
    #: the UR10's .dae files in 0.3 s; the STL collision meshes load in 0.01 s)
    collision_visuals: bool = False


UR10_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


def ur10_spec() -> RobotSpec:
    """The UR10 (example-robot-data) with the parallel two-finger gripper on ``tool0``."""
    share = example_robot_data_share()
    return RobotSpec(
        name="ur10",
        urdf=share / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur10_robot.urdf",
        arm_joints=UR10_JOINTS,
        finger_joints=("gripper_finger_left_joint", "gripper_finger_right_joint"),
        finger_links=("gripper_finger_left", "gripper_finger_right"),
        gripper_link="gripper_base",
        tool_frame="tool0",
        tcp_link="tcp",
        flange_link="tool0",
        attach_gripper=True,
        package_dirs=(share,),
        home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0),
        inertia_from_file=False,
        collision_visuals=True,
    )


def panda_spec() -> RobotSpec:
    """The Franka Panda of pybullet_data with its own two fingers."""
    urdf = pybullet_data_dir() / "franka_panda" / "panda.urdf"
    return RobotSpec(
        name="panda",
        urdf=urdf,
        arm_joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
        finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
        finger_links=("panda_leftfinger", "panda_rightfinger"),
        gripper_link="panda_hand",
        tool_frame="panda_hand",
        tcp_link="panda_grasptarget",
        package_dirs=(urdf.parent,),
        home=(0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
    )


ROBOTS = {"ur10": ur10_spec, "panda": panda_spec}


def robot_spec(robot: str) -> RobotSpec:
    """The spec of a shipped robot by name (``ur10``, ``panda``) or by a world model's
    ``skiros:modelUri`` (``ur10.urdf``, ``panda.urdf``); a URDF path that exists is simulated
    with the parallel gripper on its last link. Raises :class:`MissingModelFileError` otherwise."""
    key = Path(robot).name.lower().removesuffix(".urdf")
    if key in ROBOTS and not Path(robot).is_file():
        return ROBOTS[key]()
    path = Path(robot).expanduser()
    if not path.is_file():
        raise MissingModelFileError(
            f"robot model not found: {robot} (no such URDF file; shipped robots: {', '.join(ROBOTS)})"
        )
    tree = _parse(path)
    movable = [j for j in tree.getroot().iter("joint") if j.get("type") in ("revolute", "continuous", "prismatic")]
    children = {j.find("child").get("link") for j in tree.getroot().iter("joint")}  # type: ignore[union-attr]
    parents = {j.find("parent").get("link") for j in tree.getroot().iter("joint")}  # type: ignore[union-attr]
    leaves = [lk.get("name", "") for lk in tree.getroot().iter("link") if lk.get("name") in children - parents]
    if not movable or not leaves:
        raise SimModelError(f"{path}: no movable joints or no end link to attach a gripper to")
    return RobotSpec(
        name=path.stem,
        urdf=path,
        arm_joints=tuple(j.get("name", "") for j in movable),
        finger_joints=("gripper_finger_left_joint", "gripper_finger_right_joint"),
        finger_links=("gripper_finger_left", "gripper_finger_right"),
        gripper_link="gripper_base",
        tool_frame=leaves[-1],
        tcp_link="tcp",
        flange_link=leaves[-1],
        attach_gripper=True,
        package_dirs=tuple(path.parents[:4]),
    )


# -- URDF files -----------------------------------------------------------------------------
def _parse(path: Path) -> ET.ElementTree[ET.Element]:
    if not path.is_file():
        raise MissingModelFileError(f"URDF not found: {path}")
    try:
        return ET.parse(path)
    except ET.ParseError as exc:
        raise SimModelError(f"{path}: not a valid URDF ({exc})") from None


def resolve_mesh(filename: str, urdf: Path, package_dirs: tuple[Path, ...]) -> Path:
    """The absolute path of a URDF mesh reference (``package://``, relative or absolute)."""
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        candidates = [d / rest for d in (*package_dirs, urdf.parent)]
        package, _, inner = rest.partition("/")
        candidates += [d / inner for d in (*package_dirs, urdf.parent) if d.name == package]
    else:
        p = Path(filename)
        candidates = [p] if p.is_absolute() else [urdf.parent / p]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise MissingModelFileError(f"mesh not found: {filename} (referenced by {urdf}; looked in {candidates[0].parent})")


def _absolutize(tree: ET.ElementTree[ET.Element], urdf: Path, package_dirs: tuple[Path, ...]) -> None:
    for mesh in tree.getroot().iter("mesh"):
        mesh.set("filename", str(resolve_mesh(mesh.get("filename", ""), urdf, package_dirs)))


def _collision_visuals(root: ET.Element) -> None:
    for link in root.iter("link"):
        collision = link.find("collision/geometry/mesh")
        if collision is None:
            continue
        for visual in link.findall("visual/geometry/mesh"):
            if visual.get("filename", "").lower().endswith(".dae"):
                visual.set("filename", collision.get("filename", ""))


def build_urdf(spec: RobotSpec, cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """Write the robot's simulation URDF (meshes absolute, gripper attached) and return its path.

    The file name starts with the robot's name (``ur10_…``/``panda_…``) and is keyed by a hash
    of its content, so equal models share one file and writers never clash.
    """
    tree = _parse(spec.urdf)
    _absolutize(tree, spec.urdf, spec.package_dirs)
    root = tree.getroot()
    if spec.collision_visuals:
        _collision_visuals(root)
    if spec.attach_gripper:
        links = {lk.get("name") for lk in root.iter("link")}
        if spec.flange_link not in links:
            raise SimModelError(f"{spec.urdf}: no link '{spec.flange_link}' to attach the gripper to")
        gripper = _parse(PARALLEL_GRIPPER_URDF)
        for child in gripper.getroot():
            if child.tag in ("link", "joint"):
                root.append(child)
        mount = ET.SubElement(root, "joint", name="gripper_mount_joint", type="fixed")
        ET.SubElement(mount, "parent", link=spec.flange_link)
        ET.SubElement(mount, "child", link="gripper_base")
        ET.SubElement(mount, "origin", xyz="0 0 0", rpy="0 0 0")
    text = ET.tostring(root, encoding="unicode")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    folder = Path(cache_dir) if cache_dir is not None else Path(tempfile.gettempdir()) / "skiros_sim_models"
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"{spec.name}_sim_{digest}.urdf"
    if not out.is_file():
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text('<?xml version="1.0"?>\n' + text)
        tmp.replace(out)
    return out


@dataclass
class JointInfo:
    """One joint of a loaded robot: PyBullet index, limits and motor limits."""

    name: str
    index: int
    lower: float
    upper: float
    effort: float
    velocity: float


class RobotBody:
    """A robot multibody in a PyBullet client: joints and links by name."""

    def __init__(self, bc: BulletClient, spec: RobotSpec, urdf: Path, base_pose: tuple[tuple, tuple]) -> None:
        import pybullet as p

        self.bc = bc
        self.spec = spec
        self.urdf = urdf
        flags = p.URDF_USE_INERTIA_FROM_FILE if spec.inertia_from_file else 0
        try:
            self.id = bc.loadURDF(str(urdf), base_pose[0], base_pose[1], useFixedBase=True, flags=flags)
        except p.error as exc:
            raise SimModelError(f"PyBullet could not load {urdf}: {exc}") from None
        self.joints: dict[str, JointInfo] = {}
        self.links: dict[str, int] = {}
        for i in range(bc.getNumJoints(self.id)):
            info = bc.getJointInfo(self.id, i)
            name, link = info[1].decode(), info[12].decode()
            self.links[link] = i
            self.joints[name] = JointInfo(name, i, float(info[8]), float(info[9]), float(info[10]), float(info[11]))
        for name in (*spec.arm_joints, *spec.finger_joints):
            if name not in self.joints:
                raise SimModelError(f"{spec.urdf}: no joint '{name}' (joints: {', '.join(self.joints)})")
        for name in (*spec.finger_links, spec.gripper_link, spec.tcp_link):
            if name not in self.links:
                raise SimModelError(f"{spec.urdf}: no link '{name}'")
        self.arm_indices = [self.joints[n].index for n in spec.arm_joints]
        self.finger_indices = [self.joints[n].index for n in spec.finger_joints]
        self.finger_link_indices = [self.links[n] for n in spec.finger_links]
        self.gripper_link_indices = {self.links[spec.gripper_link], *self.finger_link_indices}
        for name, index in self.links.items():
            if name in (spec.gripper_link, *spec.finger_links) or name.startswith(("gripper_", "panda_hand")):
                self.gripper_link_indices.add(index)
        for idx in self.finger_link_indices:
            bc.changeDynamics(self.id, idx, lateralFriction=spec.finger_friction, frictionAnchor=True)
        home = np.zeros(len(spec.arm_joints)) if spec.home is None else np.asarray(spec.home, dtype=float)
        for idx, q in zip(self.arm_indices, home, strict=True):
            bc.resetJointState(self.id, idx, float(q))
        for idx in self.finger_indices:
            bc.resetJointState(self.id, idx, self.joint_limits(idx)[1])

    def joint_limits(self, index: int) -> tuple[float, float]:
        for j in self.joints.values():
            if j.index == index:
                return j.lower, j.upper
        raise KeyError(index)

    def link_pose(self, link: str) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """World pose of a link frame (URDF frame, not the inertial frame)."""
        state = self.bc.getLinkState(self.id, self.links[link], computeForwardKinematics=True)
        return tuple(state[4]), tuple(state[5])

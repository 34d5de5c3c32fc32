"""Arm kinematics with pinocchio: FK of a tool frame, Jacobians, and verified DLS IK.

The URDF is reduced to the joints on the chain from the root to the tool frame (a Panda's
finger joints are locked), so ``q`` always means "the arm's joints" and has the arm's
dimension. IK is damped least squares on the SE(3) error, clamped to the joint limits,
tried from several seeds (current + random, from a seeded generator), and every answer is
checked by FK before it is returned: an unreachable pose is a result with ``ok`` False,
never an exception.
"""

from __future__ import annotations

import importlib.util
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from skiros.world.pose import Pose

#: Acceptance of an IK answer, checked by FK: position error (m) and rotation error (rad).
IK_POSITION_TOLERANCE = 1e-3
IK_ROTATION_TOLERANCE = math.radians(0.5)


class ModelError(FileNotFoundError):
    """A URDF, mesh or frame that is not there (the message names it)."""


@dataclass(frozen=True)
class IKResult:
    """The outcome of an IK query; ``q`` is the best configuration found even when not ``ok``."""

    ok: bool
    q: np.ndarray
    position_error: float
    rotation_error: float
    iterations: int
    message: str = ""
    seeds_tried: int = 0
    time: float = 0.0


def pose_to_se3(pose: Pose) -> pin.SE3:
    """A skiros pose as a pinocchio SE3 (quaternion order x, y, z, w on both sides)."""
    x, y, z, w = pose.orientation
    return pin.SE3(pin.Quaternion(w, x, y, z).normalized().matrix(), np.asarray(pose.position, dtype=float))


def se3_to_pose(m: pin.SE3) -> Pose:
    """A pinocchio SE3 as a skiros pose."""
    q = pin.Quaternion(m.rotation)
    t = m.translation
    return Pose((float(t[0]), float(t[1]), float(t[2])), (float(q.x), float(q.y), float(q.z), float(q.w))).normalized()


@dataclass(repr=False)
class RobotModel:
    """One arm's kinematic (and, for :mod:`.collision`, geometric) model, reduced to its chain.

    Build with :meth:`from_urdf`; ``package_dirs`` resolve ``package://`` mesh paths.
    """

    urdf_path: Path
    tool_frame: str
    model: pin.Model
    package_dirs: tuple[str, ...] = ()
    locked_joints: tuple[str, ...] = ()
    q_reference: np.ndarray = field(default_factory=lambda: np.zeros(0))
    full_model: pin.Model | None = None

    def __post_init__(self) -> None:
        self.data = self.model.createData()
        if not self.model.existFrame(self.tool_frame):
            frames = ", ".join(f.name for f in self.model.frames)
            raise ModelError(f"{self.urdf_path}: no frame '{self.tool_frame}' (frames: {frames})")
        self.tool_id = self.model.getFrameId(self.tool_frame)

    def __repr__(self) -> str:
        return f"RobotModel({self.urdf_path.name!r}, tool={self.tool_frame!r}, dof={self.dof})"

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def from_urdf(
        cls,
        urdf_path: str | Path,
        tool_frame: str,
        *,
        package_dirs: tuple[str, ...] | list[str] = (),
        locked_positions: dict[str, float] | None = None,
    ) -> RobotModel:
        """Load ``urdf_path`` and keep only the joints between the root and ``tool_frame``.

        Other joints are locked at ``locked_positions`` (default: their neutral value).
        Raises :class:`ModelError` naming the file or frame that is missing.
        """
        path = Path(urdf_path)
        if not path.is_file():
            raise ModelError(f"URDF not found: {path}")
        full = pin.buildModelFromUrdf(str(path))
        if not full.existFrame(tool_frame):
            frames = ", ".join(f.name for f in full.frames)
            raise ModelError(f"{path}: no frame '{tool_frame}' (frames: {frames})")
        chain: set[int] = set()
        joint = full.frames[full.getFrameId(tool_frame)].parentJoint
        while joint > 0:
            chain.add(joint)
            joint = full.parents[joint]
        q_ref = pin.neutral(full)
        for name, value in (locked_positions or {}).items():
            if full.existJointName(name):
                q_ref[full.joints[full.getJointId(name)].idx_q] = value
        lock = [j for j in range(1, full.njoints) if j not in chain]
        model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        return cls(
            urdf_path=path,
            tool_frame=tool_frame,
            model=model,
            package_dirs=tuple(str(p) for p in package_dirs),
            locked_joints=tuple(full.names[j] for j in lock),
            q_reference=q_ref,
            full_model=full,
        )

    # -- description ----------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return int(self.model.nq)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.model.names[1:])

    @property
    def lower(self) -> np.ndarray:
        return np.asarray(self.model.lowerPositionLimit, dtype=float).copy()

    @property
    def upper(self) -> np.ndarray:
        return np.asarray(self.model.upperPositionLimit, dtype=float).copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint speed limits (rad/s) from the URDF."""
        return np.asarray(self.model.velocityLimit, dtype=float).copy()

    def neutral(self) -> np.ndarray:
        """A configuration inside the limits: zero clamped to them."""
        return np.clip(np.zeros(self.dof), self.lower, self.upper)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform sample within the joint limits."""
        return rng.uniform(self.lower, self.upper)

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tolerance) and np.all(q <= self.upper + tolerance))

    # -- kinematics -----------------------------------------------------------------------
    def _placement(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.tool_id]

    def fk(self, q: np.ndarray) -> Pose:
        """The tool frame's pose in the robot's root (base) frame."""
        return se3_to_pose(self._placement(q))

    def fk_matrix(self, q: np.ndarray) -> np.ndarray:
        """The tool frame's 4×4 pose in the base frame."""
        return self._placement(q).homogeneous.copy()

    def jacobian(self, q: np.ndarray, *, local: bool = False) -> np.ndarray:
        """The tool frame's 6×dof Jacobian (linear; angular), in the base-aligned frame at the
        tool origin, or in the tool frame when ``local``."""
        ref = pin.LOCAL if local else pin.LOCAL_WORLD_ALIGNED
        q = np.asarray(q, dtype=float)
        return pin.computeFrameJacobian(self.model, self.data, q, self.tool_id, ref).copy()

    def pose_error(self, q: np.ndarray, target: Pose) -> tuple[float, float]:
        """Position (m) and rotation (rad) error of FK(q) to ``target``."""
        return self.fk(q).distance_to(target.normalized())

    def ik(
        self,
        target: Pose,
        q_seed: np.ndarray | None = None,
        *,
        seeds: int = 8,
        rng: np.random.Generator | None = None,
        max_iterations: int = 150,
        damping: float = 1e-3,
        step: float = 1.0,
        position_tolerance: float = IK_POSITION_TOLERANCE,
        rotation_tolerance: float = IK_ROTATION_TOLERANCE,
    ) -> IKResult:
        """Joint positions putting the tool at ``target`` (base frame), by damped least squares.

        Tries ``q_seed`` (default: neutral) and then ``seeds - 1`` random configurations;
        the first one whose FK is within tolerance wins. Never raises for an unreachable
        target: the result says ``ok`` False and how close the best attempt came.
        """
        start = time.perf_counter()
        rng = rng if rng is not None else np.random.default_rng(0)
        try:
            goal = pose_to_se3(target.validated())
        except ValueError as exc:
            return IKResult(False, self.neutral(), math.inf, math.inf, 0, f"invalid target pose: {exc}")
        lo, hi = self.lower, self.upper
        first = self.neutral() if q_seed is None else np.clip(np.asarray(q_seed, dtype=float), lo, hi)
        best: tuple[float, np.ndarray, float, float] | None = None
        total = 0
        tried = 0
        for k in range(max(1, seeds)):
            q = first.copy() if k == 0 else self.random_configuration(rng)
            tried += 1
            q, iterations = self._dls(q, goal, lo, hi, max_iterations, damping, step, position_tolerance)
            total += iterations
            pos_err, rot_err = self.pose_error(q, target)  # verification by FK, always
            if pos_err < position_tolerance and rot_err < rotation_tolerance:
                return IKResult(True, q, pos_err, rot_err, total, "solved", tried, time.perf_counter() - start)
            score = pos_err + 0.1 * rot_err
            if best is None or score < best[0]:
                best = (score, q, pos_err, rot_err)
        assert best is not None
        _, q, pos_err, rot_err = best
        message = (
            f"no IK solution for tool frame '{self.tool_frame}' at position {tuple(round(v, 4) for v in target.position)}: "
            f"best of {tried} seeds is {pos_err * 1000:.1f} mm and {math.degrees(rot_err):.2f}° away "
            f"(tolerance {position_tolerance * 1000:.1f} mm, {math.degrees(rotation_tolerance):.2f}°) — unreachable"
        )
        return IKResult(False, q, pos_err, rot_err, total, message, tried, time.perf_counter() - start)

    def _dls(
        self,
        q: np.ndarray,
        goal: pin.SE3,
        lo: np.ndarray,
        hi: np.ndarray,
        max_iterations: int,
        damping: float,
        step: float,
        tolerance: float,
        max_joint_step: float = 0.3,
    ) -> tuple[np.ndarray, int]:
        """DLS iterations on the tool-frame SE(3) log error (pinocchio's classic CLIK loop)."""
        model, data, fid = self.model, self.data, self.tool_id
        eye = np.eye(6)
        for i in range(max_iterations):
            pin.framesForwardKinematics(model, data, q)
            current = data.oMf[fid]
            err_m = current.actInv(goal)
            err = pin.log6(err_m).vector
            if np.linalg.norm(err[:3]) < 0.1 * tolerance and np.linalg.norm(err[3:]) < 1e-4:
                return q, i
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            jac = -pin.Jlog6(err_m.inverse()) @ jac
            dq = -jac.T @ np.linalg.solve(jac @ jac.T + damping * eye, err)
            largest = float(np.max(np.abs(dq)))
            if largest > max_joint_step:  # small steps keep the solution on the seed's branch
                dq *= max_joint_step / largest
            q = np.clip(pin.integrate(model, q, step * dq), lo, hi)
        return q, max_iterations


# -- shipped robot models ------------------------------------------------------------------
def _example_robot_data_share() -> Path:
    """The ``share`` folder of example-robot-data (its package:// root)."""
    return Path(pin.__file__).resolve().parents[4] / "share"


def ur10_urdf_path() -> Path:
    """The UR10 URDF of example-robot-data."""
    return _example_robot_data_share() / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur10_robot.urdf"


def panda_urdf_path() -> Path:
    """The Franka Panda URDF of pybullet_data, found without importing pybullet."""
    spec = importlib.util.find_spec("pybullet_data")
    if spec is None or not spec.submodule_search_locations:
        raise ModelError("URDF not found: franka_panda/panda.urdf (the pybullet_data package is not installed)")
    return Path(next(iter(spec.submodule_search_locations))) / "franka_panda" / "panda.urdf"


def ur10_model(tool_frame: str = "tool0") -> RobotModel:
    """The UR10 arm (6 DoF), tool frame ``tool0``."""
    path = ur10_urdf_path()
    return RobotModel.from_urdf(path, tool_frame, package_dirs=(str(_example_robot_data_share()),))


def panda_model(tool_frame: str = "panda_hand") -> RobotModel:
    """The Panda arm (7 DoF, fingers locked open), tool frame ``panda_hand``."""
    path = panda_urdf_path()
    return RobotModel.from_urdf(
        path,
        tool_frame,
        package_dirs=(str(path.parent),),
        locked_positions={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
    )


def model_from_path(urdf_path: str | Path, tool_frame: str | None = None) -> RobotModel:
    """A model for an arm device's ``model_path``: the shipped UR10/Panda by name, else the file
    (package dirs: the URDF's folder and its parents)."""
    path = Path(urdf_path)
    name = path.name.lower()
    if not path.is_file():
        if name.startswith("ur10"):
            return ur10_model(tool_frame or "tool0")
        if name.startswith("panda"):
            return panda_model(tool_frame or "panda_hand")
        raise ModelError(f"URDF not found: {path}")
    if tool_frame is None:
        tool_frame = "panda_hand" if "panda" in name else "tool0"
    dirs = tuple(str(p) for p in path.parents[:6])
    return RobotModel.from_urdf(path, tool_frame, package_dirs=dirs)

"""Motion primitives: pinocchio kinematics, coal collision checks, OMPL planning, toppra/ruckig timing.

The front door: load a model (:func:`ur10_model`, :func:`panda_model`, :meth:`RobotModel.from_urdf`),
check collisions against the world model's boxes (:class:`CollisionChecker`,
:func:`obstacles_from_world`), plan (:class:`JointPlanner`), time the path
(:func:`time_parametrize`, :func:`point_to_point`; through blended corners without stopping,
:class:`~primitives.motion.blending.Blender`), move on a line (:func:`cartesian_path`);
skills use the :class:`~skiros.primitive.manager.Primitive` classes of :mod:`.primitives`.
"""

from primitives.motion.cartesian import CartesianFailure, CartesianResult, cartesian_path, line_deviation
from primitives.motion.collision import (
    DENSE_STEP,
    CollisionChecker,
    Contact,
    Obstacle,
    PathCheck,
    densify,
    obstacles_from_world,
)
from primitives.motion.kinematics import (
    IKResult,
    ModelError,
    RobotModel,
    model_from_path,
    panda_model,
    panda_urdf_path,
    ur10_model,
    ur10_urdf_path,
)
from primitives.motion.planner import JointPlanner, PlanFailure, PlanResult, seed_ompl
from primitives.motion.primitives import (
    MOTION_PRIMITIVES,
    CartesianMove,
    MotionPlan,
    MotionPrimitive,
    PlanJointMotion,
    PlanToPose,
)
from primitives.motion.timing import (
    Limits,
    TimingError,
    limit_violation,
    point_to_point,
    smooth_parametrize,
    time_parametrize,
)

__all__ = [
    "DENSE_STEP",
    "MOTION_PRIMITIVES",
    "CartesianFailure",
    "CartesianMove",
    "CartesianResult",
    "CollisionChecker",
    "Contact",
    "IKResult",
    "JointPlanner",
    "Limits",
    "ModelError",
    "MotionPlan",
    "MotionPrimitive",
    "Obstacle",
    "PathCheck",
    "PlanFailure",
    "PlanJointMotion",
    "PlanResult",
    "PlanToPose",
    "RobotModel",
    "TimingError",
    "cartesian_path",
    "densify",
    "limit_violation",
    "line_deviation",
    "model_from_path",
    "obstacles_from_world",
    "panda_model",
    "panda_urdf_path",
    "point_to_point",
    "seed_ompl",
    "smooth_parametrize",
    "time_parametrize",
    "ur10_model",
    "ur10_urdf_path",
]

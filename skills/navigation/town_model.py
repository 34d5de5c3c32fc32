"""The navigation skills' view of the world model: detections, walls, predictions, the command.

Reading gives :class:`Candidate` objects for the grounding (each with its label distribution and
footprint); writing keeps one transaction per update. Names of classes and properties are those
of ``ontology/navigation.owl``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from skills.navigation.semantics import Footprint
from skiros.world import WorldModel
from skiros.world import namespaces as ns

NAV = "http://skiros.dev/ontology/navigation.owl#"
DETECTION, WALL = NAV + "ObjectDetection", NAV + "WallDetection"
TOWN_OBJECT, BUILDING = NAV + "TownObject", NAV + "Building"
COMMAND, GOAL_REGION, PATH_PLAN = NAV + "Command", NAV + "GoalRegion", NAV + "PathPlan"
CLASS_OF = {
    "building": BUILDING,
    "car": NAV + "Car",
    "traffic_barrel": NAV + "TrafficBarrel",
    "fire_hydrant": NAV + "FireHydrant",
    "gas_pump": NAV + "GasPump",
}
#: footprint sides (m) of the object classes, for grounding on detections
SIZES = {"car": 4.3, "traffic_barrel": 0.6, "fire_hydrant": 0.35, "gas_pump": 0.9, "wall": 1.0}
P = {
    name: NAV + name
    for name in (
        "labelDistribution",
        "labelCounts",
        "detections",
        "outline",
        "origin",
        "template",
        "fitError",
        "predictionOutcome",
        "text",
        "structure",
        "grounding",
        "commandState",
        "commandReached",
        "constraintPassed",
        "startPose",
        "radius",
        "points",
        "cost",
        "replans",
        "forCommand",
        "goalObject",
        "constraintLandmark",
    )
}
HYPOTHESIS_ABOUT = ns.SKIROS + "hypothesisAbout"
MEASUREMENT_OF = ns.SKIROS + "measurementOf"


def labels_text(dist: dict[str, float]) -> str:
    return " ".join(f"{k} {round(float(v), 4):g}" for k, v in sorted(dist.items(), key=lambda kv: -kv[1]))


def parse_labels(text: object) -> dict[str, float]:
    items = str(text or "").split()
    return {items[i]: float(items[i + 1]) for i in range(0, len(items) - 1, 2)}


def points_text(points: np.ndarray) -> str:
    return " ".join(f"{v:.3f}" for v in np.asarray(points, dtype=float).ravel())


def parse_points(text: object) -> np.ndarray:
    values = [float(v) for v in str(text or "").split()]
    return np.array(values, dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class Candidate:
    """An object the command's symbols can be grounded to."""

    id: str
    labels: dict[str, float]
    footprint: Footprint
    kind: str  # detection, building, prediction, robot
    predicted: bool = False
    #: why a believed object exists: "building template", "command", "oracle" (detections: "")
    origin: str = ""

    @property
    def centre(self) -> np.ndarray:
        return self.footprint.centre

    def p(self, label: str) -> float:
        return float(self.labels.get(label, 0.0))


def scene_of(wm: WorldModel, robot: str) -> str:
    return str(wm.parent_of(robot) or wm.root)


def xy(wm: WorldModel, element: str) -> tuple[float, float]:
    p = wm.pose_of(element).position
    return float(p[0]), float(p[1])


def hypothesis_of(wm: WorldModel, element: str) -> str | None:
    hs = wm.related_to(HYPOTHESIS_ABOUT, element)
    return hs[0] if hs else None


def state_of(wm: WorldModel, element: str) -> str | None:
    h = hypothesis_of(wm, element)
    return str(wm.property(h, ns.HYPOTHESIS_STATE)) if h is not None else None


def candidates(wm: WorldModel, robot_start: tuple[float, float, float] | None = None) -> list[Candidate]:
    """Detections not anchored to a prediction, buildings and command predictions (open or
    confirmed), and the robot at its start."""
    out: list[Candidate] = []
    for d in wm.instances_of(DETECTION):
        if wm.related(d, MEASUREMENT_OF):
            continue
        labels = parse_labels(wm.property(d, P["labelDistribution"]))
        if not labels:
            continue
        top = max(labels, key=lambda k: labels[k])
        x, y = xy(wm, d)
        out.append(Candidate(d, labels, Footprint.square(x, y, SIZES.get(top, 1.0)), "detection"))
    for o in wm.instances_of(TOWN_OBJECT):
        state = state_of(wm, o)
        if state not in ("open", "accepted"):
            continue
        labels = parse_labels(wm.property(o, P["labelDistribution"]))
        outline = parse_points(wm.property(o, P["outline"]))
        if len(outline) < 3:
            x, y = xy(wm, o)
            top = max(labels, key=lambda k: labels[k]) if labels else "car"
            outline = Footprint.square(x, y, SIZES.get(top, 1.0)).outline
        origin = str(wm.property(o, P["origin"]) or "")
        kind = "building" if wm.is_a(o, BUILDING) and origin != "command" else "prediction"
        out.append(Candidate(o, labels, Footprint(outline), kind, predicted=state == "open", origin=origin))
    if robot_start is not None:
        x, y, _ = robot_start
        out.append(Candidate("robot", {"robot": 1.0}, Footprint.square(x, y, 0.8), "robot"))
    return out


def active_command(wm: WorldModel) -> str | None:
    """The latest command not reached or failed."""
    found = [c for c in wm.instances_of(COMMAND) if wm.property(c, P["commandState"]) not in ("reached", "failed")]
    return found[-1] if found else None


def command_start(wm: WorldModel, command: str) -> tuple[float, float, float]:
    x, y, yaw = (float(v) for v in str(wm.property(command, P["startPose"])).split())
    return x, y, yaw


def grounding(wm: WorldModel, command: str) -> dict[str, object]:
    text = wm.property(command, P["grounding"])
    return json.loads(str(text)) if text else {}


def walls(wm: WorldModel) -> list[tuple[str, tuple[float, float], tuple[float, float], int]]:
    out = []
    for w in wm.instances_of(WALL):
        pts = parse_points(wm.property(w, P["outline"]))
        if len(pts) == 2:
            a = (float(pts[0, 0]), float(pts[0, 1]))
            b = (float(pts[1, 0]), float(pts[1, 1]))
            out.append((w, a, b, int(wm.property(w, P["detections"]) or 0)))
    return out


def heading_of(wm: WorldModel, element: str) -> float:
    return float(wm.pose_of(element).rpy()[2])


def distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.dist(a, b)


__all__ = [
    "BUILDING",
    "CLASS_OF",
    "COMMAND",
    "DETECTION",
    "GOAL_REGION",
    "NAV",
    "PATH_PLAN",
    "SIZES",
    "TOWN_OBJECT",
    "WALL",
    "Candidate",
    "active_command",
    "candidates",
    "command_start",
    "grounding",
    "labels_text",
    "parse_labels",
    "parse_points",
    "points_text",
    "walls",
]

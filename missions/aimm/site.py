"""The prior knowledge of the mission: four scenes and the rover, as a YAML state document.

A world of the paper's size (seed 003 §VI: ≈ 326 nodes in the state, ≈ 110 under the current
scene): the rover (a mobile base with a UR10, its end effector, a pan/tilt head, two payload
storages) and four scenes — the lander with payload-box storages, a sampling site with stones,
a tool holder with three tools, and a deployment site — each with navigation locations, landmark
markers and rocks. Poses are drawn from a seeded generator, so the same seed gives the same
world. The file interface tells it (:meth:`skiros.world.interfaces.FileInterface.load_text`).
"""

from __future__ import annotations

import math
import random
from typing import Any

from skiros.world.interfaces.file import FORMAT
from skiros.world.interfaces.generic import pose_json
from skiros.world.pose import Pose

NAMESPACE = "http://skiros.dev/worlds/arches#"
PREFIXES = {
    "skiros": "http://skiros.dev/ontology/skiros.owl#",
    "aimm": "http://skiros.dev/ontology/aimm.owl#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
}
#: the scenes (id, centre x, y in the world) the rover visits
SCENES = (
    ("lander_site", 0.0, 0.0),
    ("sampling_site", 25.0, 10.0),
    ("tool_site", -15.0, 20.0),
    ("deploy_site", 30.0, -20.0),
    ("deploy_site_b", 5.0, -30.0),
)
#: the deployment sites (points of interest mission control tells) and the pads of each
DEPLOY_SITES = {"deploy_site": (0, 1), "deploy_site_b": (2, 3)}
MARKER_FAMILY = "DICT_APRILTAG_36h11"
#: a camera's optical frame (x right, y down, z forward) on a frame whose x looks forward
OPTICAL = (-0.5, 0.5, -0.5, 0.5)


class _Builder:
    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)
        self.marker_ids = iter(range(0, 587))  # tag36h11 has 587 ids

    def node(
        self,
        id: str,
        type: str,
        pose: Pose | None = None,
        children: list[dict[str, Any]] | None = None,
        **properties: Any,
    ) -> dict[str, Any]:
        data: dict[str, Any] = {"id": f":{id}", "type": type}
        if pose is not None:
            data["pose"] = pose_json(pose)
        if properties:
            data["properties"] = {k.replace("__", ":"): v for k, v in properties.items()}
        if children:
            data["children"] = children
        return data

    def shape(
        self, id: str, size: tuple[float, float, float], pose: Pose | None = None, kind: str = "box"
    ) -> dict[str, Any]:
        return self.node(
            id,
            "skiros:Shape",
            pose or Pose(),
            skiros__shapeType=kind,
            skiros__sizeX=size[0],
            skiros__sizeY=size[1],
            skiros__sizeZ=size[2],
        )

    def marker(self, id: str, pose: Pose, size: float = 0.08) -> dict[str, Any]:
        return self.node(
            id,
            "skiros:FiducialMarker",
            pose,
            aimm__markerId=next(self.marker_ids),
            aimm__markerFamily=MARKER_FAMILY,
            aimm__markerSize=size,
        )

    def approach(self, id: str, z: float = 0.15) -> dict[str, Any]:
        return self.node(id, "skiros:ManipulatorApproach", Pose((0.0, 0.0, z), (1.0, 0.0, 0.0, 0.0)))

    def storage(
        self, id: str, pose: Pose, occupied: bool, content: list[dict[str, Any]] | None = None
    ) -> dict[str, Any]:
        return self.node(
            id, "skiros:Storage", pose, [self.approach(f"{id}_approach"), *(content or [])], skiros__occupied=occupied
        )

    def grasp(self, id: str, pose: Pose, width: float) -> dict[str, Any]:
        return self.node(
            id,
            "skiros:Grasp",
            pose,
            [self.approach(f"{id}_approach", 0.1)],
            skiros__gripperWidth=width,
            skiros__graspForce=40.0,
        )

    def payload_box(self, id: str) -> dict[str, Any]:
        """A marker-tagged box: a shape, three markers, two grasps with approaches (9 nodes)."""
        return self.node(
            id,
            "aimm:PayloadBox",
            Pose((0.0, 0.0, 0.1)),
            [
                self.shape(f"{id}_shape", (0.2, 0.2, 0.2)),
                *(
                    self.marker(f"{id}_marker_{k}", Pose.from_xyz_rpy(0.1 * c, 0.1 * s, 0.0, yaw=a, pitch=math.pi / 2))
                    for k, (c, s, a) in enumerate(((1, 0, 0.0), (0, 1, math.pi / 2), (-1, 0, math.pi)))
                ),
                self.grasp(f"{id}_grasp_top", Pose((0.0, 0.0, 0.1), (1.0, 0.0, 0.0, 0.0)), 0.08),
            ],
            skiros__mass=2.5,
            aimm__material="aluminium",
            aimm__inertiaXX=0.017,
            aimm__inertiaYY=0.017,
            aimm__inertiaZZ=0.017,
        )

    def landmark(self, id: str, x: float, y: float) -> dict[str, Any]:
        """A landmark post: a shape and two markers (4 nodes)."""
        yaw = self.rng.uniform(-math.pi, math.pi)
        return self.node(
            id,
            "aimm:Landmark",
            Pose.from_xyz_rpy(x, y, 0.0, yaw=yaw),
            [
                self.shape(f"{id}_shape", (0.1, 0.1, 1.0), Pose((0.0, 0.0, 0.5)), "cylinder"),
                self.marker(f"{id}_marker_a", Pose.from_xyz_rpy(0.05, 0.0, 0.9, pitch=math.pi / 2), 0.3),
                self.marker(f"{id}_marker_b", Pose.from_xyz_rpy(-0.05, 0.0, 0.9, pitch=-math.pi / 2), 0.3),
            ],
            skiros__mass=5.0,
        )

    def rock(self, id: str, radius: float) -> dict[str, Any]:
        """Terrain the motion planner avoids: a body with its bounding shape (2 nodes)."""
        angle, distance = self.rng.uniform(-math.pi, math.pi), self.rng.uniform(1.5, radius)
        size = self.rng.uniform(0.1, 0.5)
        return self.node(
            id,
            "aimm:Rock",
            Pose.from_xyz_rpy(
                distance * math.cos(angle),
                distance * math.sin(angle),
                size / 2,
                yaw=self.rng.uniform(-math.pi, math.pi),
            ),
            [self.shape(f"{id}_shape", (size, size * 0.8, size * 0.6), kind="mesh") | {}],
            skiros__mass=round(1000 * size**3, 3),
            aimm__material="basalt",
        )

    def scene_common(self, name: str, rocks: int) -> list[dict[str, Any]]:
        """Navigation locations (3), landmarks (3, 4 nodes each) and rocks around a scene."""
        nav = [
            self.node(
                f"{name}_nav_{k}",
                "skiros:NavigationLocation",
                Pose.from_xyz_rpy(2.0 * math.cos(a), 2.0 * math.sin(a), 0.0, yaw=a + math.pi),
            )
            for k, a in enumerate((0.0, 2.1, 4.2))
        ]
        landmarks = [
            self.landmark(f"{name}_landmark_{k}", 6.0 * math.cos(a), 6.0 * math.sin(a))
            for k, a in enumerate((0.5, 2.6, 4.7))
        ]
        return [*nav, *landmarks, *(self.rock(f"{name}_rock_{k}", 8.0) for k in range(rocks))]


def rover(b: _Builder, tool: str | None = None) -> dict[str, Any]:
    """The rover (31 nodes): base shapes, a UR10 arm, its end effector, a pan/tilt head with cameras, two storages."""
    wheels = [
        b.shape(f"rover_wheel_{k}", (0.3, 0.15, 0.3), Pose((0.4 * sx, 0.35 * sy, 0.15)), "cylinder")
        for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)))
    ]
    arm_links = [
        b.shape(f"ur10_link_{k}", (0.12, 0.12, 0.6), Pose((0.0, 0.0, 0.3 + 0.2 * k)), "mesh") for k in range(3)
    ]
    effector_children = [
        b.shape("ur10_tool_flange", (0.08, 0.08, 0.05), kind="cylinder"),
        b.node("wrist_camera", "skiros:Camera", Pose((0.05, 0.0, 0.02))),
    ]
    return b.node(
        "rover",
        "aimm:RobotBase",
        Pose.from_xyz_rpy(2.0, 0.0, 0.0, yaw=math.pi),
        [
            b.shape("rover_chassis", (1.0, 0.6, 0.3), Pose((0.0, 0.0, 0.4))),
            *wheels,
            b.node("ur10", "skiros:Arm", Pose((0.3, 0.0, 0.55)), arm_links, skiros__mass=28.9),
            b.node(
                "ur10_effector",
                "aimm:EndEffector",
                Pose((0.6, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)),
                effector_children,
                skiros__mass=0.6,
            ),
            b.node(
                "pan_tilt",
                "aimm:PanTiltUnit",
                Pose((-0.3, 0.0, 1.2)),
                [
                    b.node(f"nav_camera_{side}", "skiros:Camera", Pose((0.05, 0.06 * s, 0.0), OPTICAL))
                    for side, s in (("left", 1), ("right", -1))
                ]
                + [b.shape("pan_tilt_shape", (0.1, 0.2, 0.1))],
            ),
            *(b.storage(f"rover_storage_{k}", Pose((-0.2, 0.2 * s, 0.55)), False) for k, s in enumerate((1, -1))),
            b.node(
                "rover_tool_dock",
                "skiros:Storage",
                Pose((0.0, 0.25, 0.55)),
                [b.approach("rover_tool_dock_approach")],
                skiros__occupied=False,
            ),
        ],
        skiros__mass=100.0,
    )


def lander_scene(b: _Builder) -> list[dict[str, Any]]:
    """The lander (8 storages, 6 of them holding payload boxes), around it the common parts."""
    storages = []
    for k in range(8):
        angle = 2 * math.pi * k / 8
        box = [b.payload_box(f"payload_box_{k}")] if k < 6 else []
        storages.append(
            b.storage(
                f"lander_storage_{k}",
                Pose.from_xyz_rpy(0.6 * math.cos(angle), 0.6 * math.sin(angle), 0.8, yaw=angle),
                bool(box),
                box,
            )
        )
    lander = b.node(
        "lander",
        "aimm:Lander",
        Pose(),
        [
            b.shape("lander_body", (1.5, 1.5, 0.8), Pose((0.0, 0.0, 0.4))),
            b.shape("lander_legs", (2.4, 2.4, 0.4), Pose((0.0, 0.0, 0.2))),
            *(
                b.marker(
                    f"lander_marker_{k}",
                    Pose.from_xyz_rpy(0.75 * math.cos(a), 0.75 * math.sin(a), 0.4, yaw=a, pitch=math.pi / 2),
                    0.2,
                )
                for k, a in enumerate((0.0, math.pi / 2, math.pi, 3 * math.pi / 2))
            ),
            *storages,
        ],
        skiros__mass=400.0,
    )
    return [lander, *b.scene_common("lander_site", 4)]


def sampling_scene(b: _Builder) -> list[dict[str, Any]]:
    """Rocks, landmarks and navigation locations; the stones are not known before the rover
    looks (the object localizer tells them, :func:`~missions.aimm.site.stone_node`)."""
    return b.scene_common("sampling_site", 16)


def stone_positions(seed: int = 0, count: int = 8) -> list[tuple[float, float, float]]:
    """Where the stones really are (x, y, yaw in the sampling site's frame): the simulation's truth."""
    rng = random.Random(seed + 1000)
    result = []
    for k in range(count):
        angle = 2 * math.pi * k / count + rng.uniform(-0.3, 0.3)
        result.append((1.0 * math.cos(angle), 1.0 * math.sin(angle), rng.uniform(-math.pi, math.pi)))
    return result


def stone_node(name: str, pose: Pose) -> dict[str, Any]:
    """The object localizer's model of a detected stone (its configuration file): a body with
    a shape and a grasp with its approach, at ``pose`` in the scene."""
    b = _Builder(0)
    return b.node(
        name,
        "aimm:Stone",
        pose,
        [
            b.shape(f"{name}_shape", (0.1, 0.08, 0.06), kind="mesh"),
            b.grasp(f"{name}_grasp", Pose((0.0, 0.0, 0.03), (1.0, 0.0, 0.0, 0.0)), 0.06),
        ],
        skiros__mass=0.4,
        aimm__material="basalt",
    )


def tool_scene(b: _Builder) -> list[dict[str, Any]]:
    """A tool holder with four storages, three of them holding tools (a shovel, a hand, a spectrometer)."""
    storages = []
    for k in range(4):
        tool = []
        if k < 3:
            name = ("shovel", "hand", "libs")[k]
            tool = [
                b.node(
                    name,
                    "aimm:Tool",
                    Pose((0.0, 0.0, 0.1)),
                    [
                        b.shape(f"{name}_shape", (0.1, 0.1, 0.3)),
                        b.marker(f"{name}_marker", Pose((0.05, 0.0, 0.1)), 0.04),
                        b.grasp(f"{name}_dock", Pose((0.0, 0.0, 0.15), (1.0, 0.0, 0.0, 0.0)), 0.05),
                    ],
                    skiros__mass=(1.2, 0.9, 2.1)[k],
                )
            ]
        storages.append(b.storage(f"holder_storage_{k}", Pose((0.3 * k - 0.45, 0.0, 0.6)), bool(tool), tool))
    holder = b.node(
        "tool_holder",
        "aimm:ToolHolder",
        Pose(),
        [
            b.shape("tool_holder_shape", (1.4, 0.3, 0.6), Pose((0.0, 0.0, 0.3))),
            b.marker("tool_holder_marker_a", Pose((0.0, 0.15, 0.3)), 0.12),
            b.marker("tool_holder_marker_b", Pose((0.0, -0.15, 0.3)), 0.12),
            *storages,
        ],
        skiros__mass=30.0,
    )
    return [holder, *b.scene_common("tool_site", 18)]


def deploy_scene(b: _Builder, name: str = "deploy_site") -> list[dict[str, Any]]:
    """A point of interest where payload boxes are set out (a LOFAR array spreads its boxes over
    several, seed 003 §II): two marked pads with a storage each; at the first, a board resting
    on two boxes under an abstract common parent (seed 003 §III-B)."""
    pads = []
    for k in DEPLOY_SITES[name]:
        pads.append(
            b.node(
                f"pad_{k}",
                "aimm:PhysicalBody",
                Pose((1.2 * (k % 2) - 0.6, 1.0, 0.0)),
                [
                    b.shape(f"pad_{k}_shape", (0.5, 0.5, 0.05)),
                    b.marker(f"pad_{k}_marker", Pose((0.0, 0.2, 0.03)), 0.08),
                    b.storage(f"pad_{k}_storage", Pose((0.0, 0.0, 0.05)), False),
                ],
                skiros__mass=3.0,
            )
        )
    rocks = 4  # 8 over the two sites: the deployment area has as many nodes as when it was one site of four pads
    if name != "deploy_site":
        return [*pads, *b.scene_common(name, rocks)]
    group = b.node(
        "bridge_group",
        "aimm:DependencyGroup",
        Pose((0.0, -1.5, 0.0)),
        [
            b.node(
                f"bridge_support_{k}",
                "aimm:PhysicalBody",
                Pose((0.6 * s, 0.0, 0.15)),
                [b.shape(f"bridge_support_{k}_shape", (0.3, 0.3, 0.3))],
                skiros__mass=4.0,
            )
            for k, s in enumerate((-1, 1))
        ]
        + [
            b.node(
                "bridge_board",
                "aimm:PhysicalBody",
                Pose((0.0, 0.0, 0.32)),
                [b.shape("bridge_board_shape", (1.6, 0.3, 0.04))],
                skiros__mass=2.0,
            )
        ],
    )
    return [*pads, group, *b.scene_common(name, rocks)]


def _document(tree: dict[str, Any], parent: str | None = None) -> dict[str, Any]:
    document = {"format": FORMAT, "namespace": NAMESPACE, "prefixes": PREFIXES, "tree": tree}
    if parent is not None:
        document["parent"] = parent
    return document


def arches_prior(seed: int = 0) -> dict[str, Any]:
    """The mission's initial state as a YAML state document (:mod:`skiros.world.interfaces.file`):
    the rover at the lander, the sampling site and the tool site (the deployment sites come later
    from mission control, :func:`~missions.aimm.site.deploy_sites`; the stones from the object localizer)."""
    b = _Builder(seed)
    builders = {"lander_site": lander_scene, "sampling_site": sampling_scene, "tool_site": tool_scene}
    scenes = []
    for name, x, y in SCENES:
        if name in builders:
            children = builders[name](b)
            if name == "lander_site":
                children.insert(0, rover(b))
            scenes.append(b.node(name, "skiros:Scene", Pose.from_xyz_rpy(x, y, 0.0), children))
    world = {"id": ":world", "type": "skiros:World", "properties": {"rdfs:label": "ARCHES site"}, "children": scenes}
    return _document(world)


def deploy_sites(seed: int = 0) -> list[dict[str, Any]]:
    """The scenes mission control tells at the points of interest, one subtree document under the
    world each (:data:`~missions.aimm.site.DEPLOY_SITES`)."""
    documents = []
    for k, name in enumerate(DEPLOY_SITES):
        b = _Builder(seed + 1 + k)
        b.marker_ids = iter(range(400 + 50 * k, 587))  # ids the prior does not use
        _, x, y = next(scene for scene in SCENES if scene[0] == name)
        documents.append(
            _document(b.node(name, "skiros:Scene", Pose.from_xyz_rpy(x, y, 0.0), deploy_scene(b, name)), ":world")
        )
    return documents


def stone_document(name: str, pose: Pose, scene: str) -> dict[str, Any]:
    """The object localizer's configuration of a stone, at ``pose`` in ``scene``, as a subtree document."""
    return _document(stone_node(name, pose), scene)

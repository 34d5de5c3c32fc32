"""The ARCHES-like mission of seed 003, run with every tell and ask logged with its caller.

The rover starts at the lander. A round is the paper's three missions (seed 003 §II): *sample
collection* — two marker-tagged payload boxes from the lander's storages onto the rover, the
shovel docked at the tool site, at the sampling site the object localizer tells the stones it
sees and the sampling-point generator their sampling points, two stones put into a carried box;
*LIBS analyses* — the shovel exchanged for the spectrometer, the arm brought to every sampling
point of the stones left, the spectrometer returned; *LOFAR deployment* — the carried boxes set
out on the marked pads of one point of interest, two more fetched from the lander for another's
(mission control tells both scenes at the start). At each stop the rover looks at each landmark
and localizes from all of them at once; before each manipulation the marker detector updates the
target's pose, the motion planner asks the collision world of the scene, the arm controller the
payload. Thirteen components, each with exactly one interface (:mod:`missions.aimm.components`).

``interfaces(component, interface)`` gives each component its interface: the local ones of
:mod:`skiros.world.interfaces` over one world model by default, or clients of a world-model
server in another process. The simulated site (:mod:`devices.sim.marker_site`) is the
hardware: odometry, the marker camera, the arm's grip; its truth only scores the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from devices.sim.camera import intrinsics_from_fov
from devices.sim.marker_site import MarkerSite, site_from_world, stones_in_view
from missions.aimm import components as c
from missions.aimm.site import MARKER_FAMILY, NAMESPACE, arches_prior, deploy_sites, stone_positions
from skiros.world import Ontology, WorldModel
from skiros.world.interfaces import (
    CallLog,
    DecisionInterface,
    FileInterface,
    GenericInterface,
    PerceptionInterface,
    PhysicalInterface,
)
from skiros.world.ontology import core_ontology_dir
from skiros.world.pose import Pose

#: component -> the interface it uses (Table I, one interface each)
COMPONENTS: dict[str, str] = {
    "file_system": "file",
    "mission_control": "file",
    "object_localizer": "file",
    "marker_detector": "perception",
    "environment_map": "physical",
    "motion_planner": "physical",
    "arm_controller": "physical",
    "localization": "generic",
    "navigation": "generic",
    "pan_tilt": "generic",
    "sampling_point_generator": "generic",
    "executive": "generic",
    "decision": "decision",
}
#: component -> its class in :mod:`missions.aimm.components`
COMPONENT_CLASSES: dict[str, type] = {
    "file_system": c.FileSystem,
    "mission_control": c.MissionControl,
    "object_localizer": c.ObjectLocalizer,
    "marker_detector": c.MarkerDetector,
    "environment_map": c.EnvironmentMap,
    "motion_planner": c.MotionPlanner,
    "arm_controller": c.ArmController,
    "localization": c.Localization,
    "navigation": c.Navigation,
    "pan_tilt": c.PanTilt,
    "sampling_point_generator": c.SamplingPointGenerator,
    "executive": c.Executive,
    "decision": c.Decision,
}
LOCAL_INTERFACES = {
    "generic": GenericInterface,
    "file": FileInterface,
    "physical": PhysicalInterface,
    "perception": PerceptionInterface,
    "decision": DecisionInterface,
}
MOVABLE = ("http://skiros.dev/ontology/aimm.owl#PayloadBox", "http://skiros.dev/ontology/aimm.owl#Tool")
InterfaceFactory = Callable[[str, str], Any]
#: where marker sightings come from: the camera model's noisy poses, or OpenCV's aruco on rendered images
CAMERAS = ("model", "rendered")


def aimm_ontology() -> Ontology:
    return Ontology.load([core_ontology_dir() / "aimm.owl"])


def empty_world() -> WorldModel:
    """The world model the mission starts from: the AIMM ontology, no root yet (the prior brings it)."""
    return WorldModel(aimm_ontology(), namespace=NAMESPACE, create_root=False)


def local_interfaces(wm: WorldModel, log: CallLog) -> InterfaceFactory:
    def make(component: str, interface: str) -> Any:
        return LOCAL_INTERFACES[interface](wm, caller=component, log=log)

    return make


@dataclass
class MissionResult:
    """What a run did: its log, the final state as YAML, and how far belief is from truth."""

    log: CallLog
    prior: dict[str, Any]
    final_yaml: str
    rover_error: float
    box_errors: dict[str, float] = field(default_factory=dict)
    placed: list[tuple[str, str]] = field(default_factory=list)
    stones_sampled: int = 0
    points_analysed: int = 0


class Mission:
    """One run (see the module docstring). ``wm`` is the harness's view for the simulated
    hardware's kinematics (where the camera is mounted), never a component's."""

    def __init__(
        self,
        wm: WorldModel,
        interfaces: InterfaceFactory | None = None,
        *,
        components: Mapping[str, Any] | None = None,
        seed: int = 0,
        camera: str = "model",
    ) -> None:
        """``interfaces(component, interface)`` builds each component here on its interface; or
        ``components`` are the thirteen (proxies of components in other processes, say)."""
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, not '{camera}'")
        if (interfaces is None) == (components is None):
            raise ValueError("give the mission either interfaces or components")
        self.wm, self.seed, self.camera = wm, seed, camera
        self.intrinsics = intrinsics_from_fov(640, 480, 60.0, near=0.05, far=20.0)
        if components is None:
            assert interfaces is not None
            components = {name: COMPONENT_CLASSES[name](interfaces(name, i)) for name, i in COMPONENTS.items()}
        missing = [name for name in COMPONENTS if name not in components]
        if missing:
            raise ValueError(f"the mission needs the component(s) {', '.join(missing)}")
        self.file_system = components["file_system"]
        self.mission_control = components["mission_control"]
        self.object_localizer = components["object_localizer"]
        self.detector = components["marker_detector"]
        self.environment_map = components["environment_map"]
        self.planner = components["motion_planner"]
        self.controller = components["arm_controller"]
        self.localization = components["localization"]
        self.navigation = components["navigation"]
        self.pan_tilt = components["pan_tilt"]
        self.sampler = components["sampling_point_generator"]
        self.executive = components["executive"]
        self.decision = components["decision"]
        self.site: MarkerSite | None = None
        self.stones: dict[str, Pose] = {}
        #: the true stones the object localizer has told
        self.detected: set[str] = set()
        self.placed: list[tuple[str, str]] = []
        self.sampled = 0
        #: stone -> its sampling points, for the stones told and not collected
        self.sampling_points: dict[str, list[str]] = {}
        self.analysed = 0

    # -- hardware helpers (the harness) ----------------------------------------------------
    def _camera(self) -> Pose:
        return self.wm.pose_of(c.CAMERA, c.ROVER)

    def _sightings(self, bodies: set[str] | None = None) -> list[Any]:
        assert self.site is not None
        return self.site.sightings(self._camera(), bodies)

    def _image(self) -> Any:
        assert self.site is not None
        return self.site.render(self._camera(), self.intrinsics)

    def _sync(self) -> None:
        """A replica catches up with what its server committed (a no-op for a local world model)."""
        sync = getattr(self.wm, "sync", None)
        if sync is not None:
            sync()

    # -- the mission -------------------------------------------------------------------------
    def run(self, rounds: int = 2) -> MissionResult:
        prior = arches_prior(self.seed)
        self.file_system.load_prior(prior)
        for document in deploy_sites(self.seed):
            self.mission_control.add_scene(document)
        self._sync()
        self.site = site_from_world(self.wm, c.ROVER, movable=MOVABLE, seed=self.seed)
        scene_pose = self.wm.pose_of(":sampling_site")
        self.stones = {
            f"truth_stone_{k}": scene_pose * Pose.from_xyz_rpy(x, y, 0.05, yaw=a)
            for k, (x, y, a) in enumerate(stone_positions(self.seed))
        }
        self.arrive(":lander_site")
        for r in range(rounds):
            # 1. sample collection: boxes onto the rover, the shovel, stones into a carried box
            self.load_boxes(":lander_site", 2)
            self.go(":tool_site", ":tool_site_nav_0")
            self.dock_tool(":shovel")
            self.go(":sampling_site", f":sampling_site_nav_{r % 3}")
            self.sample_stones(":sampling_site", 2)
            # 2. LIBS analyses: the spectrometer instead of the shovel, at every sampling point of the stones left
            self.go(":tool_site", ":tool_site_nav_0")
            self.return_tool(":shovel")
            self.dock_tool(":libs")
            self.go(":sampling_site", f":sampling_site_nav_{(r + 1) % 3}")
            self.analyse_stones(":sampling_site")
            self.go(":tool_site", ":tool_site_nav_0")
            self.return_tool(":libs")
            # 3. LOFAR deployment: the carried boxes onto the pads of one site, two more from the lander onto the other's
            self.go(":deploy_site", f":deploy_site_nav_{r % 3}")
            self.unload_boxes(":deploy_site")
            self.go(":lander_site", ":lander_site_nav_0")
            self.load_boxes(":lander_site", 2)
            self.go(":deploy_site_b", f":deploy_site_b_nav_{r % 3}")
            self.unload_boxes(":deploy_site_b")
            self.go(":lander_site", ":lander_site_nav_0")
            self.file_system.dump()
        final = self.file_system.dump()
        self.site.close()
        return self.result(prior, final)

    def go(self, scene: str, location: str) -> None:
        assert self.site is not None
        self.navigation.drive(location, scene, self.site)
        self._sync()
        self.arrive(scene)

    def arrive(self, scene: str) -> None:
        """Localize from the landmarks of ``scene`` (looking at each in turn, one fit over all) and map its known objects."""
        self._sync()
        for landmark in sorted(self.wm.instances_of("aimm:Landmark", scene=scene)):
            self.pan_tilt.look_at(landmark)
            self._sync()
            if self.camera == "rendered":
                self.localization.observe_image(self._image(), self.intrinsics, MARKER_FAMILY)
            else:
                self.localization.observe(self._sightings({landmark}))
        self.localization.localize()  # from every landmark seen at this stop
        self._sync()
        self.environment_map.known_objects(scene)

    def manipulate(
        self, body: str, grasp: tuple[str, str] | None, target: str, target_approach: str | None, scene: str
    ) -> None:
        """Pick ``body`` (through ``grasp``: (grasp, approach)) and put it on ``target``."""
        assert self.site is not None
        self.decision.support_of(body)
        self.pan_tilt.look_at(body)
        self._sync()
        if self.camera == "rendered":
            self.detector.update_from_image(self._image(), self.intrinsics, MARKER_FAMILY, only={self.wm.iri(body)})
        else:
            self.detector.update(self._sightings({body}), only={self.wm.iri(body)})
        self.controller.payload()
        self.planner.prepare(scene)
        if grasp is not None:
            self.executive.move_effector(grasp[1])
            self.executive.move_effector(grasp[0])
        self.decision.picked(body)
        self._sync()
        self.site.pick(self.wm.iri(body), self.wm.pose_of(body, c.ROVER))
        self.controller.payload()
        self.planner.prepare(scene)
        if target_approach is not None:
            self.executive.move_effector(target_approach)
        self.decision.placed(body, target)
        self._sync()
        self.site.place(self.wm.iri(body), self.wm.pose_of(body, c.ROVER))
        self.executive.home()
        self.placed.append((self.wm.iri(body), self.wm.iri(target)))

    def load_boxes(self, scene: str, count: int) -> None:
        for storage in self.decision.loaded_lander_storages(scene)[:count]:
            free = self.decision.free_robot_storage()
            if free is None:
                return
            self._sync()
            box = next(ch for ch in self.wm.children_of(storage) if self.wm.is_a(ch, "aimm:PayloadBox"))
            self.manipulate(box, self.decision.grasp_of(box), free, self.decision.approach_of(free), scene)

    def unload_boxes(self, scene: str) -> None:
        for storage in self.decision.full_robot_storages():
            self._sync()
            boxes = [ch for ch in self.wm.children_of(storage) if self.wm.is_a(ch, "aimm:PayloadBox")]
            free = self.decision.free_marked_storages(scene)
            if not boxes or not free:
                return
            self.manipulate(
                boxes[0], self.decision.grasp_of(boxes[0]), free[0], self.decision.approach_of(free[0]), scene
            )

    def dock_tool(self, tool: str) -> None:
        self.manipulate(tool, self.decision.grasp_of(tool), c.EFFECTOR, None, ":tool_site")

    def return_tool(self, tool: str) -> None:
        free = [s for s in self.decision.empty_storages(":tool_site") if "holder_storage" in s]
        self.manipulate(tool, None, free[0], self.decision.approach_of(free[0]), ":tool_site")

    def sample_stones(self, scene: str, count: int) -> None:
        """Tell the stones the camera sees, their sampling points; put ``count`` of them into a carried box."""
        assert self.site is not None
        self.pan_tilt.look_at(scene)
        self._sync()
        camera = self._camera()
        seen = []  # the segmentation finds the stones not yet known (each detected once)
        for key, pose in self.stones.items():
            if key not in self.detected:
                found = stones_in_view(self.site, {key: pose}, camera)
                if found:
                    self.detected.add(key)
                    seen.extend(found)
        rover_in_scene = self.wm.pose_of(c.ROVER, scene)
        stones = self.object_localizer.tell_stones([rover_in_scene * p for p in seen], scene)
        for stone in stones:
            self.sampling_points[stone] = list(self.sampler.generate(stone))
        self._sync()
        boxes = [
            ch
            for s in self.decision.full_robot_storages()
            for ch in self.wm.children_of(s)
            if self.wm.is_a(ch, "aimm:PayloadBox")
        ]
        if not boxes:
            return
        for stone in stones[:count]:
            self.manipulate(stone, self.decision.grasp_of(stone), boxes[0], None, scene)
            self.sampling_points.pop(stone)
            self.sampled += 1

    def analyse_stones(self, scene: str) -> None:
        """Measure with the docked spectrometer at every sampling point of the stones left in
        ``scene``: per point the arm's payload, the scene's collision world, the effector there."""
        for stone, points in sorted(self.sampling_points.items()):
            self.decision.support_of(stone)
            self.pan_tilt.look_at(stone)
            for point in points:
                self.controller.payload()
                self.planner.prepare(scene)
                self.executive.move_effector(point)
                self.analysed += 1
            self.executive.home()
        self.sampling_points.clear()

    def result(self, prior: dict[str, Any], final: str) -> MissionResult:
        assert self.site is not None
        self._sync()
        believed, true = self.wm.pose_of(c.ROVER), self.site.base
        rover_error = math.dist(believed.position, true.position)
        boxes = {}
        for body in self.site.bodies:
            if self.wm.is_a(body, MOVABLE[0]) and self.wm.exists(body):
                boxes[self.wm.ns.compact(body)] = math.dist(
                    self.wm.pose_of(body).position, self.site.body_pose(body).position
                )
        log = getattr(self, "log", None)
        return MissionResult(
            log if log is not None else CallLog(),
            prior,
            final,
            rover_error,
            boxes,
            self.placed,
            self.sampled,
            self.analysed,
        )


def run_mission(
    *,
    seed: int = 0,
    rounds: int = 2,
    wm: WorldModel | None = None,
    interfaces: InterfaceFactory | None = None,
    log: CallLog | None = None,
    camera: str = "model",
) -> MissionResult:
    """Run the mission in one process (the default) or with the given interface factory."""
    wm = wm if wm is not None else empty_world()
    log = log if log is not None else CallLog()
    mission = Mission(wm, interfaces or local_interfaces(wm, log), seed=seed, camera=camera)
    mission.log = log  # type: ignore[attr-defined]
    return mission.run(rounds)


def run_served_mission(
    *, seed: int = 0, rounds: int = 2, world: str = "arches", camera: str = "model"
) -> MissionResult:
    """The mission against a world-model server (in a thread of this process, on loopback) with
    its interfaces served over Zenoh: every component holds its own client (its own Zenoh session)
    of its one interface; the log is the server's, every call with its caller."""
    from skiros.remote.in_process import served_in_process
    from skiros.remote.interface_services import CLIENTS, InterfaceClient, InterfaceServices

    wm = empty_world()
    services = InterfaceServices()
    clients: list[InterfaceClient] = []
    with served_in_process(wm, world, services=[services]) as (_server, url):

        def make(component: str, interface: str) -> Any:
            client = CLIENTS[interface](url, component)
            clients.append(client)
            return client

        try:
            mission = Mission(wm, make, seed=seed, camera=camera)
            mission.log = services.log  # type: ignore[attr-defined]
            return mission.run(rounds)
        finally:
            for client in clients:
                client.close()

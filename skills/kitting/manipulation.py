"""Kitting manipulation skills: pick a localized part, place it into the kit, return home.

Motions between the fixed poses go through the trajectory library (``library_motion``:
stored trajectory to the grid pose nearest the target plus the residual); approaches and
retreats are Cartesian lines (``cartesian_move``); the gripper through ``gripper_control``.

- :class:`PickPart` — the part type's predefined grasps (``skiros:Grasp`` individuals of its
  template: the tool centre point's pose in the part frame, ``skiros:gripperWidth``,
  ``skiros:graspForce``; each also turned 180° about the approach axis — a parallel gripper
  is symmetric) are tried in order of how far the tool would tilt from straight down; the
  first whose grasp and pre-grasp have a collision-free IK solution wins. Then: open, library
  move to the pre-grasp, approach, close, lift. The part goes into the gripper in the world
  model only when the gripper senses the grasp; the post-conditions check exactly that.
- :class:`PlacePart` — above the first compartment of the kitting order without a part (by
  the world model, and by a look into it with the fixed camera nearest it: something lying there
  unknown to the world model — a part that dropped — is recorded and the compartment skipped),
  lowered until the part is 4 cm over the floor (or, when the opened fingers would not fit
  between the compartment's walls, until their tips are 1 cm over its rim), released,
  retreated; the part is then in the compartment (aligned with its long side), where it lands.
- :class:`PutBackPart` — a held part the kit could not take goes back where it was picked (the
  pick spot :class:`PickPart` recorded on the pallet: free, the part came from there): above it,
  lowered until the part is 1 cm over the pallet, released, retreated. Picked afresh in the
  next cycle, it sits in the fingers as the pick planned — a part that shifted in the fingers
  (a carry move that stopped) is what makes a placement fail again and again.
- :class:`ReturnHome` — the library's ``home`` configuration.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from skills.common.motion import FINGER_WIDTH, GRASP_DETECTED, tcp_offset
from skills.kitting.perception import FROM_PERCEPTION, KIT, KS, MEASUREMENT, MEASUREMENT_OF, ORDER_COMPARTMENT, size_of
from skills.kitting.steps import Pause, Step, StepFailed, StepSkill
from skiros.skill import Outcome
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from skiros.world.transaction import pose_from_statements

GRASP = ns.SKIROS + "Grasp"
GRIPPER_WIDTH, GRASP_FORCE = ns.SKIROS + "gripperWidth", ns.SKIROS + "graspForce"
COMPARTMENT = KIT + "KitCompartment"
CAMERA, PART = ns.SKIROS + "RGBDCamera", ns.SKIROS + "Part"
#: distance of the pre-grasp from the grasp along the approach, of the lift and of the place descent (m)
APPROACH, LIFT, PLACE_DROP = 0.12, 0.25, 0.25
#: library moves with a part in the gripper take this many times longer (the elbow of a UR10
#: has 150 N m: at full acceleration a 2.5 kg part makes it lag beyond the tracking tolerance)
CARRY_SLOWDOWN = 1.5
#: tracking tolerance (rad) of moves with a part: the simulated UR10's elbow sags ≈ 0.05 rad
#: under a 2.5 kg part at the kit poses (the position servo's stiffness, not a collision)
CARRY_TRACKING = 0.1
#: how far the arm moves straight up, unchecked, when it has stopped in contact (m)
ESCAPE = 0.25
#: seconds the fingers settle on a part before the grasp is sensed
SETTLE = 0.3
#: grasps whose tilts from straight down differ by less than this (rad) are tried in the order
#: the template lists them (a part resting a little askew must not reorder them)
TILT_STEP = math.radians(10.0)
#: how much wider than the held part the fingers open to release it (m)
RELEASE_OPENING = 0.012
#: an opening that stopped with the fingers less than this much wider than they held the part
#: (m) did not let it go: the part is caught on the fingers
LET_GO_MARGIN = 0.004
#: the part's bottom this far above the compartment floor when released (m)
RELEASE_CLEARANCE = 0.04
#: what a compartment's walls take from its outline (m): the world model gives outlines only,
#: the lab kit's dividers are 5 mm thick
WALL_ALLOWANCE = 0.005
#: fingers that do not fit between a compartment's walls at the release opening release the
#: part with their tips this far above the rim (m)
RIM_CLEARANCE = 0.01
#: the part's bottom this far above the pallet when put back (m)
PUT_BACK_CLEARANCE = 0.01
PICK_SPOT = "pick spot"
__all__ = ["SKILLS", "PickPart", "PlacePart", "PutBackPart", "ReturnHome", "grasps_of", "pick_spot"]


def grasps_of(wm: Any, part: str) -> list[tuple[str, Pose, float, float]]:
    """(grasp IRI, TCP pose in the part frame, opening width, force) of the part's template."""
    template = wm.property(part, ns.FROM_TEMPLATE)
    if not template:
        raise StepFailed(f"{wm.ns.compact(part)} has no skiros:fromTemplate: its grasps are unknown")
    onto = wm.ontology
    out = []
    for pred, obj, is_iri in onto.individual_statements(str(template)):
        if (
            not is_iri
            or pred != ns.HAS_A
            or not any(onto.is_subclass(c, GRASP) for c in onto.individual_types.get(obj, ()))
        ):
            continue
        statements = onto.individual_statements(obj)
        values = {p: v for p, v, iri in statements if not iri}
        pose = pose_from_statements(statements).normalized()
        out.append((obj, pose, float(values.get(GRIPPER_WIDTH, 0.1)), float(values.get(GRASP_FORCE, 40.0))))
    if not out:
        raise StepFailed(f"the template {wm.ns.compact(str(template))} of {wm.ns.compact(part)} has no skiros:Grasp")
    return out


def pick_spot(wm: Any, part: str) -> str | None:
    """The measurement of where ``part`` lay when it was picked (a child of its pallet), if any."""
    return next((m for m in wm.related_to(MEASUREMENT_OF, part) if wm.label(m) == PICK_SPOT), None)


def _fixed_camera_nearest(wm: Any, arm: str, pose: Pose) -> str | None:
    """The RGB-D camera nearest ``pose`` that the arm does not carry (the wrist camera would
    look past the held part), or None."""
    fixed = [c for c in sorted(wm.instances_of(CAMERA)) if wm.iri(arm) not in wm.ancestors(c)]
    if not fixed:
        return None
    target = np.asarray(pose.position)
    return min(fixed, key=lambda c: float(np.linalg.norm(np.asarray(wm.pose_of(c).position) - target)))


def _tilt(pose: Pose) -> float:
    """Angle (rad) between a pose's z axis and straight down."""
    z = pose.as_matrix()[:3, 2]
    return float(math.acos(max(-1.0, min(1.0, -z[2]))))


class _ArmSkill(StepSkill):
    """Shared: the primitives, the TCP offset, tool targets from TCP targets."""

    #: the part the skill handles and the primitives it moves with (set by ``prepare``)
    part: str
    library: Any
    cartesian: Any
    gripper: Any

    def primitives(self) -> tuple[Any, Any, Any]:
        library, cartesian = self.prim("library_motion"), self.prim("cartesian_move")
        library.prepare(self.wm, self.params["arm"])
        return library, cartesian, self.prim("gripper_control")

    def tool_for(self, tcp_world: Pose, robot: Any) -> Pose:
        """The planning tool frame's target (arm base frame) that puts the TCP at ``tcp_world``."""
        return self.in_arm_frame(tcp_world * tcp_offset(robot).inverse())

    def holding(self) -> bool:
        """Whether the gripper holds a part (in the world model)."""
        return any(self.wm.is_a(c, ns.SKIROS + "Part") for c in self.wm.children_of(self.params["gripper"]))

    def gripper_name(self) -> str:
        return self.wm.ns.compact(self.params["gripper"]).split(":", 1)[-1]

    def sense(self, gripper: Any) -> tuple[bool, float]:
        detected, width = gripper.sensing(self.gripper_name())
        with self.wm.transaction() as tx:
            tx.set_property(self.params["gripper"], GRASP_DETECTED, detected)
            tx.set_property(self.params["gripper"], FINGER_WIDTH, round(width, 6))
        return detected, width

    def line(
        self,
        cartesian: Any,
        distance: float,
        direction: tuple[float, float, float] | None,
        ignore: list[str],
        what: str,
    ) -> Any:
        cartesian.set_scene(self.wm, self.params["arm"], ignore=ignore)
        if direction is None:
            plan = cartesian.plan(distance)
        else:
            plan = cartesian.plan(distance, direction=direction, in_tool_frame=False)
        return self.execute(cartesian, plan, what, tracking_tolerance=CARRY_TRACKING if self.holding() else 0.05)


class PickPart(_ArmSkill):
    description = KS + "PickPart"

    def prepare(self) -> list[Step]:
        wm = self.wm
        self.part = self.params["part"]
        self.library, self.cartesian, self.gripper = self.primitives()
        pallet = wm.parent_of(self.part)
        robot = self.library.robot
        part_pose = wm.pose_of(self.part)
        options = []
        for iri, grasp, width, force in grasps_of(wm, self.part):
            for turn in (0.0, math.pi):
                tcp = part_pose * grasp * Pose.from_xyz_rpy(0.0, 0.0, 0.0, yaw=turn)
                options.append((round(_tilt(tcp) / TILT_STEP), iri, tcp, width, force))
        options.sort(key=lambda o: o[0])  # stable: grasps that tilt alike stay in their listed order
        q0 = self.library.current(None)
        rng = np.random.default_rng(0)
        reasons: list[str] = []
        solved = []
        for _, iri, tcp, width, force in options:
            pre = tcp * Pose((0.0, 0.0, -APPROACH))
            ik_grasp = robot.ik(self.tool_for(tcp, robot), q0, seeds=4, rng=rng)
            ik_pre = robot.ik(self.tool_for(pre, robot), ik_grasp.q if ik_grasp.ok else q0, seeds=4, rng=rng)
            if ik_grasp.ok and ik_pre.ok:
                solved.append((iri, tcp, pre, width, force, ik_grasp.q, ik_pre.q))
            else:
                reasons.append(f"{wm.ns.compact(iri)}: out of reach")
        # the fingers close around the part and may touch what it rests on: the grasp is
        # checked without both, the pre-grasp (and every move to it) without the part only
        # (without the library's clearance: a grasp is close to its neighbours by design)
        checker = self.cartesian.checker
        self.cartesian.set_scene(wm, self.params["arm"], ignore=[self.part, *([pallet] if pallet else [])])
        free_grasp = [checker.is_valid(s[5]) for s in solved]
        why_grasp = [checker.explain(s[5]) for s in solved]
        self.cartesian.set_scene(wm, self.params["arm"], ignore=[self.part])
        for ok_grasp, why, (iri, tcp, pre, width, force, _, q_pre) in zip(free_grasp, why_grasp, solved, strict=True):
            if not ok_grasp:
                reasons.append(f"{wm.ns.compact(iri)}: the grasp is {why}")
            elif not checker.is_valid(q_pre):
                reasons.append(f"{wm.ns.compact(iri)}: the pre-grasp is {checker.explain(q_pre)}")
            elif touched := self._opened_fingers_touch(tcp, width, robot):
                reasons.append(f"{wm.ns.compact(iri)}: the opened fingers would touch {', '.join(touched)}")
            else:
                self.grasp, self.pre, self.width, self.force = iri, pre, width, force
                self.skipped = reasons
                break
        else:
            raise StepFailed("no predefined grasp is reachable and collision-free: " + "; ".join(reasons[:4]))
        return [
            Step("open the gripper", lambda: self.gripper.open(self.gripper_name(), self.width), False),
            Step("move to the pre-grasp", self.to_pregrasp),
            Step("approach", lambda: self.line(self.cartesian, APPROACH, None, [self.part], "the grasp")),
            Step("close the gripper", lambda: self.gripper.close(self.gripper_name(), self.force), False),
            Step("let the fingers settle", lambda: Pause(self.clock, SETTLE), False),
            Step("take the part", self.take, False),
            Step("lift", self.lift),
        ]

    def _opened_fingers_touch(self, tcp: Pose, width: float, robot: Any) -> list[str]:
        """What the fingers, opened to ``width``, touch on their way from the pre-grasp down to
        the grasp at ``tcp`` (world): the planning model holds them closed, so a neighbour they
        would push aside is checked here (the scene is the pre-grasp's: without the part)."""
        fingers = self.cartesian.checker.locked_links_box()
        if fingers is None:
            return []
        lo, hi = (np.array(v, dtype=float) for v in fingers)
        half_span = width / 2 + max(hi[1], -lo[1])  # parallel fingers close along the tool's y
        lo[1], hi[1], lo[2] = -half_span, half_span, lo[2] - APPROACH  # swept along the approach
        tool = self.tool_for(tcp, robot)  # arm base frame
        centre = tool * Pose(tuple(float(v) for v in (lo + hi) / 2))  # type: ignore[arg-type]
        return self.cartesian.checker.box_contacts(tuple(float(v) for v in hi - lo), centre)

    def to_pregrasp(self) -> Any:
        self.library.set_scene(self.wm, self.params["arm"], ignore=[self.part])
        return self.execute(
            self.library, self.library.plan(self.tool_for(self.pre, self.library.robot)), "the pre-grasp"
        )

    def take(self) -> Any:
        self.missed = ""
        detected, width = self.sense(self.gripper)
        if not detected:  # open and back off before failing, so the arm can plan from where it is
            self.missed = (
                f"the gripper closed on nothing with {self.wm.ns.compact(self.grasp)} (width {1000 * width:.0f} mm)"
            )
            return self.gripper.open(self.gripper_name(), self.width)
        wm, pallet = self.wm, self.wm.parent_of(self.part)
        with wm.transaction() as tx:
            if pallet is not None:  # where it lay: a free spot to put it back if the kit cannot take it
                tx.add_element(
                    MEASUREMENT,
                    label=PICK_SPOT,
                    parent=pallet,
                    pose=wm.pose_of(self.part, pallet),
                    relations=[(MEASUREMENT_OF, self.part)],
                )
            tx.reparent(self.part, self.params["gripper"], relation=ns.CONTAIN)
        return None

    def lift(self) -> Any:
        pallet = self.wm.parent_of(self.part)
        if self.missed:
            ignore = [self.part, *([pallet] if pallet else [])]
            return self.line(self.cartesian, -APPROACH, None, ignore, "back off")
        ignore = [pallet] if pallet else []
        return self.line(self.cartesian, LIFT, (0.0, 0.0, 1.0), ignore, "lift the part")

    def finish(self) -> Outcome:
        if self.missed:
            return self.failure(self.missed)
        detected, width = self.sense(self.gripper)  # still held after the lift?
        if not detected:
            return self.failure(f"the part slipped during the lift (width {1000 * width:.0f} mm)")
        skipped = f" ({'; '.join(self.skipped)})" if self.skipped else ""
        return self.success(f"grasped {self.wm.ns.compact(self.part)} with {self.wm.ns.compact(self.grasp)}{skipped}")


class _Release(_ArmSkill):
    """Shared: carry the held part above where it goes, lower it, open just past it, release it
    into ``self.container`` (the world model), retreat (a retreat that stops is noted: the part
    is down already)."""

    #: properties the released part gets in the world model
    released: tuple[tuple[str, Any], ...] = ()
    #: why the part did not leave the fingers when they opened ("" while it did)
    caught = ""
    #: where the part is released into (set by ``prepare``)
    container: str

    def release_steps(self, above: Pose, drop: float, fall: float, where: str, done: str) -> list[Step]:
        """``above``: the tool's target (world frame) ``drop`` metres straight above the release;
        ``fall``: how far the part falls once released (where the world model puts it);
        ``where`` names it in the steps, ``done`` says what happened in the success message."""
        self.above = self.in_arm_frame(above)
        self.fall, self.where, self.done = fall, where, done
        self.held_width, self.caught = self.gripper.sensing(self.gripper_name())[1], ""
        container, part = self.container, self.part
        return [
            Step(f"move above {where}", self.to_above),
            Step("lower the part", lambda: self.line(self.cartesian, drop, (0.0, 0.0, -1.0), [container], "lower")),
            Step("open the gripper", self.open_a_little, False, optional=True),
            Step("let go", lambda: self.grip_if_caught("open the gripper"), False),
            Step("open again", self.open_again, False, optional=True),
            Step("release", self.release_unless_caught, False),
            Step(
                "retreat",
                lambda: self.line(self.cartesian, drop, (0.0, 0.0, 1.0), [container, part], "retreat"),
                optional=True,
            ),
        ]

    def tool_above(self, part_target: Pose, drop: float) -> Pose:
        """The tool pose (world) ``drop`` above the one that puts the held part at ``part_target``."""
        part_in_tool = self.wm.pose_of(self.params["gripper"]).inverse() * self.wm.pose_of(self.part)
        tool = part_target * part_in_tool.inverse()
        return Pose((tool.position[0], tool.position[1], tool.position[2] + drop), tuple(tool.orientation))  # type: ignore[arg-type]

    def to_above(self) -> Any:
        self.library.set_scene(self.wm, self.params["arm"])
        plan = self.library.plan(self.above, slowdown=CARRY_SLOWDOWN)
        return self.execute(self.library, plan, f"above {self.where}", tracking_tolerance=CARRY_TRACKING)

    def open_a_little(self) -> Any:
        """Open just past the part: the compartment's walls leave the fingers little room (as
        wide as the gripper opens when the fingers hold the part that wide already)."""
        _, width = self.gripper.sensing(self.gripper_name())
        motion = self.gripper.open(self.gripper_name(), width + RELEASE_OPENING)
        if motion.done and str(motion.status) == "failed":  # a width the gripper cannot open to
            motion = self.gripper.open(self.gripper_name(), None)
        return motion

    def grip_if_caught(self, opening: str) -> Any:
        """After the ``opening`` step stopped (the notes say why): fingers hardly wider than they
        held the part did not let it go — it is caught on them. They close on it again, so it is
        held rather than hanging on one finger (the arm would drag it along)."""
        stopped = next((n for n in self.notes if n.startswith(f"{opening} stopped")), "")
        _, width = self.gripper.sensing(self.gripper_name())
        if not stopped or width > self.held_width + LET_GO_MARGIN:
            self.caught = ""
            return None
        self.caught = f"the part stayed in the fingers ({stopped.split(': ', 1)[-1]})"
        force = max((g[3] for g in grasps_of(self.wm, self.part)), default=40.0)
        return self.gripper.close(self.gripper_name(), force)

    def open_again(self) -> Any:
        """A caught part, gripped again, is let go once more: fully open this time."""
        if not self.caught:
            return None
        self.notes.append(f"{self.caught}: gripped again and opened again")
        return self.gripper.open(self.gripper_name(), None)

    def release_unless_caught(self) -> Any:
        """The release (:meth:`release`), unless the part is caught in the fingers a second time:
        then they grip it again and the skill fails with it held once the arm has retreated (the
        cycle puts it back where it was picked, and picks it afresh)."""
        if self.caught:
            motion = self.grip_if_caught("open again")
            if motion is not None:
                return motion
        self.release()
        return None

    def finish(self) -> Outcome:
        if self.caught:
            return self.failure(f"{self.caught}, twice: gripped again, still held")
        note = f" ({'; '.join(self.notes)})" if self.notes else ""
        return self.success(f"{self.done}{note}")

    def landing(self) -> Pose:
        """Where the released part comes to rest (world frame): ``fall`` below the fingers (the
        fingers, opened, around its upper half — no longer inside its box)."""
        held = self.wm.pose_of(self.part)
        return Pose((held.position[0], held.position[1], held.position[2] - self.fall), tuple(held.orientation))  # type: ignore[arg-type]

    def release(self) -> None:
        """The part is in the container, where it lands; its pick spot is gone."""
        self.sense(self.gripper)
        wm = self.wm
        spot, landed = pick_spot(wm, self.part), self.landing()
        with wm.transaction() as tx:
            tx.reparent(self.part, self.container, relation=ns.CONTAIN)
            tx.set_pose(self.part, landed, frame=wm.root)
            for prop, value in self.released:
                tx.set_property(self.part, prop, value)
            if spot is not None:
                tx.remove_element(spot)


class PlacePart(_Release):
    description = KS + "PlacePart"

    def prepare(self) -> list[Step]:
        wm = self.wm
        self.part = self.params["part"]
        self.library, self.cartesian, self.gripper = self.primitives()
        compartment = self.params.get("compartment") or self._free_compartment()
        self.params["compartment"] = compartment
        self.container = compartment
        # where the part should end: centred, its x along the compartment's, its bottom
        # RELEASE_CLEARANCE over the floor; of the two turns the one the tool tilts least for
        box = size_of(wm, compartment)
        part_size = size_of(wm, self.part)
        c_pose = wm.pose_of(compartment)
        floor = -box[2] / 2 + part_size[2] / 2 + RELEASE_CLEARANCE
        aboves = [
            self.tool_above(c_pose * Pose.from_xyz_rpy(0.0, 0.0, floor, yaw=turn), PLACE_DROP)
            for turn in (0.0, math.pi)
        ]
        above = min(aboves, key=_tilt)
        rise = self._rise_over_rim(above, c_pose, box)
        above = Pose((above.position[0], above.position[1], above.position[2] + rise), tuple(above.orientation))  # type: ignore[arg-type]
        name, where = wm.ns.compact(self.part), wm.ns.compact(compartment)
        done = f"placed {name} into {where}" + (
            f" (released {100 * rise:.0f} cm higher: the fingers span the walls)" if rise else ""
        )
        return self.release_steps(above, PLACE_DROP, RELEASE_CLEARANCE + rise, "the compartment", done)

    def _rise_over_rim(self, above: Pose, c_pose: Pose, box: tuple[float, float, float]) -> float:
        """How much higher (m) to release so the fingers, opened to release the part, stay clear
        of the compartment's walls: 0 when they fit between them, else enough to lift their tips
        RIM_CLEARANCE over the rim (the top grasp of an alternator spans a 14 cm compartment)."""
        fingers = self.cartesian.checker.locked_links_box()
        if fingers is None:
            return 0.0
        lo, hi = (np.array(v, dtype=float) for v in fingers)
        _, width = self.gripper.sensing(self.gripper_name())
        half_span = (width + RELEASE_OPENING) / 2 + max(hi[1], -lo[1])  # parallel fingers close along the tool's y
        lo[1], hi[1] = -half_span, half_span
        release = Pose(
            (above.position[0], above.position[1], above.position[2] - PLACE_DROP),
            tuple(above.orientation),  # type: ignore[arg-type]
        )
        local = np.array(
            [
                (c_pose.inverse() * release).transform_point(tuple(c))
                for c in itertools.product(*zip(lo, hi, strict=True))
            ]
        )
        inside = (np.abs(local[:, 0]) <= box[0] / 2 - WALL_ALLOWANCE) & (
            np.abs(local[:, 1]) <= box[1] / 2 - WALL_ALLOWANCE
        )
        if inside.all():
            return 0.0
        return max(0.0, box[2] / 2 + RIM_CLEARANCE - float(local[:, 2].min()))

    def _free_compartment(self) -> str:
        """The first compartment of the order that holds no part — by the world model, and by a
        look into it with the fixed camera nearest it: one that holds something the world model
        does not know of (a part that dropped out of the fingers) gets it recorded and is skipped."""
        wm, order = self.wm, self.params["order"]
        listed = [r.object for r in wm.relations_of(order) if r.predicate == ORDER_COMPARTMENT]
        if not listed:
            raise StepFailed(f"{wm.ns.compact(order)} names no kit:orderCompartment")
        for c in listed:
            if any(wm.is_a(ch, ns.SKIROS + "Part") for ch in wm.children_of(c)):
                continue
            seen = self._look_into(c)
            if seen is None:
                return c
            self.notes.append(f"{wm.ns.compact(c)} holds something already ({seen} points seen): recorded")
        raise StepFailed(f"the kit is full: every compartment of {wm.ns.compact(order)} holds a part")

    def _look_into(self, compartment: str) -> int | None:
        """Look into ``compartment`` with the fixed camera nearest it; when something lies in it,
        record it there (an object of the compartment's outline, its points' box) and return how
        many points it showed; None when it is empty or no fixed camera sees into it."""
        wm = self.wm
        c_pose, box = wm.pose_of(compartment), size_of(wm, compartment)
        camera = _fixed_camera_nearest(wm, self.params["arm"], c_pose)
        if camera is None:
            return None
        try:
            seen = self.prim("box_occupancy").look(wm.ns.compact(camera).split(":", 1)[-1], c_pose, box)
        except LookupError as exc:  # no such device or primitive: the world model's word stands
            self.notes.append(f"{wm.ns.compact(compartment)} not looked into: {exc}")
            return None
        if not seen.occupied:
            return None
        local = np.asarray([(c_pose.inverse()).transform_point(tuple(p)) for p in seen.points])
        lo, hi = local.min(axis=0), local.max(axis=0)
        lo[2] = -box[2] / 2  # down to the floor: it lies there
        with wm.transaction() as tx:
            tx.add_element(
                PART,
                label="object seen in the compartment",
                parent=compartment,
                pose=Pose(tuple(float(v) for v in (lo + hi) / 2)),  # type: ignore[arg-type]
                properties={
                    FROM_PERCEPTION: True,
                    ns.SIZE_X: round(float(hi[0] - lo[0]), 4),
                    ns.SIZE_Y: round(float(hi[1] - lo[1]), 4),
                    ns.SIZE_Z: round(float(hi[2] - lo[2]), 4),
                },
            )
        return len(seen.points)


class PutBackPart(_Release):
    description = KS + "PutBackPart"
    #: on the pallet as a perceived part: the next detection replaces it
    released = ((FROM_PERCEPTION, True),)

    def prepare(self) -> list[Step]:
        wm = self.wm
        self.part = self.params["part"]
        self.library, self.cartesian, self.gripper = self.primitives()
        spot = pick_spot(wm, self.part)
        if spot is None:
            raise StepFailed(f"where {wm.ns.compact(self.part)} was picked is not known: no pick spot")
        container = wm.parent_of(spot)
        if container is None:
            raise StepFailed(f"the pick spot of {wm.ns.compact(self.part)} is on nothing")
        self.container, self.spot = container, wm.pose_of(spot)
        name, where = wm.ns.compact(self.part), wm.ns.compact(self.container)
        if not self.sense(self.gripper)[0]:  # it slipped out of the fingers: it fell back where it was picked
            self.done = f"{name} had slipped out of the fingers: back on {where}, to be detected again"
            return [Step("record where it fell", self.release, False)]
        above = self.tool_above(self.spot * Pose((0.0, 0.0, PUT_BACK_CLEARANCE)), LIFT)
        return self.release_steps(above, LIFT, PUT_BACK_CLEARANCE, "the pick spot", f"put {name} back on {where}")

    def landing(self) -> Pose:
        return self.spot  # lowered to just over it and released


class ReturnHome(_ArmSkill):
    description = KS + "ReturnHome"

    def prepare(self) -> list[Step]:
        self.library, self.cartesian, self.gripper = self.primitives()
        steps = [Step("return home", self.home)]
        self.library.set_scene(self.wm, self.params["arm"])
        stuck = not self.library.checker.is_valid(self.library.current(None))
        if stuck or self.params.get("escape") in (True, "true"):
            # after a failed step, or within the clearance of something: straight up first — with
            # empty fingers opened first, so nothing they touch (a part leaning on one) holds them
            steps.insert(0, Step("escape upwards", self.escape, optional=True))
            if not self.holding():
                steps.insert(
                    0, Step("open the gripper", lambda: self.gripper.open(self.gripper_name(), None), False, True)
                )
        return steps

    def escape(self) -> Any:
        plan = self.cartesian.plan(ESCAPE, direction=(0.0, 0.0, 1.0), in_tool_frame=False, check_collisions=False)
        return self.execute(self.cartesian, plan, "escape upwards")

    def home(self) -> Any:
        library = self.library
        library.set_scene(self.wm, self.params["arm"])
        home = library.library.poses["home"].q
        holding = self.holding()
        plan = library.plan(library.robot.fk(home), slowdown=CARRY_SLOWDOWN if holding else 1.0)
        return self.execute(library, plan, "the home pose", tracking_tolerance=CARRY_TRACKING if holding else 0.05)


SKILLS = (PickPart, PlacePart, PutBackPart, ReturnHome)

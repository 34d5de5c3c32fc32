"""The two detection skills of seed 000 (§IV-E, Fig. 5): A scans along the stem, B looks around a truss.

Both move the wrist camera through a list of viewpoints (camera poses looking at the stem), by the
``plan_to_pose`` motion primitive, and at each one capture an RGB-D frame through the
``tomato_perception`` primitive; the tomatoes found are fused with the plant's tomato measurements
in the world model (``gh:TomatoMeasurement``, filtered over views). Their configuration comes from
world-model queries (:mod:`skills.greenhouse.queries`): A's region of interest from the predicted
trusses and leaf-removal level; B's centre from the prediction of a missing truss under one open
hypothesis. A viewpoint the arm cannot reach is skipped (and said so), not fatal; so is one the
arm stopped answering on the way to (:class:`~primitives.motion.watchdog.MotionWatchdog`: the arm is
stopped).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from primitives.motion.watchdog import MotionWatchdog
from skills.greenhouse import queries as q
from skills.greenhouse.viewpoints import camera_looking_at, facing_azimuth
from skiros.skill import Outcome, Skill
from skiros.world import WorldModel
from skiros.world.pose import Pose


def _local(wm: WorldModel, iri: str) -> str:
    return wm.ns.compact(iri).split(":", 1)[-1]


class _ViewSkill(Skill):
    """Visit camera poses (world frame) one per motion, capture and fuse at each."""

    def viewpoints(self) -> list[Pose]:
        raise NotImplementedError

    def on_start(self) -> Outcome | None:
        self.plant = self.params["plant"]
        try:
            if self.ctx.primitives is None:
                raise LookupError(f"no primitives: {type(self).__name__} needs a robot with an arm and a camera")
            self.planner = self.ctx.primitives.get("plan_to_pose")
            self.perception = self.ctx.primitives.get("tomato_perception")
            self.planner.set_scene(self.wm, self.params["arm"])
            self.views = self.viewpoints()
        except LookupError as exc:
            return self.failure(str(exc))
        self.tracks, self.elements = self._load_tracks()
        self.motion: Any = None
        self.watchdog = MotionWatchdog(self.clock.now)
        self.index = -1
        self.taken = 0
        self.skipped: list[str] = []
        self.new_tomatoes: list[tuple[float, float, float]] = []
        return self._next()

    # -- world model ------------------------------------------------------------------
    def _load_tracks(self) -> tuple[list[Any], list[str]]:
        from_wm = q.tomato_measurements(self.wm, self.plant)
        track_type = type(self.perception).track_type
        tracks = [
            track_type(
                self.wm.pose_of(m).position,
                float(self.wm.property(m, q.RADIUS) or 0.02),
                int(self.wm.property(m, q.VIEW_COUNT) or 1),
            )
            for m in from_wm
        ]
        return tracks, from_wm

    def _store(self, fused: list[Any]) -> None:
        wm = self.wm
        frame = wm.parent_of(self.params["arm"]) or wm.root
        camera = self.params["camera"]
        with wm.transaction() as tx:
            for i, track in enumerate(fused):
                if i < len(self.elements):
                    if track == self.tracks[i]:
                        continue
                    e = self.elements[i]
                else:
                    e = tx.add_element(q.TOMATO_MEASUREMENT, parent=frame, relations=[(q.OF_PLANT, self.plant)])
                    tx.relate(e, q.MEASURED_BY, camera)
                    self.elements.append(e)
                    self.new_tomatoes.append(track.centre)
                tx.set_pose(e, Pose(tuple(track.centre)), frame=wm.root)
                tx.set_property(e, q.VIEW_COUNT, int(track.views))
                tx.set_property(e, q.RADIUS, round(float(track.radius), 5))
            taken = int(wm.property(self.plant, q.VIEWPOINTS) or 0) + 1
            tx.set_property(self.plant, q.VIEWPOINTS, taken)
        self.tracks = fused

    def _update_gripper(self) -> None:
        pose = self.planner.robot.fk(self.planner.current(None))
        with self.wm.transaction() as tx:
            tx.set_pose(self.params["gripper"], pose, frame=self.params["arm"])

    # -- moving and looking -----------------------------------------------------------
    def _tool_target(self, camera_world: Pose) -> Pose:
        wm = self.wm
        cam_in_tool = wm.pose_of(self.params["camera"], self.params["gripper"])
        return wm.pose_of(self.params["arm"]).inverse() * camera_world * cam_in_tool.inverse()

    def _next(self) -> Outcome | None:
        """Plan to the next reachable viewpoint; None when moving, an outcome when done."""
        while True:
            self.index += 1
            if self.index >= len(self.views) or self.stop_early():
                return self.finish()
            plan = self.planner.plan(self._tool_target(self.views[self.index]), timeout=1.0)
            if plan.ok:
                break
            self.skipped.append(f"view {self.index + 1}: {plan.failure}")
        if plan.trajectory is None or len(plan.trajectory.times) < 2 or plan.trajectory.duration <= 0:
            self.motion = None
            return self._look()
        self.motion = self.planner.execute(plan)
        return None

    def _look(self) -> Outcome | None:
        self._update_gripper()
        view = self.perception.capture(_local(self.wm, self.params["camera"]))
        self.taken += 1
        self._store(self.perception.fuse(self.tracks, view))
        return self._next()

    def tick(self) -> Outcome:
        if self.motion is None:
            return self.finish()
        status = str(getattr(self.motion, "status", "failed"))
        silent = self.watchdog.silent(self.motion) if status == "running" else None
        if silent is not None:  # the arm stopped answering: stop it, skip the view
            self.on_preempt()
            status = f"lost ({silent})"
        elif status == "running":
            return self.running(
                f"view {self.index + 1}/{len(self.views)}", progress=self.index / max(1, len(self.views))
            )
        if status != "succeeded":
            self.skipped.append(f"view {self.index + 1}: motion {status}")
            self._update_gripper()
            outcome = self._next()
        else:
            outcome = self._look()
        return outcome if outcome is not None else self.running(f"view {self.index + 1}/{len(self.views)}")

    def on_preempt(self) -> None:
        if self.motion is not None and str(getattr(self.motion, "status", "")) == "running":
            arm = self.planner.arm
            if arm is not None:
                arm.stop()

    def stop_early(self) -> bool:
        return False

    def finish(self) -> Outcome:
        self.motion = None
        note = f"; skipped {', '.join(self.skipped)}" if self.skipped else ""
        return self.success(f"{self.taken} views, {len(self.tracks)} tomatoes on record{note}")


class ScanPlant(_ViewSkill):
    """Skill A: look at the stem from the front at heights spread over the region of interest."""

    description = "http://skiros.dev/ontology/skills/greenhouse.owl#ScanPlant"

    def viewpoints(self) -> list[Pose]:
        low, high = q.scan_range(self.wm, self.plant)
        standoff, step = float(self.params.get("standoff") or 0.65), float(self.params.get("step") or 0.25)
        if standoff <= 0 or step <= 0:
            raise LookupError(f"ScanPlant: standoff ({standoff}) and step ({step}) must be positive")
        # the first and last views look a little inside the range: the image covers ± ~0.3 m
        margin = min(0.1, (high - low) / 2)
        lo, hi = low + margin, high - margin
        n = max(1, math.ceil((hi - lo) / step - 1e-9)) + 1 if hi > lo else 1
        frame = q.plant_frame(self.wm, self.plant)
        az = facing_azimuth(self.wm, self.plant, self.params["arm"])
        out = []
        for z in np.linspace(lo, hi, n) if n > 1 else [0.5 * (lo + hi)]:
            eye = (standoff * math.cos(az), standoff * math.sin(az), float(z))
            out.append(camera_looking_at(frame, eye, (0.0, 0.0, float(z))))
        return out


class LookAroundTruss(_ViewSkill):
    """Skill B: circle the camera around the predicted centre of one missing truss."""

    description = "http://skiros.dev/ontology/skills/greenhouse.owl#LookAroundTruss"

    def viewpoints(self) -> list[Pose]:
        pred = q.next_search(self.wm, self.plant)
        if pred is None:
            raise LookupError("no open hypothesis misses a truss that was not searched for: nothing left to test")
        self.prediction = pred
        radius = float(self.params.get("radius") or 0.6)
        try:
            angles = [math.radians(float(a)) for a in str(self.params.get("angles") or "60 -60").split()]
        except ValueError:
            raise LookupError(f"LookAroundTruss: angles {self.params.get('angles')!r} must be degrees") from None
        frame = q.plant_frame(self.wm, self.plant)
        az = facing_azimuth(self.wm, self.plant, self.params["arm"])
        z = pred.height.mean
        with self.wm.transaction() as tx:
            region = tx.add_element(
                q.SEARCHED, parent=self.plant, pose=Pose((0.0, 0.0, z)), relations=[(q.OF_PLANT, self.plant)]
            )
            tx.relate(region, q.SEARCHED_FOR, pred.truss)
        return [
            camera_looking_at(frame, (radius * math.cos(az + a), radius * math.sin(az + a), z), (0.0, 0.0, z))
            for a in angles
        ]

    def stop_early(self) -> bool:
        """Found: new tomatoes within the prediction's interval that make a truss (as the association
        clusters them: two tomatoes far apart, a truss's ends seen past a leaf, are not one yet) at a
        height nearer the prediction than every truss already measured (the interval is wide: more
        of a measured truss, seen past the leaf, is not the missing one)."""
        frame = q.plant_frame(self.wm, self.plant).inverse()
        near = [c for c in self.new_tomatoes if self.prediction.height.contains(frame.transform_point(c)[2], 0.03)]
        measured = q.truss_measurements(self.wm, self.plant)
        known = q.measurement_heights(self.wm, self.plant, measured)
        mean = self.prediction.height.mean
        for truss in self.perception.cluster(near):
            z = frame.transform_point(truss.centre)[2]
            if all(abs(z - mean) < abs(z - k) for k in known):
                return True
        return False

    def finish(self) -> Outcome:
        outcome = super().finish()
        what = f"looked for {self.wm.ns.compact(self.prediction.truss)} at z = {self.prediction.height.mean:.2f} m"
        return self.success(f"{what} (under {self.wm.ns.compact(self.prediction.hypothesis)}): {outcome.message}")


SKILLS = (ScanPlant, LookAroundTruss)

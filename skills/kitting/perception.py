"""Kitting perception skills: detect the parts on a pallet, localize and verify one.

Both call perception primitives (``part_detection``, ``part_localization``) on camera frames
and write what they measured into the world model — the skills, not the primitives, write:

- :class:`DetectParts` — a ``skiros:Measurement`` of the pallet (its measured top pose) and
  one per object candidate (centroid, ``ks:candidateRank`` 0 = nearest the pallet centre),
  all children of the pallet; ``ks:candidateCount`` and ``ks:supportHeight`` on the pallet.
  Earlier candidates, and perceived parts still on the pallet, are removed first: this
  detection replaces them.
- :class:`LocalizePart` — moves the wrist camera above candidate 0 through the trajectory
  library, localizes the kitting order's part there and verifies it. A verified part becomes
  a part element on the pallet (class, template, size from the order's template,
  ``skiros:fromPerception true``, ``skiros:confidence``); a rejected one sets
  ``ks:wrongPartFound`` on the pallet and fails. Given ``expected`` (a part element the world
  model already has, e.g. announced by the logistics system with ``ks:fromLogistics``), the
  candidate is verified against that part's template and the localization measures *that*
  element (its pose, size, ``ks:unlocalized false``) instead of creating one; a rejection
  also marks it ``ks:rejected`` (it is not where it was announced). Candidates where another
  localized part lies, and candidates verified wrong already, are skipped (a part the robot
  missed is not a new one). A rejected candidate is marked ``ks:wrongPart``: the report to the
  operator names that one, whichever rank it has.

Parts announced by the logistics system (``ks:fromLogistics true``) are knowledge a detection
does not replace: :class:`DetectParts` leaves them alone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from skills.kitting.steps import Step, StepFailed, StepSkill
from skiros.skill import Outcome, Skill
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

KS = "http://skiros.dev/ontology/skills/kitting.owl#"
KIT = "http://skiros.dev/ontology/kitting.owl#"
CANDIDATE_COUNT, SUPPORT_HEIGHT, CANDIDATE_RANK = KS + "candidateCount", KS + "supportHeight", KS + "candidateRank"
WRONG_PART_FOUND, REPORTED_EMPTY = KS + "wrongPartFound", KS + "reportedEmpty"
FROM_LOGISTICS, UNLOCALIZED, REJECTED = KS + "fromLogistics", KS + "unlocalized", KS + "rejected"
MISSING, WRONG_PART = KS + "missing", KS + "wrongPart"
ORDER_TEMPLATE, ORDER_COMPARTMENT = KIT + "orderPartTemplate", KIT + "orderCompartment"
MEASUREMENT, PART = ns.SKIROS + "Measurement", ns.SKIROS + "Part"
FROM_PERCEPTION, CONFIDENCE = ns.SKIROS + "fromPerception", ns.SKIROS + "confidence"
MEASURED_BY, MEASUREMENT_OF = ns.SKIROS + "measuredBy", ns.SKIROS + "measurementOf"
#: height of the wrist camera above a candidate's centroid when it looks at it (m)
VIEW_HEIGHT = 0.5
#: a candidate whose centroid is this close (m, horizontally) to a localized part is that part
EXPLAINED_RADIUS = 0.05
#: margin around a candidate's points in its obstacle box (m)
CANDIDATE_MARGIN = 0.005


def local_name(wm: Any, iri: str) -> str:
    return wm.ns.compact(iri).split(":", 1)[-1]


def size_of(wm: Any, element: str) -> tuple[float, float, float]:
    values = [wm.property(element, p) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    if any(not isinstance(v, int | float) for v in values):
        raise StepFailed(f"{wm.ns.compact(element)} has no size")
    return float(values[0]), float(values[1]), float(values[2])


def pallet_top(wm: Any, pallet: str) -> tuple[Pose, tuple[float, float, float]]:
    """The world pose of the centre of a pallet's top face, and the pallet's size."""
    size = size_of(wm, pallet)
    return wm.pose_of(pallet) * Pose((0.0, 0.0, size[2] / 2)), size


def candidates(wm: Any, pallet: str) -> list[str]:
    """The pallet's candidate measurements, first-ranked first."""
    found = [
        c for c in wm.children_of(pallet) if wm.is_a(c, MEASUREMENT) and wm.property(c, CANDIDATE_RANK) is not None
    ]
    return sorted(found, key=lambda c: int(wm.property(c, CANDIDATE_RANK)))


def unexplained_candidates(wm: Any, pallet: str, expected: str | None = None) -> list[str]:
    """The pallet's candidates, first-ranked first, without those where a part the robot already
    localized on the pallet lies (one it missed, say) — other than ``expected``: an expected part
    must not be bound to another part's body — and without those it verified as wrong parts."""
    known = [
        np.asarray(wm.pose_of(c).position[:2])
        for c in wm.children_of(pallet)
        if c != expected
        and wm.is_a(c, PART)
        and wm.property(c, FROM_PERCEPTION) is True
        and wm.property(c, UNLOCALIZED) is not True
    ]
    return [
        cand
        for cand in candidates(wm, pallet)
        if wm.property(cand, WRONG_PART) is not True
        and all(np.linalg.norm(np.asarray(wm.pose_of(cand).position[:2]) - k) > EXPLAINED_RADIUS for k in known)
    ]


def rejected_candidate(wm: Any, pallet: str) -> str | None:
    """The candidate whose localization verified a wrong part (``ks:wrongPart``), if any."""
    return next((c for c in candidates(wm, pallet) if wm.property(c, WRONG_PART) is True), None)


class DetectParts(Skill):
    """Initial part detection on one workspace-camera frame."""

    description = KS + "DetectParts"

    def on_start(self) -> Outcome | None:
        wm, pallet = self.wm, self.params["pallet"]
        try:
            prim = self.ctx.primitives.get("part_detection") if self.ctx.primitives else None
            if prim is None:
                raise LookupError("no primitives: DetectParts needs a robot with cameras")
            top, size = pallet_top(wm, pallet)
            run = prim.detect(local_name(wm, self.params["camera"]), top, (size[0], size[1]))
        except (LookupError, StepFailed) as exc:
            self.outcome = self.failure(str(exc))
            return self.outcome
        det = run.detection
        if det.status == "no_pallet":
            self.outcome = self.failure(
                f"no pallet in the view of {wm.ns.compact(self.params['camera'])}: {det.message}"
            )
            return self.outcome
        inverse = wm.pose_of(pallet).inverse()
        height = float(-det.plane.offset / det.plane.normal[2]) if det.plane is not None else top.position[2]
        with wm.transaction() as tx:
            for old in candidates(wm, pallet):
                tx.remove_element(old)
            for child in wm.children_of(pallet):
                if wm.is_a(child, PART) and wm.property(child, FROM_LOGISTICS) is True:
                    continue  # announced by the logistics system: still expected here
                if wm.is_a(child, PART) and wm.property(child, FROM_PERCEPTION) is True:
                    tx.remove_element(child, recursive=True)  # seen again, or gone: this detection replaces it
                elif wm.is_a(child, MEASUREMENT):
                    tx.remove_element(child)
            if det.pallet_pose is not None:
                tx.add_element(
                    MEASUREMENT,
                    label="pallet measurement",
                    parent=pallet,
                    pose=inverse * det.pallet_pose,
                    relations=[(MEASURED_BY, self.params["camera"]), (MEASUREMENT_OF, pallet)],
                )
            for rank, cand in enumerate(det.candidates):
                # the candidate's box in the pallet frame (with a margin): an obstacle for
                # every motion until a skill localizes it or the operator takes it away
                local = np.asarray(cand.points, dtype=float) @ np.asarray(inverse.as_matrix())[:3, :3].T
                local += np.asarray(inverse.as_matrix())[:3, 3]
                lo, hi = local.min(axis=0), local.max(axis=0)
                lo[2] = min(lo[2], size_of(wm, pallet)[2] / 2)  # down to the pallet's top
                box = hi - lo + 2 * CANDIDATE_MARGIN
                centre = tuple(float(v) for v in (lo + hi) / 2)
                tx.add_element(
                    MEASUREMENT,
                    label=f"candidate {rank}",
                    parent=pallet,
                    pose=Pose(centre),  # type: ignore[arg-type]
                    properties={
                        CANDIDATE_RANK: rank,
                        ns.SIZE_X: round(float(box[0]), 4),
                        ns.SIZE_Y: round(float(box[1]), 4),
                        ns.SIZE_Z: round(float(box[2]), 4),
                    },
                    relations=[(MEASURED_BY, self.params["camera"])],
                )
            tx.set_property(pallet, CANDIDATE_COUNT, len(det.candidates))
            tx.set_property(pallet, SUPPORT_HEIGHT, round(height, 5))
            tx.set_property(pallet, WRONG_PART_FOUND, False)
        n = len(det.candidates)
        ms = 1000.0 * run.seconds
        self.outcome = self.success(f"pallet empty ({ms:.0f} ms)" if n == 0 else f"{n} candidates ({ms:.0f} ms)")
        return None

    def tick(self) -> Outcome:
        return self.outcome


class LocalizePart(StepSkill):
    """Wrist camera above candidate 0, then localize and verify the order's part there."""

    description = KS + "LocalizePart"

    def prepare(self) -> list[Step]:
        wm = self.wm
        self.pallet, self.order = self.params["pallet"], self.params.get("order")
        self.expected = self.params.get("expected")
        found = candidates(wm, self.pallet)
        if not found:
            raise StepFailed(f"no candidate on {wm.ns.compact(self.pallet)} (run DetectParts first)")
        self.candidate = found[0]
        if self.expected:
            unexplained = unexplained_candidates(wm, self.pallet, self.expected)
            if not unexplained:
                raise StepFailed(f"every candidate on {wm.ns.compact(self.pallet)} is a part already localized")
            self.candidate = unexplained[0]
            self.template = str(wm.property(self.expected, ns.FROM_TEMPLATE) or "")
            if not self.template:
                raise StepFailed(f"{wm.ns.compact(self.expected)} has no skiros:fromTemplate: nothing to verify")
        elif self.order:
            self.template = str(wm.property(self.order, ORDER_TEMPLATE) or "")
            if not self.template:
                raise StepFailed(f"{wm.ns.compact(self.order)} names no kit:orderPartTemplate")
        else:
            raise StepFailed("LocalizePart needs an order (its part template) or an expected part")
        return [
            Step("move the wrist camera above the candidate", self.move_to_view),
            Step("localize", self.localize, False),
        ]

    def move_to_view(self) -> Any:
        wm = self.wm
        prim = self.prim("library_motion")
        prim.prepare(wm, self.params["arm"])
        prim.set_scene(wm, self.params["arm"])
        centroid = np.asarray(wm.pose_of(self.candidate).position)
        camera_in_tool = wm.pose_of(self.params["camera"], self.params["gripper"])
        failures = []
        for yaw in (0.0, math.pi / 2, -math.pi / 2, math.pi):
            tool_orientation = Pose.from_xyz_rpy(0.0, 0.0, 0.0, roll=math.pi, yaw=yaw)
            offset = np.asarray((tool_orientation * camera_in_tool).position)
            position = centroid + np.array([0.0, 0.0, VIEW_HEIGHT]) - offset
            tool = Pose(tuple(float(v) for v in position), tuple(tool_orientation.orientation))  # type: ignore[arg-type]
            plan = prim.plan(self.in_arm_frame(tool))
            if plan.ok:
                return self.execute(prim, plan, "the view pose")
            failures.append(plan.message)
        raise StepFailed(f"no view pose above the candidate is reachable: {failures[-1]}")

    def localize(self) -> None:
        wm = self.wm
        prim = self.prim("part_localization")
        height = float(wm.property(self.pallet, SUPPORT_HEIGHT) or pallet_top(wm, self.pallet)[0].position[2])
        expected = wm.pose_of(self.candidate).position
        run = prim.localize(
            local_name(wm, self.params["camera"]), self.template, height, expected, ontology=wm.ontology
        )
        self.run = run
        if not run.found:
            raise StepFailed(f"no part segmented at the candidate: {run.message}")
        if not run.accepted:
            with wm.transaction() as tx:
                tx.set_property(self.pallet, WRONG_PART_FOUND, True)
                tx.set_property(self.candidate, CONFIDENCE, round(float(run.confidence), 4))
                tx.set_property(self.candidate, WRONG_PART, True)  # the one to report, wherever it ranks
                if self.expected:
                    tx.set_property(self.expected, REJECTED, True)
            raise StepFailed(
                f"wrong part: verification confidence {run.confidence:.2f} is below {run.verification.threshold:.2f}"
            )
        onto = wm.ontology
        cls = onto.most_specific(onto.individual_types[self.template])[0]
        props: dict[str, Any] = {FROM_PERCEPTION: True, CONFIDENCE: round(float(run.confidence), 4)}
        stmts = {p: v for p, v, _ in onto.individual_statements(self.template)}
        for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z, ns.SKIROS + "mass"):
            if p in stmts:
                props[p] = stmts[p]
        inverse = wm.pose_of(self.pallet).inverse()
        if self.expected:
            self.params["part"] = self._measure(self.expected, inverse * run.pose, props)
            return None
        with wm.transaction() as tx:
            part = tx.add_element(
                cls,
                label=f"{local_name(wm, cls).lower()} (localized)",
                parent=self.pallet,
                pose=inverse * run.pose,
                properties=props,
            )
            tx.add_triple(part, ns.FROM_TEMPLATE, self.template)
            tx.remove_element(self.candidate)  # the part replaces its candidate
        self.params["part"] = part
        return None

    def _measure(self, part: str, pose: Pose, props: dict[str, Any]) -> str:
        """The expected part is where the candidate was: its pose (on the pallet) and data."""
        wm = self.wm
        with wm.transaction() as tx:
            if wm.parent_of(part) != self.pallet:
                tx.reparent(part, self.pallet, relation=ns.CONTAIN)
            tx.set_pose(part, pose)
            for p, v in props.items():
                tx.set_property(part, p, v)
            tx.set_property(part, UNLOCALIZED, False)
            tx.remove_element(self.candidate)  # the part replaces its candidate
        return part

    def finish(self) -> Outcome:
        run = self.run
        return self.success(
            f"{self.wm.ns.compact(self.params['part'])}: confidence {run.confidence:.2f} ({1000 * run.seconds:.0f} ms)"
        )


SKILLS = (DetectParts, LocalizePart)

"""Kitting orders as goals: the plannable skills that fetch announced parts and drive between pallets.

A kitting order becomes a ``goal:`` ("some alternator in compartment A, some compressor in
compartment B"). Classical planners cannot create objects, so the parts a plan moves must be
in the world model before it is made: the logistics system announces what each pallet holds —
part elements with a class and a template but no measured pose, ``ks:fromLogistics true``,
``ks:unlocalized true`` (and no size: the simulator makes no body for them). The skills here
turn that into plans:

- :class:`DriveTo` — ``common:NavigateBase`` with the location it leaves as a parameter, so the
  planner knows the robot is no longer there (NavigateBase's description only says where the
  robot ends);
- :class:`FetchPart` — at the pallet's location (``ks:palletLocation``): detect the parts with
  the pallet's workspace camera (``ks:workspaceCamera``; the arm home first, out of its
  view), localize and verify the given part at
  the first candidate (``LocalizePart`` with ``expected``: the element is measured, not
  created), pick it; the detection is skipped when the part's pose is measured already (a
  missed grasp is retried from there). When it fails, it leaves the world as it found it:
  a wrong part at the candidate is reported to the operator (who takes it away) and the part
  element is ``ks:rejected`` (its pre-condition keeps plans off it); a part the gripper lost
  is back on the pallet, and a part a grasp missed may have moved: both are unlocalized
  again; a part the detection left no candidate for (the pallet empty, or every candidate
  another localized part or a wrong one) is ``ks:missing`` — its pre-condition keeps plans off
  it too (:class:`RecordLostPart`). Either way its post-condition
  ("the gripper holds the part") fails and the task manager plans again;
- ``ks:PlacePart`` (:mod:`.manipulation`) is plannable as it is: the planner grounds its
  ``compartment``.
"""

from __future__ import annotations

from typing import Any

from skills.common.motion import GRASP_DETECTED
from skills.kitting.perception import (
    CANDIDATE_COUNT,
    FROM_PERCEPTION,
    KS,
    MISSING,
    UNLOCALIZED,
    pallet_top,
    unexplained_candidates,
)
from skiros.skill import CompoundSkill, Outcome, Skill
from skiros.skill.tree_spec import Node, selector, sequence, skill
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

COMMON = "http://skiros.dev/ontology/skills/common.owl#"
__all__ = ["SKILLS", "DriveTo", "FetchPart", "PartLocalized", "RecordLostPart"]


class DriveTo(CompoundSkill):
    description = KS + "DriveTo"

    def expand(self) -> Node:
        keys = {k: k for k in ("robot", "base", "location")}
        return sequence(skill(COMMON + "NavigateBase", remap=keys, label="navigate"), label="drive")


class PartLocalized(Skill):
    """A leaf that only tests its pre-condition (the part's pose is measured)."""

    description = KS + "PartLocalized"

    def tick(self) -> Outcome:
        return self.success()


class RecordLostPart(Skill):
    """A fetch failed: what the world model says about its part is no longer to be trusted.

    - In the gripper by the world model, but the gripper senses nothing: it slipped. Where it
      fell is not known: it goes back on its pallet, unlocalized.
    - Localized on the pallet: the fingers may have pushed it (a missed grasp): unlocalized
      again, so the next fetch measures it before it grasps.

    - Unlocalized on the pallet, and the pallet's detection left no candidate that could be it
      (none at all, or each one another localized part's or a verified wrong part's): it is not
      there — ``ks:missing``, so plans stop counting on it (and the trace says so).

    Unlocalized means without a size too: no obstacle at a stale place (a localization
    measures pose and size again).

    Succeeds when it recorded something; fails otherwise, so a fetch that failed for another
    reason (a view pose out of reach, a wrong part not reported) still fails."""

    description = KS + "RecordLostPart"

    def tick(self) -> Outcome:
        wm, part, gripper, pallet = self.wm, self.params["part"], self.params["gripper"], self.params["pallet"]
        name = wm.ns.compact(part)
        if wm.parent_of(part) == gripper:
            if wm.property(gripper, GRASP_DETECTED) is True:
                return self.failure(f"{wm.ns.compact(gripper)} still senses {name}: nothing was lost")
            top, _ = pallet_top(wm, pallet)
            with wm.transaction() as tx:
                tx.reparent(part, pallet, relation=ns.CONTAIN)
                tx.set_pose(part, Pose(tuple(top.position)), frame=wm.root)  # type: ignore[arg-type]
                self._unlocalize(tx, part)
            return self.success(
                f"{wm.ns.compact(gripper)} lost {name}: back on {wm.ns.compact(pallet)}, to be localized again"
            )
        if wm.parent_of(part) == pallet and wm.property(part, UNLOCALIZED) is False:
            with wm.transaction() as tx:
                self._unlocalize(tx, part)
            return self.success(f"the fetch of {name} failed where it lay: to be localized again")
        unlocalized = wm.parent_of(part) == pallet and wm.property(part, UNLOCALIZED) is True
        detected = wm.property(pallet, CANDIDATE_COUNT) is not None
        if unlocalized and detected and not unexplained_candidates(wm, pallet, part):
            with wm.transaction() as tx:
                tx.set_property(part, MISSING, True)
            return self.success(
                f"{name} is not on {wm.ns.compact(pallet)}: its detection left no candidate for it (marked missing)"
            )
        return self.failure(f"the fetch of {name} failed (the trace says which step and why)")

    @staticmethod
    def _unlocalize(tx: Any, part: str) -> None:
        """Pose untrusted: no size either (no obstacle at a stale place), measured again later."""
        for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z):
            tx.set_property(part, p, None)
        tx.set_property(part, UNLOCALIZED, True)
        tx.set_property(part, FROM_PERCEPTION, True)  # no body of its own: the simulator has the real one


class FetchPart(CompoundSkill):
    description = KS + "FetchPart"

    def expand(self) -> Node:
        arm = {"arm": "arm", "gripper": "gripper"}
        localize = selector(
            skill(KS + "PartLocalized", remap={"part": "part"}, label="pose measured?"),
            sequence(
                skill(KS + "ReturnHome", remap=arm, label="out of the camera's view"),
                skill(KS + "DetectParts", remap={"camera": "workspace_camera", "pallet": "pallet"}, label="detect"),
                skill(
                    KS + "LocalizePart",
                    remap={**arm, "camera": "wrist_camera", "pallet": "pallet", "expected": "part"},
                    label="localize and verify",
                ),
                label="detect and localize",
            ),
            memory=True,
            label="localized",
        )
        return selector(
            sequence(localize, skill(KS + "PickPart", remap={**arm, "part": "part"}, label="pick"), label="fetch"),
            sequence(
                skill(KS + "WrongPartFound", remap={"pallet": "pallet"}),
                skill(
                    KS + "ReportToOperator", remap={"pallet": "pallet"}, kind="wrong_part", label="report wrong part"
                ),
                label="wrong part",
            ),
            skill(KS + "RecordLostPart", remap={"gripper": "gripper", "part": "part", "pallet": "pallet"}),
            memory=True,
            label="fetch a part",
        )


SKILLS = (DriveTo, FetchPart, PartLocalized, RecordLostPart)

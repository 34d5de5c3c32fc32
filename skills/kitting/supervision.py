"""Kitting supervision: the operator, the pallet-state checks, one cycle and clearing a pallet.

- :class:`ReportToOperator` — stops and reports (``empty_pallet``, ``wrong_part``, ``kit_full``,
  ``failure``) through the ``operator_dialog`` primitive and waits: ``continue`` succeeds,
  ``abort`` fails. Reporting an empty pallet records ``ks:reportedEmpty``; after a wrong part
  the rejected candidate is dropped (the operator has taken the part away), after a full kit
  the kitted parts (the operator has taken the kit away).
- :class:`PalletEmpty`, :class:`WrongPartFound`, :class:`PalletNotCleared`,
  :class:`PalletCleared`, :class:`KitFull` — leaves whose pre-condition is the test: a false
  one fails them, which is what the selectors of the cycle branch on.
- :class:`KittingCycle` — seed 002's pipeline: detect → localize and verify → pick → place →
  home; an empty pallet, a wrong part or a failed step is reported instead (the cycle fails
  only when the operator says abort).
- :class:`ClearPallet` — cycles until the pallet was reported empty, then checks it was.
"""

from __future__ import annotations

from typing import Any

from skills.kitting.perception import (
    CANDIDATE_RANK,
    CONFIDENCE,
    KIT,
    KS,
    ORDER_COMPARTMENT,
    REPORTED_EMPTY,
    WRONG_PART_FOUND,
    candidates,
)
from skiros.skill import CompoundSkill, Outcome, Skill
from skiros.skill.tree_spec import Node, no_fail, repeat_until, selector, sequence, skill
from skiros.world import namespaces as ns

KINDS = ("empty_pallet", "wrong_part", "kit_full", "failure")
__all__ = [
    "SKILLS",
    "ClearPallet",
    "HoldingPart",
    "KitFull",
    "KittingCycle",
    "PalletCleared",
    "PalletEmpty",
    "PalletNotCleared",
    "PalletNotEmpty",
    "ReportToOperator",
    "SnapshotKit",
    "WrongPartFound",
]


class ReportToOperator(Skill):
    description = KS + "ReportToOperator"
    # not a blocking skill: the robot stops and waits for the operator, so the whole tree waits
    # with it — and a run on a simulated clock stays deterministic (a worker thread would let
    # the clock run on by a varying number of ticks)

    def on_start(self) -> Outcome | None:
        kind = str(self.params["kind"])
        if kind not in KINDS:
            return self.failure(f"unknown report kind {kind!r} (kinds: {', '.join(KINDS)})")
        try:
            self.dialog = self.ctx.primitives.get("operator_dialog") if self.ctx.primitives else None
        except LookupError:
            self.dialog = None
        if self.dialog is None or not self.dialog.available():
            return self.failure(f"the robot would report '{kind}' but has no operator to report to")
        return None

    def tick(self) -> Outcome:
        wm, pallet, kind = self.wm, self.params["pallet"], str(self.params["kind"])
        element, position, message = None, None, ""
        if kind == "empty_pallet":
            message = f"{wm.ns.compact(pallet)} is empty"
        elif kind == "wrong_part":
            found = candidates(wm, pallet)
            element = found[0] if found else None
            confidence = wm.property(element, CONFIDENCE) if element else None
            if element is not None:
                position = tuple(float(v) for v in wm.pose_of(element).position)
            message = f"a wrong part lies on {wm.ns.compact(pallet)}" + (
                f" (verification confidence {float(confidence):.2f})" if confidence is not None else ""
            )
        elif kind == "kit_full":
            order = self.params.get("order")
            message = "every compartment of the kitting order holds a part" + (
                f" ({wm.ns.compact(order)})" if order else ""
            )
        else:
            message = "a step of the kitting cycle failed (the trace says which and why)"
        assert self.dialog is not None  # on_start does not start without one
        answer = self.dialog.ask(kind, message, element=element, position=position)
        if answer != "continue":
            return self.failure(f"the operator said {answer} after: {message}")
        with wm.transaction() as tx:
            if kind == "kit_full":  # the operator took the full kit away: its parts are gone
                for part in _kitted(wm):
                    tx.remove_element(part, recursive=True)
            if kind == "empty_pallet":
                tx.set_property(pallet, REPORTED_EMPTY, True)
            if kind == "wrong_part":
                tx.set_property(pallet, WRONG_PART_FOUND, False)
                if element is not None and wm.property(element, CANDIDATE_RANK) is not None:
                    tx.remove_element(element)
        return self.success(f"reported {kind}; the operator said continue")


def _kitted(wm: Any) -> list[str]:
    """The parts the world model has in a kit compartment."""
    compartments = sorted(wm.instances_of(KIT + "KitCompartment"))
    return [p for c in compartments for p in wm.children_of(c) if wm.is_a(p, ns.SKIROS + "Part")]


class _Check(Skill):
    """A leaf that only tests its pre-condition."""

    def tick(self) -> Outcome:
        return self.success()


class PalletEmpty(_Check):
    description = KS + "PalletEmpty"


class PalletNotEmpty(_Check):
    description = KS + "PalletNotEmpty"


class WrongPartFound(_Check):
    description = KS + "WrongPartFound"


class PalletNotCleared(_Check):
    description = KS + "PalletNotCleared"


class PalletCleared(_Check):
    description = KS + "PalletCleared"


class HoldingPart(Skill):
    """Names the part the gripper holds (its pre-condition: there is one)."""

    description = KS + "HoldingPart"

    def tick(self) -> Outcome:
        wm = self.wm
        held = [p for p in wm.children_of(self.params["gripper"]) if wm.is_a(p, ns.SKIROS + "Part")]
        self.params["part"] = held[0]
        return self.success(f"holding {wm.ns.compact(held[0])}: placing it first")


class KitFull(Skill):
    """Succeeds when every compartment of the order holds a part (a plain test, no condition
    vocabulary says "all of")."""

    description = KS + "KitFull"

    def tick(self) -> Outcome:
        wm, order = self.wm, self.params["order"]
        listed = [r.object for r in wm.relations_of(order) if r.predicate == ORDER_COMPARTMENT]
        full = bool(listed) and all(
            any(wm.is_a(c, ns.SKIROS + "Part") for c in wm.children_of(compartment)) for compartment in listed
        )
        return self.success("the kit is full") if full else self.failure("the kit has a free compartment")


class SnapshotKit(Skill):
    """A PNG of the kit as a camera sees it, the kitted parts outlined with their names."""

    description = KS + "SnapshotKit"

    def tick(self) -> Outcome:
        wm, order = self.wm, self.params["order"]
        try:
            capture = self.ctx.primitives.get("camera_capture") if self.ctx.primitives else None
            if capture is None:
                raise LookupError("no primitives: SnapshotKit needs a robot with cameras")
        except LookupError as exc:
            return self.failure(str(exc))
        boxes = []
        compartments = [r.object for r in wm.relations_of(order) if r.predicate == ORDER_COMPARTMENT]
        for compartment in compartments:
            for part in (p for p in wm.children_of(compartment) if wm.is_a(p, ns.SKIROS + "Part")):
                boxes.append((f"{wm.ns.compact(part)} in {wm.ns.compact(compartment)}", _corners(wm, part)))
        camera = wm.ns.compact(self.params["camera"]).split(":", 1)[-1]
        path = capture.snapshot(
            camera,
            str(self.params.get("path") or "out/kitting_box.png"),
            boxes=boxes,
            title=f"{len(boxes)} parts kitted",
        )
        return self.success(f"{len(boxes)} kitted parts, snapshot {path}")


def _corners(wm: Any, element: str) -> Any:
    """The eight corners (world frame) of an element's box."""
    import numpy as np

    size = [float(wm.property(element, p) or 0.0) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    pose = wm.pose_of(element)
    signs = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    return np.array([pose.transform_point(tuple(s * np.asarray(size))) for s in signs])


class KittingCycle(CompoundSkill):
    description = KS + "KittingCycle"

    def expand(self) -> Node:
        pallet = {"pallet": "pallet"}
        both = {"pallet": "pallet", "order": "order"}

        def report(kind: str) -> Any:
            return skill(KS + "ReportToOperator", remap=both, kind=kind, label=f"report {kind.replace('_', ' ')}")

        return sequence(
            no_fail(sequence(skill(KS + "KitFull", remap={"order": "order"}), report("kit_full")), label="kit full?"),
            selector(
                sequence(  # a placement failed in an earlier cycle: the part is still in the gripper
                    skill(KS + "HoldingPart", remap={"part": "part"}),
                    skill(KS + "PlacePart", remap={"part": "part", "order": "order"}, label="place the held part"),
                    skill(KS + "ReturnHome", label="home"),
                    label="held part",
                ),
                sequence(
                    skill(KS + "DetectParts", remap={"camera": "workspace_camera", "pallet": "pallet"}, label="detect"),
                    skill(KS + "PalletEmpty", remap=pallet),
                    report("empty_pallet"),
                    label="empty pallet",
                ),
                sequence(
                    skill(KS + "PalletNotEmpty", remap=pallet),
                    skill(
                        KS + "LocalizePart",
                        remap={"camera": "wrist_camera", "pallet": "pallet", "order": "order", "part": "part"},
                        label="localize and verify",
                    ),
                    skill(KS + "PickPart", remap={"part": "part"}, label="pick"),
                    skill(KS + "PlacePart", remap={"part": "part", "order": "order"}, label="place"),
                    skill(KS + "ReturnHome", label="home"),
                    label="kit one part",
                ),
                sequence(
                    skill(KS + "WrongPartFound", remap=pallet),
                    report("wrong_part"),
                    skill(KS + "ReturnHome"),
                    label="wrong part",
                ),
                sequence(report("failure"), skill(KS + "ReturnHome", escape=True), label="failed step"),
                memory=True,
                label="outcome",
            ),
            label="kitting cycle",
        )


class ClearPallet(CompoundSkill):
    description = KS + "ClearPallet"

    def expand(self) -> Node:
        keys = {k: k for k in ("workspace_camera", "wrist_camera", "pallet", "order")}
        cycles = int(self.params.get("max_cycles") or 40)
        return sequence(
            repeat_until(
                sequence(
                    skill(KS + "PalletNotCleared", remap={"pallet": "pallet"}),
                    skill(KS + "KittingCycle", remap=keys),
                ),
                until="failure",
                max_repeats=cycles,
                label="cycles until the pallet is empty",
            ),
            skill(KS + "PalletCleared", remap={"pallet": "pallet"}, label="cleared?"),
            label="clear the pallet",
        )


SKILLS = (
    ReportToOperator,
    PalletEmpty,
    WrongPartFound,
    PalletNotCleared,
    PalletCleared,
    KitFull,
    HoldingPart,
    PalletNotEmpty,
    KittingCycle,
    ClearPallet,
    SnapshotKit,
)

"""The association step, the conclusion and the task as a query machine (seed 000, §IV-D, §IV-F).

:class:`AssociateTrusses` clusters the plant's tomato measurements into truss measurements and
stores the hypotheses of :mod:`skills.greenhouse.association` in the world model (alternatives
linked, in the core's hypothesis elements); the previous open hypotheses and unanchored truss
measurements are replaced, since a new association sees all measurements at once (smoothing, not
filtering). :class:`ConcludeTrusses` resolves a single complete hypothesis. :class:`LocalizeTrusses`
is Algorithm 1/2 as a behaviour tree whose every decision is a world-model query: scan (A),
associate, then as long as some open hypothesis misses a truss nobody searched for, look for it
(B) and associate again; conclude.
"""

from __future__ import annotations

import math

from skills.greenhouse import queries as q
from skills.greenhouse.association import enumerate_hypotheses, gnn_hypothesis
from skiros.skill import CompoundSkill, Outcome, Skill, repeat_until, sequence, skill
from skiros.skill.tree_spec import Node
from skiros.world.pose import Pose

SK = "http://skiros.dev/ontology/skills/greenhouse.owl#"
#: tomatoes farther than this from the stem axis are not this plant's concern (m)
PLANT_RADIUS = 0.4
RESOLVED, UNDETERMINED = "resolved", "undetermined"


class AssociateTrusses(Skill):
    description = SK + "AssociateTrusses"

    def tick(self) -> Outcome:
        wm, plant = self.wm, self.params["plant"]
        mode = str(self.params.get("mode") or "mht").lower()
        if mode not in ("mht", "gnn"):
            return self.failure(f"AssociateTrusses: mode must be 'mht' or 'gnn', not {mode!r}")
        try:
            perception = self.ctx.primitives.get("tomato_perception") if self.ctx.primitives else None
            if perception is None:
                raise LookupError("no primitives: AssociateTrusses needs the tomato_perception primitive")
            model = q.plant_model(wm, plant)
        except LookupError as exc:
            return self.failure(str(exc))
        frame = q.plant_frame(wm, plant)
        tomatoes = []
        for m in q.tomato_measurements(wm, plant):
            x, y, _ = frame.inverse().transform_point(wm.pose_of(m).position)
            if math.hypot(x, y) <= PLANT_RADIUS:
                tomatoes.append(wm.pose_of(m).position)
        clusters = perception.cluster(tomatoes)
        robot_frame = wm.parent_of(q.tomato_measurements(wm, plant)[0]) if tomatoes else wm.root
        with wm.transaction() as tx:
            for h in q.open_hypotheses(wm, plant):
                wm.hypotheses.reject(h)
            for m in q.truss_measurements(wm, plant):
                if not wm.related(m, q.MEASUREMENT_OF):
                    tx.remove_element(m)
            measurements = []
            for c in clusters:
                m = tx.add_element(q.TRUSS_MEASUREMENT, parent=robot_frame, relations=[(q.OF_PLANT, plant)])
                tx.set_pose(m, Pose(tuple(c.centre)), frame=wm.root)
                tx.set_property(m, q.TOMATO_COUNT, len(c.members))
                measurements.append(m)
        heights = q.measurement_heights(wm, plant, measurements)
        hyps = [gnn_hypothesis(heights, model)] if mode == "gnn" else enumerate_hypotheses(heights, model)
        created = wm.hypotheses.create_alternatives(
            [{measurements[i]: t for i, t in h.items()} for h in hyps], about=model.trusses
        )
        return self.success(f"{len(measurements)} trusses measured, {len(created)} hypotheses ({mode})")


class ConcludeTrusses(Skill):
    description = SK + "ConcludeTrusses"

    def tick(self) -> Outcome:
        wm, plant = self.wm, self.params["plant"]
        open_ = q.open_hypotheses(wm, plant)
        if len(open_) == 1 and not wm.hypotheses.missing_under(open_[0]):
            h = open_[0]
            pairs = ", ".join(f"{wm.ns.compact(t)} ← {wm.ns.compact(m)}" for m, t in wm.hypotheses.associations(h))
            wm.hypotheses.resolve(h, update_poses=True)
            with wm.transaction() as tx:
                tx.set_property(plant, q.CONCLUSION, RESOLVED)
            return self.success(f"{RESOLVED}: {wm.ns.compact(h)} ({pairs})")
        with wm.transaction() as tx:
            tx.set_property(plant, q.CONCLUSION, UNDETERMINED)
        missing = sorted({wm.ns.compact(t) for h in open_ for t in wm.hypotheses.missing_under(h)})
        note = f", missing under some: {', '.join(missing)}" if missing else ""
        return self.success(f"{UNDETERMINED}: {len(open_)} hypotheses left{note}")


class LocalizeTrusses(CompoundSkill):
    """For one plant, localize all trusses below the leaf-removal level."""

    description = SK + "LocalizeTrusses"

    def expand(self) -> Node:
        keys = {"plant": "plant"}
        assoc = {"plant": "plant", "mode": "mode"}
        return sequence(
            skill(SK + "ScanPlant", remap=keys, label="A: scan the plant"),
            skill(SK + "AssociateTrusses", remap=assoc, label="associate"),
            repeat_until(
                sequence(
                    skill(SK + "LookAroundTruss", remap=keys, label="B: look for a missing truss"),
                    skill(SK + "AssociateTrusses", remap=assoc, label="associate again"),
                ),
                until="failure",
                max_repeats=12,
                label="test the hypotheses",
            ),
            skill(SK + "ConcludeTrusses", remap=keys, label="conclude"),
        )


SKILLS = (AssociateTrusses, ConcludeTrusses, LocalizeTrusses)

__all__ = ["RESOLVED", "SKILLS", "UNDETERMINED", "AssociateTrusses", "ConcludeTrusses", "LocalizeTrusses"]

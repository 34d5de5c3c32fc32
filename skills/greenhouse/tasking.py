"""The association step, the conclusion and the task as a query machine (seed 000, §IV-D, §IV-F).

:class:`AssociateTrusses` clusters the plant's tomato measurements into truss measurements (a
cluster of more tomatoes than a truss carries split, the pieces of one truss joined:
:mod:`skills.greenhouse.structure`) and stores the hypotheses of :mod:`skills.greenhouse.association`
in the world model (alternatives linked, in the core's hypothesis elements); the previous open
hypotheses and unanchored truss measurements are replaced, since a new association sees all
measurements at once (smoothing, not filtering). A truss measurement beyond every model truss's
reach (a neighbour plant's) takes part in no hypothesis. :class:`ConcludeTrusses` resolves a single
complete hypothesis, and says so when the plant contradicts its model (a truss within reach of the
stem that no hypothesis explains: the scene's plant type is not this plant's).
:class:`LocalizeTrusses` is Algorithm 1/2 as a behaviour tree whose every decision is a world-model
query: scan (A), associate, then as long as some open hypothesis misses a truss nobody searched
for, look for it (B) and associate again; conclude.
"""

from __future__ import annotations

import math

import numpy as np

from skills.greenhouse import queries as q
from skills.greenhouse.association import enumerate_hypotheses, gnn_hypothesis, within_reach
from skills.greenhouse.structure import ChainLimits, join_fragments, split_chains
from skiros.skill import CompoundSkill, Outcome, Skill, repeat_until, sequence, skill
from skiros.skill.tree_spec import Node
from skiros.world import WorldModel
from skiros.world.pose import Pose

SK = "http://skiros.dev/ontology/skills/greenhouse.owl#"
#: tomatoes farther than this from the stem axis are outside the scan's region of interest (m): about
#: the half-width the camera sees at the scan's standoff; the trusses' reach decides which are this plant's
PLANT_RADIUS = 0.4
#: tomato tracks a truss may show beyond its plant type's count: a tomato seen twice (two tracks a
#: little apart) is not yet a second truss
DUPLICATE_TRACKS = 2
RESOLVED, UNDETERMINED, CONTRADICTED = "resolved", "undetermined", "contradicted"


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
        tomatoes, local = [], []
        for m in q.tomato_measurements(wm, plant):
            position = wm.pose_of(m).position
            x, y, z = frame.inverse().transform_point(position)
            if math.hypot(x, y) <= PLANT_RADIUS:
                tomatoes.append(position)
                local.append((x, y, z))
        most = model.max_tomatoes + DUPLICATE_TRACKS if model.max_tomatoes is not None else None
        groups = [list(c.members) for c in perception.cluster(tomatoes, most)]
        if model.reach and most is not None:  # a truss is one chain of tomatoes off its stem
            axis = next(iter(model.reach.values())).axis
            limits = ChainLimits(tomatoes=most)
            groups = join_fragments(local, split_chains(local, groups, axis, limits), axis, limits)
        clusters = [(np.mean([tomatoes[i] for i in g], axis=0), len(g)) for g in groups]
        robot_frame = wm.parent_of(q.tomato_measurements(wm, plant)[0]) if tomatoes else wm.root
        with wm.transaction() as tx:
            for h in q.open_hypotheses(wm, plant):
                wm.hypotheses.reject(h)
            for m in q.truss_measurements(wm, plant):
                if not wm.related(m, q.MEASUREMENT_OF):
                    tx.remove_element(m)
            measurements = []
            for centre, count in sorted(clusters, key=lambda c: float(c[0][2])):
                m = tx.add_element(q.TRUSS_MEASUREMENT, parent=robot_frame, relations=[(q.OF_PLANT, plant)])
                tx.set_pose(m, Pose(tuple(float(c) for c in centre)), frame=wm.root)  # type: ignore[arg-type]
                tx.set_property(m, q.TOMATO_COUNT, count)
                measurements.append(m)
        heights = q.measurement_heights(wm, plant, measurements)
        xy = q.measurement_positions(wm, plant, measurements)
        hyps = [gnn_hypothesis(heights, model, xy=xy)] if mode == "gnn" else enumerate_hypotheses(heights, model, xy=xy)
        created = wm.hypotheses.create_alternatives(
            [{measurements[i]: t for i, t in h.items()} for h in hyps], about=model.trusses
        )
        others = len(measurements) - sum(within_reach(model, xy, len(measurements)))
        note = f" ({others} beyond the reach of this plant's stem)" if others and model.reach else ""
        return self.success(f"{len(measurements)} trusses measured{note}, {len(created)} hypotheses ({mode})")


def unexplained(wm: WorldModel, plant: str, open_: list[str]) -> list[str]:
    """The plant's unanchored truss measurements that hang within reach of its stem and that no open
    hypothesis associates: trusses of this plant its model cannot explain. None without a reach in
    the model (then a measurement nobody explains may be another plant's, seed 000's situation 3)."""
    model = q.plant_model(wm, plant)
    if not model.reach:
        return []
    current = [m for m in q.truss_measurements(wm, plant) if not wm.related(m, q.MEASUREMENT_OF)]
    inside = within_reach(model, q.measurement_positions(wm, plant, current), len(current))
    explained = {m for h in open_ for m, _ in wm.hypotheses.associations(h)}
    return [m for m, ok in zip(current, inside, strict=True) if ok and m not in explained]


class ConcludeTrusses(Skill):
    description = SK + "ConcludeTrusses"

    def tick(self) -> Outcome:
        wm, plant = self.wm, self.params["plant"]
        open_ = q.open_hypotheses(wm, plant)
        try:
            extra = unexplained(wm, plant, open_)
        except LookupError as exc:
            return self.failure(str(exc))
        if extra:
            with wm.transaction() as tx:
                tx.set_property(plant, q.CONCLUSION, CONTRADICTED)
            frame = q.plant_frame(wm, plant).inverse()
            where = ", ".join(
                f"{wm.ns.compact(m)} at z = {frame.transform_point(wm.pose_of(m).position)[2]:.2f} m" for m in extra
            )
            n = len(q.plant_model(wm, plant).trusses)
            verb, pronoun = ("hangs", "it") if len(extra) == 1 else ("hang", "them")
            return self.failure(
                f"{CONTRADICTED}: {wm.ns.compact(plant)} does not fit its model — {where} {verb} within reach of "
                f"its stem but no hypothesis of the {n}-truss model explains {pronoun}: the scene's plant type is not "
                f"this plant's (check the scene, or the simulated plant's trusses and spacing)"
            )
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

__all__ = [
    "CONTRADICTED",
    "RESOLVED",
    "SKILLS",
    "UNDETERMINED",
    "AssociateTrusses",
    "ConcludeTrusses",
    "LocalizeTrusses",
    "unexplained",
]

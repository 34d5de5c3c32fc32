"""The navigation skills of seed 001 and their compound, ``nav:NavigateByCommand``.

    ParseCommand                    the TBS command → a nav:Command element (its structure, the start pose)
    repeat until the goal is reached (a check answered no ends it):
        NotAtGoal                   fails (answered no) once the robot stands in the goal region of a real object
        PerceiveTown                LADAR + laser + camera → detections (labels fused), walls; the grid map
        PredictBuildings            wall outlines → buildings completed from templates (§6.1), confirmed or dropped
        GroundCommand               grounding (§7.2); a predicted goal object when confidence is low (§6.2);
                                    predictions confirmed by a detection or dropped when seen empty
        PlanPath                    weighted cost map (obstacles, predictions, the constraint's preference, cover)
        DriveAlongPath              a stretch of the path, then back to perceiving (continuous re-planning)
    AtGoal                          the robot is in the goal region

Every decision reads the world model; the grid map lives in the ``navigation_map`` primitive.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy.ndimage import binary_dilation

from skills.navigation import town_model as tm
from skills.navigation.grammar import Command, CommandError, ObjectRef, parse_command
from skills.navigation.grounding import (
    Viewpoint,
    best,
    ground,
    joint,
    predict_location,
    relation_probability,
    salient,
)
from skills.navigation.relations import RelationModels
from skills.navigation.town_model import NAV, Candidate, P
from skiros.skill import CompoundSkill, Outcome, Skill, repeat_until, sequence, skill
from skiros.skill.tree_spec import Node
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

NS = "http://skiros.dev/ontology/skills/navigation.owl#"
DEFAULT_MODELS = "out/navigation"
#: goal-object confidence under which the command is taken to be inconsistent with the world model
CONFIDENCE = 0.5
#: predictions from the command dropped before the best real answer above LAST_RESORT is taken
MAX_DROPS = 3
LAST_RESORT = 0.25
#: a command prediction is confirmed by a real object grounding the goal this close to it (m: the predicted
#: place is the best one of a region up to 15 m deep, a pose within it is a region's, seed 001 §6.2); farther,
#: it was wrong about where (superseded: removed, counted apart from confirmed and dropped)
CONFIRM_RADIUS = 6.0
#: the goal point is reached within this (m)
GOAL_RADIUS = 0.75


def _primitives(s: Skill | CompoundSkill, *names: str) -> list[Any]:
    if s.ctx.primitives is None:
        raise LookupError(f"{type(s).__name__} needs the robot's primitives ({', '.join(names)})")
    return [s.ctx.primitives.get(n) for n in names]


def _models(folder: str) -> RelationModels:
    return RelationModels.load(Path(folder) / "relations.json")


class ParseCommand(Skill):
    description = NS + "ParseCommand"

    def tick(self) -> Outcome:
        wm = self.wm
        order = self.params.get("order")
        text = wm.property(order, P["text"]) if order else self.params.get("command")
        if not text:
            where = f"the order {wm.ns.compact(order)} has no nav:text" if order else "no command text or order"
            return self.failure(where)
        try:
            command = parse_command(str(text))
            (nav_map,) = _primitives(self, "navigation_map")
        except (CommandError, LookupError) as exc:
            return self.failure(str(exc))
        pose = nav_map.pose()
        x, y, yaw = pose.position[0], pose.position[1], pose.rpy()[2]
        with wm.transaction() as tx:
            for old in wm.instances_of(tm.COMMAND):
                if old != order and wm.property(old, P["commandState"]) not in ("reached", "failed"):
                    tx.set_property(old, P["commandState"], "failed")
            c = order or tx.add_element(tm.COMMAND, label=command.describe())
            tx.set_property(c, P["text"], str(text))
            tx.set_property(c, P["commandReached"], False)
            tx.set_property(c, P["structure"], command.to_json())
            tx.set_property(c, P["startPose"], f"{x:.3f} {y:.3f} {yaw:.4f}")
            tx.set_property(c, P["commandState"], "given")
            tx.set_property(c, P["replans"], 0)
        return self.success(command.describe())


class _CommandSkill(Skill):
    """A skill working on the active command."""

    def command(self) -> tuple[str, Command]:
        c = tm.active_command(self.wm)
        if c is None:
            raise LookupError("no active command (run nav:ParseCommand first)")
        return c, Command.from_json(str(self.wm.property(c, P["structure"])))

    def map_command_and_models(self) -> tuple[Any, str, Command, Any]:
        """The navigation map primitive, the active command (element, parse) and the learned models;
        LookupError, FileNotFoundError or ValueError says which is missing."""
        (nav_map,) = _primitives(self, "navigation_map")
        command, parsed = self.command()
        return nav_map, command, parsed, _models(str(self.params.get("models") or DEFAULT_MODELS))

    def robot_xy(self) -> tuple[float, float]:
        p = self.wm.pose_of(self.params["robot"]).position
        return float(p[0]), float(p[1])


class NotAtGoal(_CommandSkill):
    description = NS + "NotAtGoal"

    def tick(self) -> Outcome:
        try:
            c, _ = self.command()
        except LookupError as exc:
            return self.failure(str(exc))
        reached, why = at_goal(self.wm, c, self.robot_xy())
        return self.failure(f"at the goal: {why}") if reached else self.success(why)


class AtGoal(_CommandSkill):
    description = NS + "AtGoal"

    def tick(self) -> Outcome:
        wm = self.wm
        found = [c for c in wm.instances_of(tm.COMMAND)]
        if not found:
            return self.failure("no command")
        c = tm.active_command(wm) or found[-1]
        reached, why = at_goal(wm, c, self.robot_xy())
        with wm.transaction() as tx:
            tx.set_property(c, P["commandState"], "reached" if reached else "failed")
            tx.set_property(c, P["commandReached"], reached)
        return self.success(why) if reached else self.failure(f"not at the goal: {why}")


def at_goal(wm: Any, command: str, robot: tuple[float, float]) -> tuple[bool, str]:
    """Whether the robot stands in the command's goal region, grounded on a real object."""
    regions = [g for g in wm.related_to(P["forCommand"], command) if wm.is_a(g, tm.GOAL_REGION)]
    if not regions:
        return False, "no goal region yet"
    g = regions[0]
    gx, gy = tm.xy(wm, g)
    radius = float(wm.property(g, P["radius"]) or 1.0)
    structure = wm.property(command, P["structure"])
    around = structure is not None and any(
        r.relation == "around" for r in Command.from_json(str(structure)).action_constraints
    )
    if around and not passed_by(wm, command):
        return False, "not yet by the landmark it should stay around"
    goal = wm.related(command, P["goalObject"])
    if not goal and wm.property(command, P["commandState"]) != "grounded":
        return False, "exploring"
    if goal and tm.state_of(wm, goal[0]) == "open" and wm.property(goal[0], P["origin"]) == "command":
        return False, f"the goal {wm.ns.compact(goal[0])} is still a prediction"
    d = math.dist(robot, (gx, gy))
    if d <= radius:
        return True, f"{d:.1f} m from the goal point"
    return False, f"{d:.1f} m to the goal"


class PerceiveTown(_CommandSkill):
    description = NS + "PerceiveTown"

    def tick(self) -> Outcome:
        try:
            perception, nav_map = _primitives(self, "town_perception", "navigation_map")
            perception.model_path = Path(str(self.params.get("models") or DEFAULT_MODELS)) / "scene_classifier.npz"
            obs = perception.perceive()
        except LookupError as exc:
            return self.failure(str(exc))
        nav_map.integrate(obs.ladar, obs.laser)
        wm, robot = self.wm, self.params["robot"]
        scene = tm.scene_of(wm, robot)
        labels = perception.classifier.labels
        classes = ("wall", "traffic_barrel", "car", "gas_pump", "fire_hydrant")
        likelihood = perception.classifier.confusion[[labels.index(k) for k in classes]]
        existing = [(d, tm.xy(wm, d)) for d in wm.instances_of(tm.DETECTION)]
        pose = nav_map.pose()
        new, updated = 0, 0
        with wm.transaction() as tx:
            tx.set_pose(
                robot,
                Pose.from_xyz_rpy(pose.position[0], pose.position[1], 0.0, 0.0, 0.0, pose.rpy()[2]),
                frame=wm.root,
            )
            for o in obs.objects:
                top = classes[int(np.argmax(o.posterior))]
                gate = 2.5 if top == "car" else 1.2
                match = min(existing, key=lambda e: math.dist(e[1], o.centre), default=None)
                counts = np.asarray(o.label_counts)
                if match is not None and math.dist(match[1], o.centre) <= gate:
                    d = match[0]
                    old = tm.parse_labels(wm.property(d, P["labelCounts"]))
                    counts = counts + np.array([old.get(k, 0.0) for k in labels])
                    n = int(wm.property(d, P["detections"]) or 1) + 1
                    w = 1.0 / n
                    x = (1 - w) * match[1][0] + w * o.centre[0]
                    y = (1 - w) * match[1][1] + w * o.centre[1]
                    updated += 1
                else:
                    d = tx.add_element(tm.DETECTION, parent=scene)
                    n, (x, y) = 1, o.centre
                    new += 1
                post = _naive_bayes(counts, likelihood, perception.params.evidence_weight, n)
                tx.set_pose(d, Pose((x, y, 0.0)), frame=wm.root)
                tx.set_property(d, P["labelCounts"], tm.labels_text(dict(zip(labels, counts, strict=True))))
                tx.set_property(d, P["labelDistribution"], tm.labels_text(dict(zip(classes, post, strict=True))))
                tx.set_property(d, P["detections"], n)
                tx.set_property(d, ns.SKIROS + "timestamp", float(obs.stamp))
        self._merge_walls(obs.walls)
        return self.success(
            f"{len(obs.objects)} objects ({new} new), {len(obs.walls)} wall pieces, {obs.seconds['total'] * 1000:.0f} ms"
        )

    def _merge_walls(self, pieces: list[Any]) -> None:
        if not pieces:
            return
        (templates,) = _primitives(self, "building_templates")
        wm = self.wm
        known = tm.walls(wm)
        merged = templates.merge([templates.wall(a, b, n) for _, a, b, n in known], pieces)
        scene = tm.scene_of(wm, self.params["robot"])
        old = {(tuple(np.round(a, 3)), tuple(np.round(b, 3))): e for e, a, b, _ in known}
        new = {(tuple(np.round(w.a, 3)), tuple(np.round(w.b, 3))): w for w in merged}
        with wm.transaction() as tx:
            for key, e in old.items():
                if key not in new:
                    tx.remove_element(e)
            for key, w in new.items():
                if key in old:
                    continue
                e = tx.add_element(tm.WALL, parent=scene)
                mid = ((w.a[0] + w.b[0]) / 2, (w.a[1] + w.b[1]) / 2)
                tx.set_pose(e, Pose((mid[0], mid[1], 0.0)), frame=wm.root)
                tx.set_property(e, P["outline"], tm.points_text(np.array([w.a, w.b])))
                tx.set_property(e, P["detections"], int(w.support))


def _naive_bayes(counts: np.ndarray, likelihood: np.ndarray, weight: float, frames: int) -> np.ndarray:
    """p(class | labels) ∝ Π p(l | class)^(weight / frames^½) from a uniform prior."""
    log = (weight / math.sqrt(max(frames, 1))) * (np.log(likelihood) @ counts)
    log -= log.max()
    post = np.exp(log)
    return post / post.sum()


class PredictBuildings(_CommandSkill):
    description = NS + "PredictBuildings"

    def tick(self) -> Outcome:
        try:
            templates, nav_map = _primitives(self, "building_templates", "navigation_map")
            command, _ = self.command()
        except LookupError as exc:
            return self.failure(str(exc))
        if str(self.params.get("strategy") or "predict") == "explore":
            return self.success("no predictions (explore until landmarks are seen)")
        wm = self.wm
        known = tm.walls(wm)
        walls = [templates.wall(a, b, n) for _, a, b, n in known]
        robot = self.robot_xy()
        buildings = [
            b
            for b in wm.instances_of(tm.BUILDING)
            if tm.state_of(wm, b) in ("open", "accepted") and wm.property(b, P["origin"]) != "command"
        ]
        outlines = {b: tm.parse_points(wm.property(b, P["outline"])) for b in buildings}
        made, confirmed, dropped, revised = 0, 0, 0, 0
        groups = []
        for group, corners in templates.groups(walls):
            ws = [walls[i] for i in group]
            length = sum(w.length for w in ws)
            gap = min(float(w.distance(np.array([robot]))[0]) for w in ws)
            if length >= 2.5 and gap <= 35.0:
                # the most informative clusters first (seed 001 §6.1: size, corners, distance)
                groups.append((length + 3.0 * corners - 0.3 * gap, ws))
        groups.sort(key=lambda item: -item[0])
        for _, ws in groups[:4]:
            pairs = [(w.a, w.b) for w in ws]
            mine = [b for b, o in outlines.items() if templates.coverage(pairs, o) > 0 and _touches(ws, o)]
            if mine:
                b = mine[0]
                error = templates.error(pairs, outlines[b])
                free = nav_map.free_share(_sample(outlines[b]))
                if error > 0.6 or free > 0.25:
                    why = f"walls off its outline (error {error:.2f} m², {free:.0%} seen free)"
                    fit = templates.match(pairs, robot, nav_map.free_share)
                    if (
                        fit is not None and fit.error <= 0.5 and fit.free_share <= 0.2
                    ):  # within what a kept one may show
                        # the walls still make a building, of another shape: the same hypothesis, revised
                        self._revise(command, b, fit, why)
                        outlines[b] = fit.outline
                        revised += 1
                    else:  # no template explains the walls any more: the prediction cannot stand
                        self._drop(command, b, why)
                        dropped += 1
                elif tm.state_of(wm, b) == "open":
                    cov = templates.coverage(pairs, outlines[b])
                    if cov >= float(wm.property(b, ns.SKIROS + "confidence") or 1.0) + 0.2:
                        h = tm.hypothesis_of(wm, b)
                        if h is not None:
                            wm.hypotheses.resolve(h)
                        _outcome(wm, command, f"confirmed {wm.ns.compact(b)} (building, {cov:.0%} of its outline seen)")
                        confirmed += 1
                    continue
                else:
                    continue
            fit = templates.match(pairs, robot, nav_map.free_share)
            if fit is None or fit.error > 0.5 or fit.free_share > 0.15:
                continue  # no template fits what was seen (nor what was seen free)
            cov = templates.coverage(pairs, fit.outline)
            scene = tm.scene_of(wm, self.params["robot"])
            with wm.transaction() as tx:
                b = tx.add_element(tm.BUILDING, parent=scene, label=f"building ({fit.template})")
                cx, cy = fit.centre
                tx.set_pose(b, Pose((cx, cy, 0.0)), frame=wm.root)
                tx.set_property(b, P["outline"], tm.points_text(fit.outline))
                tx.set_property(b, P["labelDistribution"], "building 1")
                tx.set_property(b, P["origin"], "building template")
                tx.set_property(b, P["template"], fit.template)
                tx.set_property(b, P["fitError"], round(float(fit.error), 4))
                tx.set_property(b, ns.SKIROS + "confidence", round(cov, 3))
                tx.relate(b, P["forCommand"], command)
                wm.hypotheses.create(
                    {}, about=[b], confidence=round(cov, 3), label=f"{fit.template} from {len(ws)} walls"
                )
            outlines[b] = fit.outline
            made += 1
        return self.success(f"{made} buildings predicted, {confirmed} confirmed, {revised} revised, {dropped} dropped")

    def _revise(self, command: str, b: str, fit: Any, why: str) -> None:
        """A new outline for a predicted (open) building whose walls another template fits better."""
        wm = self.wm
        with wm.transaction() as tx:
            cx, cy = fit.centre
            tx.set_pose(b, Pose((cx, cy, 0.0)), frame=wm.root)
            tx.set_property(b, P["outline"], tm.points_text(fit.outline))
            tx.set_property(b, P["template"], fit.template)
            tx.set_property(b, P["fitError"], round(float(fit.error), 4))
        if tm.state_of(wm, b) == "open":
            _outcome(wm, command, f"revised {wm.ns.compact(b)} (building: {why}; now {fit.template})")

    def _drop(self, command: str, b: str, why: str) -> None:
        wm = self.wm
        h = tm.hypothesis_of(wm, b)
        was_open = tm.state_of(wm, b) == "open"
        if was_open:
            _outcome(wm, command, f"dropped {wm.ns.compact(b)} (building: {why})")
        with wm.transaction() as tx:
            if h is not None:
                wm.hypotheses.reject(h)
            tx.remove_element(b)


def _touches(walls: list[Any], outline: np.ndarray) -> bool:
    pts = np.concatenate([w.sample(0.5) for w in walls])
    from skills.navigation.semantics import Footprint

    return float(np.median(Footprint(outline).distance(pts))) < 1.0 or bool(
        (np.min(np.linalg.norm(pts[:, None] - outline[None], axis=-1), axis=1) < 3.0).any()
    )


def _sample(outline: np.ndarray, step: float = 0.5) -> np.ndarray:
    out = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        n = max(1, int(math.dist(a, b) / step))
        out.append(a + (np.arange(n)[:, None] / n) * (b - a))
    return np.concatenate(out)


def _outcome(wm: Any, command: str, text: str) -> None:
    """Append a prediction's outcome to the command's record ('confirmed …' / 'revised …' / 'dropped …', in order)."""
    old = wm.property(command, P["predictionOutcome"])
    with wm.transaction() as tx:
        tx.set_property(command, P["predictionOutcome"], f"{old} | {text}" if old else text)


class GroundCommand(_CommandSkill):
    description = NS + "GroundCommand"

    def tick(self) -> Outcome:
        try:
            nav_map, command, parsed, models = self.map_command_and_models()
        except (LookupError, FileNotFoundError, ValueError) as exc:
            return self.failure(str(exc))
        wm = self.wm
        start = tm.command_start(wm, command)
        view = Viewpoint(*start)
        mode = str(self.params.get("strategy") or "predict")
        note = self._update_predictions(command, parsed, models, view, nav_map)
        pool = tm.candidates(wm, start)
        target = parsed.goal.target
        if mode == "labels":
            target = ObjectRef(target.label, target.definite)
        scores = ground(target, pool, models, view)
        _, confidence = best(scores)
        outlines = [
            tm.parse_points(wm.property(b, P["outline"]))
            for b in wm.instances_of(tm.BUILDING)
            if tm.state_of(wm, b) in ("open", "accepted")
        ]
        cost = nav_map.cost_map(predicted_outlines=outlines, keep_free=[self.robot_xy()])
        field = nav_map.cost_field(cost, self.robot_xy())
        predicted = ""
        tries = len(_dropped_points(wm, command))
        if parsed.goal.region is None and confidence < CONFIDENCE and mode != "explore" and tries < MAX_DROPS:
            spot = self._predict(command, target, pool, models, view, nav_map, field.cumulative)
            if spot:
                predicted = f"; predicted {spot}"
                pool = tm.candidates(wm, start)
                scores = ground(target, pool, models, view)
                _, confidence = best(scores)
        by_id = {c.id: c for c in pool}
        landmark_scores = None
        action = parsed.action_constraints[0] if parsed.action_constraints else None
        if action is not None:
            landmark_scores = ground(action.landmark, pool, models, view)
            if action.landmark.definite and not action.landmark.constraints:
                landmark_scores = salient(landmark_scores, {c.id: c for c in pool}, view)

        def path_cost(g: str, a: str | None) -> float:
            point = goal_point(by_id[g], parsed.goal.region, models, view, nav_map.frame, field.cumulative)
            return float(field.cost_at(np.array([point]))[0]) if point is not None else math.inf

        # after MAX_DROPS predictions came to nothing, the best real answer will do, if it is fair
        floor = CONFIDENCE if tries < MAX_DROPS or mode == "explore" else LAST_RESORT
        good = {k: v for k, v in scores.items() if v >= floor}
        pair = joint(good, landmark_scores, path_cost) if good else None
        if pair is None or pair.goal is None:
            why = f"no {target.label.replace('_', ' ')} grounds the goal (best {confidence:.2f})"
            return self._explore(command, parsed, pool, models, view, nav_map, field, f"{why}{note}")
        g = by_id[pair.goal]
        point = goal_point(g, parsed.goal.region, models, view, nav_map.frame, field.cumulative)
        if point is None:
            why = f"no reachable goal at {wm.ns.compact(g.id) if g.kind != 'robot' else 'the robot'}"
            return self._explore(command, parsed, pool, models, view, nav_map, field, f"{why}{note}")
        radius = GOAL_RADIUS
        self._write(command, g, pair.landmark, point, radius, pair.confidence, parsed)
        what = wm.ns.compact(g.id) if g.kind != "robot" else "robot"
        state = "a prediction" if g.predicted else ("confirmed" if g.kind == "prediction" else g.kind)
        return self.success(f"goal {what} ({state}, confidence {pair.confidence:.2f}){predicted}{note}")

    def _explore(
        self,
        command: str,
        parsed: Command,
        pool: list[Candidate],
        models: RelationModels,
        view: Viewpoint,
        nav_map: Any,
        field: Any,
        why: str,
    ) -> Outcome:
        """No grounding: go to the frontier of the seen space (free cells beside unseen ones) that is
        cheapest to reach and nearest the command's innermost landmark, to see more there."""
        anchor = _innermost(parsed.goal.target)
        lid, score = best(ground(anchor, pool, models, view)) if anchor is not parsed.goal.target else (None, 0.0)
        by_id = {c.id: c for c in pool}
        if lid is not None and score >= 0.2:
            focus = by_id[lid].centre
        else:
            focus = np.array([view.x + 15.0 * math.cos(view.yaw), view.y + 15.0 * math.sin(view.yaw)])
        grid = nav_map.grid
        frame = nav_map.frame
        frontier = grid.free() & binary_dilation(~grid.seen())
        frontier &= np.isfinite(field.cumulative)
        cells = frame.mesh()
        robot = np.asarray(self.robot_xy())
        away = np.linalg.norm(cells - robot, axis=-1) > 3.0
        frontier &= away
        if not frontier.any():
            point = (float(focus[0]), float(focus[1]))
        else:
            rows, cols = np.nonzero(frontier)
            pts = cells[rows, cols]
            value = field.cumulative[rows, cols] + 1.0 * np.linalg.norm(pts - focus, axis=1)
            k = int(np.argmin(value))
            point = (float(pts[k, 0]), float(pts[k, 1]))
        self._write(command, None, None, point, 1.0, 0.0, None)
        return self.success(f"exploring toward ({point[0]:.1f}, {point[1]:.1f}): {why}")

    def _write(
        self,
        command: str,
        goal: Candidate | None,
        landmark: str | None,
        point: tuple[float, float],
        radius: float,
        conf: float,
        parsed: Command | None,
    ) -> None:
        wm = self.wm
        scene = tm.scene_of(wm, self.params["robot"])
        regions = [g for g in wm.related_to(P["forCommand"], command) if wm.is_a(g, tm.GOAL_REGION)]
        with wm.transaction() as tx:
            region = regions[0] if regions else tx.add_element(tm.GOAL_REGION, parent=scene, label="goal region")
            tx.set_pose(region, Pose((float(point[0]), float(point[1]), 0.0)), frame=wm.root)
            tx.set_property(region, P["radius"], float(radius))
            if not regions:
                tx.relate(region, P["forCommand"], command)
            for prop in ("goalObject", "constraintLandmark"):
                for old in wm.related(command, P[prop]):
                    tx.unrelate(command, P[prop], old)
            if goal is not None and goal.kind != "robot":
                tx.relate(command, P["goalObject"], goal.id)
            if landmark is not None and landmark != "robot":
                tx.relate(command, P["constraintLandmark"], landmark)
            data = {
                "goal": goal.id if goal else None,
                "landmark": landmark,
                "confidence": round(conf, 3),
                "point": [round(point[0], 2), round(point[1], 2)],
            }
            tx.set_property(command, P["grounding"], json.dumps(data))
            tx.set_property(command, P["commandState"], "grounded" if goal is not None else "exploring")

    def _predict(
        self,
        command: str,
        target: ObjectRef,
        pool: list[Candidate],
        models: RelationModels,
        view: Viewpoint,
        nav_map: Any,
        reachable: np.ndarray,
    ) -> str:
        wm = self.wm
        if any(
            tm.state_of(wm, o) == "open"
            for o in wm.related_to(P["forCommand"], command)
            if not wm.is_a(o, tm.BUILDING) and wm.is_a(o, tm.TOWN_OBJECT)
        ):
            return ""
        frame = nav_map.frame
        grid = nav_map.grid
        cells = frame.mesh().reshape(-1, 2)
        free = grid.passes.reshape(-1) >= 4
        outlines = [
            tm.parse_points(wm.property(b, P["outline"]))
            for b in wm.instances_of(tm.BUILDING)
            if tm.state_of(wm, b) in ("open", "accepted")
        ]
        # not seen free, in the open (a metre from anything seen, outside predicted buildings), and reachable
        allowed = ~free & np.isfinite(reachable.reshape(-1))
        margin = 4.5 if target.label == "building" else 1.0  # room for the object's footprint
        allowed &= nav_map.open_cells(margin).reshape(-1) & ~nav_map.inside(outlines).reshape(-1)
        for gone in _dropped_points(wm, command):
            allowed &= np.linalg.norm(cells - gone, axis=1) > (9.0 if target.label == "building" else 4.0)
        spot, p = predict_location(
            target, pool, models, view, cells, allowed, extent=4.0 if target.label == "building" else 0.0
        )
        if spot is None or p < 0.3:
            return ""
        scene = tm.scene_of(wm, self.params["robot"])
        with wm.transaction() as tx:
            o = tx.add_element(
                tm.CLASS_OF.get(target.label, tm.TOWN_OBJECT),
                parent=scene,
                label=f"predicted {target.label.replace('_', ' ')}",
            )
            tx.set_pose(o, Pose((float(spot[0]), float(spot[1]), 0.0)), frame=wm.root)
            tx.set_property(o, P["labelDistribution"], f"{target.label} 0.9")
            tx.set_property(o, P["origin"], "command")
            if target.label == "building":  # a typical footprint, so that it can be planned around and checked
                square = np.array([[4.0, 4.0], [-4.0, 4.0], [-4.0, -4.0], [4.0, -4.0]]) + spot
                tx.set_property(o, P["outline"], tm.points_text(square))
            tx.relate(o, P["forCommand"], command)
            wm.hypotheses.create(
                {}, about=[o], confidence=round(p, 3), label=f"a {target.label} where the command says"
            )
        return f"{wm.ns.compact(o)} at ({spot[0]:.1f}, {spot[1]:.1f})"

    def _update_predictions(
        self, command: str, parsed: Command, models: RelationModels, view: Viewpoint, nav_map: Any
    ) -> str:
        """Confirm a command prediction when a real object grounds the goal; drop it when its place is in view and empty."""
        wm = self.wm
        notes = []
        preds = [
            o
            for o in wm.related_to(P["forCommand"], command)
            if wm.is_a(o, tm.TOWN_OBJECT) and wm.property(o, P["origin"]) == "command" and tm.state_of(wm, o) == "open"
        ]
        if not preds:
            return ""
        target = parsed.goal.target
        pool = [c for c in tm.candidates(wm, tm.command_start(wm, command)) if c.kind != "prediction"]
        real = {k: v for k, v in ground(target, pool, models, view).items() if v >= CONFIDENCE and k != "robot"}
        by_id = {c.id: c for c in pool}
        cam = wm.instances_of(NAV + "RGBCamera")
        for o in preds:
            h = tm.hypothesis_of(wm, o)
            if h is None:
                continue
            spot = tm.xy(wm, o)
            if real:
                d = max(real, key=lambda k: real[k])
                off = float(by_id[d].footprint.distance(np.array([spot]))[0])
                if off > CONFIRM_RADIUS:  # the goal is elsewhere: the prediction was wrong, not confirmed
                    x, y = spot
                    _outcome(
                        wm,
                        command,
                        f"superseded {wm.ns.compact(o)} at {x:.1f} {y:.1f} (the goal found {off:.1f} m away:"
                        f" {wm.ns.compact(d)})",
                    )
                    with wm.transaction() as tx:
                        wm.hypotheses.reject(h)
                        tx.remove_element(o)
                    notes.append(f"superseded {wm.ns.compact(o)}")
                    continue
            if real and wm.is_a(o, tm.BUILDING):  # confirmed by a building completed from walls: it stands in
                _outcome(wm, command, f"confirmed {wm.ns.compact(o)} by {wm.ns.compact(d)}")
                with wm.transaction() as tx:
                    wm.hypotheses.resolve(h)
                    tx.remove_element(o)
                notes.append(f"confirmed {wm.ns.compact(o)}")
                continue
            if real:
                with wm.transaction() as tx:
                    a = tx.add_element(ns.ASSOCIATION)
                    tx.relate(a, ns.ASSOCIATED_MEASUREMENT, d)
                    tx.relate(a, ns.ASSOCIATED_OBJECT, o)
                    tx.relate(a, ns.UNDER_HYPOTHESIS, h)
                wm.hypotheses.resolve(h, update_poses=True)
                with wm.transaction() as tx:
                    tx.set_property(o, P["labelDistribution"], wm.property(d, P["labelDistribution"]))
                _outcome(wm, command, f"confirmed {wm.ns.compact(o)} by {wm.ns.compact(d)}")
                notes.append(f"confirmed {wm.ns.compact(o)}")
                continue
            sensor = wm.pose_of(cam[0]) if cam else nav_map.pose()
            if wm.is_a(o, tm.BUILDING):  # a building where the command says: dropped once its place is seen free
                outline = tm.parse_points(wm.property(o, P["outline"]))
                if nav_map.free_share(_sample(outline, 1.0)) > 0.4:
                    x, y = spot
                    _outcome(wm, command, f"dropped {wm.ns.compact(o)} at {x:.1f} {y:.1f} (its place seen free)")
                    with wm.transaction() as tx:
                        wm.hypotheses.reject(h)
                        tx.remove_element(o)
                    notes.append(f"dropped {wm.ns.compact(o)}")
                continue
            close = math.dist(spot, self.robot_xy()) <= 3.0 and not nav_map.occupied_near(spot, 1.0)
            if close:  # beside it: the laser would return from anything standing there
                x, y = spot
                _outcome(wm, command, f"dropped {wm.ns.compact(o)} at {x:.1f} {y:.1f} (beside it, nothing there)")
                with wm.transaction() as tx:
                    wm.hypotheses.reject(h)
                    tx.remove_element(o)
                notes.append(f"dropped {wm.ns.compact(o)}")
                continue
            if nav_map.in_view(spot, sensor, max_range=12.0, half_fov=math.radians(40)):
                seen = int(wm.property(o, P["detections"]) or 0) + 1
                with wm.transaction() as tx:
                    tx.set_property(o, P["detections"], seen)
                if seen >= 2:
                    x, y = tm.xy(wm, o)
                    _outcome(wm, command, f"dropped {wm.ns.compact(o)} at {x:.1f} {y:.1f} (in view, nothing there)")
                    with wm.transaction() as tx:
                        wm.hypotheses.reject(h)
                        tx.remove_element(o)
                    notes.append(f"dropped {wm.ns.compact(o)}")
        return ("; " + ", ".join(notes)) if notes else ""


def _innermost(ref: ObjectRef) -> ObjectRef:
    """The innermost landmark of a symbol (only its label constrains it), or the symbol itself."""
    for rel in ref.constraints:
        return _innermost(rel.landmark)
    return ref


def _dropped_points(wm: Any, command: str) -> list[np.ndarray]:
    text = str(wm.property(command, P["predictionOutcome"]) or "")
    out = []
    for part in text.split(" | "):
        if part.startswith("dropped") and " at " in part and "(building:" not in part:
            try:
                x, y = (float(v) for v in part.split(" at ")[1].split(" (")[0].split())
                out.append(np.array([x, y]))
            except ValueError:
                continue
    return out


def goal_point(
    goal: Candidate, region: str | None, models: RelationModels, view: Viewpoint, frame: Any, cumulative: np.ndarray
) -> tuple[float, float] | None:
    """The cheapest reachable cell of the goal region: near the object, or in its region (back, left …)."""
    reach = 2.0 if region is None else 5.0
    rows, cols = frame.window(goal.footprint.outline.min(axis=0) - reach, goal.footprint.outline.max(axis=0) + reach)
    cells = frame.mesh()[rows, cols].reshape(-1, 2)
    if len(cells) == 0:
        return None
    costs = cumulative[rows, cols].reshape(-1)
    if region is None and goal.p("building") < 0.5:
        # a detected object's position is the middle of the points seen, on its near side: stand
        # 1-1.5 m from that, not from a footprint of its typical size around it (a car's is 4.3 m);
        # with the goal radius, the robot stops within 2.25 m of it (at the object: 2.5 m, seed 001's region)
        gap = np.linalg.norm(cells - goal.centre, axis=1)
        ring = (gap >= 1.0) & (gap <= 1.5)
        value = costs
    elif region is None:  # a building: close to its outline, which is partly a template's guess
        gap = goal.footprint.distance(cells)
        ring = (gap >= 0.9) & (gap <= 1.5)
        value = costs
    else:  # the region's core: where the relation surely holds, cheapest first
        gap = goal.footprint.distance(cells)
        rel = {"back": "behind", "front": "in_front_of", "left": "left_of", "right": "right_of"}[region]
        ring = (gap >= 1.5) & (gap <= 4.5)
        p = np.zeros(len(cells))
        p[ring] = relation_probability(models, rel, cells[ring], goal, view)
        ring &= p >= 0.9
        value = costs + 60.0 * (1.0 - p)
    ok = ring & np.isfinite(costs)
    if not ok.any():
        return None
    k = int(np.flatnonzero(ok)[np.argmin(value[ok])])
    return float(cells[k, 0]), float(cells[k, 1])


class PlanPath(_CommandSkill):
    description = NS + "PlanPath"

    def tick(self) -> Outcome:
        try:
            nav_map, command, parsed, models = self.map_command_and_models()
        except (LookupError, FileNotFoundError, ValueError) as exc:
            return self.failure(str(exc))
        wm = self.wm
        regions = [g for g in wm.related_to(P["forCommand"], command) if wm.is_a(g, tm.GOAL_REGION)]
        if not regions:
            return self.failure("no goal region: ground the command first")
        goal = tm.xy(wm, regions[0])
        start = tm.command_start(wm, command)
        view = Viewpoint(*start)
        frame = nav_map.frame
        preference = None
        landmark = wm.related(command, P["constraintLandmark"])
        action = parsed.action_constraints[0] if parsed.action_constraints else None
        pool = {c.id: c for c in tm.candidates(wm, start)}
        lid = None
        if (
            action is not None
            and str(self.params.get("strategy") or "predict") == "labels"
            and not passed_by(wm, command)
        ):
            with wm.transaction() as tx:  # the labels-only baseline ignores the action constraint
                tx.set_property(command, P["constraintPassed"], True)
        if action is not None and str(self.params.get("strategy") or "predict") != "labels":
            lid = landmark[0] if landmark else ("robot" if action.landmark.label == "robot" else None)
            if lid in pool:
                preference = constraint_preference(action.relation, pool[lid], models, view, frame)
        outlines = [
            tm.parse_points(wm.property(b, P["outline"]))
            for b in wm.instances_of(tm.BUILDING)
            if tm.state_of(wm, b) in ("open", "accepted")
        ]
        robot = self.robot_xy()
        cover = 1.5 if parsed.mode == "covertly" else 0.0
        cost = nav_map.cost_map(
            predicted_outlines=outlines,
            preference=preference,
            weights=nav_map.weights(cover=cover),
            keep_free=[robot, goal],
        )
        field = nav_map.cost_field(cost, robot)
        via = ""
        if action is not None and action.relation == "around" and lid in pool and not passed_by(wm, command):
            # "stay around X": the path passes by X (a preference alone lets a short way miss it)
            if float(pool[lid].footprint.distance(np.array([robot]))[0]) <= AROUND_PASS:
                with wm.transaction() as tx:
                    tx.set_property(command, P["constraintPassed"], True)
            else:
                point = _via_point(pool[lid], nav_map, cost, field, goal)
                if point is not None:
                    goal, via = point, f" by {wm.ns.compact(lid)} first (around it)"
        path = nav_map.path(field, cost, goal)
        plans = [p for p in wm.related_to(P["forCommand"], command) if wm.is_a(p, tm.PATH_PLAN)]
        if not path:  # the map may open up: no plan this cycle, the robot waits and looks again
            with wm.transaction() as tx:
                for plan in plans:
                    tx.set_property(plan, P["points"], "")
            return self.success(f"no path to the goal ({goal[0]:.1f}, {goal[1]:.1f}) yet: waiting")
        total = float(field.cost_at(np.array([goal]))[0])
        with wm.transaction() as tx:
            plan = plans[0] if plans else tx.add_element(tm.PATH_PLAN, label="path plan")
            if not plans:
                tx.relate(plan, P["forCommand"], command)
            tx.set_property(plan, P["points"], tm.points_text(np.array(path)))
            tx.set_property(plan, P["cost"], round(total, 2))
            tx.set_property(command, P["replans"], int(wm.property(command, P["replans"]) or 0) + 1)
        length = sum(math.dist(a, b) for a, b in itertools.pairwise(path))
        return self.success(f"{len(path)} waypoints, {length:.1f} m, cost {total:.1f}{via}")


#: "stay around X" is kept once the robot came this close to X (m; the judge's reference is 4 m)
AROUND_PASS = 3.0


def passed_by(wm: Any, command: str) -> bool:
    """Whether the robot has passed by the landmark of the command's "around" constraint."""
    return bool(wm.property(command, P["constraintPassed"]))


def _via_point(
    landmark: Candidate, nav_map: Any, cost: np.ndarray, field: Any, goal: tuple[float, float]
) -> tuple[float, float] | None:
    """The cell 1.5-2.5 m from the landmark that makes the cheapest way robot → cell → goal (None: none reachable)."""
    frame = nav_map.frame
    lo, hi = landmark.footprint.outline.min(axis=0) - 3.0, landmark.footprint.outline.max(axis=0) + 3.0
    rows, cols = frame.window(lo, hi)
    cells = frame.mesh()[rows, cols].reshape(-1, 2)
    gap = landmark.footprint.distance(cells)
    ring = (gap >= 1.5) & (gap <= AROUND_PASS - 0.5)
    there = field.cumulative[rows, cols].reshape(-1)
    back = nav_map.cost_field(cost, goal).cumulative[rows, cols].reshape(-1)
    value = there + back
    ok = ring & np.isfinite(value)
    if not ok.any():
        return None
    k = int(np.flatnonzero(ok)[np.argmin(value[ok])])
    return float(cells[k, 0]), float(cells[k, 1])


class DriveAlongPath(_CommandSkill):
    """Drive the current plan for ``stretch`` seconds (or to its end), then succeed: the loop
    perceives and re-plans before the next stretch."""

    description = NS + "DriveAlongPath"

    def on_start(self) -> Outcome | None:
        try:
            (self.nav_map,) = _primitives(self, "navigation_map")
            command, _ = self.command()
        except LookupError as exc:
            return self.failure(str(exc))
        wm = self.wm
        plans = [p for p in wm.related_to(P["forCommand"], command) if wm.is_a(p, tm.PATH_PLAN)]
        if not plans:
            return self.failure("no path plan")
        path = [tuple(p) for p in tm.parse_points(wm.property(plans[0], P["points"]))]
        if not path:
            self.motion = None
            self.until = self.clock.now() + float(self.params.get("stretch") or 3.0)
            return None
        goal = wm.related(command, P["goalObject"])
        face = tm.xy(wm, goal[0]) if goal else None  # look at the goal object on arrival (a prediction is checked so)
        self.motion = self.nav_map.follow(path[1:] or path, face=face)
        self.until = self.clock.now() + float(self.params.get("stretch") or 3.0)
        return None

    def tick(self) -> Outcome:
        m = self.motion
        if m is None:  # no plan: wait a stretch, looking
            return self.success("no plan: waited") if self.clock.now() >= self.until else self.running("waiting")
        status = str(m.status)
        if status == "failed":
            return self.failure(f"drive: {m.message}")
        if status == "succeeded" or self.clock.now() >= self.until:
            self.nav_map.stop()
            pose = self.nav_map.pose()
            with self.wm.transaction() as tx:
                tx.set_pose(
                    self.params["robot"],
                    Pose.from_xyz_rpy(pose.position[0], pose.position[1], 0.0, 0.0, 0.0, pose.rpy()[2]),
                    frame=self.wm.root,
                )
            return self.success(f"at ({pose.position[0]:.1f}, {pose.position[1]:.1f})")
        return self.running(progress=m.progress)

    def on_preempt(self) -> None:
        if hasattr(self, "nav_map"):
            self.nav_map.stop()


class NavigateByCommand(CompoundSkill):
    """Parse, then perceive → predict → ground → plan → drive until the goal is reached."""

    description = NS + "NavigateByCommand"

    def expand(self) -> Node:
        return navigation_tree({"command": "command"}, int(self.params.get("max_cycles") or 80))


class FollowCommand(CompoundSkill):
    """NavigateByCommand for a command element of the world (its ``nav:text``), so that a goal
    ``nav:commandReached`` of it can be planned."""

    description = NS + "FollowCommand"

    def expand(self) -> Node:
        return navigation_tree({"order": "command"}, int(self.params.get("max_cycles") or 80))


def navigation_tree(parse: dict[str, str], max_cycles: int) -> Node:
    """The navigation loop of seed 001 (§3), the command taken by ``ParseCommand`` with ``parse``'s remap."""
    keys = {"robot": "robot"}
    models = {"robot": "robot", "models": "models"}
    ground = {"robot": "robot", "models": "models", "strategy": "strategy"}
    plan = {"robot": "robot", "models": "models", "strategy": "strategy"}
    return sequence(
        skill(NS + "ParseCommand", remap=parse, label="parse"),
        repeat_until(
            sequence(
                skill(NS + "NotAtGoal", remap=keys, label="not there yet"),
                skill(NS + "PerceiveTown", remap=models, label="perceive"),
                skill(
                    NS + "PredictBuildings",
                    remap={"robot": "robot", "strategy": "strategy"},
                    label="complete buildings",
                ),
                skill(NS + "GroundCommand", remap=ground, label="ground"),
                skill(NS + "PlanPath", remap=plan, label="plan"),
                skill(NS + "DriveAlongPath", remap={"robot": "robot", "stretch": "stretch"}, label="drive"),
            ),
            until="failure",
            max_repeats=max_cycles,
            label="until the goal is reached",
        ),
        skill(NS + "AtGoal", remap=keys, label="at the goal"),
    )


SKILLS = (
    ParseCommand,
    NotAtGoal,
    PerceiveTown,
    PredictBuildings,
    GroundCommand,
    PlanPath,
    DriveAlongPath,
    AtGoal,
    NavigateByCommand,
    FollowCommand,
)


def constraint_preference(
    relation: str, landmark: Candidate, models: RelationModels, view: Viewpoint, frame: Any
) -> np.ndarray:
    """The preference layer of an action constraint: 1 where the path should not go (the other
    side of the landmark, or away from it for "around"), 0 where it should, near the landmark only."""
    cells = frame.mesh().reshape(-1, 2)
    gap = landmark.footprint.distance(cells)
    near = gap <= 15.0
    out = np.zeros(len(cells))
    if relation == "around":
        p = relation_probability(models, "around", cells[near], landmark, view)
        out[near] = 1.0 - p
        out[gap > 15.0] = 1.0
    else:
        other = {"left_of": "right_of", "right_of": "left_of"}[relation]
        out[near] = relation_probability(models, other, cells[near], landmark, view)
    return out.reshape(frame.rows, frame.cols)


__all__ = ["NS", "SKILLS", "NavigateByCommand", "at_goal", "constraint_preference", "goal_point"]

"""World-model queries of the truss task (seed 000, §IV-C): what the skills and the association ask.

Every answer comes from the graph: the plant's trusses are the ``gh:Truss`` elements physically
connected to its stem; their intervals come from the ``gh:GeometricConnection`` help elements
expressed in the plant frame, chained from the plant frame (absolute) and between objects
(relative), as the paper's traversals do. Nothing here knows how many trusses a plant has.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from skills.greenhouse.association import Hypothesis, Interval, PlantModel, predict_height
from skiros.world import WorldModel
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

GH = "http://skiros.dev/ontology/greenhouse.owl#"
PLANT, STEM, TRUSS, LEVEL = GH + "Plant", GH + "Stem", GH + "Truss", GH + "LeafRemovalLevel"
CONNECTION = GH + "GeometricConnection"
TOMATO_MEASUREMENT, TRUSS_MEASUREMENT, SEARCHED = (
    GH + "TomatoMeasurement",
    GH + "TrussMeasurement",
    GH + "SearchedRegion",
)
PHYSICAL = GH + "physicalConnection"
LEVEL_OF = GH + "leafRemovalLevelOf"
FROM, TO, IN = GH + "connectionFrom", GH + "connectionTo", GH + "expressedIn"
VECTOR_Z, TOL_Z = GH + "vectorZ", GH + "toleranceZ"
VIEW_COUNT, RADIUS, TOMATO_COUNT = GH + "viewCount", GH + "tomatoRadius", GH + "tomatoCount"
SEARCHED_FOR, CONCLUSION, VIEWPOINTS = GH + "searchedFor", GH + "conclusion", GH + "viewpointsTaken"
OF_PLANT = GH + "ofPlant"
MEASURED_BY = ns.SKIROS + "measuredBy"
MEASUREMENT_OF = ns.SKIROS + "measurementOf"


class PlantQueryError(LookupError):
    """The world model lacks what the task needs about a plant (names the plant and what is missing)."""


def _name(wm: WorldModel, e: str) -> str:
    return wm.ns.compact(e)


def stem_of(wm: WorldModel, plant: str) -> str:
    plant = wm.iri(plant)
    stems = [e for e in wm.related(plant, PHYSICAL) if wm.is_a(e, STEM)]
    stems += [e for e in wm.children_of(plant) if wm.is_a(e, STEM) and e not in stems]
    if not stems:
        raise PlantQueryError(f"{_name(wm, plant)}: no gh:Stem physically connected to the plant")
    return stems[0]


def trusses_of(wm: WorldModel, plant: str) -> list[str]:
    """The model trusses physically connected to the plant's stem."""
    plant = wm.iri(plant)
    return [e for e in wm.related(stem_of(wm, plant), PHYSICAL) if wm.is_a(e, TRUSS)]


def level_of(wm: WorldModel, plant: str) -> str:
    plant = wm.iri(plant)
    levels = wm.related_to(LEVEL_OF, plant)
    if not levels:
        raise PlantQueryError(f"{_name(wm, plant)}: no gh:LeafRemovalLevel (gh:leafRemovalLevelOf the plant)")
    return levels[0]


def connections(wm: WorldModel, plant: str) -> list[tuple[str, str, Interval]]:
    """(from, to, z interval) of every geometric connection expressed in the plant frame."""
    plant = wm.iri(plant)
    out = []
    for c in wm.related_to(IN, plant):
        if not wm.is_a(c, CONNECTION):
            continue
        a, b = wm.related(c, FROM), wm.related(c, TO)
        z, tol = wm.property(c, VECTOR_Z), wm.property(c, TOL_Z)
        if not a or not b or z is None:
            raise PlantQueryError(f"{_name(wm, c)}: a geometric connection needs connectionFrom, connectionTo, vectorZ")
        out.append((a[0], b[0], Interval(float(z), float(tol or 0.0))))
    return out


def absolute_intervals(wm: WorldModel, plant: str) -> dict[str, Interval]:
    """Height interval (plant frame) of every element reachable from the plant frame over connections."""
    plant = wm.iri(plant)
    edges: dict[str, list[tuple[str, Interval]]] = {}
    for a, b, iv in connections(wm, plant):
        edges.setdefault(a, []).append((b, iv))
        edges.setdefault(b, []).append((a, -iv))
    seen = {plant: Interval(0.0, 0.0)}
    queue = deque([plant])
    while queue:
        x = queue.popleft()
        for y, iv in edges.get(x, ()):
            if y not in seen:
                seen[y] = seen[x] + iv
                queue.append(y)
    del seen[plant]
    return seen


def plant_model(wm: WorldModel, plant: str) -> PlantModel:
    """The association's model of a plant: trusses lowest first (by predicted height)."""
    plant = wm.iri(plant)
    trusses = trusses_of(wm, plant)
    if not trusses:
        raise PlantQueryError(f"{_name(wm, plant)}: no gh:Truss connected to its stem")
    absolute = absolute_intervals(wm, plant)
    missing = [_name(wm, t) for t in trusses if t not in absolute]
    if missing:
        raise PlantQueryError(f"{_name(wm, plant)}: no geometric connection places {', '.join(missing)}")
    relative = {(a, b): iv for a, b, iv in connections(wm, plant) if a in trusses and b in trusses}
    trusses.sort(key=lambda t: absolute[t].mean)
    return PlantModel(tuple(trusses), {t: absolute[t] for t in trusses}, relative)


def scan_range(wm: WorldModel, plant: str) -> tuple[float, float]:
    """Skill A's region of interest (plant-frame heights): the lowest predicted truss position to
    the highest predicted leaf-removal level."""
    plant = wm.iri(plant)
    absolute = absolute_intervals(wm, plant)
    level = level_of(wm, plant)
    trusses = [absolute[t] for t in trusses_of(wm, plant) if t in absolute]
    if level not in absolute or not trusses:
        raise PlantQueryError(f"{_name(wm, plant)}: no connection chain places its trusses and its leaf-removal level")
    return min(iv.low for iv in trusses), absolute[level].high


def plant_frame(wm: WorldModel, plant: str) -> Pose:
    plant = wm.iri(plant)
    return wm.pose_of(plant)


def in_plant(wm: WorldModel, plant: str, world_point: tuple[float, float, float]) -> tuple[float, float, float]:
    plant = wm.iri(plant)
    return plant_frame(wm, plant).inverse().transform_point(world_point)


def truss_measurements(wm: WorldModel, plant: str) -> list[str]:
    plant = wm.iri(plant)
    return [m for m in wm.instances_of(TRUSS_MEASUREMENT) if _of(wm, m, plant)]


def _of(wm: WorldModel, measurement: str, plant: str) -> bool:
    plant = wm.iri(plant)
    plants = wm.related(measurement, OF_PLANT)
    return not plants or plant in plants


def tomato_measurements(wm: WorldModel, plant: str) -> list[str]:
    plant = wm.iri(plant)
    return [m for m in wm.instances_of(TOMATO_MEASUREMENT) if _of(wm, m, plant)]


def measurement_heights(wm: WorldModel, plant: str, measurements: list[str]) -> list[float]:
    plant = wm.iri(plant)
    return [in_plant(wm, plant, wm.pose_of(m).position)[2] for m in measurements]


def open_hypotheses(wm: WorldModel, plant: str) -> list[str]:
    """Open hypotheses about this plant's trusses, in creation order."""
    plant = wm.iri(plant)
    trusses = set(trusses_of(wm, plant))
    hs = [h for h in wm.hypotheses.all("open") if trusses & set(wm.related(h, ns.SKIROS + "hypothesisAbout"))]
    return sorted(hs, key=_creation_order)


def _creation_order(iri: str) -> tuple[int, str]:
    tail = iri.rsplit("-", 1)[-1]
    return (int(tail), iri) if tail.isdigit() else (0, iri)


@dataclass(frozen=True)
class Prediction:
    """Where a missing truss should be under a hypothesis (plant-frame height interval)."""

    hypothesis: str
    truss: str
    height: Interval


def predictions(wm: WorldModel, plant: str) -> list[Prediction]:
    """For each open hypothesis, its missing trusses and where they should be: the queries that
    configure skill B (measured trusses + relative connections, else the prior)."""
    plant = wm.iri(plant)
    model = plant_model(wm, plant)
    out = []
    for h in open_hypotheses(wm, plant):
        pairs = wm.hypotheses.associations(h)
        measurements = [m for m, _ in pairs]
        heights = measurement_heights(wm, plant, measurements)
        hyp: Hypothesis = {i: t for i, (_, t) in enumerate(pairs)}
        for t in wm.hypotheses.missing_under(h):
            if t in model.absolute:
                out.append(Prediction(h, t, predict_height(heights, hyp, model, t)))
    return out


def searched_heights(wm: WorldModel, plant: str) -> list[float]:
    plant = wm.iri(plant)
    return [in_plant(wm, plant, wm.pose_of(s).position)[2] for s in wm.instances_of(SEARCHED) if _of(wm, s, plant)]


def prior_distance(model: PlantModel, prediction: Prediction) -> float:
    """How far a prediction lies from its truss's prior (absolute) interval, in tolerances: 0 at the
    prior's mean, 1 at its edge. Orders the tests only; no hypothesis is pruned by it."""
    prior = model.absolute[prediction.truss]
    return abs(prediction.height.mean - prior.mean) / max(prior.tol, 1e-9)


def next_search(wm: WorldModel, plant: str, tolerance: float = 0.06) -> Prediction | None:
    """The prediction of a missing truss that no search has covered yet (within ``tolerance`` in
    height), the one closest to its truss's prior first (ties: the older hypothesis first)."""
    plant = wm.iri(plant)
    done = searched_heights(wm, plant)
    model = plant_model(wm, plant)
    todo = [p for p in predictions(wm, plant) if all(abs(p.height.mean - z) > tolerance for z in done)]
    return min(todo, key=lambda p: prior_distance(model, p)) if todo else None

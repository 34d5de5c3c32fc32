"""Part models: which parts the ontology knows, training their surfel maps, storing and loading.

A *part* is a template individual of the ontology (e.g. ``kit:alternator_model``) with a
``skiros:meshUri``; it can be named by its short name (``alternator``), its template
(``kit:alternator_model``, ``alternator_model``) or its class (``kit:Alternator``).

Training (the paper's setup phase) renders the part's mesh alone from views on a sphere cap
(:func:`devices.sim.part_views.render_training_views`: the simulator is the only renderer here,
imported when training is asked for), lifts each depth image to a cloud in the part frame —
the view poses are known — and fuses all views into one multi-resolution surfel map. Models are
stored as ``<folder>/<part>_<hash>.npz``, the hash covering the mesh file's bytes and the
training settings, so an edited mesh or other settings train a new model instead of reusing a
stale one; :func:`load_part_model` trains on demand when the file is missing.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from primitives.perception.clouds import depth_to_cloud, transform_cloud
from primitives.perception.surfel_map import DEFAULT_RESOLUTIONS, SurfelMap, build_surfel_map
from skiros.world import namespaces as ns
from skiros.world.ontology import Ontology, core_ontology_dir

MESH_URI = ns.SKIROS + "meshUri"
PART = ns.SKIROS + "Part"
DEFAULT_FOLDER = Path("out/part_models")
#: the module that renders training views (the simulator plugin)
VIEWS_MODULE = "devices.sim.part_views"


class UnknownPartError(KeyError):
    """A part name the ontology does not know (the message lists the known ones)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "unknown part"


@dataclass(frozen=True)
class PartSpec:
    """A trainable part: short ``name``, template and class IRIs, its mesh file, its size."""

    name: str
    template: str
    part_class: str
    mesh: Path
    size: tuple[float, float, float] | None

    @property
    def diameter(self) -> float:
        """The bounding box diagonal (m), NaN when the template has no size."""
        return math.sqrt(sum(s * s for s in self.size)) if self.size else math.nan


@dataclass(frozen=True)
class TrainingSettings:
    """How a model is trained (part of the stored model's hash)."""

    views: int = 30
    radius: float = 0.5
    min_elevation_deg: float = 25.0
    resolutions: tuple[float, ...] = DEFAULT_RESOLUTIONS
    min_count: int = 6

    def as_dict(self) -> dict:
        return {
            "views": self.views,
            "radius": self.radius,
            "min_elevation_deg": self.min_elevation_deg,
            "resolutions": list(self.resolutions),
            "min_count": self.min_count,
        }


def default_ontology() -> Ontology:
    """The ontologies shipped with skiros (the core and every domain ontology in its folder)."""
    return Ontology.load(sorted(core_ontology_dir().glob("*.owl")))


def _local(iri: str) -> str:
    return iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def known_parts(ontology: Ontology, mesh_dirs: tuple[str | Path, ...] = ()) -> dict[str, PartSpec]:
    """Short name → :class:`PartSpec` of every part template with a ``skiros:meshUri``."""
    views = importlib.import_module(VIEWS_MODULE)
    out: dict[str, PartSpec] = {}
    for individual, classes in sorted(ontology.individual_types.items()):
        if not any(ontology.is_subclass(c, PART) for c in classes):
            continue
        props = {p: o for p, o, is_iri in ontology.individual_statements(individual) if not is_iri}
        if MESH_URI not in props:
            continue
        size = tuple(props.get(ns.SKIROS + f"size{a}") for a in "XYZ")
        part_class = next(c for c in classes if ontology.is_subclass(c, PART))
        name = _local(individual).removesuffix("_model")
        where, _ = ontology.locate(individual)  # a relative mesh is found next to its ontology file first
        try:
            mesh = views.resolve_mesh_uri(str(props[MESH_URI]), mesh_dirs, Path(where).parent if where else None)
        except FileNotFoundError as exc:
            raise FileNotFoundError(f"{_local(individual)}: {exc}") from None
        out[name] = PartSpec(
            name,
            individual,
            part_class,
            mesh,
            tuple(float(s) for s in size) if all(s is not None for s in size) else None,  # type: ignore[arg-type]
        )
    return out


def resolve_part(part: str, ontology: Ontology | None = None, mesh_dirs: tuple[str | Path, ...] = ()) -> PartSpec:
    """The part named ``part``: short name, template or class, prefixed, local or full IRI
    (case-insensitive). Raises :class:`UnknownPartError` naming it and the known parts."""
    ontology = ontology if ontology is not None else default_ontology()
    parts = known_parts(ontology, mesh_dirs)
    wanted = part.strip()
    if ":" in wanted and not wanted.startswith("http"):
        prefix, _, local = wanted.partition(":")
        if prefix in ontology.prefixes:
            wanted = ontology.prefixes[prefix] + local
    key = _local(wanted).lower()
    for spec in parts.values():
        names = {spec.name.lower(), _local(spec.template).lower(), _local(spec.part_class).lower()}
        if wanted in (spec.template, spec.part_class) or key in names:
            return spec
    known = ", ".join(f"{n} ({_local(s.part_class)})" for n, s in sorted(parts.items())) or "none"
    raise UnknownPartError(f"unknown part '{part}': known parts are {known}")


def model_hash(spec: PartSpec, settings: TrainingSettings) -> str:
    """Hash of the mesh file's bytes and the training settings (12 hex digits)."""
    h = hashlib.sha1(spec.mesh.read_bytes())
    h.update(json.dumps(settings.as_dict(), sort_keys=True).encode())
    return h.hexdigest()[:12]


def model_path(spec: PartSpec, folder: str | Path = DEFAULT_FOLDER, settings: TrainingSettings | None = None) -> Path:
    settings = settings or TrainingSettings()
    return Path(folder) / f"{spec.name}_{model_hash(spec, settings)}.npz"


def train_part_model(spec: PartSpec, settings: TrainingSettings | None = None) -> SurfelMap:
    """Render the part alone from ``settings.views`` viewpoints (exact depth) and fuse the
    views' clouds, in the part frame, into a multi-resolution surfel map."""
    settings = settings or TrainingSettings()
    views = importlib.import_module(VIEWS_MODULE)
    frames = views.render_training_views(
        spec.mesh, views=settings.views, radius=settings.radius, min_elevation_deg=settings.min_elevation_deg
    )
    points, colors, viewpoints = [], [], []
    for frame in frames:
        k = views.WRIST_INTRINSICS
        cloud = transform_cloud(depth_to_cloud(frame.depth, k), frame.camera_pose).reshape(-1, 3)
        ok = np.isfinite(cloud).all(axis=1)
        points.append(cloud[ok])
        colors.append(frame.rgb.reshape(-1, 3)[ok])
        viewpoints.append(np.broadcast_to(np.asarray(frame.camera_pose.position), (int(ok.sum()), 3)))
    pts = np.concatenate(points)
    if len(pts) == 0:
        raise RuntimeError(f"training {spec.name}: the rendered views show nothing of {spec.mesh}")
    meta = {
        "part": spec.name,
        "template": spec.template,
        "part_class": spec.part_class,
        "mesh": str(spec.mesh),
        "mesh_sha1": hashlib.sha1(spec.mesh.read_bytes()).hexdigest(),
        "size": list(spec.size) if spec.size else None,
        "diameter": spec.diameter,
        "training": settings.as_dict(),
        "points": len(pts),
    }
    return build_surfel_map(
        pts,
        np.concatenate(viewpoints),
        colors=np.concatenate(colors),
        resolutions=settings.resolutions,
        min_count=settings.min_count,
        meta=meta,
    )


def load_part_model(
    part: str | PartSpec,
    folder: str | Path = DEFAULT_FOLDER,
    *,
    ontology: Ontology | None = None,
    settings: TrainingSettings | None = None,
    retrain: bool = False,
    progress: Callable[[str], None] | None = print,
) -> SurfelMap:
    """The stored model of ``part`` in ``folder``, trained (and stored) first if missing or
    if ``retrain``; ``progress`` receives a message when training starts and ends."""
    spec = part if isinstance(part, PartSpec) else resolve_part(part, ontology)
    settings = settings or TrainingSettings()
    path = model_path(spec, folder, settings)
    if path.is_file() and not retrain:
        model = SurfelMap.load(path)
        model.meta["path"] = str(path)
        model.meta["trained"] = False
        return model
    if progress is not None:
        progress(f"training the surfel model of {spec.name} ({settings.views} views of {spec.mesh.name})…")
    model = train_part_model(spec, settings)
    model.save(path)
    if progress is not None:
        sizes = ", ".join(f"{len(lvl)} surfels @ {lvl.resolution * 100:.2f} cm" for lvl in model.levels)
        progress(f"stored {path} ({sizes})")
    model.meta["path"] = str(path)
    model.meta["trained"] = True
    return model


__all__ = [
    "DEFAULT_FOLDER",
    "PartSpec",
    "TrainingSettings",
    "UnknownPartError",
    "default_ontology",
    "known_parts",
    "load_part_model",
    "model_path",
    "resolve_part",
    "train_part_model",
]

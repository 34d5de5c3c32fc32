"""Perception services on RGB-D frames (numpy and open3d; never pybullet).

* :mod:`~primitives.perception.clouds` — depth → organized cloud with cached pixel rays (numpy),
  frame transforms by a :class:`~skiros.world.pose.Pose` (e.g. ``wm.pose_of(camera, frame)``),
  voxel downsampling and normals (open3d).
* :mod:`~primitives.perception.planes` — RANSAC (seeded, vectorized numpy by default for
  reproducibility; open3d ``segment_plane`` on request), least-squares refinement (numpy SVD),
  horizontal planes by the normal vs gravity.
* :mod:`~primitives.perception.clusters` — Euclidean clustering (open3d ``cluster_dbscan`` with
  ``min_points = 1``).
* :mod:`~primitives.perception.integral_normals` — normals of an organized cloud from integral
  images (vectorized numpy, by hand).
* :mod:`~primitives.perception.part_detection` — initial part detection on a pallet from a
  workspace camera (seed 002 §IV-B); :mod:`~primitives.perception.open3d_detection` — its Open3D
  peer (RANSAC + DBSCAN); both are timed and scored by ``benchmarks.detection``.
* :mod:`~primitives.perception.tomatoes` — red-blob tomato detection in RGB-D, fusion over views,
  truss clustering, and the ``tomato_perception`` primitive (seed 000).
* :mod:`~primitives.perception.snapshot` — PNG snapshots with overlays (numpy + zlib).
* :mod:`~primitives.perception.surfel_map` — multi-resolution surfel maps (MRSMaps; numpy, by hand).
* :mod:`~primitives.perception.part_models` — part models from the ontology: training from
  rendered views (``skiros train-part``), storing and loading.
* :mod:`~primitives.perception.part_segmentation` — the part's segment in a wrist-camera frame.
* :mod:`~primitives.perception.surfel_registration` — initial pose hypotheses and soft-assignment
  EM registration of a part model, coarse to fine.
* :mod:`~primitives.perception.part_verification` — observation likelihood with occlusions → confidence.
* :mod:`~primitives.perception.icp_peers` — Open3D / small_gicp peers of the registration (compared
  with ours by ``benchmarks.localization``).

They work on the images a camera returns (RGB, metric depth with NaN); the segmentation image
is for scoring only and is never read here.
"""

from primitives.perception.clouds import (
    depth_to_cloud,
    estimate_normals,
    pixel_rays,
    to_open3d,
    transform_cloud,
    valid_mask,
    valid_points,
    voxel_downsample,
)
from primitives.perception.clusters import Cluster, euclidean_clusters
from primitives.perception.icp_peers import run_peer
from primitives.perception.integral_normals import integral_image_normals
from primitives.perception.open3d_detection import detect_parts_open3d
from primitives.perception.part_detection import (
    DetectionParams,
    PalletRegion,
    PartCandidate,
    PartDetection,
    detect_parts,
)
from primitives.perception.part_models import (
    PartSpec,
    TrainingSettings,
    UnknownPartError,
    known_parts,
    load_part_model,
    resolve_part,
    train_part_model,
)
from primitives.perception.part_segmentation import PartNotFoundError, PartSegment, segment_part
from primitives.perception.part_verification import DEFAULT_THRESHOLD, Verification, verify_part
from primitives.perception.planes import (
    GRAVITY,
    Plane,
    PlaneFitError,
    fit_plane,
    fit_plane_ransac,
    horizontal_planes,
    plane_height,
    points_above,
    refine_plane,
)
from primitives.perception.snapshot import PALETTE, Snapshot, depth_image, project_points, save_snapshot, write_png
from primitives.perception.surfel_map import SurfelLevel, SurfelMap, build_surfel_map
from primitives.perception.surfel_registration import (
    Localization,
    RegistrationResult,
    RegistrationSettings,
    initial_poses,
    localize_part,
    localize_segment,
    register,
)
from primitives.perception.tomatoes import (
    TomatoParams,
    TomatoPerception,
    TomatoTrack,
    TrussCluster,
    cluster_trusses,
    detect_tomatoes,
    fuse_tomatoes,
    red_mask,
)

__all__ = [
    "DEFAULT_THRESHOLD",
    "GRAVITY",
    "PALETTE",
    "Cluster",
    "DetectionParams",
    "Localization",
    "PalletRegion",
    "PartCandidate",
    "PartDetection",
    "PartNotFoundError",
    "PartSegment",
    "PartSpec",
    "Plane",
    "PlaneFitError",
    "RegistrationResult",
    "RegistrationSettings",
    "Snapshot",
    "SurfelLevel",
    "SurfelMap",
    "TomatoParams",
    "TomatoPerception",
    "TomatoTrack",
    "TrainingSettings",
    "TrussCluster",
    "UnknownPartError",
    "Verification",
    "build_surfel_map",
    "cluster_trusses",
    "depth_image",
    "depth_to_cloud",
    "detect_parts",
    "detect_parts_open3d",
    "detect_tomatoes",
    "estimate_normals",
    "euclidean_clusters",
    "fit_plane",
    "fit_plane_ransac",
    "fuse_tomatoes",
    "horizontal_planes",
    "initial_poses",
    "integral_image_normals",
    "known_parts",
    "load_part_model",
    "localize_part",
    "localize_segment",
    "pixel_rays",
    "plane_height",
    "points_above",
    "project_points",
    "red_mask",
    "refine_plane",
    "register",
    "resolve_part",
    "run_peer",
    "save_snapshot",
    "segment_part",
    "to_open3d",
    "train_part_model",
    "transform_cloud",
    "valid_mask",
    "valid_points",
    "verify_part",
    "voxel_downsample",
    "write_png",
]

"""Algorithm 1 of seed 004: a static reachability map of an arm, and its query.

Construction: random joint samples (8000 in the thesis), FK of each, the TCP position put in
its 1 cm voxel and its orientation in the nearest of ``N_r`` = 720 rotation bins spread
uniformly over the unit-quaternion sphere (S³ with q ≡ −q; uniform on the sphere rather than
in Euler angles, which would crowd the poles). Stored as ``out/reachability/<robot>.npz`` —
keyed by the robot's name and the map's parameters — and loaded from there next time.

Query: the voxel of a position, else the nearest voxels within a range; their rotation bins;
farthest-point sampling among them; small random perturbations.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from primitives.motion.kinematics import RobotModel
from skiros.world.pose import Pose

DEFAULT_DIR = Path("out") / "reachability"
#: joint samples of the map: the thesis draws 8000 for a Kinova Gen3 Lite; a UR10's workspace is
#: some twenty times larger, so 8000 samples leave most 1 cm voxels near a target empty — 200 000
#: give about as many orientations per query range as the thesis' arm had (built once, ≈ 5 s)
UR10_SAMPLES = 200_000


def rotation_bins(n: int = 720, seed: int = 0) -> np.ndarray:
    """``n`` unit quaternions (x, y, z, w), w ≥ 0, spread over S³: a seeded uniform draw
    relaxed by a few rounds of repulsion so that neighbours are evenly spaced."""
    q = Rotation.random(n, random_state=seed).as_quat()
    q[q[:, 3] < 0] *= -1
    for _ in range(20):
        dots = np.abs(q @ q.T)
        np.fill_diagonal(dots, 0.0)
        nearest = dots.argmax(axis=1)
        sign = np.sign((q * q[nearest]).sum(axis=1))[:, None]
        q = q - 0.05 * sign * q[nearest]
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        q[q[:, 3] < 0] *= -1
    return q


@dataclass
class ReachabilityMap:
    """Voxel → rotation bins seen there; ``bins`` the bins' quaternions (x, y, z, w)."""

    robot: str
    voxel: float
    bins: np.ndarray
    voxels: np.ndarray  # (M, 3) integer voxel indices
    voxel_bins: list[np.ndarray]  # bin indices per voxel
    samples: int

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        name: str,
        *,
        samples: int = UR10_SAMPLES,
        voxel: float = 0.01,
        n_bins: int = 720,
        seed: int = 0,
        tcp: Pose | None = None,
    ) -> ReachabilityMap:
        """Algorithm 1's construction phase for ``robot`` (its TCP = tool frame × ``tcp``)."""
        rng = np.random.default_rng(seed)
        bins = rotation_bins(n_bins, seed)
        tree = cKDTree(np.vstack([bins, -bins]))
        tcp = tcp or Pose.identity()
        found: dict[tuple[int, int, int], set[int]] = {}
        for _ in range(samples):
            pose = robot.fk(robot.random_configuration(rng)) * tcp
            key = tuple(int(v) for v in np.floor(np.asarray(pose.position) / voxel))
            _, k = tree.query(np.asarray(pose.orientation))
            found.setdefault(key, set()).add(int(k) % n_bins)  # type: ignore[arg-type]
        keys = sorted(found)
        return cls(
            name, voxel, bins, np.asarray(keys, dtype=np.int32), [np.asarray(sorted(found[k])) for k in keys], samples
        )

    # -- storage -------------------------------------------------------------------------
    @staticmethod
    def path_for(name: str, samples: int, voxel: float, n_bins: int, directory: Path = DEFAULT_DIR) -> Path:
        tag = hashlib.sha1(f"{samples}:{voxel}:{n_bins}".encode()).hexdigest()[:8]
        return Path(directory) / f"{name}_{tag}.npz"

    def save(self, path: Path) -> Path:
        path.parent.mkdir(parents=True, exist_ok=True)
        lengths = np.asarray([len(b) for b in self.voxel_bins])
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(
            tmp,
            robot=self.robot,
            voxel=self.voxel,
            bins=self.bins,
            voxels=self.voxels,
            flat=np.concatenate(self.voxel_bins) if self.voxel_bins else np.zeros(0, int),
            lengths=lengths,
            samples=self.samples,
        )
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path) -> ReachabilityMap:
        data = np.load(path)
        splits = np.cumsum(data["lengths"])[:-1]
        return cls(
            str(data["robot"]),
            float(data["voxel"]),
            data["bins"],
            data["voxels"],
            list(np.split(data["flat"], splits)),
            int(data["samples"]),
        )

    @classmethod
    def cached(
        cls,
        robot: RobotModel,
        name: str,
        *,
        samples: int = UR10_SAMPLES,
        voxel: float = 0.01,
        n_bins: int = 720,
        tcp: Pose | None = None,
        directory: Path = DEFAULT_DIR,
    ) -> ReachabilityMap:
        """The stored map of ``name`` with these parameters, built and stored if there is none."""
        path = cls.path_for(name, samples, voxel, n_bins, directory)
        if path.is_file():
            return cls.load(path)
        built = cls.build(robot, name, samples=samples, voxel=voxel, n_bins=n_bins, tcp=tcp)
        built.save(path)
        return built

    # -- query ---------------------------------------------------------------------------
    def rotations_near(self, position: np.ndarray, search_range: float = 0.08, *, at_least: int = 1) -> np.ndarray:
        """Quaternions of the bins reached in the voxel of ``position``, else in every voxel
        within ``search_range`` (m) of it (Algorithm 1's query). With ``at_least`` > 1 the
        range's voxels are pooled whenever the position's own voxel holds fewer bins than that:
        one voxel of a large arm's map holds one or two samples, too few to choose from."""
        key = np.floor(np.asarray(position) / self.voxel).astype(np.int32)
        hit = np.flatnonzero((self.voxels == key).all(axis=1))
        if sum(len(self.voxel_bins[i]) for i in hit) < at_least:
            d = np.linalg.norm((self.voxels - key) * self.voxel, axis=1)
            hit = np.flatnonzero(d <= search_range)
        if len(hit) == 0:
            return np.zeros((0, 4))
        ids = np.unique(np.concatenate([self.voxel_bins[i] for i in hit]))
        return self.bins[ids]


def farthest_point_rotations(quats: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` of ``quats`` chosen by farthest-point sampling in rotation angle (q ≡ −q)."""
    if len(quats) <= k:
        return quats.copy()
    chosen = [int(rng.integers(len(quats)))]
    dist = np.full(len(quats), np.inf)
    for _ in range(k - 1):
        last = quats[chosen[-1]]
        angle = 2 * np.arccos(np.clip(np.abs(quats @ last), 0.0, 1.0))
        dist = np.minimum(dist, angle)
        chosen.append(int(dist.argmax()))
    return quats[chosen]


def perturb(quats: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Each quaternion turned by a random small rotation (axis-angle, ``sigma`` rad per axis)."""
    noise = Rotation.from_rotvec(rng.normal(0.0, sigma, size=(len(quats), 3)))
    return (noise * Rotation.from_quat(quats)).as_quat()


def angle(q1: np.ndarray, q2: np.ndarray) -> float:
    return float(2 * math.acos(min(1.0, abs(float(np.dot(q1, q2))))))


__all__ = ["ReachabilityMap", "farthest_point_rotations", "perturb", "rotation_bins"]

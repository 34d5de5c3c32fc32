"""Depth-noise model of a structured-light / active-stereo RGB-D sensor (numpy only).

The simulator renders exact depth; a real sensor does not return it. :class:`DepthNoise`
turns a rendered metric depth image into what a Kinect v1 or a RealSense D435 would report,
so that perception is developed and benchmarked against realistic input:

* **Axial noise** (along the optical axis) after Nguyen, Izadi & Lovell, "Modeling Kinect
  Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012:
  ``σ_z(z, θ) = a + b (z − z0)² + c / √z · θ² / (π/2 − θ)²`` with, for the Kinect v1,
  a = 0.0012 m, b = 0.0019 m⁻¹, z0 = 0.4 m, c = 0.0001 m^1.5; θ is the angle between the
  surface normal and the view ray. It grows with z², as a triangulating sensor's error must.
* **Lateral noise**: each pixel reads the depth of a neighbour displaced by a Gaussian of
  σ_L ≈ 0.8 px (Nguyen et al. measured 0.8–1 px), which frays depth edges.
* **Disparity quantization**: the sensor measures disparity ``d = f·b / z`` in sub-pixel steps
  (Kinect v1: 1/8 px), so depth comes in levels ``Δz = z² / (f·b) · step`` apart
  (Khoshelham & Oude Elberink, Sensors 2012, report ≈ 7 cm at 5 m, which this reproduces).
* **Dropout** (NaN, no return): at grazing incidence (θ beyond ``max_incidence``, where the
  projected pattern is not seen), at depth discontinuities (each pixel next to a jump is lost
  with probability ``edge_dropout``: occlusion shadows and mixed pixels), and outside
  ``[min_range, max_range]``.

Normals come from the depth image itself (one-sided differences, choosing the side without a
discontinuity, so that a jump does not look like a grazing surface). Everything is vectorized;
a 640×480 image takes a few tens of milliseconds. Randomness comes only from the numpy
``Generator`` (or seed) passed to :meth:`DepthNoise.apply`, so runs are reproducible.

Not modelled: the Kinect's speckle/IR interference between several sensors, multipath, and the
projector-shadow asymmetry (dropout is symmetric about an edge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from skiros.device.interfaces import CameraIntrinsics


@dataclass(frozen=True)
class DepthNoise:
    """Parameters of the depth-noise model (defaults: the Kinect v1 of Nguyen et al. 2012).

    Set a parameter to 0 to switch its effect off; :meth:`none` switches all of them off.
    """

    #: Axial σ_z constant term (m).
    axial_a: float = 0.0012
    #: Axial σ_z quadratic coefficient (m⁻¹): σ grows with b (z − z0)².
    axial_b: float = 0.0019
    #: Depth where the quadratic term vanishes (m).
    axial_z0: float = 0.4
    #: Axial σ_z angular coefficient (m^1.5): c / √z · θ² / (π/2 − θ)².
    axial_c: float = 0.0001
    #: Lateral σ_L in pixels (a pixel reads a neighbour displaced by N(0, σ_L²) in u and v).
    lateral_px: float = 0.8
    #: Stereo / projector baseline b (m) for disparity quantization.
    baseline: float = 0.075
    #: Disparity quantization step (px): the sub-pixel resolution of the matcher; 0 = none.
    disparity_step: float = 1.0 / 8.0
    #: Focal length (px) of the disparity computation; None = the camera's fx.
    disparity_focal_px: float | None = None
    #: Output resolution of the depth stream (m; both sensors stream millimetres); 0 = none.
    depth_unit: float = 0.001
    #: Incidence angle (rad, normal vs view ray) beyond which the sensor returns nothing.
    max_incidence: float = math.radians(75.0)
    #: Probability that a pixel next to a depth discontinuity is lost.
    edge_dropout: float = 0.5
    #: A neighbour's depth differing by more than this fraction of z is a discontinuity.
    edge_jump: float = 0.03
    #: Shortest depth measured (m); closer → NaN.
    min_range: float = 0.4
    #: Longest depth measured (m); farther → NaN.
    max_range: float = 4.5

    # -- presets ----------------------------------------------------------------------
    @classmethod
    def kinect_v1(cls) -> DepthNoise:
        """Microsoft Kinect v1 (PrimeSense structured light): Nguyen et al. 2012, 1/8 px
        disparity, 7.5 cm baseline, 0.4–4.5 m."""
        return cls()

    @classmethod
    def realsense_d435(cls) -> DepthNoise:
        """Intel RealSense D435 (active stereo, 50 mm baseline). Intel's RMS model
        ``σ = z² · s / (f · b)`` with s ≈ 0.08 px sub-pixel RMS and f ≈ 640 px (848×480 depth,
        87° HFOV ≈ 450 px; 1280×720 ≈ 640 px) gives b_z ≈ 0.0025 m⁻¹ about z0 = 0; the angular
        term is borrowed from the Kinect model; range 0.2–10 m (Intel datasheet; usable depth
        much closer to 3 m at this noise level)."""
        return cls(
            axial_a=0.0005,
            axial_b=0.0025,
            axial_z0=0.0,
            axial_c=0.0001,
            lateral_px=0.5,
            baseline=0.050,
            disparity_step=1.0 / 32.0,
            max_incidence=math.radians(78.0),
            edge_dropout=0.4,
            min_range=0.2,
            max_range=10.0,
        )

    @classmethod
    def none(cls) -> DepthNoise:
        """Zero noise: :meth:`apply` returns the depth unchanged (NaN stays NaN)."""
        return cls(
            axial_a=0.0,
            axial_b=0.0,
            axial_c=0.0,
            lateral_px=0.0,
            disparity_step=0.0,
            depth_unit=0.0,
            max_incidence=math.pi,
            edge_dropout=0.0,
            min_range=0.0,
            max_range=math.inf,
        )

    def with_(self, **changes: float | None) -> DepthNoise:
        """A copy with some parameters changed."""
        return replace(self, **changes)  # type: ignore[arg-type]

    @property
    def is_zero(self) -> bool:
        return self == DepthNoise.none()

    # -- the model --------------------------------------------------------------------
    def axial_sigma(self, z: np.ndarray, theta: np.ndarray | float = 0.0) -> np.ndarray:
        """σ_z (m) at depth ``z`` (m) and incidence ``theta`` (rad)."""
        z = np.asarray(z, dtype=np.float64)
        theta = np.clip(np.asarray(theta, dtype=np.float64), 0.0, math.pi / 2 - 1e-3)
        angular = self.axial_c / np.sqrt(np.maximum(z, 1e-6)) * theta**2 / (math.pi / 2 - theta) ** 2
        return self.axial_a + self.axial_b * (z - self.axial_z0) ** 2 + angular

    def quantization_step(self, z: np.ndarray | float, fx: float) -> np.ndarray:
        """Spacing (m) of the depth levels at ``z`` caused by disparity quantization."""
        f = self.disparity_focal_px or fx
        return np.asarray(z, dtype=np.float64) ** 2 / (f * self.baseline) * self.disparity_step

    def apply(
        self, depth: np.ndarray, intrinsics: CameraIntrinsics, rng: np.random.Generator | int | None = 0
    ) -> np.ndarray:
        """Noisy copy of the metric ``depth`` (H, W) seen through ``intrinsics``: float32 with
        NaN where the sensor returns nothing. ``rng`` is a numpy Generator or a seed."""
        clean = np.asarray(depth, dtype=np.float32)
        if clean.ndim != 2:
            raise ValueError(f"depth must be an (H, W) image, got shape {clean.shape}")
        if self.is_zero:
            return clean.copy()
        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        z = np.where(np.isfinite(clean) & (clean > 0), clean, np.nan).astype(np.float64)
        h, w = z.shape

        theta, edges = _incidence_and_edges(z, intrinsics, self.edge_jump)

        # lateral: read a neighbour displaced by N(0, σ_L²) pixels (nearest pixel)
        if self.lateral_px > 0:
            rows = np.arange(h)[:, None] + np.rint(gen.normal(0.0, self.lateral_px, (h, w))).astype(np.intp)
            cols = np.arange(w)[None, :] + np.rint(gen.normal(0.0, self.lateral_px, (h, w))).astype(np.intp)
            rows = np.clip(rows, 0, h - 1)
            cols = np.clip(cols, 0, w - 1)
            z = z[rows, cols]
            theta = theta[rows, cols]
            edges = edges[rows, cols]

        # axial Gaussian noise
        sigma = self.axial_sigma(np.nan_to_num(z, nan=1.0), theta)
        out = z + gen.standard_normal((h, w)) * sigma

        # disparity quantization: round d = f·b/z to the matcher's sub-pixel step
        if self.disparity_step > 0:
            fb = (self.disparity_focal_px or intrinsics.fx) * self.baseline
            with np.errstate(divide="ignore", invalid="ignore"):
                disparity = np.rint(fb / out / self.disparity_step) * self.disparity_step
                out = np.where(disparity > 0, fb / disparity, np.nan)
        if self.depth_unit > 0:
            out = np.rint(out / self.depth_unit) * self.depth_unit

        # dropout: grazing incidence, depth edges (randomly), range
        lost = theta > self.max_incidence
        if self.edge_dropout > 0:
            lost |= edges & (gen.random((h, w)) < self.edge_dropout)
        with np.errstate(invalid="ignore"):
            lost |= ~((out >= self.min_range) & (out <= self.max_range))
        out[lost] = np.nan
        return out.astype(np.float32)


def _incidence_and_edges(z: np.ndarray, k: CameraIntrinsics, edge_jump: float) -> tuple[np.ndarray, np.ndarray]:
    """Incidence angle θ (rad, normal vs view ray) per pixel and the mask of pixels next to a
    depth discontinuity, from the depth image alone.

    With ``x̃ = (u − cx)/fx``, ``ỹ = (v − cy)/fy`` and the depth derivatives per pixel ``z_u``,
    ``z_v``, the surface normal is ``n = (−fx z_u, −fy z_v, z + x̃ fx z_u + ỹ fy z_v)`` and
    ``n · (x̃, ỹ, 1) = z``, so ``cos θ = z / (|n| |(x̃, ỹ, 1)|)`` — no 3D points are needed.
    Each derivative is the one-sided difference with the smaller change, so a discontinuity
    does not look like a grazing surface.
    """
    z = z.astype(np.float32)
    h, w = z.shape
    xt = ((np.arange(w, dtype=np.float32) - k.cx) / k.fx)[None, :]
    yt = ((np.arange(h, dtype=np.float32) - k.cy) / k.fy)[:, None]

    def derivative(axis: int) -> tuple[np.ndarray, np.ndarray]:
        fwd = np.full_like(z, np.nan)
        bwd = np.full_like(z, np.nan)
        if axis == 1:
            fwd[:, :-1] = z[:, 1:] - z[:, :-1]
            bwd[:, 1:] = fwd[:, :-1]
        else:
            fwd[:-1] = z[1:] - z[:-1]
            bwd[1:] = fwd[:-1]
        afwd = np.abs(fwd)
        abwd = np.abs(bwd)
        smaller = np.where(np.nan_to_num(afwd, nan=np.inf) <= np.nan_to_num(abwd, nan=np.inf), fwd, bwd)
        return np.nan_to_num(smaller, nan=0.0), np.fmax(afwd, abwd)

    zu, jump_u = derivative(1)
    zv, jump_v = derivative(0)
    a = k.fx * zu
    b = k.fy * zv
    nz = z + xt * a + yt * b
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = z / np.sqrt((a * a + b * b + nz * nz) * (xt * xt + yt * yt + 1.0))
        theta = np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), 0.0, 1.0))
        edges = np.nan_to_num(np.fmax(jump_u, jump_v) / z, nan=0.0) > edge_jump
    # a pixel beside a missing one is an edge too
    missing = ~np.isfinite(z)
    near_missing = np.zeros_like(missing)
    near_missing[:, 1:] |= missing[:, :-1]
    near_missing[:, :-1] |= missing[:, 1:]
    near_missing[1:] |= missing[:-1]
    near_missing[:-1] |= missing[1:]
    edges |= near_missing & ~missing
    return theta, edges

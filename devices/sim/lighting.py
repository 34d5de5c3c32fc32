"""Uneven light on a simulated scene: a low sun with shadows, patches of light and shade, exposure, sensor noise.

A greenhouse is not lit like a lab: the sun comes from one side through the roof, leaves and the
greenhouse's structure throw shade, and a camera's auto-exposure changes from view to view.
:class:`SceneLighting` describes that for a :class:`~devices.sim.world.SimWorld` (its ``lighting``
attribute); every :class:`~devices.sim.camera.SimRGBDCamera` of the world then renders with it:

1. **The renderer's light** (TinyRenderer): one directional light (``direction`` towards the sun),
   ambient / diffuse / specular coefficients, and shadows (a shadow map: leaves shade the trusses
   behind them).
2. **Light and shade patches** fixed in the world (not in the image, so a patch stays on the same
   tomatoes from every view): each multiplies the brightness of the surfaces near its centre by
   ``1 + gain·exp(−d²/2σ²)`` (gain < 0: shade, > 0: sun flecks). The surface points come from the
   exact depth of the render.
3. **Exposure** of each capture: auto-exposure scales the image so that the median brightness of
   what it sees is ``exposure_target``, then a log-normal factor (the exposure loop is never exact).
4. **Sensor noise**: Gaussian, with a signal-dependent (shot) part, in 8-bit units.

Hue is what stays: every step multiplies a pixel's channels alike, except the specular highlight and
the noise. Randomness comes from the generators passed in, so a seeded scene renders the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose


@dataclass(frozen=True)
class LightPatch:
    """A patch of sun (``gain`` > 0) or shade (< 0) centred at a world point, Gaussian of σ ``radius``."""

    centre: tuple[float, float, float]
    radius: float
    gain: float

    def __post_init__(self) -> None:
        if self.radius <= 0 or self.gain <= -1.0:
            raise ValueError(f"LightPatch: radius must be > 0 and gain > −1, got {self.radius}, {self.gain}")


@dataclass(frozen=True)
class SceneLighting:
    """How a scene is lit (see the module docstring). ``direction`` points towards the light (world)."""

    direction: tuple[float, float, float] = (-0.5, 0.3, 1.0)
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.6
    diffuse: float = 0.35
    specular: float = 0.05
    shadows: bool = False
    patches: tuple[LightPatch, ...] = field(default=())
    #: auto-exposure's target median brightness of the surfaces seen (0-255; 0: no auto-exposure)
    exposure_target: float = 0.0
    #: σ of the log of each capture's exposure error (0: exact)
    exposure_sd: float = 0.0
    #: sensor noise: σ = ``noise_floor`` + ``noise_shot`` · √value (8-bit units)
    noise_floor: float = 0.0
    noise_shot: float = 0.0

    def __post_init__(self) -> None:
        if np.linalg.norm(self.direction) < 1e-9:
            raise ValueError("SceneLighting: the light direction must not be zero")
        for name in ("ambient", "diffuse", "specular", "exposure_target", "exposure_sd", "noise_floor", "noise_shot"):
            if getattr(self, name) < 0:
                raise ValueError(f"SceneLighting.{name} must be ≥ 0, got {getattr(self, name)}")

    @classmethod
    def greenhouse(
        cls, rng: np.random.Generator, around: tuple[float, float, float], extent: float = 0.6
    ) -> SceneLighting:
        """A random greenhouse light around the point ``around`` (the plant; see :meth:`in_frame`): a sun 20-65° high
        from any side, shadows on, 4-7 light and shade patches within ``extent`` of it, exposure
        varying by ~15 % between captures, a noisy sensor."""
        elevation = math.radians(float(rng.uniform(20.0, 65.0)))
        azimuth = float(rng.uniform(-math.pi, math.pi))
        direction = (
            math.cos(elevation) * math.cos(azimuth),
            math.cos(elevation) * math.sin(azimuth),
            math.sin(elevation),
        )
        patches = []
        for _ in range(int(rng.integers(4, 8))):
            offset = rng.uniform(-extent, extent, 3) * (0.5, 0.8, 1.0)
            centre = tuple(float(a + o) for a, o in zip(around, offset, strict=True))
            gain = float(rng.uniform(-0.55, -0.25)) if rng.random() < 0.5 else float(rng.uniform(0.2, 0.5))
            patches.append(LightPatch(centre, float(rng.uniform(0.06, 0.2)), gain))  # type: ignore[arg-type]
        warm = float(rng.uniform(0.0, 0.08))
        return cls(
            direction=direction,
            colour=(1.0, 1.0 - 0.5 * warm, 1.0 - warm),
            ambient=float(rng.uniform(0.35, 0.55)),
            diffuse=float(rng.uniform(0.45, 0.75)),
            specular=float(rng.uniform(0.05, 0.3)),
            shadows=True,
            patches=tuple(patches),
            exposure_target=float(rng.uniform(85.0, 120.0)),
            exposure_sd=0.15,
            noise_floor=2.0,
            noise_shot=0.35,
        )

    def in_frame(self, frame: Pose) -> SceneLighting:
        """This lighting, described in ``frame``, expressed in the world (``frame``: its world pose)."""
        patches = tuple(replace(pt, centre=frame.transform_point(pt.centre)) for pt in self.patches)
        return replace(self, direction=frame.rotate_vector(self.direction), patches=patches)

    def render_options(self) -> dict[str, object]:
        """The keyword arguments of ``pybullet.getCameraImage`` for the renderer's light."""
        return {
            "lightDirection": [float(v) for v in self.direction],
            "lightColor": [float(v) for v in self.colour],
            "lightDistance": 3.0,
            "lightAmbientCoeff": self.ambient,
            "lightDiffuseCoeff": self.diffuse,
            "lightSpecularCoeff": self.specular,
            "shadow": 1 if self.shadows else 0,
        }

    def gain(self, depth: np.ndarray, pose: Pose, k: CameraIntrinsics) -> np.ndarray:
        """(H, W) brightness factor of the patches at the surface each pixel sees (1 where nothing is hit;
        a patch is computed out to 3 σ of its centre, where its effect falls below 2 %)."""
        h, w = depth.shape
        out = np.ones((h, w), np.float32)
        if not self.patches:
            return out
        z = np.asarray(depth, np.float32)
        x = ((np.arange(w, dtype=np.float32) - k.cx) / k.fx)[None, :] * z
        y = ((np.arange(h, dtype=np.float32) - k.cy) / k.fy)[:, None] * z
        m = pose.as_matrix()
        world = [m[i, 0] * x + m[i, 1] * y + m[i, 2] * z + m[i, 3] for i in range(3)]  # elementwise: no BLAS
        for patch in self.patches:
            cx, cy, cz = patch.centre
            with np.errstate(invalid="ignore"):
                d2 = (world[0] - cx) ** 2 + (world[1] - cy) ** 2 + (world[2] - cz) ** 2
                near = d2 < 9.0 * patch.radius**2  # NaN (nothing hit) is never near
            out[near] *= 1.0 + patch.gain * np.exp(-d2[near] / (2.0 * patch.radius**2))
        return out

    def apply(
        self, rgb: np.ndarray, depth: np.ndarray, pose: Pose, k: CameraIntrinsics, rng: np.random.Generator
    ) -> np.ndarray:
        """The image a camera returns: ``rgb`` (rendered with :meth:`render_options`) under the patches,
        one exposure and the sensor's noise (``depth``: the exact depth of the render, NaN = no hit)."""
        img = rgb.astype(np.float32) * self.gain(depth, pose, k)[..., None]
        hit = np.isfinite(depth)
        if self.exposure_target > 0 and hit.any():
            brightest = np.maximum(np.maximum(img[..., 0], img[..., 1]), img[..., 2])[hit][::7]  # a sample: the median
            img *= self.exposure_target / max(float(np.median(brightest)), 1.0)
        if self.exposure_sd > 0:
            img *= float(np.exp(rng.normal(0.0, self.exposure_sd)))
        if self.noise_floor > 0 or self.noise_shot > 0:
            sigma = self.noise_floor + self.noise_shot * np.sqrt(np.clip(img, 0.0, None))
            img += rng.standard_normal(img.shape, dtype=np.float32) * sigma
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


__all__ = ["LightPatch", "SceneLighting"]

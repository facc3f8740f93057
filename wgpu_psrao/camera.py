"""A pinhole camera and its matrices, in float64.

The GPU never sees world coordinates: every position is made relative to the
eye in float64 first (see ``scene.py``), so scenes far from the origin keep
their precision. Matrices here follow WebGPU conventions: right-handed view
space looking down -z, clip z in [0, 1], and reverse-Z (near -> 1, far -> 0)
for the best use of a float32 depth buffer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import culprit

# Largest camera coordinate accepted: far beyond any scene float32 positions can
# hold relative to the eye, and small enough that products of coordinates (norms,
# cross products) stay finite in float64 (1e155 overflowed: found by hypothesis).
COORDINATE_LIMIT = 1e18


@dataclass(frozen=True)
class Camera:
    eye: tuple[float, float, float] = (0.0, 1.0, 3.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 45.0  # vertical, degrees

    def validate(self, where: str = "camera") -> Camera:
        vals = {}
        for key in ("eye", "target", "up"):
            v = getattr(self, key)
            if (
                not isinstance(v, list | tuple | np.ndarray)
                or len(v) != 3
                or not all(
                    isinstance(x, int | float | np.floating) and not isinstance(x, bool) for x in v
                )
            ):
                raise culprit(f"{where}.{key}", f"must be three numbers (got {v!r})")
            if not all(math.isfinite(float(x)) for x in v):
                raise culprit(f"{where}.{key}", f"must be finite (got {list(v)})")
            if not all(abs(float(x)) <= COORDINATE_LIMIT for x in v):
                raise culprit(
                    f"{where}.{key}",
                    f"coordinates must be within +-{COORDINATE_LIMIT:g} (got {list(v)})",
                )
            vals[key] = tuple(float(x) for x in v)
        fov = self.fov_y
        if isinstance(fov, bool) or not isinstance(fov, int | float) or not 0.0 < fov < 180.0:
            raise culprit(f"{where}.fov_y", f"must be a number in (0, 180) degrees (got {fov!r})")
        eye, target, up = (np.array(vals[k]) for k in ("eye", "target", "up"))
        # Norms of scaled vectors: squaring 1e155 overflows float64 (hypothesis found it).
        # A component of 1e-295 next to 1 underflows when squared, harmlessly (so did
        # that one).
        with np.errstate(under="ignore"):
            scale = max(np.abs(eye).max(), np.abs(target).max(), 1e-300)
            fwd = target / scale - eye / scale
            if np.linalg.norm(fwd) <= 1e-12:
                raise culprit(f"{where}.target", "must differ from camera.eye")
            up_scale = np.abs(up).max()
            if up_scale == 0.0:
                raise culprit(f"{where}.up", "must not be the zero vector")
            fwd_n = fwd / np.linalg.norm(fwd)
            up_n = (up / up_scale) / np.linalg.norm(up / up_scale)
            parallel = np.linalg.norm(np.cross(fwd_n, up_n)) < 1e-6
        if parallel:
            raise culprit(
                f"{where}.up", "must not be parallel to the view direction (target - eye)"
            )
        return Camera(vals["eye"], vals["target"], vals["up"], float(fov))

    # -------------------------------------------------------------- geometry
    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit right, up, forward vectors (float64)."""
        eye, target, up = (
            np.asarray(v, dtype=np.float64) for v in (self.eye, self.target, self.up)
        )
        with np.errstate(under="ignore"):  # tiny components square to 0: harmless
            f = target - eye
            f /= np.linalg.norm(f)
            r = np.cross(f, up)
            r /= np.linalg.norm(r)
            u = np.cross(r, f)
        return r, u, f

    def view_rotation(self) -> np.ndarray:
        """4x4 view matrix of the camera-relative space (rotation only, eye at origin)."""
        r, u, f = self.basis()
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r, u, -f
        return m

    def view_matrix(self) -> np.ndarray:
        """4x4 world -> view matrix (float64), for export."""
        m = self.view_rotation()
        m[:3, 3] = -m[:3, :3] @ np.asarray(self.eye, dtype=np.float64)
        return m

    def projection(self, aspect: float, near: float, far: float) -> np.ndarray:
        """Reverse-Z perspective: view z = -near -> depth 1, z = -far -> depth 0."""
        t = 1.0 / math.tan(math.radians(self.fov_y) / 2.0)
        p = np.zeros((4, 4))
        p[0, 0] = t / aspect
        p[1, 1] = t
        p[2, 2] = near / (far - near)
        p[2, 3] = far * near / (far - near)
        p[3, 2] = -1.0
        return p

    def ray_vectors(self, aspect: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectors whose combination ndc.x * rx + ndc.y * ry + rz is a pixel's ray direction."""
        r, u, f = self.basis()
        th = math.tan(math.radians(self.fov_y) / 2.0)
        return r * th * aspect, u * th, f

    def pixel_rays(self, width: int, height: int) -> np.ndarray:
        """Unit ray directions (H, W, 3) through pixel centres, float64 (mirror of the WGSL)."""
        rx, ry, rz = self.ray_vectors(width / height)
        xs = (np.arange(width) + 0.5) / width * 2.0 - 1.0
        ys = 1.0 - (np.arange(height) + 0.5) / height * 2.0
        d = xs[None, :, None] * rx + ys[:, None, None] * ry + rz
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def as_dict(self) -> dict:
        return {
            "eye": list(self.eye),
            "target": list(self.target),
            "up": list(self.up),
            "fov_y": self.fov_y,
        }

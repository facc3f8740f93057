"""Ray-traced ground truth for ambient accessibility, on the CPU with Embree.

Estimates A(x) of docs/method.md ("The quantity being estimated") for given
shading points against the *whole* scene, so it sees the occluders a
screen-space method cannot (hidden and off-screen geometry). Used to judge the
GPU renderer; see tests/test_reference.py for the analytic checks.

Numerics follow docs/robustness.md:

* **Sampling.** Cosine-weighted directions (Malley's method: Shirley-Chiu
  concentric disk, then z = sqrt(max(0, 1 - x^2 - y^2))), so A is the plain
  mean of the per-ray accessibility. The 2D points are the R2 sequence
  (Roberts 2018, "The unreasonable effectiveness of quasirandom sequences")
  evaluated in float64, with a per-pixel Cranley-Patterson rotation (a
  random toroidal shift of the whole point set). The shift makes every
  sample uniformly distributed, so each pixel's estimate is unbiased; an
  azimuth-only kernel rotation (as in the thesis) would not be. The shift is
  a hash of (seed, flat pixel index): results do not depend on the chunk
  size, the thread count or which other pixels are masked.
* **Tangent frame.** Duff et al. 2017, "Building an Orthonormal Basis,
  Revisited" (JCGT 6(1)), with ``sign = 1 if n.z >= 0 else -1``.
* **Self-intersection.** See :func:`self_intersection_offset`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

__all__ = [
    "OFFSET_ULPS",
    "ReferenceResult",
    "reference_ao",
    "self_intersection_offset",
]

#: k in the ray-origin offset k * ulp_f32(m); see :func:`self_intersection_offset`.
OFFSET_ULPS = 16.0

#: Rays traced per chunk when ``chunk_pixels`` is not given. About 150 bytes
#: of temporaries per ray and worker (~10 MB), small enough to stay in cache:
#: measured 1.4x faster than 2^20-ray chunks.
CHUNK_RAYS = 1 << 16

_FALLOFFS = ("none", "linear", "quadratic")

# Plastic number g (x^3 = x + 1); R2 uses alpha = (1/g, 1/g^2) (Roberts 2018).
_PLASTIC = 1.324717957244746
_R2_ALPHA = np.array([1.0 / _PLASTIC, 1.0 / _PLASTIC**2])


@dataclass
class ReferenceResult:
    """Output of :func:`reference_ao`.

    ao: accessibility in [0, 1] (1 = open), shape of ``mask``, float32;
        1 for masked-out pixels.
    stderr: per-pixel Monte-Carlo standard error of ``ao`` (sample standard
        deviation over sqrt(rays)), float32; 0 for masked-out pixels.
    rays: rays per pixel.
    offset: per-pixel ray-origin offset along the normal, world units,
        float32; 0 for masked-out pixels.
    seconds: wall time of the call.
    """

    ao: np.ndarray
    stderr: np.ndarray
    rays: int
    offset: np.ndarray | float
    seconds: float


def self_intersection_offset(magnitude, min_offset=0.0, k: float | None = None) -> np.ndarray:
    """Ray-origin offset along the normal: ``max(k * ulp_f32(magnitude), min_offset)``.

    ``magnitude`` is the largest |coordinate| the float32 intersection test
    involves for this ray, in the translated frame: the maximum over the
    scene's translated float32 vertices (the triangle under the point may be
    any of them) and the translated shading point. ``ulp_f32(m)`` is
    ``np.spacing(np.float32(m))``, the float32 spacing at m.

    Why k = 16 ulps: rounding each vertex to float32 moves a point of its
    triangle by at most (sqrt(3)/2) ulp along the normal, rounding the ray
    origin (after the offset is added) by as much again, and Embree's
    translate-to-origin edge and distance tests add a few ulps more (pbrt-v4
    bounds the analogous error by gamma(7) * max|coord|); the sum is about
    5 ulps, and k = 16 leaves a factor of three. Because the offset is along
    the normal and every ray leaves the upper hemisphere, it does not shrink
    at grazing angles (docs/robustness.md, "Self-intersection"), unlike a
    t-epsilon.

    ``min_offset`` (world units, scalar or per pixel) lets the caller add a
    larger bound, e.g. the GPU renderer's quantization error
    (sqrt(3)/2) * E / (2^k - 1).
    """
    if k is None:
        k = OFFSET_ULPS  # read at call time so a caller (or test) can change it
    m = np.asarray(magnitude, dtype=np.float64)
    ulp = np.spacing(np.abs(m).astype(np.float32)).astype(np.float64)
    return np.maximum(k * ulp, np.asarray(min_offset, dtype=np.float64))


def reference_ao(
    triangles,
    positions,
    normals,
    mask,
    radius: float,
    rays: int = 256,
    falloff: str = "none",
    seed: int = 0,
    progress: Callable[[int, int], object] | None = None,
    chunk_pixels: int | None = None,
    *,
    min_offset=0.0,
    threads: int | None = None,
) -> ReferenceResult:
    """Monte-Carlo ambient accessibility A(x) of the shading points, traced with Embree.

    Args:
        triangles: (T, 3, 3) world-space triangles, the whole scene (float64
            preferred; it is translated before the float32 conversion).
        positions: (H, W, 3) world-space shading points (any leading shape).
        normals: (H, W, 3) unit *geometric* normals on the side being shaded
            (renormalised here). With interpolated shading normals, directions
            below the true tangent plane legitimately hit the own surface.
        mask: (H, W) bool, pixels to compute, or None for all.
        radius: R > 0 (may be ``inf`` for an unbounded radius).
        rays: directions per pixel, >= 2 (the standard error needs two).
        falloff: weight w(t) of a hit at distance t <= R: "none" (w = 1),
            "linear" (1 - t/R) or "quadratic" (1 - (t/R)^2); w = 0 for a miss.
            A = mean(1 - w).
        seed: int; the same seed gives bit-identical results.
        progress: called as ``progress(done_pixels, total_pixels)`` after each
            chunk, from the calling thread (e.g. a ``progress.ProgressBar``).
        chunk_pixels: pixels traced per chunk; default keeps a chunk near
            ``CHUNK_RAYS`` rays.
        min_offset: extra lower bound on the ray-origin offset, world units,
            scalar or (H, W) (see :func:`self_intersection_offset`).
        threads: worker threads (Embree and numpy release the GIL); default
            the number of usable CPUs.

    Frames: the scene is translated (in float64) by the centre of its bounding
    box before conversion to float32, and each ray starts at
    ``(x - centre) + offset * n`` with
    ``offset = max(k * ulp_f32(max(M, |x - centre|_inf)), min_offset)``,
    k = ``OFFSET_ULPS`` = 16 and M the largest |coordinate| of the translated
    float32 vertices. The offset biases A by O(offset / R) (a ceiling at
    height h is seen at h - offset).
    """
    t_start = time.perf_counter()
    if falloff not in _FALLOFFS:
        raise ValueError(f"falloff must be one of {_FALLOFFS}, got {falloff!r}")
    rays = int(rays)
    if rays < 2:
        raise ValueError("rays must be >= 2 (the standard error needs two samples)")
    radius = float(radius)
    if not radius > 0.0:
        raise ValueError("radius must be > 0")

    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    if not np.all(np.isfinite(tris)):
        raise ValueError("triangles contain NaN or inf")
    pos = np.asarray(positions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    if pos.shape[-1] != 3 or nrm.shape != pos.shape:
        raise ValueError(f"positions {pos.shape} and normals {nrm.shape} must be (..., 3) alike")
    shape = pos.shape[:-1]
    if mask is None:
        mask = np.ones(shape, dtype=bool)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != shape:
        raise ValueError(f"mask {mask.shape} does not match positions {shape}")

    ao = np.ones(shape, dtype=np.float32)
    stderr = np.zeros(shape, dtype=np.float32)
    offset_img = np.zeros(shape, dtype=np.float32)

    pix = np.flatnonzero(mask)  # flat pixel indices: the key of each pixel's sample shift
    total = int(pix.size)
    if total == 0:
        return ReferenceResult(ao, stderr, rays, offset_img, time.perf_counter() - t_start)

    # Translate in float64 so the float32 scene sits near the origin.
    if len(tris):
        flat = tris.reshape(-1, 3)
        centre = 0.5 * (flat.min(axis=0) + flat.max(axis=0))
        local32 = np.ascontiguousarray((tris - centre).astype(np.float32))
        scene_mag = float(np.abs(local32).max())
    else:
        centre = np.zeros(3)
        local32 = None
        scene_mag = 0.0

    p = pos.reshape(-1, 3)[pix] - centre
    n = nrm.reshape(-1, 3)[pix]
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n))):
        raise ValueError("positions or normals of masked-in pixels contain NaN or inf")
    nlen = np.linalg.norm(n, axis=1)
    if np.any(nlen == 0.0):
        raise ValueError("zero-length normal at a masked-in pixel")
    n = n / nlen[:, None]

    mag = np.maximum(scene_mag, np.abs(p).max(axis=1))
    min_off = np.broadcast_to(np.asarray(min_offset, dtype=np.float64), shape).reshape(-1)[pix]
    off = self_intersection_offset(mag, min_off)
    offset_img.reshape(-1)[pix] = off

    if local32 is None:  # empty scene: nothing can occlude
        if progress is not None:
            progress(total, total)
        return ReferenceResult(ao, stderr, rays, offset_img, time.perf_counter() - t_start)

    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, local32)
    # Commit (first run) on this thread, before workers trace concurrently.
    scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32), query="OCCLUDED")

    base = _r2_points(rays)
    origins = p + off[:, None] * n
    seed_key = _splitmix64(np.array([int(seed) % (1 << 64)], dtype=np.uint64))[0]
    # Beyond float32 range means unbounded; Embree accepts an infinite tfar.
    r32 = np.float32(radius) if radius <= float(np.finfo(np.float32).max) else np.float32(np.inf)

    def trace(lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        k = hi - lo
        shift = _pixel_shifts(seed_key, pix[lo:hi])
        d = _cosine_directions(base, shift, n[lo:hi]).reshape(-1, 3)
        o = np.repeat(origins[lo:hi].astype(np.float32), rays, axis=0)
        tfar = np.full(k * rays, r32, dtype=np.float32)
        if falloff == "none":
            hit = scene.run(o, d, dists=tfar, query="OCCLUDED") != -1
            a = 1.0 - hit.reshape(k, rays).mean(axis=1)
            # Binary samples: sample variance (ddof=1) is a(1-a) * n/(n-1).
            se = np.sqrt(np.maximum(a * (1.0 - a), 0.0) / (rays - 1))
            return a, se
        # DISTANCE returns tfar unchanged on a miss, so t < R is a hit; a hit
        # at exactly R has weight 0 under both falloffs, so nothing is lost.
        t = scene.run(o, d, dists=tfar, query="DISTANCE").astype(np.float64).reshape(k, rays)
        hit = t < radius
        x = np.ones_like(t)  # t/R, 1 for a miss (weight 0); no inf/inf when R = inf
        x[hit] = t[hit] / radius
        acc = x if falloff == "linear" else x * x  # accessibility 1 - w
        return acc.mean(axis=1), acc.std(axis=1, ddof=1) / np.sqrt(rays)

    step = int(chunk_pixels) if chunk_pixels else max(1, CHUNK_RAYS // rays)
    if step < 1:
        raise ValueError("chunk_pixels must be >= 1")
    bounds = [(lo, min(lo + step, total)) for lo in range(0, total, step)]
    workers = threads or _usable_cpus()
    a_out = np.empty(total)
    se_out = np.empty(total)
    with ThreadPoolExecutor(max_workers=max(1, min(workers, len(bounds)))) as pool:
        futures = [pool.submit(trace, lo, hi) for lo, hi in bounds]
        try:
            for (lo, hi), fut in zip(bounds, futures, strict=True):  # in order: monotone
                a_out[lo:hi], se_out[lo:hi] = fut.result()
                if progress is not None:
                    progress(hi, total)
        except BaseException:
            for fut in futures:  # Ctrl-C or an error: do not trace the queued chunks
                fut.cancel()
            raise

    ao.reshape(-1)[pix] = a_out
    stderr.reshape(-1)[pix] = se_out
    return ReferenceResult(ao, stderr, rays, offset_img, time.perf_counter() - t_start)


# --------------------------------------------------------------------------- helpers


def _usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _r2_points(count: int) -> np.ndarray:
    """First ``count`` R2 points in [0, 1)^2, float64 (exact enough for i < 2^40)."""
    i = np.arange(count, dtype=np.float64)[:, None]
    u = 0.5 + i * _R2_ALPHA
    return u - np.floor(u)


_U64 = np.uint64


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finaliser (Steele, Lea, Flood 2014) on uint64 arrays, wrapping."""
    x = x + _U64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> _U64(30))) * _U64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> _U64(27))) * _U64(0x94D049BB133111EB)
    return x ^ (x >> _U64(31))


def _pixel_shifts(seed_key, pixel_index: np.ndarray) -> np.ndarray:
    """Per-pixel Cranley-Patterson shift in [0, 1)^2 from a hash of (seed, pixel)."""
    key = _splitmix64(pixel_index.astype(np.uint64) ^ seed_key)
    h = np.stack([_splitmix64(key), _splitmix64(key ^ _U64(0xD1B54A32D192ED03))], axis=1)
    # Top 53 bits -> a float64 in [0, 1) that never rounds up to 1.
    return (h >> _U64(11)).astype(np.float64) * (1.0 / (1 << 53))


def _duff_frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent of unit normals n (P, 3): Duff et al. 2017, listing 3."""
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    s = np.where(nz >= 0.0, 1.0, -1.0)  # not sign(): sign(0) = 0 breaks -1/(s + z)
    a = -1.0 / (s + nz)
    b = nx * ny * a
    t = np.stack([1.0 + s * nx * nx * a, s * b, -s * nx], axis=1)
    bt = np.stack([b, s + ny * ny * a, -ny], axis=1)
    return t, bt


def _malley(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cosine-weighted local direction (x, y, z) from [0,1)^2 (Malley's method).

    Shirley & Chiu 1997 concentric map onto the unit disk (area-preserving),
    then lift: z = sqrt(1 - r^2), written (1 - |r|)(1 + |r|) so grazing
    directions keep their relative precision.
    """
    a = 2.0 * u - 1.0
    b = 2.0 * v - 1.0
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(first, (np.pi / 4) * (b / a), (np.pi / 2) - (np.pi / 4) * (a / b))
    phi[r == 0.0] = 0.0  # a = b = 0: the centre, any angle
    ar = np.abs(r)
    z = np.sqrt(np.maximum(0.0, (1.0 - ar) * (1.0 + ar)))
    return r * np.cos(phi), r * np.sin(phi), z


def _cosine_directions(base: np.ndarray, shift: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(P, rays, 3) float32 cosine-weighted world directions about normals n (P, 3)."""
    u = base[None, :, 0] + shift[:, 0, None]
    v = base[None, :, 1] + shift[:, 1, None]
    u -= np.floor(u)  # toroidal shift: wrap into [0, 1)
    v -= np.floor(v)
    x, y, z = _malley(u, v)
    t, bt = _duff_frame(n)
    d = np.empty((*x.shape, 3), dtype=np.float32)
    for k in range(3):  # per component on (P, rays): no (P, rays, 3) float64 temporaries
        d[..., k] = x * t[:, k, None] + y * bt[:, k, None] + z * n[:, k, None]
    return d

"""float64 numpy references for the numerical WGSL functions (tests/gpu_harness.py runs those).

Each reference computes the exact-in-float64 answer from the *float32* inputs
the GPU received, so the comparison measures the GPU function alone.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

EPS32 = 2.0**-24  # unit roundoff of float32


# ---------------------------------------------------------------- intersection
def intersect(o, d, p0, p1, p2, t_max):
    """Two-sided ray-triangle test in float64 (barycentric form, Cramer's rule).

    Returns (t, b0, b1, b2, cos): t where the ray meets the triangle's plane (nan if
    parallel), the barycentrics of that point scaled by the triangle's largest edge
    function (so min(b) is a signed distance to the nearest edge relative to the
    triangle size) and |cos| between ray and normal.
    """
    o, d, p0, p1, p2 = (np.asarray(v, np.float64).reshape(-1, 3) for v in (o, d, p0, p1, p2))
    e1, e2 = p1 - p0, p2 - p0
    n = np.cross(e1, e2)
    denom = np.einsum("ij,ij->i", n, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("ij,ij->i", n, p0 - o) / denom
        x = o + t[:, None] * d
        # barycentrics from sub-areas projected on n
        nn = np.einsum("ij,ij->i", n, n)
        b0 = np.einsum("ij,ij->i", np.cross(p1 - x, p2 - x), n) / nn
        b1 = np.einsum("ij,ij->i", np.cross(p2 - x, p0 - x), n) / nn
        b2 = 1.0 - b0 - b1
        cos = np.abs(denom) / (np.sqrt(nn) * np.linalg.norm(d, axis=1))
    return t, np.stack([b0, b1, b2], 1), cos


def intersect_decided(o, d, p0, p1, p2, t_max, margin):
    """(hit, decided): the float64 answer and whether it is clear by ``margin``.

    A case is decided when every barycentric is either > margin or one is < -margin,
    the ray is not within ``margin`` of parallel, and t is not within margin*t of 0 or t_max.
    """
    t, b, cos = intersect(o, d, p0, p1, p2, t_max)
    tm = np.broadcast_to(np.asarray(t_max, np.float64), t.shape)
    with np.errstate(invalid="ignore"):
        inside = (b > margin).all(1)
        outside = (b < -margin).any(1)
        t_clear = (t > margin * np.abs(t)) & ((t < tm * (1 - margin)) | (t > tm * (1 + margin)))
        t_clear |= t < -margin * np.abs(t)
        hit = inside & (t > 0) & (t <= tm)
        decided = (inside | outside) & (cos > margin) & np.isfinite(t) & t_clear
    return hit, decided, t, cos


# ---------------------------------------------------------------- packing
def quantize(x, k):
    """Exact round-to-nearest on 2^k - 1 levels of clamp(x, 0, 1) in float64 (NaN -> 0)."""
    x = np.asarray(x, np.float64)
    levels = float(2**k - 1)
    xc = np.where(np.isnan(x), 0.0, np.clip(x, 0.0, 1.0))
    return np.floor(0.5 + levels * xc), levels


def quantize_error_bound(k):
    """|decode(encode(x)) - x| bound in box units for x in [0, 1]: half a step plus float32."""
    levels = 2.0**k - 1
    return 0.5 / levels + 4 * EPS32


# ---------------------------------------------------------------- frame
def frame_errors(m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Max |M^T M - I| per frame (M's columns are tangent, bitangent, normal), float64."""
    m = np.asarray(m, np.float64)
    cols = np.stack([m[:, 0], m[:, 1], m[:, 2]], axis=2)  # (N, 3 comps, 3 cols)
    g = np.einsum("nki,nkj->nij", cols, cols) - np.eye(3)
    err = np.abs(g).reshape(len(m), -1).max(1)
    err = np.maximum(err, np.abs(m[:, 2] - np.asarray(n, np.float64)).max(1))
    # right-handed: t x b = n
    err = np.maximum(err, np.abs(np.cross(m[:, 0], m[:, 1]) - m[:, 2]).max(1))
    return err


# ---------------------------------------------------------------- sampling
def pcg(v):
    v = np.asarray(v, np.uint64)
    m = np.uint64(0xFFFFFFFF)
    state = (v * np.uint64(747796405) + np.uint64(2891336453)) & m
    word = (
        ((state >> ((state >> np.uint64(28)) + np.uint64(4))) ^ state) * np.uint64(277803737)
    ) & m
    return ((word >> np.uint64(22)) ^ word).astype(np.uint32)


def hash3(a, b, c):
    return pcg(np.asarray(a, np.uint32) ^ pcg(np.asarray(b, np.uint32) ^ pcg(c)))


def unit(x):
    """ps_unit exactly: (x >> 8) / 2^24 in [0, 1 - 2^-24]."""
    return (np.asarray(x, np.uint64) >> np.uint64(8)).astype(np.float64) / 2.0**24


R2_A1, R2_A2 = 3242174889, 2447445413


def r2(i, shift_x, shift_y):
    i = np.asarray(i, np.uint64)
    m = np.uint64(0xFFFFFFFF)
    ux = (i * np.uint64(R2_A1) + np.uint64(shift_x)) & m
    uy = (i * np.uint64(R2_A2) + np.uint64(shift_y)) & m
    return np.stack([unit(ux), unit(uy)], -1)


def concentric_disk(u):
    """Shirley-Chiu concentric map in float64."""
    a = 2.0 * np.asarray(u, np.float64) - 1.0
    ax, ay = a[..., 0], a[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        big_x = np.abs(ax) > np.abs(ay)
        r = np.where(big_x, ax, ay)
        phi = np.where(big_x, np.pi / 4 * (ay / ax), np.pi / 2 - np.pi / 4 * (ax / ay))
    out = np.stack([r * np.cos(phi), r * np.sin(phi)], -1)
    return np.where(((ax == 0) & (ay == 0))[..., None], 0.0, out)


def cosine_hemisphere(u):
    d = concentric_disk(u)
    return np.concatenate([d, np.sqrt(np.maximum(0, 1 - (d**2).sum(-1)))[..., None]], -1)


def chi_square_cosine(dirs: np.ndarray, n_r: int = 9, n_phi: int = 13):
    """Pearson chi-square of directions against the cosine-weighted density.

    Under cos(theta)/pi, the disk projection (x, y) is uniform: r^2 and phi are
    independent uniforms, so an (r^2, phi) grid has equal expected counts.
    Returns (statistic, degrees of freedom).
    """
    d = np.asarray(dirs, np.float64)
    r2v = np.clip(d[:, 0] ** 2 + d[:, 1] ** 2, 0, 1 - 1e-16)
    phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    hist, _, _ = np.histogram2d(r2v, phi, bins=[n_r, n_phi], range=[[0, 1], [0, 2 * np.pi]])
    expected = len(d) / (n_r * n_phi)
    stat = float(((hist - expected) ** 2 / expected).sum())
    return stat, n_r * n_phi - 1


def chi_square_threshold(dof: int, alpha: float) -> float:
    """Upper ``alpha`` quantile of chi-square(dof) (Wilson-Hilferty, accurate for dof > 30)."""
    z = _normal_quantile(1 - alpha)
    return dof * (1 - 2 / (9 * dof) + z * math.sqrt(2 / (9 * dof))) ** 3


def _normal_quantile(p: float) -> float:
    lo, hi = -40.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if 0.5 * math.erfc(-mid / math.sqrt(2)) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def z_bound(n_tests: int, alpha: float = 1e-6) -> float:
    """Two-sided normal quantile with a Bonferroni correction for ``n_tests`` (>= 5 sigma)."""
    return max(5.0, _normal_quantile(1 - alpha / (2 * n_tests)))


# ---------------------------------------------------------------- AO oracles (finite R)
def groove_occlusion(s, alpha, R, lift=0.0, n=1200):
    """Occlusion of a point at slant ``s`` on one face of a V-groove of infinite half-planes.

    Finite radius ``R``; the ray origin is lifted by ``lift`` along the face normal.
    Deterministic midpoint quadrature of the cosine-weighted measure (Malley: disk
    point (sqrt(u) cos phi, sqrt(u) sin phi) on an n x n grid in (u, phi)); returns
    the estimate and its quadrature error bound (difference to the n/2 grid, times 2).
    """
    return _groove(float(s), float(alpha), float(R), float(lift), int(n))


@cache
def _groove(s, alpha, R, lift, n):
    def est(m):
        u = (np.arange(m) + 0.5) / m
        ph = (np.arange(m) + 0.5) / m * 2 * np.pi
        uu, pp = np.meshgrid(u, ph, indexing="ij")
        r = np.sqrt(uu)
        lx, ly, lz = r * np.cos(pp), r * np.sin(pp), np.sqrt(1 - uu)
        h = 0.5 * alpha
        # face 1 (x >= 0): up-slope u1, normal n1; face 2 mirrored
        u1 = np.array([np.sin(h), np.cos(h), 0.0])
        n1 = np.array([-np.cos(h), np.sin(h), 0.0])
        u2 = np.array([-np.sin(h), np.cos(h), 0.0])
        n2 = np.array([np.cos(h), np.sin(h), 0.0])
        ez = np.array([0.0, 0.0, 1.0])
        p = s * u1 + lift * n1
        w = lx[..., None] * u1 + ly[..., None] * ez + lz[..., None] * n1
        wn = w @ n2
        dist = p @ n2
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -dist / wn
            q = p + t[..., None] * w
            hit = (wn < 0) & (t > 0) & (t <= R) & (q @ u2 >= 0)
        return float(hit.mean())

    a, b = est(n), est(n // 2)
    return a, 2 * abs(a - b) + 1.0 / n**2

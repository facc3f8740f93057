"""ps_intersect_triangle / ps_triangle_normal / ps_intersect_plane on adversarial inputs.

Each test names the naive formulation it catches (tests/naive_variants.py runs
them; the output is in docs/robustness.md). Geometry tests are deterministic:
zero failures allowed.
"""

from __future__ import annotations

import gpu_harness as H
import numerics_ref as ref
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from robust_common import FAST, aim, gpu, log_uniform, unit_vectors

pytestmark = gpu

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


# ----------------------------------------------------------- parallel / coplanar
def parallel_cases():
    """Rays with det = 0: in the plane (through the interior, along an edge) and above it."""
    o = [[-1, 0.25, 0], [-1, 0.0, 0], [0.25, -1, 0], [-1, 0.25, 1e-3], [-1, 0.25, -0.5], [2, 2, 0]]
    d = [[1, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [-1, -1, 0]]
    return np.array(o, np.float32), np.array(d, np.float32)


def check_parallel(swap=None):
    o, d = parallel_cases()
    t = H.intersect(o, d, TRI[0], TRI[1], TRI[2], 10.0, swap=swap)
    return t, np.flatnonzero(t != -1.0)


def test_parallel_and_coplanar_rays_miss():
    # catches: negative-form accept test (robustness.md input (-1, 0.25, 0), dir (1, 0, 0))
    t, bad = check_parallel()
    assert bad.size == 0, f"det = 0 rays reported hits {t[bad]} for cases {bad}"


# ----------------------------------------------------------- tiny / huge triangles
def tiny_triangle_rays(exps, seed=0, per=256):
    """Triangles of edge 10^e at random places, rays straight through interior points."""
    rng = np.random.default_rng(seed)
    out = []
    for e in exps:
        s = 10.0**e
        c = rng.uniform(-10, 10, 3) * s  # away from the origin by a few edge lengths
        p = c + s * np.array([[0, 0, 0], [1, 0.1, 0], [0.2, 1, 0.3]])
        w = rng.dirichlet([1, 1, 1], per) * 0.98 + 0.02 / 3
        target = w @ p
        o, d = aim(rng, target, s * log_uniform(rng, -1, 2, per))
        out.append((np.broadcast_to(p.astype(np.float32), (per, 3, 3)), o, d))
    return out


def check_tiny(exps, swap=None):
    misses = {}
    for e, (p, o, d) in zip(exps, tiny_triangle_rays(exps), strict=True):
        t = H.intersect(o, d, p[:, 0], p[:, 1], p[:, 2], 1e30, swap=swap)
        misses[e] = int((t <= 0).sum())
    return misses


def test_tiny_triangles_hit_without_det_epsilon():
    # catches: |det| < 1e-6 rejection (Moller-Trumbore with an absolute epsilon)
    exps = [-8, -6, -4, -3, -2, 0, 4, 8]
    misses = check_tiny(exps)
    assert all(m == 0 for m in misses.values()), f"misses per log10(edge): {misses}"


@FAST
@given(
    scale=st.floats(-8, 8),
    center=st.floats(-8, 8),
    reach=st.floats(-1, 2),
    seed=st.integers(0, 2**31),
)
def test_matches_float64_reference(scale, center, reach, seed):
    # catches: one-sided (back-face culling) test; t not divided by det
    bad = check_float64_reference(scale, center, reach, seed)
    assert bad["missed clear hits"] == 0, "missed clear hits"
    assert bad["hit clear misses"] == 0, "hit clear misses"
    assert bad["t beyond bound"] == 0, f"t error {bad['max t error / bound']:.2f} x bound"


def check_float64_reference(scale, center, reach, seed, swap=None):
    """Counts of clear hits missed, clear misses hit and t errors beyond the bound."""
    rng = np.random.default_rng(seed)
    n = 2048
    s, cm = 10.0**scale, 10.0**center
    c = rng.choice([-1, 1], 3) * cm * rng.uniform(0.5, 1, 3)
    p = (c + s * rng.normal(size=(n, 3, 3))).astype(np.float32)
    w = rng.normal(size=(n, 3)) + 1.0 / 3  # some outside
    w /= w.sum(1, keepdims=True)
    target = np.einsum("ni,nij->nj", w, p.astype(np.float64))
    o, d = aim(rng, target, s * 10.0**reach * rng.uniform(0.5, 2, n))
    t_max = np.float32(3e38)
    t = H.intersect(o, d, p[:, 0], p[:, 1], p[:, 2], t_max, swap=swap).astype(np.float64)
    p64 = p.astype(np.float64)
    t_ref, b, cos = ref.intersect(o, d, p64[:, 0], p64[:, 1], p64[:, 2], t_max)
    rel = p64 - o.astype(np.float64)[:, None, :]
    big = np.abs(rel).max(axis=(1, 2))
    edge = np.linalg.norm(p64[:, [1, 2, 0]] - p64, axis=2).max(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        margin = 512 * ref.EPS32 * (big / edge) / cos
        inside = (b > margin[:, None]).all(1) & (t_ref > 0)
        outside = (b < -margin[:, None]).any(1) | (t_ref < 0)
    decided = np.isfinite(margin) & (margin < 0.1)
    must_hit = decided & inside
    must_miss = decided & outside
    dn = np.linalg.norm(d.astype(np.float64), axis=1)
    tol = 64 * ref.EPS32 * big / (dn * cos)
    hits = must_hit & (t > 0)
    err = np.abs(t - t_ref)[hits]
    beyond = ~(err <= tol[hits])
    return {
        "missed clear hits": int((must_hit & (t <= 0)).sum()),
        "hit clear misses": int((must_miss & (t > 0)).sum()),
        "t beyond bound": int(beyond.sum()),
        "max t error / bound": float(np.max(err / tol[hits])) if hits.any() else 0.0,
    }


# ----------------------------------------------------------- watertightness
def diagonal_rays(offset, n=20000, seed=1):
    """A unit quad split along its diagonal, at ``offset``; rays aimed at the diagonal."""
    rng = np.random.default_rng(seed)
    off = np.asarray(offset, np.float64)
    q = off + np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.3], [0, 1, 0.3]])  # folded quad
    q32 = q.astype(np.float32)
    a, b, c, dd = q32
    tri1 = np.stack([a, b, c])  # shares a-c with tri2; both wound the same way
    tri2 = np.stack([a, c, dd])
    s = rng.uniform(0.02, 0.98, n)
    target = a.astype(np.float64) + s[:, None] * (c.astype(np.float64) - a.astype(np.float64))
    dirs = unit_vectors(rng, n)
    dirs[:, 2] = np.abs(dirs[:, 2]) + 0.05  # from above the fold
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    o, d = aim(rng, target, rng.uniform(0.5, 4.0, n), dirs)
    return tri1, tri2, o, d


def leaks(tri1, tri2, o, d, swap=None):
    t1 = H.intersect(o, d, tri1[0], tri1[1], tri1[2], 1e30, swap=swap)
    t2 = H.intersect(o, d, tri2[0], tri2[1], tri2[2], 1e30, swap=swap)
    return int(((t1 <= 0) & (t2 <= 0)).sum())


OFFSETS = [(0, 0, 0), (1000, -1000, 1000), (1e5, 3e4, -7e4)]


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "1e3", "1e5"])
def test_watertight_shared_edge(offset):
    # catches: textbook Moller-Trumbore (misses both triangles on the diagonal)
    tri1, tri2, o, d = diagonal_rays(offset)
    assert leaks(tri1, tri2, o, d) == 0


def fan_rays(offset, k=7, height=0.0, n=8192, seed=2):
    """A closed fan of ``k`` triangles around a centre vertex (a pyramid if height > 0)."""
    rng = np.random.default_rng(seed)
    off = np.asarray(offset, np.float64)
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    rim = np.stack([np.cos(ang), np.sin(ang), np.zeros(k)], 1) * rng.uniform(0.5, 1.5, (k, 1))
    apex = off + np.array([0, 0, height])
    rim = (off + rim).astype(np.float32)
    apex = apex.astype(np.float32)
    tris = np.stack([np.broadcast_to(apex, (k, 3)), rim, np.roll(rim, -1, axis=0)], 1)
    dirs = unit_vectors(rng, n)
    dirs[:, 2] = np.abs(dirs[:, 2]) + 2.0  # within ~30 degrees of the axis
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    # half the rays at the centre vertex, half at the spokes
    s = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(0.01, 0.9, n))
    spoke = rim[rng.integers(0, k, n)].astype(np.float64)
    target = apex + s[:, None] * (spoke - apex)
    o, d = aim(rng, target, rng.uniform(0.3, 3.0, n), dirs)
    return tris, o, d


def fan_leaks(tris, o, d, swap=None):
    hit = np.zeros(len(o), bool)
    for tri in tris:
        hit |= H.intersect(o, d, tri[0], tri[1], tri[2], 1e30, swap=swap) > 0
    return int((~hit).sum())


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "1e3", "1e5"])
@pytest.mark.parametrize("height", [0.0, 0.2])
def test_watertight_vertex_fan(offset, height):
    # catches: textbook Moller-Trumbore (rays through the shared vertex fall between)
    tris, o, d = fan_rays(offset, height=height)
    assert fan_leaks(tris, o, d) == 0


# ----------------------------------------------------------- degenerate triangles
def degenerate_cases(seed=3, n=4096):
    """Collinear, repeated-vertex, all-zero triangles, rays aimed at their segments."""
    rng = np.random.default_rng(seed)
    cases = []
    for scale in (1e-3, 1.0, 1e3):
        a = rng.normal(size=3) * scale
        b = a + rng.normal(size=3) * scale
        for kind, tri in (
            ("collinear", [a, b, a + 0.5 * (b - a)]),
            ("collinear-exact", [np.zeros(3), np.ones(3) * scale, np.ones(3) * 0.5 * scale]),
            ("repeated", [a, b, b]),
            ("point", [a, a, a]),
            ("zero", [np.zeros(3)] * 3),
        ):
            tri = np.asarray(tri, np.float32)
            s = rng.uniform(0, 1, n)
            target = tri[0].astype(np.float64) + s[:, None] * (tri[1] - tri[0]).astype(np.float64)
            o, d = aim(rng, target, scale * rng.uniform(0.1, 10, n))
            cases.append((f"{kind}@{scale:g}", tri, o, d))
    # The cleared texel: all-zero triangle, rays from the origin (the eye) and near it.
    o = np.zeros((n, 3), np.float32)
    o[n // 2 :] = rng.normal(size=(n - n // 2, 3)) * 1e-3
    cases.append(("zero-from-eye", np.zeros((3, 3), np.float32), o, unit_vectors(rng, n)))
    return cases


def check_degenerate(swap=None):
    bad = {}
    for name, tri, o, d in degenerate_cases():
        t = H.intersect(o, d, tri[0], tri[1], tri[2], 1e30, swap=swap)
        if (t > 0).any():
            bad[name] = int((t > 0).sum())
    return bad


def test_degenerate_and_empty_triangles_never_hit():
    # catches: accepting det != 0 alone (a rounding-noise det on a collinear triangle)
    assert check_degenerate() == {}


def check_nan_inf(swap=None):
    """Rays at the unit triangle with one coordinate NaN or +-Inf: counts of bad answers."""
    rng = np.random.default_rng(4)
    n = 2048
    specials = np.array([np.nan, np.inf, -np.inf, 3e38, -3e38], np.float32)
    p = np.broadcast_to(TRI, (n, 3, 3)).copy()
    idx = rng.integers(0, 9, n)
    p.reshape(n, 9)[np.arange(n), idx] = specials[rng.integers(0, 3, n)]
    o = np.broadcast_to(np.float32([0.2, 0.2, 1]), (n, 3))
    d = np.broadcast_to(np.float32([0, 0, -1]), (n, 3))
    t = H.intersect(o, d, p[:, 0], p[:, 1], p[:, 2], 10.0, swap=swap)
    return {
        "non-finite t": int((~np.isfinite(t)).sum()),
        "t out of range": int((~((t == -1) | ((t > 0) & (t <= 10)))).sum()),
        "hits": int((t != -1).sum()),
    }


def test_nan_inf_vertices_never_hit():
    # catches: negative-form tests (NaN compares false and falls through to a hit)
    bad = check_nan_inf()
    assert bad["non-finite t"] == 0
    assert bad["t out of range"] == 0, "non-finite geometry gave an out-of-range t"
    assert bad["hits"] == 0, f"{bad['hits']} hits on NaN/Inf triangles"


def check_triangle_normal(swap=None):
    """Rows of ps_triangle_normal / ps_intersect_plane that differ from the exact answer."""
    rows, expect = [], []
    for s in (1e-20, 1e-8, 1.0, 1e8, 1e19):
        rows.append(np.array([[0, 0, 0], [s, 0, 0], [0, s, 0]]))
        expect.append([0, 0, 1])
    for tri in (
        [[0, 0, 0]] * 3,
        [[0, 0, 0], [1, 1, 1], [2, 2, 2]],
        [[1, 2, 3], [1, 2, 3], [4, 5, 6]],
    ):
        rows.append(np.array(tri, float))
        expect.append([0, 0, 0])
    p = np.array(rows, np.float32)
    n, t = H.triangle_normal_and_plane(
        p[:, 0], p[:, 1], p[:, 2], [[0.1, 0.1, 1.0]], [[0.0, 0.0, -1.0]], swap=swap
    )
    want_n = np.array(expect, np.float32)
    # the plane test hits the non-degenerate ones at z = 0 (t = 1) and rejects the rest
    want_t = np.array([1.0] * 5 + [-1.0] * 3, np.float32)
    # np.testing.assert_allclose's test (rtol 1e-7, atol 1e-6), NaN counted as wrong
    bad_n = ~np.isclose(n, want_n, rtol=1e-7, atol=1e-6).all(1)
    bad_t = t != want_t
    return {
        "normal": [(float(p[i, 1].max()), n[i].tolist()) for i in np.flatnonzero(bad_n)],
        "plane t": [(float(p[i, 1].max()), float(t[i])) for i in np.flatnonzero(bad_t)],
    }


def test_triangle_normal_tiny_huge_degenerate():
    # catches: unscaled cross product (1e-20 edges underflow, 1e20 edges overflow)
    assert check_triangle_normal() == {"normal": [], "plane t": []}

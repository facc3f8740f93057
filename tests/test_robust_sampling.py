"""Noise and direction sampling (lib_sampling.wgsl): integer parts, edge inputs, chi-square."""

from __future__ import annotations

import gpu_harness as H
import numerics_ref as ref
import numpy as np
from robust_common import gpu

pytestmark = gpu

EDGE_U32 = np.array(
    [0, 1, 255, 256, 0x7FFFFFFF, 0x80000000, 0xFFFFFF00, 0xFFFFFFFE, 0xFFFFFFFF], np.uint32
)


def test_unit_interval_endpoints():
    # catches: x * 2^-32 (0xFFFFFFFF rounds to exactly 1.0)
    out = H.sampling(EDGE_U32, EDGE_U32)
    u = out["unit"].astype(np.float64)
    np.testing.assert_array_equal(u, ref.unit(EDGE_U32))
    assert u.max() == 1 - 2.0**-24 and u.min() == 0.0
    assert np.all(u < 1.0)


def test_pcg_hash_r2_are_bit_exact():
    # catches: a 64-bit or float R2 (fract(n * alpha)); any deviation of the integer hashes
    rng = np.random.default_rng(0)
    x = np.concatenate([EDGE_U32, rng.integers(0, 2**32, 4096, dtype=np.uint64).astype(np.uint32)])
    y = rng.integers(0, 2**32, x.size, dtype=np.uint64).astype(np.uint32)
    z = rng.integers(0, 2**32, x.size, dtype=np.uint64).astype(np.uint32)
    out = H.sampling(x, y, z)
    np.testing.assert_array_equal(out["pcg"], ref.pcg(x))
    np.testing.assert_array_equal(out["hash3"], ref.hash3(x, y, z))
    np.testing.assert_array_equal(out["r2"].astype(np.float64), ref.r2(x, y, z))


def r2_distinct(start=65536, n=4096, swap=None):
    i = np.arange(start, start + n, dtype=np.uint32)
    r = H.sampling(i, 0, 0, swap=swap)["r2"]
    return min(np.unique(r[:, 0]).size, np.unique(r[:, 1]).size), n


def test_r2_keeps_resolution_at_large_indices():
    # catches: float R2 fract(n * 0.7548...) (0.0039 resolution at n = 65536)
    distinct, n = r2_distinct()
    assert distinct == n


def hemisphere_edges(swap=None):
    edge = np.array([0.0, 1 - 2.0**-24, 0.5, 0.5 - 2.0**-24, 2.0**-24], np.float32)
    uu = np.stack(np.meshgrid(edge, edge), -1).reshape(-1, 2)
    _, d = H.disk(uu, swap=swap)
    return uu, d


def test_cosine_hemisphere_at_edge_inputs():
    # guards the map at u = 0, 1 - 2^-24 and the raw extreme words (finite, unit, z >= 0);
    # its naive variant x * 2^-32 is caught by test_unit_interval_endpoints
    uu, d = hemisphere_edges()
    assert np.all(np.isfinite(d))
    assert np.all(d[:, 2] >= 0)
    np.testing.assert_allclose(np.linalg.norm(d.astype(np.float64), axis=1), 1, atol=8 * ref.EPS32)
    want = ref.cosine_hemisphere(uu.astype(np.float64))
    np.testing.assert_allclose(d[:, :2], want[:, :2], atol=8e-7)
    # z = sqrt(1 - |d|^2) is ill-conditioned at the rim: an error e of |d|^2 moves z
    # by at most sqrt(e); |d|^2 is rounded a few times (e <= 8 eps)
    np.testing.assert_allclose(d[:, 2], want[:, 2], atol=np.sqrt(8 * ref.EPS32) + 8e-7)
    # the raw extreme word gives a direction too: ps_unit(0xFFFFFFFF) feeds the map
    out = H.sampling(EDGE_U32, EDGE_U32[::-1])
    assert np.all(np.isfinite(out["dir"])) and np.all(out["dir"][:, 2] >= 0)


def chi_square(n=1 << 18, seed=1, swap=None):
    rng = np.random.default_rng(seed)
    x = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32)
    y = rng.integers(0, 2**32, n, dtype=np.uint64).astype(np.uint32)
    dirs = H.sampling(x, y, swap=swap)["dir"]
    return ref.chi_square_cosine(dirs)


def test_cosine_distribution_chi_square():
    # catches: uniform hemisphere directions (z = u) fed to the cosine estimator
    stat, dof = chi_square()
    assert stat < ref.chi_square_threshold(dof, 1e-6), (stat, dof)


def test_r2_directions_chi_square_as_the_ao_pass_uses_them():
    # catches: a Cranley-Patterson shift that is not modulo 2^32 (clumps directions)
    rng = np.random.default_rng(2)
    pix = 1 << 14
    i = np.tile(np.arange(16, dtype=np.uint32), pix)
    sx = np.repeat(rng.integers(0, 2**32, pix, dtype=np.uint64).astype(np.uint32), 16)
    sy = np.repeat(rng.integers(0, 2**32, pix, dtype=np.uint64).astype(np.uint32), 16)
    u = ref.r2(i, sx, sy)
    np.testing.assert_array_equal(H.sampling(i, sx, sy)["r2"].astype(np.float64), u)
    _, d = H.disk(u.astype(np.float32))
    stat, dof = ref.chi_square_cosine(d)
    assert stat < ref.chi_square_threshold(dof, 1e-6), (stat, dof)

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


def check_bit_exact(swap=None):
    """Mismatching words of ps_pcg, ps_hash3 and ps_r2 against numpy on edge and random words."""
    rng = np.random.default_rng(0)
    x = np.concatenate([EDGE_U32, rng.integers(0, 2**32, 4096, dtype=np.uint64).astype(np.uint32)])
    y = rng.integers(0, 2**32, x.size, dtype=np.uint64).astype(np.uint32)
    z = rng.integers(0, 2**32, x.size, dtype=np.uint64).astype(np.uint32)
    out = H.sampling(x, y, z, swap=swap)
    return {
        "pcg": int((out["pcg"] != ref.pcg(x)).sum()),
        "hash3": int((out["hash3"] != ref.hash3(x, y, z)).sum()),
        "r2": int((out["r2"].astype(np.float64) != ref.r2(x, y, z)).any(1).sum()),
    }


def test_pcg_hash_r2_are_bit_exact():
    # catches: a 64-bit or float R2 (fract(n * alpha)); any deviation of the integer hashes
    assert check_bit_exact() == {"pcg": 0, "hash3": 0, "r2": 0}


def tile_shifts(mode: int, tiles: int = 512, seed: int = 7) -> np.ndarray:
    """ps_pixel_shift of the pixels of ``tiles`` 4x4 tiles: (tiles, 4, 4, 2) u32, [ty, tx]."""
    t = np.arange(tiles)
    tx, ty = (t % 64) * 4, (t // 64) * 4
    dy, dx = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    gx = (tx[:, None, None] + dx).ravel()
    gy = (ty[:, None, None] + dy).ravel()
    return H.pixel_shift(gx, gy, seed, mode).reshape(tiles, 4, 4, 2)


def test_white_noise_shift_is_the_thesis_per_pixel_hash():
    # catches: any change to the rotation the thesis' march was made with (linear_golden.npz)
    rng = np.random.default_rng(3)
    gx, gy = rng.integers(0, 16384, (2, 2048), dtype=np.uint64).astype(np.uint32)
    seed = rng.integers(0, 2**32, 2048, dtype=np.uint64).astype(np.uint32)
    got = H.pixel_shift(gx, gy, seed, 0)
    h = ref.hash3(gx, gy, seed)
    want = np.stack([ref.pcg(h), ref.pcg(h ^ np.uint32(0x9E3779B9))], 1)
    np.testing.assert_array_equal(got, want)


def interleaved_strata(shifts: np.ndarray) -> dict:
    """Per tile: the 16 shifts relative to the first, in 1/16ths (exact multiples?), and
    in each aligned 2x2 block in quarters."""
    rel = (shifts - shifts[:, :1, :1]).reshape(len(shifts), 16, 2)  # u32 wraps: on the torus
    exact = bool(np.all(rel % (1 << 28) == 0))
    sixteenths = rel >> 28
    distinct16 = int(sum(np.unique(t[:, a]).size == 16 for t in sixteenths for a in (0, 1)))
    quarters = 0
    for by in (0, 2):
        for bx in (0, 2):
            blk = shifts[:, by : by + 2, bx : bx + 2] - shifts[:, by : by + 1, bx : bx + 1]
            q = blk.reshape(len(shifts), 4, 2) >> 30
            quarters += int(sum(np.unique(t[:, a]).size == 4 for t in q for a in (0, 1)))
    return {"exact": exact, "distinct16": distinct16, "quarters": quarters}


def test_interleaved_noise_stratifies_each_tile_and_stays_uniform():
    # catches: a per-pixel hash (no strata), offsets that collide (7k -> 4k: four values),
    # one hash per pixel plus offsets (strata lost), a tile hash without offsets (16 equal)
    tiles = 512
    s = tile_shifts(1, tiles)
    assert interleaved_strata(s) == {"exact": True, "distinct16": 2 * tiles, "quarters": 8 * tiles}
    # each pixel alone: uniform over the tiles (chi-square over 16 cells per axis, per
    # position in the tile; alpha = 1e-6 Bonferroni over the 32 tests: about 60 at 15 dof)
    cells = (s >> 28).reshape(tiles, 16, 2)
    for pos in range(16):
        for a in (0, 1):
            counts = np.bincount(cells[:, pos, a], minlength=16)
            exp = tiles / 16
            assert ((counts - exp) ** 2 / exp).sum() < 60.0, (pos, a, counts)
    # and tiles differ: the tile hash, not a constant
    assert np.unique(s[:, 0, 0, 0]).size > tiles * 0.99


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
    # the rim of the square (|d| = 1): there the float32 |d|^2 rounds above 1 at about
    # 2% of the points, so z = sqrt(1 - |d|^2) needs its max(0, ...)
    v = np.arange(1, 4096, dtype=np.float32) / 4096
    rim = [np.stack([np.full_like(v, side), v], 1) for side in (0.0, 1 - 2.0**-24)]
    uu = np.concatenate([uu, *rim, *(r[:, ::-1] for r in rim)])
    _, d = H.disk(uu, swap=swap)
    return uu, d


def check_hemisphere_edges(swap=None):
    """Edge inputs of ps_cosine_hemisphere: counts of directions failing each property."""
    uu, d = hemisphere_edges(swap=swap)
    d64 = d.astype(np.float64)
    want = ref.cosine_hemisphere(uu.astype(np.float64))
    with np.errstate(invalid="ignore"):
        norm_err = np.abs(np.linalg.norm(d64, axis=1) - 1)
        xy_err = np.abs(d64[:, :2] - want[:, :2])
        z_err = np.abs(d64[:, 2] - want[:, 2])
        # the raw extreme word gives a direction too: ps_unit(0xFFFFFFFF) feeds the map
        raw = H.sampling(EDGE_U32, EDGE_U32[::-1], swap=swap)["dir"]
        return {
            "non-finite": int((~np.isfinite(d)).any(1).sum()),
            "z < 0": int((~(d[:, 2] >= 0)).sum()),
            # np.testing.assert_allclose's test: |a - b| <= atol + 1e-7 |b|
            "|d| != 1": int((~(norm_err <= 8 * ref.EPS32 + 1e-7)).sum()),
            "xy off": int((~(xy_err <= 8e-7 + 1e-7 * np.abs(want[:, :2]))).any(1).sum()),
            # z = sqrt(1 - |d|^2) is ill-conditioned at the rim: an error e of |d|^2 moves
            # z by at most sqrt(e); |d|^2 is rounded a few times (e <= 8 eps)
            "z off": int((~(z_err <= np.sqrt(8 * ref.EPS32) + 8e-7 + 1e-7 * want[:, 2])).sum()),
            "raw words bad": int((~(np.isfinite(raw).all(1) & (raw[:, 2] >= 0))).sum()),
        }


def test_cosine_hemisphere_at_edge_inputs():
    # catches: z = sqrt(1 - |d|^2) without max(0, ...) (NaN at the rim), the concentric
    # map without its a = 0 case (0/0 at u = 0.5); guards the map at u = 0, 1 - 2^-24
    # and the raw extreme words (finite, unit, z >= 0)
    bad = check_hemisphere_edges()
    assert all(v == 0 for v in bad.values()), bad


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


def r2_chi_square(swap=None):
    """R2 with per-pixel shifts (16 samples x 16384 pixels, as the AO pass draws them):
    words differing from numpy, and the chi-square of the directions the GPU makes of them."""
    rng = np.random.default_rng(2)
    pix = 1 << 14
    i = np.tile(np.arange(16, dtype=np.uint32), pix)
    sx = np.repeat(rng.integers(0, 2**32, pix, dtype=np.uint64).astype(np.uint32), 16)
    sy = np.repeat(rng.integers(0, 2**32, pix, dtype=np.uint64).astype(np.uint32), 16)
    u = H.sampling(i, sx, sy, swap=swap)["r2"]
    differ = int((u.astype(np.float64) != ref.r2(i, sx, sy)).any(1).sum())
    # the GPU's own u (equal to numpy's when the words match) through the GPU's map
    _, d = H.disk(u, swap=swap)
    stat, dof = ref.chi_square_cosine(d)
    return differ, stat, dof


def test_r2_directions_chi_square_as_the_ao_pass_uses_them():
    # catches: a Cranley-Patterson shift that is not modulo 2^32 (clumps directions)
    differ, stat, dof = r2_chi_square()
    assert differ == 0, f"{differ} R2 points differ from numpy"
    assert stat < ref.chi_square_threshold(dof, 1e-6), (stat, dof)

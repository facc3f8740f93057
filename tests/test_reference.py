"""The Embree reference against the analytic oracles of docs/robustness.md.

Monte-Carlo checks use the tolerance of robustness.md ("Monte Carlo
tolerance"): |mean - oracle| <= 5 sigma, sigma = sqrt(p (1 - p) / N_total)
with N_total = rays x points. Where the oracle varies over the points, sigma
of the mean is sqrt(sum_i p_i (1 - p_i) / rays) / points, which reduces to the
same formula for equal p_i. For the weighted falloffs p (1 - p) still bounds
the per-ray variance (a weight in [0, 1] has E[w^2] <= E[w]). The reference
uses randomised quasi-Monte Carlo, whose error is smaller than this binomial
sigma, so the test is conservative, never loose by a hand-picked number.
Exact oracles (open plane, closed box) allow no deviation at all.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

pytest.importorskip("embreex", reason="the CPU reference needs embreex (Embree 4)")

from wgpu_psrao import oracles, reference
from wgpu_psrao.progress import ProgressBar, format_progress
from wgpu_psrao.reference import reference_ao, self_intersection_offset

RAYS = 16384  # per point: 16 points give N_total = 262144, sigma <= 1e-3
Z = 5.0

UP = np.array([0.0, 1.0, 0.0])
EX = np.array([1.0, 0.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])


def grid(origin, e1, e2, normal, s1, s2):
    """Points origin + a*e1 + b*e2 for a in s1, b in s2, shape (len(s1), len(s2), 3)."""
    a, b = np.meshgrid(np.asarray(s1, float), np.asarray(s2, float), indexing="ij")
    pos = np.asarray(origin, float) + a[..., None] * e1 + b[..., None] * e2
    nrm = np.broadcast_to(np.asarray(normal, float), pos.shape).copy()
    return pos, nrm


def floor_grid(half=0.2, n1=4, n2=4):
    """Points on y = 0 near the axis, normal up."""
    return grid(
        (0.0, 0.0, 0.0), EX, EZ, UP, np.linspace(-half, half, n1), np.linspace(-half, half, n2)
    )


def assert_occlusion_matches(result, oracle, mask=None):
    """5-sigma check of the mean occlusion over the (masked) points."""
    ao = result.ao.astype(np.float64)
    if mask is None:
        mask = np.ones(ao.shape, bool)
    p = np.broadcast_to(np.asarray(oracle, float), ao.shape)[mask]
    measured = 1.0 - ao[mask].mean()
    expected = p.mean()
    sigma = math.sqrt(np.sum(p * (1.0 - p)) / result.rays) / p.size
    assert abs(measured - expected) <= Z * sigma, (
        f"occlusion {measured:.6f} vs oracle {expected:.6f}: "
        f"{(measured - expected) / sigma if sigma else float('inf'):+.2f} sigma"
    )
    return measured, sigma


# --------------------------------------------------------------------------- oracles


@pytest.mark.parametrize("c", [0.3, 0.7])
def test_ceiling_matches_oracle(c):
    R = 1.0
    tris = oracles.ceiling_triangles(c * R, size=6.0 * R)
    pos, nrm = floor_grid()
    res = reference_ao(tris, pos, nrm, None, R, rays=RAYS)
    assert_occlusion_matches(res, oracles.ceiling_occlusion(c * R, R))


@pytest.mark.parametrize("c", [0.25, 0.6])
def test_floor_wall_matches_oracle(c):
    R = 2.0
    d0 = c * R
    tris = oracles.floor_wall_triangles(size=4.0 * R)
    xs = d0 * np.array([0.9, 0.97, 1.03, 1.1])  # oracle evaluated per point
    pos, nrm = grid((0.0, 0.0, 0.0), EX, EZ, UP, xs, np.linspace(-0.3, 0.3, 4))
    res = reference_ao(tris, pos, nrm, None, R, rays=RAYS)
    assert_occlusion_matches(res, oracles.floor_wall_occlusion(pos[..., 0], R))


@pytest.mark.parametrize("alpha_deg", [60, 90, 120])
def test_v_groove_matches_oracle(alpha_deg):
    alpha = math.radians(alpha_deg)
    # Faces 1e4 deep and 4e4 long against points 0.5..2 from the crease: the
    # edge bias (order s / depth) is ~5e-5, far below sigma (~9e-4).
    depth, length, R = 1.0e4, 4.0e4, 1.0e6
    tris = oracles.v_groove_triangles(alpha, length, depth)
    rows = []
    for side in (+1, -1):  # two rows of points on each face
        direction, normal = oracles.v_groove_face(alpha, side)
        pos, nrm = grid((0.0, 0.0, 0.0), direction, EZ, normal, [0.5, 2.0], np.linspace(-1, 1, 4))
        rows.append((pos, nrm))
    pos = np.concatenate([r[0] for r in rows])
    nrm = np.concatenate([r[1] for r in rows])
    res = reference_ao(tris, pos, nrm, None, R, rays=RAYS)
    assert_occlusion_matches(res, oracles.v_groove_occlusion(alpha))


def test_lone_plane_is_open_far_from_origin():
    # Plane centred on the origin: points up to 1.2e4 away keep their raw
    # magnitude in float32 (the scene centre is the origin), the hard case.
    size = 3.0e4
    tris = oracles.plane_triangles(size, divisions=8)
    s = np.array([-1.2e4, -1.0e4 - 0.37, 0.123, 1.0e4 + 0.71])
    pos, nrm = grid((0.0, 0.0, 0.0), EX, EZ, UP, s, s)
    res = reference_ao(tris, pos, nrm, None, radius=10.0, rays=1024)
    assert np.all(res.ao == 1.0)
    assert np.all(res.stderr == 0.0)


def _tilted_far_plane():
    n = np.array([0.3, 0.9, 0.2]) / np.linalg.norm([0.3, 0.9, 0.2])
    t1 = np.cross(n, EX)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    centre = np.array([1.0e4 + 0.1234, 3.3, -1.0e4 + 0.77])
    size = 3.0e4
    tris = oracles.quad_grid_triangles(centre - 0.5 * size * (t1 + t2), size * t1, size * t2, 4)
    normal = np.cross(t1, t2)  # the winding's normal, = n
    rng = np.random.default_rng(1)
    st = rng.uniform(-1.2e4, 1.2e4, (32, 32, 2))
    pos = centre + st[..., :1] * t1 + st[..., 1:] * t2
    return tris, pos, np.broadcast_to(normal, pos.shape).copy()


def test_tilted_far_plane_is_open():
    tris, pos, nrm = _tilted_far_plane()
    res = reference_ao(tris, pos, nrm, None, radius=1.0, rays=256)
    assert np.all(res.ao == 1.0)


def test_tilted_far_plane_self_hits_without_offset(monkeypatch):
    # The previous test has teeth: with no offset, float32 rounding puts many
    # origins below their own plane.
    monkeypatch.setattr(reference, "OFFSET_ULPS", 0.0)
    tris, pos, nrm = _tilted_far_plane()
    res = reference_ao(tris, pos, nrm, None, radius=1.0, rays=256)
    assert np.mean(res.ao < 1.0) > 0.05


def test_inside_closed_box_is_fully_occluded():
    # robustness.md: a point inside a closed surface has O = 1, exactly
    # (watertightness: no ray may leak through a shared edge).
    tris = oracles.inward_box_triangles(1.0)
    rng = np.random.default_rng(7)
    pos = rng.uniform(-0.9, 0.9, (8, 8, 3))
    nrm = rng.normal(size=(8, 8, 3))
    for radius, falloff in ((np.inf, "none"), (np.inf, "linear"), (1e300, "quadratic")):
        res = reference_ao(tris, pos, nrm, None, radius, rays=512, falloff=falloff)
        assert np.all(res.ao == 0.0), (radius, falloff)


# --------------------------------------------------------------------------- estimator


def test_falloffs_on_ceiling():
    R, c = 1.0, 0.5
    tris = oracles.ceiling_triangles(c * R, size=6.0 * R)
    pos, nrm = floor_grid()
    occ = {}
    for falloff in ("none", "linear", "quadratic"):
        res = reference_ao(tris, pos, nrm, None, R, rays=RAYS, falloff=falloff)
        oracle = oracles.ceiling_occlusion(c * R, R, falloff)
        occ[falloff], _ = assert_occlusion_matches(res, oracle)
    assert occ["linear"] < occ["quadratic"] < occ["none"]


def test_cosine_not_uniform():
    # robustness.md, "Sampling": uniform directions averaged without the 2 cos
    # weight give 1 - c on the ceiling; cosine weighting gives 1 - c^2.
    R, c = 1.0, 0.5
    tris = oracles.ceiling_triangles(c * R, size=6.0 * R)
    pos, nrm = floor_grid()
    res = reference_ao(tris, pos, nrm, None, R, rays=RAYS)
    wrong = 1.0 - c
    measured = 1.0 - res.ao.astype(np.float64).mean()
    sigma = math.sqrt(wrong * (1.0 - wrong) / (RAYS * pos.shape[0] * pos.shape[1]))
    assert abs(measured - wrong) > Z * sigma
    assert_occlusion_matches(res, 1.0 - c * c)


def test_stderr_is_binomial_sample_error():
    R, c = 1.0, 0.6
    tris = oracles.ceiling_triangles(c * R, size=6.0 * R)
    pos, nrm = grid((0.0, 0.0, 0.0), EX, EZ, UP, [0.0, 0.1], [0.0, 0.1])
    rays = 64
    res = reference_ao(tris, pos, nrm, None, R, rays=rays)
    a = res.ao.astype(np.float64)
    np.testing.assert_allclose(res.stderr, np.sqrt(a * (1 - a) / (rays - 1)), rtol=1e-5)
    assert res.rays == rays and res.seconds > 0.0
    assert np.all(res.stderr > 0.0)


def test_deterministic_and_chunk_independent():
    tris = oracles.floor_wall_triangles(size=4.0)
    pos, nrm = grid((0.0, 0.0, 0.0), EX, EZ, UP, np.linspace(0.1, 1.0, 6), np.linspace(-1, 1, 5))
    kw = {"radius": 1.0, "rays": 64}
    a = reference_ao(tris, pos, nrm, None, seed=3, **kw)
    b = reference_ao(tris, pos, nrm, None, seed=3, chunk_pixels=7, threads=2, **kw)
    c = reference_ao(tris, pos, nrm, None, seed=4, **kw)
    np.testing.assert_array_equal(a.ao, b.ao)
    np.testing.assert_array_equal(a.stderr, b.stderr)
    assert not np.array_equal(a.ao, c.ao)
    d = reference_ao(tris, pos, nrm, None, seed=3, falloff="linear", chunk_pixels=5, **kw)
    e = reference_ao(tris, pos, nrm, None, seed=3, falloff="linear", threads=1, **kw)
    np.testing.assert_array_equal(d.ao, e.ao)


def test_mask():
    tris = oracles.ceiling_triangles(0.5, size=6.0)
    pos, nrm = floor_grid(n2=3)
    mask = np.zeros(pos.shape[:2], bool)
    mask[1, :] = True
    mask[3, 2] = True
    pos_bad = pos.copy()
    pos_bad[~mask] = np.nan  # masked-out pixels are never read
    full = reference_ao(tris, pos, nrm, None, 1.0, rays=128)
    part = reference_ao(tris, pos_bad, nrm, mask, 1.0, rays=128, chunk_pixels=2)
    assert part.ao.shape == mask.shape == part.stderr.shape == part.offset.shape
    assert part.ao.dtype == np.float32 and part.stderr.dtype == np.float32
    assert np.all(part.ao[~mask] == 1.0)
    assert np.all(part.stderr[~mask] == 0.0)
    assert np.all(part.offset[~mask] == 0.0)
    # The per-pixel rotation is keyed by the pixel, not by its rank in the mask.
    np.testing.assert_array_equal(part.ao[mask], full.ao[mask])
    assert np.all(part.ao[mask] < 1.0)

    empty = reference_ao(tris, pos_bad, nrm, np.zeros_like(mask), 1.0)
    assert np.all(empty.ao == 1.0) and np.all(empty.stderr == 0.0)
    with pytest.raises(ValueError):
        reference_ao(tris, pos_bad, nrm, None, 1.0)


def test_offset_is_scale_aware_and_honours_min_offset():
    tris = oracles.plane_triangles(2.0, center=(5.0e3, 0.0, 0.0))
    pos, nrm = grid((5.0e3, 0.0, 0.0), EX, EZ, UP, [0.0, 0.5], [0.0, 0.5])
    res = reference_ao(tris, pos, nrm, None, 1.0, rays=16)
    # Translated to its centre, the scene's magnitude is 1, not 5e3.
    expected = reference.OFFSET_ULPS * float(np.spacing(np.float32(1.0)))
    np.testing.assert_allclose(res.offset, expected, rtol=1e-6)
    big = reference_ao(tris, pos, nrm, None, 1.0, rays=16, min_offset=1e-3)
    np.testing.assert_allclose(big.offset, 1e-3, rtol=1e-6)
    np.testing.assert_array_equal(big.ao, 1.0)
    ulps = np.spacing(np.float32([1.0, 1024.0]))
    np.testing.assert_allclose(
        self_intersection_offset([1.0, 1024.0]), reference.OFFSET_ULPS * ulps, rtol=1e-7
    )


def test_progress_callback():
    tris = oracles.plane_triangles(4.0)
    pos, nrm = floor_grid(1.0, 5, 5)
    calls = []

    def progress(done, total):
        calls.append((done, total))

    reference_ao(tris, pos, nrm, None, 1.0, rays=8, chunk_pixels=6, progress=progress)
    assert calls == [(6, 25), (12, 25), (18, 25), (24, 25), (25, 25)]


def test_bad_arguments():
    tris = oracles.plane_triangles(4.0)
    pos, nrm = grid((0.0, 0.0, 0.0), EX, EZ, UP, [0.0], [0.0])
    with pytest.raises(ValueError):
        reference_ao(tris, pos, nrm, None, 1.0, rays=1)
    with pytest.raises(ValueError):
        reference_ao(tris, pos, nrm, None, 1.0, falloff="cubic")
    with pytest.raises(ValueError):
        reference_ao(tris, pos, nrm, None, 0.0)
    with pytest.raises(ValueError):
        reference_ao(tris, pos, np.zeros_like(nrm), None, 1.0)


def test_duff_frame_is_orthonormal():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(1000, 3))
    # robustness.md's failure case for Frisvad 2012, the z = 0 case and the poles.
    frisvad_bad = [0.00038527316, 0.00038460016, -0.99999988079]
    n = np.concatenate([n, [frisvad_bad, [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t, b = reference._duff_frame(n)
    for u, v in ((t, n), (b, n), (t, b)):
        assert np.abs(np.sum(u * v, axis=1)).max() < 1e-12
    for u in (t, b):
        assert np.abs(np.linalg.norm(u, axis=1) - 1.0).max() < 1e-12
    np.testing.assert_allclose(np.cross(t, b), n, atol=1e-12)


def test_directions_are_cosine_hemisphere():
    n = np.tile([[0.0, 0.0, -1.0]], (4, 1))
    base = reference._r2_points(4096)
    shifts = reference._pixel_shifts(np.uint64(0), np.arange(4))
    d = reference._cosine_directions(base, shifts, n).astype(np.float64)
    cos = -d[..., 2]
    assert cos.min() >= 0.0
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-6)
    # Cosine-weighted: E[cos] = 2/3, E[cos^2] = 1/2 (uniform would give 1/2, 1/3).
    assert abs(cos.mean() - 2 / 3) < 2e-3
    assert abs((cos**2).mean() - 1 / 2) < 2e-3


# --------------------------------------------------------------------------- oracles/builders


def test_oracle_limits():
    assert oracles.ceiling_occlusion(0.0, 1.0) == 1.0
    assert oracles.ceiling_occlusion(1.0, 1.0) == 0.0
    assert oracles.ceiling_occlusion(2.0, 1.0, "quadratic") == 0.0
    assert oracles.floor_wall_occlusion(0.0, 1.0) == 0.5
    assert oracles.floor_wall_occlusion(1.5, 1.0) == 0.0
    assert oracles.v_groove_occlusion(math.pi) == pytest.approx(0.0, abs=1e-15)
    assert oracles.v_groove_occlusion(math.pi / 2) == pytest.approx(0.5)
    np.testing.assert_allclose(oracles.ceiling_occlusion(np.array([0.5]), 1.0, "linear"), [0.25])


@pytest.mark.parametrize(
    "tris, normals",
    [
        (oracles.plane_triangles(2.0), [UP]),
        (oracles.ceiling_triangles(1.0, 2.0), [UP, -UP]),
        (oracles.floor_wall_triangles(2.0), [UP, EX]),
        (
            oracles.v_groove_triangles(math.radians(90), 2.0, 1.0),
            [oracles.v_groove_face(math.radians(90), s)[1] for s in (+1, -1)],
        ),
    ],
)
def test_builders_wind_towards_the_open_side(tris, normals):
    assert tris.dtype == np.float64 and tris.shape[1:] == (3, 3)
    ng = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    ng /= np.linalg.norm(ng, axis=1, keepdims=True)
    parts = np.split(ng, len(normals))
    assert all(len(p) >= 8 for p in parts)
    for part, normal in zip(parts, normals, strict=True):
        np.testing.assert_allclose(part, np.broadcast_to(normal, part.shape), atol=1e-12)


# --------------------------------------------------------------------------- progress bar


def test_format_progress():
    assert format_progress(42, 100, 1.23, width=10) == "[####......]  42% 1.2 s"
    assert format_progress(0, 0, 0.0, width=4) == "[####] 100% 0.0 s"


def test_progress_bar_writes_only_when_forced_or_tty():
    quiet = io.StringIO()
    bar = ProgressBar(stream=quiet)
    bar(1, 2)
    bar.close()
    assert quiet.getvalue() == ""

    out = io.StringIO()
    with ProgressBar("ref", stream=out, force=True, width=4) as bar:
        bar.update(1, 2)
        bar.update(2, 2)
    text = out.getvalue()
    assert text.startswith("\rref [##..]  50%")
    assert "\rref [####] 100%" in text and text.endswith(" s\n")

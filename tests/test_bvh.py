"""The BVH of the GPU ray tracer: structure, brute-force equality, and the WGSL traversal."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_psrao import oracles
from wgpu_psrao.bvh import MAX_DEPTH, _intersect, build_bvh, closest_hit


def random_soup(n: int, seed: int = 0, spread: float = 0.05) -> np.ndarray:
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1.0, 1.0, (n, 1, 3))
    return centres + rng.normal(scale=spread, size=(n, 3, 3))


def brute_force(tris, o, d, t_max):
    """Moller-Trumbore against every triangle at once (float64): t or -1 per triangle."""
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    pv = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pv)
    ok = det != 0
    det = np.where(ok, det, 1.0)
    tv = o - tris[:, 0]
    u = np.einsum("ij,ij->i", tv, pv) / det
    qv = np.cross(tv, e1)
    v = (qv @ d) / det
    t = np.einsum("ij,ij->i", e2, qv) / det
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t <= t_max)
    return np.where(hit, t, -1.0)


def leaves(bvh):
    return [(int(bvh.a[i]), int(bvh.count[i])) for i in range(bvh.node_count) if bvh.count[i]]


@pytest.mark.parametrize("n", [1, 2, 5, 300, 3000])
def test_every_triangle_in_exactly_one_leaf(n):
    bvh = build_bvh(random_soup(n))
    ranges = sorted(leaves(bvh))
    covered = np.concatenate([bvh.order[a : a + c] for a, c in ranges])
    assert sorted(covered.tolist()) == list(range(n))
    # leaf ranges tile `order` without overlap
    pos = 0
    for a, c in ranges:
        assert a == pos
        pos += c
    assert pos == n
    assert bvh.depth <= MAX_DEPTH + 1


def test_bounds_contain_children_and_triangles():
    tris = random_soup(2000, seed=3)
    bvh = build_bvh(tris)
    for i in range(bvh.node_count):
        a, c = int(bvh.a[i]), int(bvh.count[i])
        if c == 0:
            for child in (a, a + 1):
                assert np.all(bvh.lo[i] <= bvh.lo[child]) and np.all(bvh.hi[i] >= bvh.hi[child])
        else:
            t = tris[bvh.order[a : a + c]]
            assert np.all(t.min(axis=(0, 1)) >= bvh.lo[i]) and np.all(
                t.max(axis=(0, 1)) <= bvh.hi[i]
            )
    assert bvh.count.max() <= 4 or bvh.depth > MAX_DEPTH


def test_sah_beats_nothing():
    # The SAH tree must be far cheaper to traverse than a flat list: leaves small.
    bvh = build_bvh(random_soup(4000, seed=5))
    sizes = np.array([c for _, c in leaves(bvh)])
    assert sizes.max() <= 4 and sizes.mean() >= 1.5


def test_identical_centroids_fall_back_to_median_splits():
    rng = np.random.default_rng(1)
    tris = np.tile(rng.normal(size=(1, 3, 3)), (50, 1, 1))
    bvh = build_bvh(tris)
    assert sorted(bvh.order.tolist()) == list(range(50))
    assert max(c for _, c in leaves(bvh)) <= 4


@pytest.mark.parametrize("seed", [0, 1])
def test_closest_hit_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    tris = random_soup(800, seed=seed, spread=0.1)
    bvh = build_bvh(tris)
    misses = hits = 0
    for _ in range(300):
        o = rng.uniform(-1.5, 1.5, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        t_max = float(rng.uniform(0.2, 4.0))
        t, ti = closest_hit(bvh, tris, o, d, t_max)
        ts = brute_force(tris, o, d, t_max)
        ts = ts[ts > 0]
        if ts.size == 0:
            assert t == -1.0 and ti == -1
            misses += 1
        else:
            assert t == pytest.approx(ts.min(), rel=1e-12)
            assert _intersect(o, d, tris[ti], t_max) == pytest.approx(t, rel=1e-12)
            hits += 1
    assert hits > 30 and misses > 30  # both branches exercised


def test_axis_aligned_rays_and_flat_scene():
    # Zero direction components (1/d is huge) and a flat box extent along y.
    tris = oracles.plane_triangles(2.0, divisions=6)
    bvh = build_bvh(tris)
    t, ti = closest_hit(bvh, tris, (0.1, 1.0, 0.2), (0.0, -1.0, 0.0), 5.0)
    assert t == pytest.approx(1.0) and ti >= 0
    t, _ = closest_hit(bvh, tris, (0.1, 1.0, 0.2), (0.0, 1.0, 0.0), 5.0)
    assert t == -1.0


def test_packed_nodes_are_conservative_in_float32():
    tris = random_soup(500, seed=7) + 1000.0
    bvh = build_bvh(tris)
    eye = np.array([1000.3, 999.1, 1001.7])
    nodes = bvh.packed_nodes(eye)
    rel = (tris - eye).astype(np.float32)  # what the GPU holds
    for i in range(bvh.node_count):
        a, c = int(bvh.a[i]), int(bvh.count[i])
        if c:
            t = rel[bvh.order[a : a + c]]
            assert np.all(t.min(axis=(0, 1)) >= nodes[i, 0:3])
            assert np.all(t.max(axis=(0, 1)) <= nodes[i, 4:7])
    assert np.array_equal(nodes[:, 7].view(np.uint32), bvh.count)
    assert np.array_equal(nodes[:, 3].view(np.uint32), bvh.a)


def test_empty_input_is_an_error():
    with pytest.raises(ValueError):
        build_bvh(np.zeros((0, 3, 3)))


# --------------------------------------------------------------------------- GPU


@pytest.mark.gpu
def test_rtao_inside_a_closed_box_is_fully_occluded():
    # Watertight traversal + intersection: from inside a closed box every ray hits.
    from wgpu_psrao.camera import Camera
    from wgpu_psrao.renderer import Renderer
    from wgpu_psrao.scene import Scene
    from wgpu_psrao.settings import Settings

    cam = Camera((0.3, 0.2, 0.4), (-0.5, -0.3, -1.0), (0.0, 1.0, 0.0), 90.0)
    scene = Scene.from_triangles(oracles.inward_box_triangles(1.0), cam, name="box")
    s = Settings(width=32, height=24, blur=False, method="rtao", samples=64, radius=10.0)
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    mask, _, _ = r.surface()
    assert mask.all()
    assert np.all(r.ao() == 0.0)


@pytest.mark.gpu
def test_rtao_matches_the_reference_on_the_default_scene():
    from wgpu_psrao.reference import reference_ao
    from wgpu_psrao.renderer import Renderer
    from wgpu_psrao.scene import load_scene

    scene = load_scene()
    s = scene.render_settings().replace(
        width=48, height=36, blur=False, method="rtao", samples=64, storage="triangle-id"
    )
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    mask, pos, nrm = r.surface()
    ref = reference_ao(scene.triangles(), pos, nrm, mask, s.radius, rays=256)
    diff = r.ao()[mask].astype(np.float64) - ref.ao[mask]
    # Two unbiased estimators (64 and 256 rays): the mean difference is noise only.
    sigma = np.sqrt(np.mean(ref.ao[mask] * (1 - ref.ao[mask])) * (1 / 64 + 1 / 256) / mask.sum())
    assert abs(diff.mean()) < 5 * sigma + 2e-3
    assert np.abs(diff).mean() < 0.05

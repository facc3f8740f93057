"""k-bit packing (wgsl/lib/lib_pack.wgsl) against its numpy mirror and a float64 reference."""

from __future__ import annotations

import gpu_harness as H
import numerics_ref as ref
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from robust_common import FAST, gpu

from wgpu_psrao import packing
from wgpu_psrao.camera import Camera
from wgpu_psrao.renderer import Renderer
from wgpu_psrao.scene import Scene
from wgpu_psrao.settings import Settings

pytestmark = gpu

ENDPOINTS = np.array(
    [
        0.0,
        -0.0,
        1.0,
        np.nextafter(1, 2),
        2.0,
        1e30,
        -1.0,
        -1e-30,
        np.nan,
        np.inf,
        -np.inf,
        0.5,
        1e-30,
        np.nextafter(1, 0),
        1 / 3,
    ],
    np.float32,
)


def check_endpoints(swap=None):
    """Per bit width, the endpoints whose code or decode is wrong."""
    bad = {}
    for k in range(1, 33):
        q, dec = H.quantize(ENDPOINTS, k, swap=swap)
        mask = packing.field_mask(k)
        mirror = packing.quantize(ENDPOINTS, k)
        exact, _ = ref.quantize(ENDPOINTS.astype(np.float64), k)
        exact = np.where(np.isposinf(ENDPOINTS), mask, exact)
        wrong = (q > mask) | (q != mirror)
        # 0 and everything below decodes to exactly 0, 1 and above to exactly 1
        lo = ~(ENDPOINTS > 0) & ~np.isposinf(ENDPOINTS)
        hi = (ENDPOINTS >= 1) | np.isposinf(ENDPOINTS)
        wrong |= lo & (dec != 0) | hi & (dec != 1)
        # float32 arithmetic: (2^k - 1) * x is rounded to 24 bits, so the code is the
        # exact round-to-nearest up to k = 16 and within one level above
        diff = np.abs(q.astype(np.float64) - exact)
        wrong |= diff > (0 if k <= 16 else 1)
        if wrong.any():
            bad[k] = [float(x) for x in ENDPOINTS[wrong]]
    return bad


def test_quantize_endpoints_every_bit_width():
    # catches: u32(x * 2^k) (1.0 spills to 2^k) and the (1 << k) - 1 mask (0 at k = 32)
    assert check_endpoints() == {}


def round_trip_bias(k, n=1 << 16, seed=0, swap=None):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, n).astype(np.float32)
    _, dec = H.quantize(x, k, swap=swap)
    err = dec.astype(np.float64) - x
    step = 1.0 / (2.0**k - 1)
    # the rounding error of a uniform x is uniform on +-step/2: sigma of the mean
    sigma = step / np.sqrt(12 * n)
    return err, step, sigma


@pytest.mark.parametrize("k", [1, 3, 8, 10, 11, 16])
def test_round_trip_error_and_bias(k):
    # catches: floor encode with q / 2^k decode (bias of half a step)
    err, _, sigma = round_trip_bias(k)
    assert np.abs(err).max() <= ref.quantize_error_bound(k)
    assert abs(err.mean()) <= ref.z_bound(6) * sigma + 4 * ref.EPS32


BITS = [(11, 11, 10), (10, 11, 11), (1, 1, 30), (30, 1, 1), (1, 30, 1), (8, 8, 8), (3, 4, 5)]


@FAST
@given(
    bits=st.sampled_from(BITS),
    extent_exp=st.floats(-6, 6),
    center_exp=st.floats(-6, 6),
    seed=st.integers(0, 2**31),
)
def test_pack_matches_numpy_mirror(bits, extent_exp, center_exp, seed):
    # catches: a mirror that rounds in float64 (words differ from the GPU's)
    assert check_pack_mirror(bits, extent_exp, center_exp, seed) == {
        "words differ": 0,
        "decode off": 0,
        "moved > half step": 0,
    }


def check_pack_mirror(bits, extent_exp, center_exp, seed, swap=None):
    """GPU pack/unpack against wgpu_psrao/packing.py: counts of disagreeing vertices."""
    rng = np.random.default_rng(seed)
    ext = (10.0**extent_exp * rng.uniform(0.2, 1, 3)).astype(np.float32)
    lo = (rng.choice([-1, 1], 3) * 10.0**center_exp).astype(np.float32)
    inv = (1.0 / ext.astype(np.float64)).astype(np.float32)
    n = 4096
    u = rng.uniform(-0.05, 1.05, (n, 3))
    u[: n // 8] = rng.choice([0.0, 1.0], (n // 8, 3))  # box corners and faces
    p = (lo + u * ext).astype(np.float32)
    w, dec = H.pack(p, lo, inv, ext, bits, swap=swap)
    words = packing.pack_vertices(p, lo, inv, bits)
    mirror = packing.unpack_vertices(w, lo, ext, bits)
    # the decode is box_min + extent * u: one product and one sum, a fused
    # multiply-add may differ by one rounding of the larger term
    tol = 2 * ref.EPS32 * (np.abs(lo) + np.abs(ext))
    step = packing.quantization_step(ext, bits)
    inside = ((u >= 0) & (u <= 1)).all(1)
    moved = np.abs(dec.astype(np.float64) - p)[inside]
    bound = 0.5 * step + 4 * ref.EPS32 * (np.abs(lo) + ext) + 1e-30
    return {
        "words differ": int((w != words).sum()) if w.shape == words.shape else n,
        "decode off": int((~(np.abs(dec.astype(np.float64) - mirror) <= tol)).any(1).sum()),
        "moved > half step": int((~(moved <= bound)).any(1).sum()),
    }


def fan_scene(k=6, center=(0.2, 0.1, -0.3)):
    c = np.asarray(center, float)
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False) + 0.3
    rim = (
        c + np.stack([np.cos(ang), np.zeros(k), np.sin(ang)], 1) * np.linspace(0.7, 1.3, k)[:, None]
    )
    tris = np.stack([np.broadcast_to(c, (k, 3)), np.roll(rim, -1, 0), rim], 1)
    cam = Camera(eye=(0.3, 2.5, 0.4), target=tuple(c), up=(0, 0, -1), fov_y=70)
    return tris, cam


def check_shared_vertex(bits):
    """Render a fan in packed storage; how the words of its shared vertices disagree."""
    tris, cam = fan_scene()
    r = Renderer(
        Scene.from_triangles(tris, cam),
        Settings(width=96, height=72, storage="packed", bits=bits, blur=False),
    )
    r.render(outputs=("ao",))
    words = r.read_texture("tri_packed").reshape(-1, 4)
    words = words[words[:, 3] > 0]
    ids = np.unique(words[:, 3])
    centre = words[:, 0]  # vertex 0 of every triangle is the shared centre
    lo, ext = r.packing_frame()
    inv = (1.0 / ext.astype(np.float64)).astype(np.float32)
    rel = (tris[0, 0] - np.asarray(cam.eye)).astype(np.float32)
    # rim vertices are shared by neighbouring triangles (v1 of one is v2 of the next)
    by_id = {int(i): words[words[:, 3] == i][0] for i in ids}
    rim = [
        t
        for t in range(1, len(tris) + 1)
        if t in by_id and t % len(tris) + 1 in by_id and by_id[t][1] != by_id[t % len(tris) + 1][2]
    ]
    return {
        "triangles on screen": f"{len(ids)} of {len(tris)}",
        "centre words": int(np.unique(centre).size),
        "centre == mirror": bool(np.all(centre == packing.pack_vertices(rel, lo, inv, bits))),
        "rim vertices differing": len(rim),
    }


@pytest.mark.parametrize("bits", [(11, 11, 10), (3, 3, 3), (1, 1, 30), (16, 8, 8)])
def test_shared_vertex_packs_bit_identically(bits):
    # catches: quantizing relative to each triangle (its own box, or a delta from v0):
    # the shared vertex gets a different word in each triangle and the fan cracks
    got = check_shared_vertex(bits)
    n = len(fan_scene()[0])
    assert got["triangles on screen"] == f"{n} of {n}", "every fan triangle must be on screen"
    assert got["centre words"] == 1, f"{got['centre words']} different words for one vertex"
    assert got["centre == mirror"]
    assert got["rim vertices differing"] == 0

"""The peer AO methods (ssao, hbao, gtao, vbao, alchemy, rtao) on analytic scenes.

- An open plane: nothing occludes, every method must say so.
- A 90-degree V-groove seen along its bisector: near the crease each method
  must match the ground truth within its documented bias
  (wgpu_psrao.passes.peers.GROOVE_BIAS, docs/bench.md "The peers").
- vbao's point: with an unbounded thickness it is GTAO; with its default one it
  has no halo around the thin pole of the bench scene ``thin``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wgpu_psrao import oracles
from wgpu_psrao.bench import scene_path
from wgpu_psrao.camera import Camera
from wgpu_psrao.passes.peers import GROOVE_BIAS
from wgpu_psrao.reference import reference_ao
from wgpu_psrao.reference_cli import reference_for_renderer
from wgpu_psrao.scene import Scene
from wgpu_psrao.settings import METHODS, Settings

pytestmark = pytest.mark.gpu

PEERS = [m for m in METHODS if m != "psrao"]
W, H = 64, 48


@pytest.fixture(scope="module")
def plane_renderer():
    from wgpu_psrao.renderer import Renderer

    tris = oracles.plane_triangles(40.0, divisions=8)
    cam = Camera((0.3, 1.6, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 50.0)
    scene = Scene.from_triangles(tris, cam, name="plane")
    return Renderer(scene, Settings(width=W, height=H, blur=False))


@pytest.mark.parametrize("method", PEERS)
def test_open_plane_is_unoccluded(plane_renderer, method):
    r = plane_renderer
    s = Settings(width=W, height=H, blur=False, method=method, samples=16, steps=8, radius=0.5)
    r.render(settings=s, outputs=("ao", "surface"))
    mask, _, _ = r.surface()
    ao = r.ao()
    assert mask.mean() > 0.9
    a = ao[mask]
    # Exact G-buffer points: no false occlusion on a plane. GTAO loses up to 3% at
    # the far edge of the plane, seen at under 5 degrees (docs/bench.md, "Known
    # limits"); everything else is float rounding.
    assert a.min() >= (0.96 if method == "gtao" else 0.99), (method, float(a.min()))
    assert a.mean() >= 0.997, (method, float(a.mean()))


ALPHA = math.pi / 2
R = 1.0


@pytest.fixture(scope="module")
def groove():
    from wgpu_psrao.renderer import Renderer

    depth, length = 2.0, 12.0
    tris = oracles.v_groove_triangles(ALPHA, length, depth, divisions=8)
    # Along the bisector (straight down the groove's axis of symmetry), the whole
    # cross-section on screen: faces rise to |x| = 2 at y = 2.
    cam = Camera((0.0, 7.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 50.0)
    scene = Scene.from_triangles(tris, cam, name="v-groove")
    r = Renderer(scene, Settings(width=W, height=H, blur=False, radius=R))
    r.render(settings=Settings(width=W, height=H, blur=False, radius=R), outputs=("surface",))
    mask, pos, nrm = r.surface()
    # face pixels near the crease (slant distance s <= 0.35 R) and near the centre
    # along the crease (|z| <= 1.5), so the finite faces do not matter
    s = np.abs(pos[..., 0]) / math.sin(ALPHA / 2)
    near = mask & (s <= 0.35 * R) & (s >= 0.02) & (np.abs(pos[..., 2]) <= 1.5)
    ref = reference_ao(tris, pos, nrm, near, R, rays=1024, min_offset=r.self_offset(r.settings))
    return r, near, ref, s


def test_groove_reference_is_near_the_oracle(groove):
    _, near, ref, s = groove
    assert near.sum() >= 40
    oracle = 1.0 - oracles.v_groove_occlusion(ALPHA)
    # Finite R: a point at distance s from the crease sees about 0.6 s / R less
    # occlusion than the infinite-radius oracle (1 + cos a) / 2.
    deficit = ref.ao[near].mean() - oracle
    assert 0.0 <= deficit <= 0.6 * s[near].max() / R + 0.01


@pytest.mark.parametrize("method", PEERS)
def test_groove_within_documented_bias(groove, method):
    r, near, ref, _ = groove
    s = Settings(width=W, height=H, blur=False, method=method, samples=32, steps=16, radius=R)
    r.render(settings=s, outputs=("ao",))
    ao = r.ao()
    bias = float(ao[near].mean() - ref.ao[near].mean())
    lo, hi = GROOVE_BIAS[method]
    # the reference's own Monte Carlo error of the mean is ~1e-3; allow 0.01 of noise
    assert lo - 0.01 <= bias <= hi + 0.01, (method, bias)


def test_vbao_without_a_thickness_bound_is_gtao(groove):
    # a thickness far beyond the scene fills every sector below the highest horizon
    # on each side: the bitmask integral is GTAO's slice integral (same slices, same
    # samples); what is left is GTAO's per-slice normalization (vbao takes the ratio)
    r, near, _, _ = groove
    base = Settings(width=W, height=H, blur=False, samples=32, steps=16, radius=R)
    r.render(settings=base.replace(method="gtao"), outputs=("ao",))
    gtao = r.ao()[near].astype(np.float64)
    r.render(settings=base.replace(method="vbao", thickness=1e3), outputs=("ao",))
    deep = r.ao()[near].astype(np.float64)
    r.render(settings=base.replace(method="vbao", thickness=0.02), outputs=("ao",))
    shallow = r.ao()[near].astype(np.float64)
    assert abs(deep.mean() - gtao.mean()) < 0.003, (deep.mean(), gtao.mean())
    assert np.abs(deep - gtao).max() < 0.05
    # ... and a thin one lets light through between the samples' intervals
    assert shallow.mean() > deep.mean() + 0.05, (shallow.mean(), deep.mean())


def test_vbao_has_no_halo_behind_a_thin_pole():
    # bench scene "thin": a 6 cm pole 45 cm before a wall; GTAO's infinitely thick
    # depth darkens the wall around it (too occluded), vbao's thickness does not
    from wgpu_psrao import Renderer, load_scene

    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=W, height=H, samples=16, steps=16, storage="triangle-id", blur=False
    )
    r = Renderer(scene, base)
    r.render(settings=base.replace(method="gtao"), outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, base, rays=256, seed=1)
    err = {}
    for method in ("gtao", "vbao"):
        r.render(settings=base.replace(method=method), outputs=("ao",))
        e = r.ao().astype(np.float64)[mask] - ref.ao[mask]
        err[method] = (float(np.abs(e).mean()), float(e.mean()))
    # measured (64x48, 16 x 16, thickness 0.15): gtao 0.034 (bias -0.024), vbao 0.009
    assert err["gtao"][1] < -0.01, err  # the halo
    assert err["vbao"][0] < 0.5 * err["gtao"][0], err
    assert abs(err["vbao"][1]) < 0.01, err

"""The peel layer (``--layers 3``): per texel the nearest triangle behind its solid,
tested exactly by both marches where a ray passes behind that solid."""

from __future__ import annotations

import numpy as np
import pytest
from robust_common import gpu
from test_layers import ball_on_floor, errors

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.errors import InputError
from wgpu_psrao.frame import make_plan
from wgpu_psrao.settings import Settings

pytestmark = gpu
SMALL = Settings(width=96, height=72, samples=16, storage="float", blur=False, guard_band=0)


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_peel_layer_only_adds_exact_hits(march):
    # three layers march as two and test one more real triangle behind the solids: no
    # pixel gets lighter, and the default scene's hidden steps and floor darken some
    # (the hierarchical march visits more texels, its far bounds reaching the peel
    # triangles: a cap it cannot reach, so no direction is cut short)
    s = SMALL.replace(march=march, steps=1024)
    r = Renderer(load_scene(), s)
    two = r.render(settings=s.replace(layers=2), outputs=("ao",))
    ao2 = r.ao().copy()
    three = r.render(settings=s.replace(layers=3), outputs=("ao",))
    ao3 = r.ao()
    assert "peel" in three.passes and "peel" not in two.passes
    assert np.all(ao3 <= ao2)
    assert (ao3 < ao2 - 1e-3).sum() >= 50


@pytest.mark.parametrize("back_pass", ["raster", "compute", "fused"])
def test_peel_layer_lies_behind_the_solid_and_covers_the_pixel(back_pass):
    # per pixel with a peel triangle: not the front or the back one, its plane behind
    # the solid's far end along the pixel's centre ray, and the ray inside it
    scene = load_scene()
    s = SMALL.replace(layers=3, back_pass=back_pass, storage="triangle-id")
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    peel = r.read_texture("peel_tri_id").astype(np.int64)
    front = r.read_texture("tri_id").astype(np.int64)
    back = r.read_texture("back_tri_id").astype(np.int64)
    pos = r.read_texture("position").astype(np.float64)
    back_pos = r.read_texture("back_position").astype(np.float64)
    has = peel > 0
    assert has.sum() > 200
    assert not np.any(has & ((peel == front) | (peel == back)))
    # the scene's triangles, camera-relative in float64 (the eye at the origin)
    eye = np.asarray(scene.camera.eye, np.float64)
    tris = np.concatenate([m.positions[m.indices] for m in scene.meshes]) - eye
    ys, xs = np.nonzero(has)
    t = tris[peel[ys, xs] - 1]
    d = pos[ys, xs, :3] / np.linalg.norm(pos[ys, xs, :3], axis=1, keepdims=True)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    dist = np.einsum("ij,ij->i", n, t[:, 0]) / np.einsum("ij,ij->i", n, d)
    end = np.where(
        back_pos[ys, xs, 3] > 0,
        np.linalg.norm(back_pos[ys, xs, :3], axis=1),
        np.linalg.norm(pos[ys, xs, :3], axis=1),
    )
    assert (dist > end * (1 - 1e-4)).mean() > 0.99
    x = d * dist[:, None]
    inside = [
        np.einsum("ij,ij->i", np.cross(t[:, (k + 1) % 3] - t[:, k], x - t[:, k]), n) >= -1e-9
        for k in range(3)
    ]
    assert np.logical_and.reduce(inside).mean() > 0.98
    # of a closed mesh only the faces a ray enters it by (its outward normal towards
    # the eye); the floor, an open mesh, may be seen from either side
    from wgpu_psrao.solids import triangle_solid_codes

    code = triangle_solid_codes(scene.meshes)[peel[ys, xs] - 1]
    closed = code != 0
    outward = np.where((code & 1) == 1, -1.0, 1.0)[:, None] * n
    assert closed.sum() > 50
    assert np.all(np.einsum("ij,ij->i", outward, d)[closed] < 0)


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_peel_layer_finds_what_solids_hide_from_the_view(march):
    # the default scene: the step behind the box, the floor and the wall behind the
    # sphere occlude points the front and back layers leave open (too open by +0.004
    # at 192x144 with 128 directions; three layers +0.0008, MAE 0.0083 -> 0.0055; here,
    # without a guard band: bias +0.0049 -> +0.0023, MAE 0.0156 -> 0.0135; the
    # hierarchical march, which also enters the solid past silhouette centre lines:
    # +0.0027 -> -0.0003, MAE 0.0147 -> 0.0124)
    base = SMALL.replace(samples=32, march=march)
    err = errors(load_scene(), base, {2: dict(layers=2), 3: dict(layers=3)})
    (mae2, bias2), (mae3, bias3) = err[2], err[3]
    assert bias2 > 0.002, err
    assert abs(bias3) < 0.6 * bias2 and mae3 < 0.9 * mae2, err


def test_peel_layer_keeps_the_ball_and_floor_and_the_thin_pole():
    # where nothing hides behind the solids, a third layer changes little
    err = errors(ball_on_floor(), SMALL.replace(samples=32), {2: {"layers": 2}, 3: {"layers": 3}})
    assert err[3][0] <= err[2][0] + 0.001, err


def test_four_layers_do_not_exist_and_three_hold_only_their_own():
    with pytest.raises(InputError, match=r"'layers': must be in \[1, 3\]"):
        SMALL.replace(layers=4)
    # the peel pass and its texture exist only with three layers; it reuses the compute
    # back pass's per-pixel atomics, which the raster back pass alone does not need
    raster = SMALL.replace(back_pass="raster")
    p2 = make_plan(raster.replace(layers=2), ("ao",), ("ao",), True)
    p3 = make_plan(raster.replace(layers=3), ("ao",), ("ao",), True)
    assert "peel" not in p2.pass_names() and "peel_tri_id" not in p2.textures()
    assert p2.buffers() == []
    assert p3.pass_names().index("peel") > p3.pass_names().index("back_surface")
    assert "peel_tri_id" in p3.textures() and "back_big" in p3.buffers()
    # the hierarchical march reads it too, after the pyramid that bounds it
    h3 = make_plan(raster.replace(layers=3, march="hierarchical"), ("ao",), ("ao",), True)
    assert h3.pass_names().index("peel") < h3.pass_names().index("hiz")


def test_three_layers_keep_the_scale_and_far_offset_invariances():
    from test_layers import ball_render
    from test_robust_e2e import ao_difference

    a, m, ids = ball_render("compute", layers=3)
    b, m2, ids2 = ball_render("compute", scale=1024.0, layers=3)
    assert np.array_equal(m, m2) and np.array_equal(ids, ids2) and np.array_equal(a, b)
    for shift in ((1e4, -3e3, 5e4), (123456.789, 0.0, -98765.4321)):
        b, m2, _ = ball_render("compute", shift=shift, layers=3)
        diff, allowed = ao_difference(a, b, m & m2)
        assert diff <= allowed, (shift, diff, allowed)


def test_peel_depth_view_shows_the_hidden_surfaces():
    # the box, the sphere, the torus and the pole hold what they hide; the floor and
    # the wall hold nothing behind them (dark blue); without three layers: one line
    r = Renderer(load_scene(), SMALL.replace(layers=3, view="peel_depth"))
    r.render(outputs=("image",))
    img = r.image().astype(np.float64)
    grey = (np.abs(img[..., 0] - img[..., 2]) < 8) & (img[..., 0] > 40)
    blue = img[..., 2] > img[..., 0] + 40
    assert grey.mean() > 0.1 and blue.mean() > 0.3
    with pytest.raises(InputError, match="view 'peel_depth'"):
        r.render(settings=SMALL.replace(layers=2, view="peel_depth"), outputs=("image",))

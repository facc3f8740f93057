"""The back layer on half the grid (``--back-resolution half``): one back face per 2 x 2
block of render texels, found at the block's first texel, taken by a texel only where
it belongs to the texel's own closed mesh (wgsl/psrao/lib_back.wgsl)."""

from __future__ import annotations

import numpy as np
import pytest
from robust_common import gpu
from test_layers import back_layers, ball_on_floor, errors

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.cli import main
from wgpu_psrao.frame import BACK, back_pass_for, make_plan
from wgpu_psrao.gpu import get_context
from wgpu_psrao.passes.triangle import TARGETS
from wgpu_psrao.renderer import Renderer as R
from wgpu_psrao.settings import Settings


def on_gpu(test):
    """The marks of a test that renders (robust_common.gpu)."""
    for mark in gpu:
        test = mark(test)
    return test


def test_half_grid_plan_sizes_and_back_pass():
    s = Settings(width=81, height=61, layers=2, back_resolution="half", guard_band=3)
    plan = make_plan(s, ("ao", "blur"), ("ao",), True, triangles=10)
    assert plan.render_size == (87, 67) and plan.back_size == (44, 34)  # ceil of half
    full = make_plan(s.replace(back_resolution="full"), ("ao", "blur"), ("ao",), True)
    est, est_full = R.memory_estimate(plan), R.memory_estimate(full)
    for name in ("back_position", "back_normal", BACK + "tri_packed"):
        assert est[name] == 44 * 34 * 16 and est_full[name] == 87 * 67 * 16
    assert est["position"] == est_full["position"]  # the front layer stays on the full grid
    # the raster back pass draws the render grid: a half grid is found in compute
    for bp in ("raster", "auto"):
        assert back_pass_for(s.replace(back_pass=bp), 10, 3, False) == "compute"
    assert back_pass_for(s.replace(back_pass="raster", back_resolution="full"), 10) == "raster"
    one = make_plan(s.replace(layers=1), ("ao",), ("ao",), True)
    assert not one.back_half  # one layer: nothing to halve


def test_bad_back_resolution_is_one_line(capsys, tmp_path):
    out = tmp_path / "a.png"
    assert main(["render", "-o", str(out), "--back-resolution", "quarter"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--back-resolution" in err[0] and "quarter" in err[0]
    assert not out.exists()


def half_and_full(scene, s, back_pass):
    """(full-grid textures, ids, AO), (half-grid ...) of one back pass, and the texel tags."""
    r = Renderer(scene, s)
    out = []
    for res in ("full", "half"):
        f = r.render(settings=s.replace(back_pass=back_pass, back_resolution=res), outputs=("ao",))
        assert f.plan.back_half == (res == "half") and f.plan.back_pass == back_pass
        names = [BACK + n for n, _ in TARGETS[s.storage]] + ["back_position", "back_normal"]
        tex = {n.removeprefix(BACK): r.read_texture(n) for n in names}
        ids = tex["tri_packed"][..., 3] if s.storage == "packed" else tex["tri_id"]
        out.append((tex, ids.astype(np.int64), r.ao(), r.read_texture("position")[..., 3]))
    return out


@on_gpu
@pytest.mark.parametrize("storage", ["packed", "float"])
@pytest.mark.parametrize("back_pass", ["compute", "fused"])
def test_half_grid_holds_the_full_layer_at_each_blocks_first_texel(back_pass, storage):
    # The half grid tests the centres of the blocks' first texels: there it keeps the
    # triangle the full grid keeps (ties on shared edges apart), word for word, with
    # the same plane; the plane's w and the texel's position.w carry the mesh tag.
    if back_pass == "fused" and not get_context().has_atomic64:
        pytest.skip("the fused back pass needs 64-bit atomics")
    s = Settings(width=80, height=60, samples=4, storage=storage, layers=2)
    (tex_f, id_f, _, tag_f), (tex_h, id_h, _, tag_h) = half_and_full(load_scene(), s, back_pass)
    h, w = id_h.shape
    assert (h, w) == ((id_f.shape[0] + 1) // 2, (id_f.shape[1] + 1) // 2)
    first = id_f[::2, ::2]
    assert (first > 0).sum() > 100 and np.array_equal(first > 0, id_h > 0)
    same = first == id_h
    assert same[first > 0].mean() >= 0.99
    for name in tex_f:
        a, b = tex_f[name][::2, ::2][same], tex_h[name][same]
        if name == "position":
            assert np.array_equal(a[:, :3], b[:, :3])
            assert np.all(b[:, 3][id_h[same] > 0] >= 2.0)  # 1 + a closed mesh's code
            assert np.all(a[:, 3][id_h[same] > 0] == 1.0)
        else:
            assert np.array_equal(a, b), name
    # covered texels keep w >= 1 (the renderer's mask, the peers' tests); w = 1 with
    # the full grid, 1 + the mesh's code (0 for an open mesh) with the half grid
    assert np.array_equal(tag_f > 0, tag_h > 0) and np.all(tag_f[tag_f > 0] == 1.0)
    assert set(np.unique(tag_h[tag_h > 0])) > {1.0}  # open floor and closed objects


@on_gpu
@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_half_grid_keeps_the_undersides_of_solids(march):
    # what the back layer is for (test_layers), at a quarter of its per-pixel work: the
    # floor under the ball and box, within 0.002 of the full grid's MAE. Without the
    # mesh check a floor texel takes the ball's back plane where its block's first
    # texel is the ball's: the default scene's MAE doubled (docs/march.md).
    base = Settings(width=96, height=72, samples=32, radius=0.6, storage="float", blur=False)
    cfg = {res: dict(march=march, layers=2, back_resolution=res) for res in ("full", "half")}
    cfg["one"] = dict(march=march, layers=1)
    err = errors(ball_on_floor(), base, cfg)
    assert err["half"][0] <= err["full"][0] + 0.002, err
    assert abs(err["half"][1]) < 0.5 * err["one"][1], err  # most of the bias still gone


@on_gpu
def test_half_grid_runs_every_layer_and_view():
    # three layers (the peel pass reads the half grid's planes, its own per render
    # pixel), the back layer's view, and a switch back to the full grid
    scene = ball_on_floor()
    s = Settings(width=64, height=48, samples=4, layers=3, back_resolution="half", guard_band=0)
    r = Renderer(scene, s)
    f = r.render(settings=s, outputs=("ao",))
    assert "peel" in f.passes and r.read_texture("peel_tri_id").shape[:2] == (48, 64)
    ao_half = r.ao()
    img = r.render(settings=s.replace(view="back_depth"), outputs=("image",))
    assert img.plan.back_half and np.asarray(r.image()).std() > 0
    r.render(settings=s.replace(back_resolution="full"), outputs=("ao",))
    assert r.read_texture("back_position").shape[:2] == (48, 64)
    assert np.abs(r.ao() - ao_half).mean() < 0.02


@on_gpu
def test_half_grid_is_a_fused_and_a_compute_layer_alike():
    # both passes keep the same face per block: the same layer as at full resolution
    if not get_context().has_atomic64:
        pytest.skip("the fused back pass needs 64-bit atomics")
    s = Settings(width=80, height=60, samples=4, storage="packed", layers=2)
    s = s.replace(back_resolution="half")
    (tex_c, id_c, ao_c), (tex_f, id_f, ao_f) = back_layers(load_scene(), s, ("compute", "fused"))
    covered = id_c > 0
    assert covered.sum() > 100 and np.array_equal(covered, id_f > 0)
    same = id_c == id_f
    assert same[covered].mean() >= 0.99
    for name in tex_c:  # where both keep one face, the same words and plane
        assert np.array_equal(tex_c[name][same], tex_f[name][same]), name
    assert np.abs(ao_c - ao_f).mean() < 1e-3


@on_gpu
def test_half_grid_never_darkens_the_thin_pole():
    # At 128x96 the pole's top cap, seen from below, gives a grazing back plane that,
    # extended a texel, reached far behind the pole and darkened the wall (bias
    # -0.0024, MAE doubled). A texel other than the block's first takes the plane only
    # where its depth there stays near the first texel's (lib_back.wgsl): too open
    # where the thin pole loses its solid, never darker than the full grid.
    from wgpu_psrao.bench import scene_path

    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=128, height=96, samples=64, storage="float", blur=False, layers=2
    )
    cfg = {res: dict(back_resolution=res) for res in ("full", "half")} | {"one": dict(layers=1)}
    err = errors(scene, base, cfg)
    assert err["half"][1] >= err["full"][1] - 0.0005, err
    assert err["half"][0] < err["one"][0], err  # the back layer still pays

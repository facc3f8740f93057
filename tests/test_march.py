"""The two psrao marches (issue 10): the thesis' linear march kept bit for bit, and the
hierarchical march (closed per-texel surface, conservative DDA, depth pyramid) checked
against Embree on a dense mesh, against float64 for its pyramid, and on thin occluders."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from robust_common import gpu

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.camera import Camera
from wgpu_psrao.passes.hiz import hiz_levels, hiz_size
from wgpu_psrao.reference_cli import reference_for_renderer
from wgpu_psrao.scene import Mesh, Scene
from wgpu_psrao.settings import HIERARCHICAL_CAP, Settings

pytestmark = gpu

GOLDEN = Path(__file__).parent / "data" / "linear_golden.npz"


# ------------------------------------------------------------- the thesis' march
def test_linear_march_is_bit_identical_to_the_thesis_march():
    # tests/data/linear_golden.npz: the AO of the linear march as it was before the
    # hierarchical march existed (commit fd21bff), 64x48, 8 directions x 16 steps, seed 3,
    # white noise
    golden = np.load(GOLDEN)
    for key in golden.files:
        name, storage = key.split("/")
        scene = load_scene() if name == "default" else load_scene(scene_path(name))
        s = scene.render_settings().replace(
            width=64,
            height=48,
            samples=8,
            steps=16,
            storage=storage,
            blur=False,
            seed=3,
            guard_band=0,  # the thesis' frame: the image alone
            noise="white",  # and its per-pixel rotation
            packing_frame="scene",  # and its packing box around the whole scene
        )
        assert s.march == "linear"
        r = Renderer(scene, s)
        r.render(outputs=("ao",))
        assert np.array_equal(r.ao(), golden[key]), key


# ------------------------------------------------------------- a dense mesh
def bowl(subdivisions: int) -> Scene:
    """A unit hemisphere bowl seen from above its opening: every occluder on screen."""
    import trimesh

    sph = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    v, f = np.asarray(sph.vertices), np.asarray(sph.faces)
    keep = (v[f][:, :, 1] < 1e-9).all(axis=1)
    mesh = trimesh.Trimesh(v, f[keep], process=True)
    cam = Camera((0.0, 1.7, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0), 72.0).validate()
    pos, idx = np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.uint32)
    return Scene(cam, [Mesh("bowl", pos, idx)], source=f"<bowl {len(idx)}>")


def bowl_errors(subdivisions: int, marches=("linear", "hierarchical")) -> dict:
    scene = bowl(subdivisions)
    base = Settings(
        width=96, height=72, samples=32, radius=1.5, storage="float", blur=False, steps=0
    )
    r = Renderer(scene, base)
    r.render(outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, base, rays=256, seed=1)
    out = {"triangles": scene.triangle_count}
    for march in marches:
        r.render(settings=base.replace(march=march), outputs=("ao", "surface"))
        e = r.ao().astype(np.float64)[mask] - ref.ao[mask]
        out[march] = (float(np.abs(e).mean()), float(e.mean()), r.march_stats())
    return out


def test_dense_mesh_hierarchical_matches_embree_where_linear_fails():
    coarse = bowl_errors(2, marches=("hierarchical",))
    fine = bowl_errors(5)
    assert coarse["triangles"] < 200 and fine["triangles"] > 10_000
    mae_l, bias_l, _ = fine["linear"]
    mae_h, bias_h, stats = fine["hierarchical"]
    # the linear march misses the crossings (all one sign: too open) ...
    assert bias_l > 0.15, fine
    # ... the closed surface does not: bias at the noise level, and the error at the
    # finest tessellation within 0.01 of the coarsest (issue 10's density target)
    assert abs(bias_h) < 0.01, fine
    assert mae_h < 0.2 * mae_l, fine
    assert abs(mae_h - coarse["hierarchical"][0]) < 0.01, (coarse, fine)
    assert stats["cap"] == HIERARCHICAL_CAP and stats["cut_short"] < 0.001 * stats["directions"]


def test_thin_pole_gets_no_halo():
    # a 3 cm pole before a wall: a patch that grows past the silhouette darkens the wall
    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=96, height=72, samples=32, storage="float", blur=False, steps=0
    )
    r = Renderer(scene, base)
    r.render(outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, base, rays=256, seed=1)
    err = {}
    for march in ("linear", "hierarchical"):
        r.render(settings=base.replace(march=march), outputs=("ao", "surface"))
        e = r.ao().astype(np.float64)[mask] - ref.ao[mask]
        err[march] = (float(np.abs(e).mean()), float(e.mean()))
    assert err["hierarchical"][0] <= err["linear"][0] + 0.002, err
    assert err["hierarchical"][1] > -0.01, err  # no over-occlusion


# ------------------------------------------------------------- the pyramid
def hierarchical_frame(scene_name="default", size=(75, 53)):
    """A hierarchical frame at an odd size (the pyramid's padding and odd levels)."""
    scene = load_scene(scene_path(scene_name))
    s = scene.render_settings().replace(
        width=size[0],
        height=size[1],
        samples=4,
        march="hierarchical",
        storage="float",
        guard_band=0,  # the pyramid of the image alone (the guard band: test_guard.py)
    )
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    return r, s


def convex_sphere_ao(march: str) -> np.ndarray:
    """AO of a lone icosphere (nothing else in the scene), covered pixels only."""
    import trimesh

    sph = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    cam = Camera((0.3, 0.8, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40.0).validate()
    pos, idx = np.asarray(sph.vertices), np.asarray(sph.faces, dtype=np.uint32)
    scene = Scene(cam, [Mesh("sphere", pos, idx)], source="<sphere>")
    s = Settings(width=96, height=72, samples=32, steps=0, radius=0.5, storage="float")
    r = Renderer(scene, s.replace(blur=False, march=march))
    r.render(outputs=("ao", "surface"))
    return r.ao()[r.surface()[0]]


def test_convex_solid_alone_stays_nearly_open():
    # A convex solid cannot occlude itself: A = 1 everywhere. The linear march tests
    # exact triangles (one pixel in 1950 is touched); the hierarchical march's patches
    # are planes within the footprint, and over a ridge between two facets the later
    # facet's plane stands in front of the earlier one's surface: without the
    # convex-edge rule (the patch mask's ridge bits, docs/march.md) 462 pixels lose
    # light, mean 0.9834; with it 20, mean 0.9997.
    lin = convex_sphere_ao("linear")
    assert lin.mean() > 0.9995 and (lin < 1).mean() < 0.005
    hier = convex_sphere_ao("hierarchical")
    assert hier.mean() > 0.998, hier.mean()
    assert (hier < 1).mean() < 0.03, (hier < 1).mean()


def test_pyramid_bounds_are_conservative_against_float64():
    r, s = hierarchical_frame()
    w, h = s.width, s.height
    levels = hiz_levels((w, h))
    assert levels >= 5
    pos = r.read_texture("position").astype(np.float64)
    nrm = r.read_texture("normal").astype(np.float64)
    covered = pos[..., 3] > 0.5
    # float64 inverse view depth of each texel's plane at its four corners
    params = r.frame_params(s)
    rx, ry, rz = (params[k][:3].astype(np.float64) for k in ("ray_x", "ray_y", "ray_z"))
    n, p = nrm[..., :3], pos[..., :3]
    d = np.einsum("ijk,ijk->ij", n, p)
    corners = []
    for cx in (0, 1):
        for cy in (0, 1):
            x = (np.arange(w)[None, :] + cx) / w * 2 - 1
            y = 1 - (np.arange(h)[:, None] + cy) / h * 2
            dirs = x[..., None] * rx + y[..., None] * ry + rz
            corners.append(np.einsum("ijk,ijk->ij", n, dirs) / np.where(covered, d, 1.0))
    corners = np.stack(corners)
    near64, far64 = corners.max(axis=0), corners.min(axis=0)
    # the far bound reaches the stored triangle's deepest vertex too (its exact test
    # reaches beyond the footprint): view depth = clip w, float64
    vp = params["view_proj"].astype(np.float64).T  # back to [row][col]
    deepest = np.zeros((h, w))
    for k in range(3):
        v = r.read_texture(f"tri_v{k}").astype(np.float64)[..., :3]
        deepest = np.maximum(deepest, v @ vp[3, :3] + vp[3, 3])
    far64 = np.where(
        deepest > 0, np.minimum(far64, 1.0 / np.where(deepest > 0, deepest, 1.0)), far64
    )
    level0 = r.read_texture("hiz", 0)
    ok = covered & (far64 > 0)
    assert ok.sum() > 0.5 * w * h
    near, far = level0[:h, :w, 0], level0[:h, :w, 1]
    # conservative: the stored near bound is at least the true largest 1/depth, the far
    # one at most the smallest ...
    assert np.all(near[ok] >= near64[ok]) and np.all(far[ok] <= far64[ok])
    # ... and tight (the margin is 2^-16 relative, the encoding's rounding less)
    assert np.all(near[ok] <= near64[ok] * (1 + 1e-4)) and np.all(far[ok] >= far64[ok] * (1 - 1e-4))
    # empty texels and the padding never block a skip
    empty = ~covered
    assert np.all(level0[:h, :w][empty] == [0.0, np.float32(3.40282347e38)])
    assert np.all(level0[h:, :, 0] == 0.0) and np.all(level0[:, w:, 0] == 0.0)
    # every coarser cell bounds the texels it covers: cell c of level l covers
    # [c 2^l, (c + 1) 2^l)
    padded = level0
    for level in range(1, levels):
        cells = r.read_texture("hiz", level)
        k = 1 << level
        hh, ww = cells.shape[:2]
        blocks = padded.reshape(hh, k, ww, k, 2)
        assert np.array_equal(cells[..., 0], blocks[..., 0].max(axis=(1, 3)))
        assert np.array_equal(cells[..., 1], blocks[..., 1].min(axis=(1, 3)))


def test_pyramid_padding_is_empty_after_resizes_and_repeated_frames():
    """The base pass covers the padded level 0 only the first time a texture serves a
    render size, later frames only the image's workgroups (passes/hiz.py,
    base_groups): after frames at a grown render grid (a guard band) and back, each
    twice, the pyramid is a fresh renderer's, padding (0, BIG) included."""
    r, s = hierarchical_frame("thin", size=(96, 72))
    for band in (8, 0):  # 112 x 88 (new textures), then 96 x 72 again
        r.render(s.replace(guard_band=band), outputs=("ao",))
        r.render(s.replace(guard_band=band), outputs=("ao",))  # the image's groups only
    fresh, _ = hierarchical_frame("thin", size=(96, 72))
    for level in range(hiz_levels((96, 72))):
        assert np.array_equal(r.read_texture("hiz", level), fresh.read_texture("hiz", level))
    level0 = r.read_texture("hiz", 0)
    assert level0.shape[:2] == (128, 128)
    assert np.all(level0[72:, :] == [0.0, np.float32(3.40282347e38)])
    assert np.all(level0[:, 96:] == [0.0, np.float32(3.40282347e38)])


def test_patch_edges_agree_on_both_sides_and_stop_at_silhouettes():
    r, _ = hierarchical_frame("thin", size=(96, 72))
    patch = r.read_texture("hiz_patch")
    mask = patch[..., 3].astype(np.uint32)
    covered = r.read_texture("position")[..., 3] > 0.5
    assert np.array_equal((mask & 16) != 0, covered)
    left, right, up, down = (((mask >> b) & 1) == 1 for b in range(4))
    assert np.array_equal(right[:, :-1], left[:, 1:])  # symmetric across every edge
    assert np.array_equal(down[:-1, :], up[1:, :])
    # the ridge bits (convex edges) are set only on continuing edges, also symmetric
    ridge = [((mask >> (5 + b)) & 1) == 1 for b in range(4)]
    assert all(np.all(~r | c) for r, c in zip(ridge, (left, right, up, down), strict=True))
    assert np.array_equal(ridge[1][:, :-1], ridge[0][:, 1:])
    assert np.array_equal(ridge[3][:-1, :], ridge[2][1:, :])
    assert ridge[1].sum() > 0  # the pole's facets meet in ridges
    # the pole (ids of its triangles) against the wall behind it: no edge continues
    ids = r.read_texture("tri_id").astype(np.int64) - 1
    starts = np.cumsum([0, *(m.indices.shape[0] for m in r.scene.meshes)])
    names = [m.name for m in r.scene.meshes]
    lo, hi = starts[names.index("pole")], starts[names.index("pole") + 1]
    pole = (ids >= lo) & (ids < hi)
    assert pole.sum() > 20
    silhouette = pole[:, :-1] & ~pole[:, 1:] & covered[:, 1:]
    assert silhouette.sum() > 10 and not np.any(right[:, :-1][silhouette])
    # inside the wall and the floor, away from creases, almost every edge continues
    interior = covered & ~pole
    pairs = interior[:, :-1] & interior[:, 1:]
    assert right[:, :-1][pairs].mean() > 0.9


# ------------------------------------------------------------- the cap, the settings
def test_cap_cuts_are_counted_exported_and_reported(tmp_path, capsys):
    scene = load_scene()
    s = scene.render_settings().replace(width=64, height=48, samples=4, march="hierarchical")
    r = Renderer(scene, s)
    r.render(settings=s.replace(steps=1), outputs=("ao",))
    short = r.march_stats()
    r.render(settings=s.replace(steps=1024), outputs=("ao",))
    full = r.march_stats()
    assert short["cut_short"] > 0.5 * short["directions"] and full["cut_short"] == 0
    assert short["directions"] == full["directions"] == full["pixels"] * 4
    assert short["cap"] == 1 and full["cap"] == 1024
    assert Renderer(scene, s.replace(march="linear")).march_stats() is None
    # a render says so when the cap cut more than 1% of the directions
    r.render(settings=s.replace(steps=1), outputs=("ao",))
    assert "cap (1, --steps) cut" in r.cut_short_notice()
    r.render(settings=s.replace(steps=1024), outputs=("ao",))
    assert r.cut_short_notice() is None

    from wgpu_psrao.cli import main

    out = tmp_path / "x"
    args = ["render", "-o", str(tmp_path / "a.png"), "--width", "48", "--height", "36"]
    assert main([*args, "--march", "hierarchical", "--steps", "2", "--export", str(out)]) == 0
    assert "note: the hierarchical march's iteration cap (2, --steps)" in capsys.readouterr().out
    meta = json.loads((out / "meta.json").read_text())
    assert meta["settings"]["march"] == "hierarchical" and meta["steps_used"] == 2
    assert meta["march"]["cap"] == 2 and meta["march"]["cut_short"] > 0
    assert "hiz" in meta["passes"]


def test_auto_steps_follow_the_march():
    s = Settings()
    assert s.steps == 0 and s.effective_steps == 16
    assert s.replace(march="hierarchical").effective_steps == HIERARCHICAL_CAP
    assert s.replace(march="hierarchical", method="gtao").effective_steps == 16
    assert s.replace(march="hierarchical", steps=5).effective_steps == 5


@pytest.mark.parametrize(
    "flags, needle",
    [
        (["--march", "diagonal"], "--march: must be one of linear, hierarchical"),
        (["--march", ""], "--march"),
        (["--view", "iterations"], "--view: view 'iterations'"),
        (["--steps", "-1"], "--steps: must be in [0, 1024]"),
    ],
)
def test_bad_march_settings_exit_2_with_one_line(tmp_path, flags, needle):
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "wgpu_psrao", "render", "-o", str(tmp_path / "o.png"), *flags]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert not (tmp_path / "o.png").exists()


def test_the_frame_holds_the_pyramid_only_for_the_hierarchical_march():
    scene = load_scene()
    s = scene.render_settings().replace(width=40, height=30, samples=2, guard_band=0)
    r = Renderer(scene, s)
    r.render(outputs=("ao",))
    assert "hiz" not in r.res and "hiz_patch" not in r.res
    f = r.render(settings=s.replace(march="hierarchical"), outputs=("ao",))
    assert "hiz" in f.passes
    assert "hiz" in r.res and "hiz_patch" in r.res
    levels = hiz_levels((40, 30))
    pw, ph = hiz_size((40, 30))
    assert pw % (1 << (levels - 1)) == 0 and ph % (1 << (levels - 1)) == 0
    expected = sum((pw >> k) * (ph >> k) for k in range(levels)) * 8
    assert r.res.bytes()["hiz"] == expected == Renderer.memory_estimate(r.plan())["hiz"]
    r.render(settings=s, outputs=("ao",))
    assert "hiz" not in r.res  # back to linear: the pyramid goes
    assert math.isfinite(float(r.ao().mean()))

"""Frames for people: accumulation, smooth shading, one submission per frame, and an
export that follows the frame (issue 12)."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from wgpu_psrao import Camera, Renderer, Scene, Settings, load_scene
from wgpu_psrao.cli import main
from wgpu_psrao.oracles import v_groove_occlusion_finite, v_groove_triangles
from wgpu_psrao.scene import EFFECTS

pytestmark = pytest.mark.gpu
SUBSETS = [c for n in range(len(EFFECTS) + 1) for c in itertools.combinations(EFFECTS, n)]


def _accumulate(r: Renderer, outputs=("ao", "surface")):
    frame = r.render(outputs=outputs)
    while frame.plan.accumulate and frame.accumulated < r.settings.accumulate:
        frame = r.render(outputs=outputs)
    return frame


# ------------------------------------------------------------------ accumulation
def _groove():
    """A 90-degree V-groove seen along its bisector, and its exact AO per pixel."""
    a, depth, length, radius = math.radians(90), 1.6, 4.0, 1.5
    cam = Camera((0.0, depth + 8.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 32.0)
    scene = Scene.from_triangles(v_groove_triangles(a, length, depth, divisions=2), cam)
    return scene, (a, depth, length, radius)


def test_4_directions_x_16_frames_reach_the_error_of_64_directions():
    scene, (a, depth, length, radius) = _groove()
    base = Settings(width=64, height=64, steps=16, radius=radius, blur=False)
    one = Renderer(scene, base.replace(samples=64))
    one.render(outputs=("ao", "surface"))
    mask, pos, _ = one.surface()
    sel = mask & (np.abs(pos[..., 2]) < 1.0)
    s = np.hypot(pos[..., 0], pos[..., 1])
    truth = 1.0 - v_groove_occlusion_finite(
        a, s[sel], pos[..., 2][sel], radius, length, depth, grid=256
    )
    assert sel.sum() > 500

    def mae(ao):
        return float(np.abs(ao[sel] - truth).mean())

    acc = Renderer(scene, base.replace(samples=4, accumulate=16))
    frame = _accumulate(acc)
    assert frame.accumulated == 16 and frame.passes[:2] == ["ao", "accumulate"]
    single4 = Renderer(scene, base.replace(samples=4))
    single4.render(outputs=("ao",))
    e64, e4x16, e4 = mae(one.ao()), mae(acc.ao()), mae(single4.ao())
    assert e4x16 <= 1.15 * e64, (e4x16, e64)  # the target
    assert e4x16 < 0.5 * e4, (e4x16, e4)  # and the frames did add up
    # psrao continues each pixel's rotated sequence: the mean is the 64-direction AO
    assert np.array_equal(acc.ao(), one.ao())


def test_accumulation_resets_on_what_the_ao_depends_on():
    r = Renderer(load_scene(), Settings(width=48, height=36, samples=2, steps=4, accumulate=3))
    out = ("image", "ao")  # the AO kept in every view, as the GUI does

    def render(outputs=out, **kw):
        return r.render(outputs=outputs, **kw)

    assert [render().accumulated for _ in range(4)] == [1, 2, 3, 3]
    assert render().passes == []  # converged
    assert render(settings=r.settings.replace(view="normal")).passes == ["composite"]
    assert r.accumulated() == 3  # a composite change keeps the mean
    f = render(settings=r.settings.replace(view="final", blur_radius=2))
    assert f.passes == ["blur_x", "blur_y", "composite"] and f.accumulated == 3
    cam = r.camera
    moved = Camera(tuple(np.add(cam.eye, (0.1, 0, 0))), cam.target, cam.up, cam.fov_y)
    assert render(camera=moved).accumulated == 1
    assert render(settings=r.settings.replace(seed=5)).accumulated == 1
    render()
    assert render(settings=r.settings.replace(accumulate=1)).accumulated == 1
    r.invalidate()
    assert render(settings=r.settings.replace(accumulate=2)).accumulated == 1
    # a debug view without the AO output releases the mean: it starts again
    render()
    assert render(settings=r.settings.replace(view="normal"), outputs=("image",)).accumulated == 0
    assert render(settings=r.settings.replace(view="final")).accumulated == 1


def test_invalidate_a_stage_reruns_it_and_what_follows():
    r = Renderer(load_scene(), Settings(width=48, height=36, samples=2, steps=4, accumulate=3))
    out = ("image", "ao")
    assert [r.render(outputs=out).accumulated for _ in range(3)] == [1, 2, 3]
    r.invalidate("blur")  # the bench's blur timed alone: the converged mean stays
    f = r.render(outputs=out)
    assert f.passes == ["blur_x", "blur_y", "composite"] and f.accumulated == 3
    r.invalidate("ao")  # the AO again: its accumulation starts again
    f = r.render(outputs=out)
    assert f.passes[0] == "ao" and "surface" not in f.passes and f.accumulated == 1
    with pytest.raises(ValueError, match="unknown stage 'blurr'"):
        r.invalidate("blurr")


@pytest.mark.parametrize("method", ["hbao", "gtao"])
def test_peers_draw_new_noise_per_frame(method):
    s = Settings(width=48, height=36, samples=2, steps=4, blur=False, method=method)
    r = Renderer(load_scene(), s.replace(accumulate=2))
    r.render(outputs=("ao", "surface"))
    first = r.read_texture("ao").copy()
    r.render(outputs=("ao", "surface"))
    second = r.read_texture("ao").copy()
    assert not np.array_equal(first, second)  # decorrelated frames
    assert np.allclose(r.ao(), (first + second) / 2, atol=1e-6)  # their mean
    single = Renderer(load_scene(), s)
    single.render(outputs=("ao",))
    assert np.array_equal(single.ao(), first)  # frame 0 is the plain frame


def test_cli_accumulate_records_frames_and_directions(tmp_path, capsys):
    exp = tmp_path / "exp"
    args = ["render", "--export", str(exp), "--width", "48", "--height", "36"]
    assert main([*args, "--samples", "3", "--steps", "4", "--accumulate", "5"]) == 0
    assert "accumulated 5 frames (15 directions per pixel)" in capsys.readouterr().out
    meta = json.loads((exp / "meta.json").read_text())
    assert meta["accumulate"] == {"frames": 5, "directions_per_pixel": 15}
    assert meta["settings"]["accumulate"] == 5
    assert main([*args, "--accumulate", "2", "--frames", "3"]) == 2
    assert "--frames" in capsys.readouterr().err


# ---------------------------------------------------------------- smooth shading
def test_shading_normal_follows_the_sphere_and_the_rest_stays_geometric():
    scene = load_scene()
    r = Renderer(scene, Settings(width=160, height=120, samples=2, steps=4))
    frame = r.render(outputs=("image", "ao", "surface", "shading_normal"))
    assert frame.plan.smooth and "shading_normal" in r.res
    mask, pos, geo = r.surface()
    sn = r.shading_normal()
    centre, radius = np.array([0.15, 0.55, 0.35]), 0.55  # default.toml's sphere
    d = pos - centre
    on = mask & (np.abs(np.linalg.norm(d, axis=-1) - radius) < 0.01)
    assert on.sum() > 300
    exact = d[on] / np.linalg.norm(d[on], axis=-1, keepdims=True)

    def angle(n):
        return np.degrees(np.arccos(np.clip(np.sum(n * exact, axis=-1), -1, 1)))

    # the facets' normals are off by up to a facet's half-angle; the smooth ones by far less
    assert angle(sn[on]).mean() < angle(geo[on]).mean() / 3, (angle(sn[on]).mean(),)
    # flat faces (floor, wall, box) keep their face normal
    floor = mask & (np.abs(pos[..., 1]) < 1e-4)
    assert np.allclose(sn[floor], [0.0, 1.0, 0.0], atol=1e-3)
    # the AO and normal.npy do not see it: the same as without the shading effect
    flat = load_scene()
    flat.effects = ("ao", "blur")
    r2 = Renderer(flat, r.settings)
    r2.render(outputs=("ao", "surface"))
    assert np.array_equal(r2.ao(), r.ao()) and np.array_equal(r2.surface()[2], geo)


def test_file_normals_are_used_where_the_mesh_has_them(tmp_path):
    n = np.array([0.3, 0.0, 1.0]) / np.linalg.norm([0.3, 0.0, 1.0])
    obj = tmp_path / "quad.obj"
    obj.write_text(
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
        + f"vn {n[0]} {n[1]} {n[2]}\n"
        + "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n"
    )
    scene = load_scene(obj)
    assert scene.meshes[0].normals is not None
    r = Renderer(scene, Settings(width=48, height=36, samples=1, steps=1))
    r.render(outputs=("image", "surface", "shading_normal"))
    mask, _, geo = r.surface()
    sn = r.shading_normal()
    assert mask.sum() > 100
    assert np.allclose(geo[mask], [0, 0, 1], atol=1e-5)
    assert np.allclose(sn[mask], n, atol=2e-3)  # the file's, not the face's


# ----------------------------------------------------------- one submission per frame
def test_one_submission_renders_the_same_frame():
    s = Settings(width=64, height=48, samples=4, steps=4)
    per_pass = Renderer(load_scene(), s)
    a = per_pass.render(outputs=("image", "ao"), submit="pass")
    one = Renderer(load_scene(), s)
    b = one.render(outputs=("image", "ao"), submit="frame")
    assert a.submission == "pass" and b.submission == "frame" and b.passes == a.passes
    assert set(a.wall_ms) == set(a.passes) and b.wall_ms == {} and b.queue_ms > 0
    assert np.array_equal(per_pass.image(), one.image())
    assert np.array_equal(per_pass.ao(blurred=True), one.ao(blurred=True))
    check = one.ctx.timestamp_check  # decided by the first frame submitted pass by pass
    assert b.timing_method == ("timestamp" if check.trusted else "frame")
    assert set(b.timings_ms) == (set(b.passes) if check.trusted else set())
    # auto: one submission exactly where the device's timestamps are trusted
    c = one.render(settings=s.replace(seed=1), outputs=("image", "ao"))
    assert c.submission == ("frame" if check.trusted else "pass")
    with pytest.raises(Exception, match="submit"):
        one.render(submit="sometimes")


def test_timestamp_check_follows_its_stated_tolerance():
    from wgpu_psrao.gpu import get_context
    from wgpu_psrao.timestamps import ABS_MS, HIGH, LOW, REL

    r = Renderer(load_scene(), Settings(width=64, height=48, samples=2, steps=2))
    r.render(submit="pass")
    check = get_context().timestamp_check
    assert check.probe.wall_ms >= 20.0 or check.probe.iterations >= 1 << 26
    within = all(abs(t - w) <= REL * w + ABS_MS for t, w in check.passes.values())
    total_t = sum(t for t, _ in check.passes.values())
    total_w = sum(w for _, w in check.passes.values())
    sum_ok = LOW * total_w - ABS_MS <= total_t <= HIGH * total_w + ABS_MS
    assert check.trusted == (check.probe.ok and within and sum_ok)
    assert ("not trusted" in check.describe()) != check.trusted


# ------------------------------------------------------------- export follows the frame
@pytest.mark.parametrize("effects", SUBSETS, ids=lambda e: "+".join(e) or "none")
def test_export_writes_what_each_effects_subset_has(effects, tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(
        f"effects = {json.dumps(list(effects))}\n"
        "[camera]\neye = [1.2, 1.7, 4.2]\ntarget = [0.0, 0.45, -0.4]\n"
        '[[mesh]]\nprimitive = "plane"\nsize = [4.0, 4.0]\n'
        '[[mesh]]\nprimitive = "sphere"\nradius = 0.5\ntranslate = [0.0, 0.5, 0.0]\n'
    )
    exp, png = tmp_path / "exp", tmp_path / "a.png"
    args = ["render", str(scene), "--export", str(exp), "-o", str(png)]
    assert main([*args, "--width", "48", "--height", "36", "--samples", "2", "--steps", "2"]) == 0
    files = {p.name for p in exp.iterdir()}
    expected = {"mask.npy", "position.npy", "normal.npy", "meta.json"}
    expected |= {"ao.npy"} if "ao" in effects else set()
    expected |= {"ao_blurred.npy"} if {"ao", "blur"} <= set(effects) else set()
    expected |= {"shading_normal.npy"} if "shading" in effects else set()
    assert files == expected
    meta = json.loads((exp / "meta.json").read_text())
    assert set(meta["files"]) == files and meta["effects"] == list(effects)
    assert meta["accumulate"]["frames"] == (1 if "ao" in effects else 0)
    for name in files - {"meta.json"}:
        arr = np.load(exp / name)
        assert arr.shape[:2] == (36, 48)
        assert arr.dtype == (np.bool_ if name == "mask.npy" else np.float32)

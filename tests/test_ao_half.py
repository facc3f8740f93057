"""The AO on half the grid (--ao-resolution half), for every method.

- The upsample pass is its numpy mirror (wgpu_psrao/upsample.py) to float rounding,
  with the guard band in the frame.
- An open plane stays open for every method: the half grid, its blur and the
  upsample add no occlusion.
- On the V-groove against Embree the pixels the half grid marches from have the
  full grid's error; the others the upsample's, largest beside a crease.
- The outputs keep the image's grid: ao.npy, ao_blurred.npy, iterations.npy, the
  accumulated mean; a bad value exits 2 with one line.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from wgpu_psrao import oracles
from wgpu_psrao.bench import scene_path
from wgpu_psrao.camera import Camera
from wgpu_psrao.cli import main
from wgpu_psrao.reference import reference_ao
from wgpu_psrao.scene import Scene, load_scene
from wgpu_psrao.settings import METHODS, Settings
from wgpu_psrao.upsample import upsample_ao

pytestmark = pytest.mark.gpu

W, H = 64, 48


@pytest.fixture(scope="module")
def default_renderer():
    from wgpu_psrao.renderer import Renderer

    scene = load_scene(scene_path("default"))
    base = scene.render_settings().replace(width=W + 1, height=H + 1, samples=4)
    return Renderer(scene, base), base


def test_upsample_pass_is_its_numpy_mirror(default_renderer):
    # odd sizes: the half grid's last column and row stand for one pixel each
    r, base = default_renderer
    s = base.replace(ao_resolution="half", blur=False)
    result = r.render(s, outputs=("ao", "surface"))
    assert result.plan.guard > 0 and "upsample" in result.passes
    half = r.read_texture("ao")
    assert half.shape == ((H + 2) // 2, (W + 2) // 2)
    gpu = r.ao()
    assert gpu.shape == (H + 1, W + 1)
    pos, nrm = (r.image_view(r.read_texture(n)) for n in ("position", "normal"))
    mirror = upsample_ao(half, pos, nrm, s.blur_depth_sigma, s.blur_normal_power)
    assert np.abs(mirror - gpu).max() < 1e-5
    # an even pixel is its own half-grid texel's AO
    covered = pos[0::2, 0::2, 3] != 0
    assert np.array_equal(gpu[0::2, 0::2][covered], half[covered])
    assert np.any(np.abs(gpu[1::2, 1::2] - half[: H // 2, : W // 2]) > 1e-3)  # the rest is not
    # with the blur: the frame's texture is the blurred AO upsampled; the AO before
    # it comes to the image through the mirror, on the image's grid as well
    s = s.replace(blur=True)
    r.render(s, outputs=("ao", "surface"))
    blurred, raw = r.ao(blurred=True), r.ao()
    assert blurred.shape == raw.shape == (H + 1, W + 1)
    assert np.array_equal(blurred, r.read_texture("ao_full"))
    assert np.abs(raw - gpu).max() < 1e-5  # the same AO before the blur as above
    assert tuple(r.texture("ao_full").size[:2]) == (W + 1, H + 1)


@pytest.fixture(scope="module")
def plane_renderer():
    from wgpu_psrao.renderer import Renderer

    tris = oracles.plane_triangles(40.0, divisions=8)
    cam = Camera((0.3, 1.6, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 50.0)
    scene = Scene.from_triangles(tris, cam, name="plane")
    return Renderer(scene, Settings(width=W, height=H))


@pytest.mark.parametrize("method", METHODS)
def test_open_plane_is_unoccluded_on_half_the_grid(plane_renderer, method):
    r = plane_renderer
    s = Settings(width=W, height=H, method=method, samples=16, steps=8, radius=0.5)
    s = s.replace(ao_resolution="half", storage="triangle-id" if method != "psrao" else "packed")
    r.render(settings=s, outputs=("ao", "surface"))
    mask, _, _ = r.surface()
    ao = r.ao(blurred=True)
    assert ao.shape == (H, W) and mask.mean() > 0.9
    a = ao[mask]
    # as on the full grid (test_peers.py): GTAO's far edge at grazing angles apart
    assert a.min() >= (0.96 if method == "gtao" else 0.99), (method, float(a.min()))
    assert a.mean() >= 0.997, (method, float(a.mean()))


ALPHA = math.pi / 2
R = 1.0


@pytest.mark.parametrize("method", ["psrao", "gtao"])
def test_groove_on_half_the_grid(method):
    """Against Embree near the V-groove's crease, converged (256 directions, no blur):
    the pixels a half-grid texel is marched from have the full grid's error there (a
    texel marched from another pixel than its own would not); the others carry the
    upsample's own error, which a crease shows most: beside it a pixel's neighbour
    across the crease has no weight (its normal), so it takes its one neighbour
    farther out, more open (psrao +0.02 measured)."""
    from wgpu_psrao.renderer import Renderer

    tris = oracles.v_groove_triangles(ALPHA, 12.0, 2.0, divisions=8)
    cam = Camera((0.0, 7.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 50.0)
    scene = Scene.from_triangles(tris, cam, name="v-groove")
    base = Settings(width=W, height=H, radius=R, method=method, samples=256, steps=16)
    base = base.replace(blur=False, storage="float" if method == "psrao" else "triangle-id")
    r = Renderer(scene, base)
    r.render(settings=base, outputs=("surface",))
    mask, pos, nrm = r.surface()
    s = np.abs(pos[..., 0]) / math.sin(ALPHA / 2)
    near = mask & (s <= 0.5 * R) & (s >= 0.02) & (np.abs(pos[..., 2]) <= 1.5)
    ref = reference_ao(tris, pos, nrm, near, R, rays=1024, min_offset=r.self_offset(base))
    marched = np.zeros_like(near)
    marched[0::2, 0::2] = True
    err = {}
    for res in ("full", "half"):
        r.render(settings=base.replace(ao_resolution=res), outputs=("ao", "surface"))
        d = r.ao() - ref.ao
        err[res] = [float(np.abs(d[near & m]).mean()) for m in (marched, ~marched)]
    assert (near & marched).sum() >= 20
    assert abs(err["half"][0] - err["full"][0]) < 0.005, err
    assert err["half"][1] <= err["full"][1] + 0.03, err


def test_the_outputs_keep_the_images_grid(tmp_path):
    exp = tmp_path / "exp"
    small = ["--width", str(W), "--height", str(H), "--samples", "4", "--ao-resolution", "half"]
    args = ["render", "-o", str(tmp_path / "a.png"), *small, "--accumulate", "2"]
    assert (
        main([*args, "--march", "hierarchical", "--view", "iterations", "--export", str(exp)]) == 0
    )
    meta = json.loads((exp / "meta.json").read_text())
    assert meta["settings"]["ao_resolution"] == "half"
    assert "upsample" in meta["timings_ms"]
    mask = np.load(exp / "mask.npy")
    for name in ("ao.npy", "ao_blurred.npy", "iterations.npy"):
        a = np.load(exp / name)
        assert a.shape == (H, W) and a.dtype == np.float32, name
    # the counts of each half-grid texel stand for its 2 x 2 block, covered or not
    it = np.load(exp / "iterations.npy")
    assert np.array_equal(it[0::2, 0::2], it[1::2, 1::2]) and it[mask].mean() > 1


def test_a_bad_value_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    assert main(["render", "-o", str(out), "--ao-resolution", "quarter"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ao-resolution" in err[0] and "quarter" in err[0], err
    assert out.read_bytes() == b"precious"

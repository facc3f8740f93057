"""The guard band (``--guard-band``, issue 11): the first passes see past the image's edge;
the image, the exports and their pixel grid stay as without it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh
from robust_common import gpu

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.camera import Camera
from wgpu_psrao.reference_cli import reference_for_renderer
from wgpu_psrao.scene import Mesh, Scene
from wgpu_psrao.settings import Settings

pytestmark = gpu

W, H = 96, 72


def wall_beyond_the_edge() -> Scene:
    """A floor seen from straight above and a low wall just beyond the image's left edge:
    the floor beside the edge is occluded by what the image does not show."""
    half = 3 * math.tan(math.radians(30)) * W / H  # the floor's half width in view
    floor = trimesh.Trimesh(
        [[-6, 0, -6], [6, 0, -6], [6, 0, 6], [-6, 0, 6]], [[0, 2, 1], [0, 3, 2]]
    )
    wall = trimesh.creation.box(extents=(0.3, 0.3, 8.0))
    wall.apply_translation((-half - 0.17, 0.15, 0.0))
    meshes = [
        Mesh("floor", np.asarray(floor.vertices, float), np.asarray(floor.faces, np.uint32)),
        Mesh("wall", np.asarray(wall.vertices), np.asarray(wall.faces, np.uint32)),
    ]
    cam = Camera((0.0, 3.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 60.0).validate()
    return Scene(cam, meshes, source="<a wall beyond the left edge>")


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_the_default_guard_band_sees_an_occluder_beyond_the_edge(march):
    scene = wall_beyond_the_edge()
    base = Settings(width=W, height=H, samples=32, radius=0.5, storage="float", blur=False)
    r = Renderer(scene, base)
    r.render(outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, base, rays=256, seed=1)
    strip = np.zeros_like(mask)
    strip[:, :8] = True  # about a quarter of a metre of floor beside the edge
    strip &= mask
    assert 1.0 - ref.ao[strip].mean() > 0.1  # the truth: the strip is occluded
    err = {}
    for g in (0, -1):
        r.render(settings=base.replace(guard_band=g, march=march), outputs=("ao", "surface"))
        err[g] = float(np.abs(r.ao().astype(np.float64)[strip] - ref.ao[strip]).mean())
    assert r.guard_band(base) >= 6  # auto: the radius projected, here 11 px capped at 6
    assert err[0] > 0.1 and err[-1] <= 0.04, err  # issue 11's target: at most 0.04


def test_the_image_and_its_pixel_grid_stay_as_without_a_guard_band(tmp_path):
    scene = load_scene()
    s = scene.render_settings().replace(width=W, height=H, samples=4, blur=False)
    r = Renderer(scene, s)
    r.render(settings=s.replace(guard_band=0), outputs=("image", "ao", "surface"))
    m0, p0, n0 = r.surface()
    ao0 = r.ao()
    r.render(settings=s.replace(guard_band=16), outputs=("image", "ao", "surface"))
    assert r.res.get("position").size[:2] == (W + 32, H + 32)
    assert r.res.get("ao").size[:2] == (W, H) and r.res.get("color").size[:2] == (W, H)
    m1, p1, n1 = r.surface()
    assert r.image().shape == (H, W, 4) and r.ao().shape == (H, W)
    assert (m0 == m1).mean() > 0.999  # the same pixel centres see the same surfaces
    both = m0 & m1
    scale = float(np.abs(p0[both]).max())
    assert float(np.abs(p1[both] - p0[both]).max()) <= 1e-5 * scale
    assert float(np.abs(n1[both] - n0[both]).max()) <= 1e-4
    # inside the image, away from its edges, the AO is the same estimate
    inner = both.copy()
    inner[:8], inner[-8:], inner[:, :8], inner[:, -8:] = False, False, False, False
    assert abs(float(r.ao()[inner].mean()) - float(ao0[inner].mean())) < 0.01

    from wgpu_psrao.cli import main

    out = tmp_path / "x"
    args = ["render", "-o", str(tmp_path / "a.png"), "--width", str(W), "--height", str(H)]
    assert main([*args, "--guard-band", "12", "--export", str(out)]) == 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["guard_band"] == 12 and meta["width"] == W
    for name in ("ao.npy", "position.npy", "normal.npy", "mask.npy"):
        assert np.load(out / name).shape[:2] == (H, W), name


def test_the_frame_holds_the_band_only_when_it_is_not_zero():
    scene = load_scene()
    s = scene.render_settings().replace(width=40, height=30, samples=2, guard_band=0)
    r = Renderer(scene, s)
    r.render(outputs=("ao",))
    assert r.res.get("depth").size[:2] == (40, 30)
    r.render(settings=s.replace(guard_band=5), outputs=("ao",))
    assert r.res.get("depth").size[:2] == (50, 40)
    est = Renderer.memory_estimate(r.plan())
    assert est["normal"] == 50 * 40 * 16 and est["ao"] == 40 * 30 * 4
    assert r.res.bytes()["normal"] == est["normal"]
    assert Settings().guard_band == -1  # auto by default

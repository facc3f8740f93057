"""psrao's slice estimator (--estimator slices, wgsl/psrao/ao_slice_pass.wgsl).

Each slice tests every fetched triangle exactly against the half-circle of its
plane (32 sectors), so it estimates the same A(x) as the ray estimator from the
same stored surface:

- an open plane stays at A = 1, also at grazing angles (no chord of its own plane);
- the analytic oracles (V-groove, floor beside a wall) hold for it as for the
  rays (tests/test_robust_e2e.py);
- on the default scene (box, sphere, torus, pole) with one and with two layers,
  many slices and many rays converge to the same mean AO: the two estimators see
  the same triangles and the same solids;
- the setting's limits exit with one line naming the flag (tests/test_cli.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_psrao import oracles
from wgpu_psrao.camera import Camera
from wgpu_psrao.scene import Scene
from wgpu_psrao.settings import Settings

pytestmark = pytest.mark.gpu

W, H = 64, 48


@pytest.mark.parametrize("layers", [1, 2])
@pytest.mark.parametrize("storage", ["packed", "float"])
def test_open_plane_is_unoccluded(storage, layers):
    from wgpu_psrao.renderer import Renderer

    tris = oracles.plane_triangles(40.0, divisions=8)
    cam = Camera((0.3, 1.6, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 50.0)
    s = Settings(
        width=W,
        height=H,
        blur=False,
        estimator="slices",
        storage=storage,
        layers=layers,
        samples=16,
        steps=16,
        radius=0.5,
    )
    r = Renderer(Scene.from_triangles(tris, cam, name="plane"), s)
    r.render(settings=s, outputs=("ao", "surface"))
    mask = r.surface()[0]
    a = r.ao()[mask]
    assert mask.mean() > 0.9
    # the plane's far edge is seen at under 5 degrees: its neighbours' chords lie on
    # the tangent plane, below every sector's test direction
    assert a.min() >= 0.999, float(a.min())


@pytest.mark.parametrize("layers", [1, 2])
def test_slices_and_rays_converge_to_the_same_ao(layers):
    from wgpu_psrao import Renderer, load_scene
    from wgpu_psrao.bench import scene_path

    scene = load_scene(scene_path("default"))
    base = scene.render_settings().replace(
        width=96, height=72, storage="float", layers=layers, blur=False, steps=32
    )
    r = Renderer(scene, base)
    r.render(settings=base.replace(samples=256), outputs=("ao", "surface"))
    mask = r.surface()[0]
    rays = r.ao().astype(np.float64)[mask]
    r.render(settings=base.replace(estimator="slices", samples=64), outputs=("ao",))
    slices = r.ao().astype(np.float64)[mask]
    # 256 rays per pixel: the mean over the pixels has a standard error of ~3e-4;
    # the slices' taps and the rays' steps differ, so allow a little more
    assert abs(rays.mean() - slices.mean()) <= 0.003, (rays.mean(), slices.mean())
    # ... and pixel by pixel within the rays' own noise (about 0.02 per pixel)
    assert np.abs(rays - slices).mean() <= 0.02, float(np.abs(rays - slices).mean())

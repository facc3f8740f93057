"""The blur (blur_pass.wgsl): its two estimates against a float64 model of the same
weights, and what the weighted line (--blur-fit linear) does at a crease."""

from __future__ import annotations

import numpy as np
import pytest
from robust_common import gpu

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.reference_cli import reference_for_renderer

pytestmark = gpu


def blur_1d(ao, nz, axis, s, fit):
    """One pass of the blur in float64: the same taps and weights as the shader, the
    weighted mean or the weighted least-squares line at the pixel (k = 0)."""
    h, w = ao.shape
    radius = s.blur_radius
    sigma = max(radius * 0.5, 0.5)
    n, z = nz[..., :3].astype(np.float64), nz[..., 3].astype(np.float64)
    covered = z > 0
    sums = np.zeros((5, h, w))
    ys, xs = np.mgrid[0:h, 0:w]
    for k in range(-radius, radius + 1):
        ty, tx = (ys + k, xs) if axis == 1 else (ys, xs + k)
        inside = (ty >= 0) & (ty < h) & (tx >= 0) & (tx < w)
        ty, tx = np.clip(ty, 0, h - 1), np.clip(tx, 0, w - 1)
        dz = (z[ty, tx] - z) / (s.blur_depth_sigma * np.where(covered, z, 1.0))
        agree = (n[ty, tx] * n).sum(-1)
        nw = np.where(agree > 0, np.abs(agree) ** s.blur_normal_power, 0.0)
        with np.errstate(under="ignore"):  # far-apart depths: a weight of 0
            wgt = np.exp(-0.5 * (k / sigma) ** 2 - dz * dz) * nw * (inside & covered[ty, tx])
        a = ao[ty, tx]
        sums += [wgt, wgt * a, wgt * k, wgt * k * k, wgt * k * a]
    weight, sa, sk, skk, ska = sums
    weight = np.where(weight > 0, weight, 1.0)  # uncovered pixels: kept as they are below
    mean = sa / weight
    if fit:
        mk = sk / weight
        var = skk / weight - mk * mk
        slope = (ska / weight - mk * mean) / np.where(var > 0, var, 1)
        mean = np.where(var > 1e-3, np.clip(mean - slope * mk, 0.0, 1.0), mean)
    return np.where(covered, mean, ao)


def blurred(r, s):
    r.render(settings=s, outputs=("ao", "surface"))
    nz = r.read_texture("normal")
    return r.ao(blurred=False).astype(np.float64), nz, r.ao(blurred=True).astype(np.float64)


@pytest.mark.parametrize("fit", ["mean", "linear"])
def test_blur_is_the_weighted_mean_or_line_of_its_taps(fit):
    scene = load_scene(scene_path("thin"))
    s = scene.render_settings().replace(
        width=64, height=48, samples=4, guard_band=0, blur_fit=fit, blur_radius=3
    )
    ao, nz, out = blurred(Renderer(scene, s), s)
    model = blur_1d(blur_1d(ao, nz, 0, s, fit == "linear"), nz, 1, s, fit == "linear")
    assert np.abs(out - model).max() < 2e-5
    other = blur_1d(blur_1d(ao, nz, 0, s, fit != "linear"), nz, 1, s, fit != "linear")
    assert np.abs(out - other).max() > 0.01  # the two estimates differ somewhere


def test_linear_blur_takes_the_bias_off_the_crease():
    # along the floor-wall crease the blur's taps lie on one side of each pixel (the
    # other surface's normal turns their weight to 0) and the AO falls towards the
    # crease: the mean is too open there, the line at the pixel is not (96x72, 32
    # directions: +0.036 against +0.009 on the 695 pixels beside the crease)
    scene = load_scene(scene_path("thin"))
    s = scene.render_settings().replace(width=96, height=72, samples=32, storage="float")
    r = Renderer(scene, s)
    r.render(settings=s, outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, s, rays=256, seed=1)
    g = r.guard_band(s)
    n = r.read_texture("normal")[g : g + 72, g : g + 96, :3]
    # pixels with a pixel of the other surface within the blur's reach above or below
    near = np.zeros(mask.shape, bool)
    for k in range(1, s.blur_radius + 1):
        turn = (n[k:] * n[:-k]).sum(-1) < 0.5
        near[k:] |= turn
        near[:-k] |= turn
    sel = mask & near & (ref.ao < 0.9)
    assert sel.sum() > 100
    bias = {}
    for fit in ("mean", "linear"):
        r.render(settings=s.replace(blur_fit=fit), outputs=("ao", "surface"))
        bias[fit] = float((r.ao(blurred=True).astype(np.float64) - ref.ao)[sel].mean())
    assert bias["mean"] > 0.01 and abs(bias["linear"]) < 0.4 * bias["mean"], bias

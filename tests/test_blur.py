"""The blur (blur_pass.wgsl): its three estimates against a float64 model of the same
weights, what the weighted line (--blur-fit linear) does at a crease and the weighted
parabola (quadratic) where the AO bends."""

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
    weighted mean, or the value at the pixel (k = 0) of the taps' weighted
    least-squares line or parabola (falling back to the line where the offsets do not
    determine a parabola, to the mean where they do not determine a line)."""
    h, w = ao.shape
    radius = s.blur_radius
    sigma = max(radius * 0.5, 0.5)
    n, z = nz[..., :3].astype(np.float64), nz[..., 3].astype(np.float64)
    covered = z > 0
    m = np.zeros((5, h, w))  # sums of weight x k^i, i = 0..4
    t = np.zeros((3, h, w))  # sums of weight x k^i x ao, i = 0..2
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
        m += [wgt * float(k) ** i for i in range(5)]
        t += [wgt * float(k) ** i * a for i in range(3)]
    weight = np.where(m[0] > 0, m[0], 1.0)  # uncovered pixels: kept as they are below
    m1, m2, m3, m4 = (m[i] / weight for i in range(1, 5))
    mean, t1, t2 = (t[i] / weight for i in range(3))
    out = mean
    if fit != "mean":
        var = m2 - m1 * m1
        line = mean - (t1 - m1 * mean) / np.where(var > 0, var, 1) * m1
        out = np.where(var > 1e-3, np.clip(line, 0.0, 1.0), mean)
    if fit == "quadratic":
        g = np.stack([np.ones_like(m1), m1, m2, m1, m2, m3, m2, m3, m4], -1).reshape(h, w, 3, 3)
        det = np.linalg.det(g)
        ok = (var > 1e-3) & (det > 0.1 * np.maximum(var, 0) ** 3)
        rhs = np.stack([mean, t1, t2], -1)[..., None]
        c = np.linalg.solve(np.where(ok[..., None, None], g, np.eye(3)), rhs)[..., 0, 0]
        out = np.where(ok, np.clip(c, 0.0, 1.0), out)
    return np.where(covered, out, ao)


def blurred(r, s):
    r.render(settings=s, outputs=("ao", "surface"))
    nz = r.read_texture("normal")
    return r.ao(blurred=False).astype(np.float64), nz, r.ao(blurred=True).astype(np.float64)


@pytest.mark.parametrize(
    "fit, radius", [("mean", 3), ("linear", 3), ("quadratic", 3), ("quadratic", 16)]
)
def test_blur_is_the_weighted_mean_line_or_parabola_of_its_taps(fit, radius):
    # half-width 16: the parabola's moments in f32 at a wide window (x = k / radius)
    scene = load_scene(scene_path("thin"))
    s = scene.render_settings().replace(
        width=64, height=48, samples=4, guard_band=0, blur_fit=fit, blur_radius=radius
    )
    ao, nz, out = blurred(Renderer(scene, s), s)
    model = blur_1d(blur_1d(ao, nz, 0, s, fit), nz, 1, s, fit)
    assert np.abs(out - model).max() < 2e-5
    for other in {"mean", "linear", "quadratic"} - {fit}:  # the estimates differ somewhere
        assert np.abs(out - blur_1d(blur_1d(ao, nz, 0, s, other), nz, 1, s, other)).max() > 0.01


def test_parabola_over_three_taps_is_the_pixel_itself():
    # at half-width 1 a parabola through three taps passes through all three: where
    # both neighbours along each axis count (the same surface) the blur leaves the
    # pixel as it is; where one barely counts (a silhouette's other side) the offsets
    # do not determine a parabola and the line through the rest stands in
    scene = load_scene(scene_path("thin"))
    s = scene.render_settings().replace(
        width=64, height=48, samples=2, guard_band=0, blur_fit="quadratic", blur_radius=1
    )
    ao, nz, out = blurred(Renderer(scene, s), s)
    n, z = nz[..., :3].astype(np.float64), nz[..., 3].astype(np.float64)
    inner = np.zeros(z.shape, bool)
    inner[1:-1, 1:-1] = z[1:-1, 1:-1] > 0
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        zn, nn = np.roll(z, (-dy, -dx), (0, 1)), np.roll(n, (-dy, -dx), (0, 1))
        same = (np.abs(zn - z) < 0.3 * s.blur_depth_sigma * z) & ((nn * n).sum(-1) > 0.999)
        inner &= same
    assert inner.sum() > 1000
    assert np.abs(out - ao)[inner].max() < 1e-5
    assert np.abs(ao[1:] - ao[:-1])[inner[1:]].max() > 0.4  # a noisy AO a blur would change
    assert np.abs(out - ao).max() > 1e-4  # and beside silhouettes the line moves it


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


def test_parabola_takes_the_curvature_bias_off_a_wide_blur():
    # a wide mean or line darkens where the AO bends down (the knee at the occlusion
    # radius, the valley of a contact shadow: about curvature x the taps' variance);
    # the parabola has no such term. The blur's own bias: its output less its input
    # (the noise averages out over the image, the march's bias cancels), 96x72,
    # 32 directions, half-width 8: line -0.0050, parabola -0.0003; the mean +0.0024,
    # too open beside the crease, where its taps lie on one side (the test above)
    scene = load_scene(scene_path("thin"))
    s = scene.render_settings().replace(
        width=96, height=72, samples=32, march="hierarchical", layers=2, blur_radius=8
    )
    r = Renderer(scene, s)
    bias = {}
    for fit in ("mean", "linear", "quadratic"):
        r.render(settings=s.replace(blur_fit=fit), outputs=("ao", "surface"))
        mask = r.surface()[0]
        bias[fit] = float((r.ao(blurred=True).astype(np.float64) - r.ao())[mask].mean())
    assert bias["linear"] < -0.003, bias
    assert abs(bias["quadratic"]) < 0.2 * min(abs(bias["linear"]), abs(bias["mean"])), bias

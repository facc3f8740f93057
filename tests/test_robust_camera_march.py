"""Camera-ray reconstruction (lib_camera.wgsl) and the AO march's clipping (ao_pass.wgsl)."""

from __future__ import annotations

import gpu_harness as H
import numerics_ref as ref
import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from robust_common import FAST, gpu

from wgpu_psrao.camera import Camera

pytestmark = gpu


@FAST
@given(
    fov=st.floats(0.01, 179.0),
    w=st.integers(1, 16384),
    h=st.integers(1, 16384),
    seed=st.integers(0, 2**31),
)
def test_camera_dir_matches_float64(fov, w, h, seed):
    # catches: ndc.y not flipped (rows top-down), rays off by half a pixel
    rng = np.random.default_rng(seed)
    eye = rng.normal(size=3) * 1e4
    cam = Camera(eye=tuple(eye), target=tuple(eye + rng.normal(size=3)), up=(0, 1, 0), fov_y=fov)
    rx, ry, rz = cam.ray_vectors(w / h)
    n = 1024
    ix = np.concatenate([[0, w - 1, 0, w - 1], rng.integers(0, w, n - 4)])
    iy = np.concatenate([[0, 0, h - 1, h - 1], rng.integers(0, h, n - 4)])
    px = np.stack([ix + 0.5, iy + 0.5], 1)
    d, _ = H.camera_dir(px, (w, h), rx, ry, rz)
    nx = (ix + 0.5) / w * 2 - 1  # Camera.pixel_rays, at the chosen pixels only
    ny = 1 - (iy + 0.5) / h * 2
    want = nx[:, None] * rx + ny[:, None] * ry + rz
    raw = np.linalg.norm(want, axis=1)
    want /= raw[:, None]
    if w * h <= 4096:
        np.testing.assert_allclose(want, cam.pixel_rays(w, h)[iy, ix], atol=1e-12)
    # ndc = px / size * 2 - 1 carries an absolute error of a few eps (cancellation
    # near the centre), which ray_x and ray_y scale; then a few roundings and the
    # normalization (relative to the unnormalized length)
    scale = sum(np.linalg.norm(v) for v in (rx, ry, rz))
    tol = 16 * ref.EPS32 * scale / raw
    err = np.linalg.norm(d.astype(np.float64) - want, axis=1)
    assert np.all(err <= tol), float((err / tol).max())


def in_bounds_cases():
    size = (160, 120)
    tex = [
        (0, 0),
        (159, 119),
        (160, 0),
        (0, 120),
        (-1, 0),
        (0, -1),
        (2**31 - 1, 0),
        (-(2**31), 5),
        (159, 120),
        (5, 5),
    ]
    want = [True, True, False, False, False, False, False, False, False, True]
    return size, np.array(tex, np.int64).astype(np.int32), np.array(want)


def check_in_bounds(swap=None):
    size, tex, want = in_bounds_cases()
    _, got = H.camera_dir(
        np.zeros((len(tex), 2)), size, [1, 0, 0], [0, 1, 0], [0, 0, -1], texel=tex, swap=swap
    )
    return got, want


def test_in_bounds_edges():
    # catches: u32(x) <= size (off by one: texel == size reads outside the texture)
    got, want = check_in_bounds()
    np.testing.assert_array_equal(got, want)


def clip_cases(seed=0, n=8192):
    rng = np.random.default_rng(seed)
    size = np.array([160.0, 120.0])
    a = rng.uniform(0, 1, (n, 2)) * size
    a[:16] = [[0, 0], [160, 120], [0, 120], [160, 0]] * 4  # corners
    mag = 10.0 ** rng.uniform(-3, 30, (n, 1))
    b = a + rng.normal(size=(n, 2)) * mag
    b[16:24] = a[16:24]  # zero-length segments
    special = np.array([np.nan, np.inf, -np.inf, 3e38], np.float32)
    k = rng.integers(0, n, n // 16)
    b[k, rng.integers(0, 2, k.size)] = special[rng.integers(0, 4, k.size)]
    return a.astype(np.float32), b.astype(np.float32), size


def check_clip(swap=None):
    a, b, size = clip_cases()
    f, e, _ = H.march_clip(a, b, size, swap=swap)
    bad = ~((f >= 0) & (f <= 1))  # NaN fails too
    tol = 2e-4 * size  # 24-bit rounding of coordinates below 2^8: a few ulp
    ok = ~bad
    outside = (e[ok] < -tol) | (e[ok] > size + tol)
    nonfinite_b = ~np.isfinite(b).all(1)
    inside_b = np.isfinite(b).all(1) & (b >= 0).all(1) & (b <= size).all(1)
    return {
        "f not in [0,1]": int(bad.sum()),
        "end outside": int(outside.any(1).sum()),
        "inside b clipped": int((inside_b & (f != 1)).sum()),
        "non-finite b marched": int((nonfinite_b & (f != 0)).sum()),
    }


def test_march_clip_stays_on_screen():
    # catches: the negative-form range check (NaN end point gives f = NaN, a march to nowhere)
    assert all(v == 0 for v in check_clip().values()), check_clip()


def check_to_pixel(swap=None):
    """ps_clip_to_pixel at the corners and centre of ndc: (got, expected) pixel coordinates."""
    # pixel (0, 0) is the top-left corner: ndc (-1, 1) -> (0, 0), ndc (1, -1) -> size
    clip = np.array([[-1, 1, 0.5, 1], [1, -1, 0.5, 1], [0, 0, 0.5, 2], [-2, 2, 0, 2]], np.float32)
    _, _, s = H.march_clip(np.zeros((4, 2)), np.zeros((4, 2)), (160, 120), clip=clip, swap=swap)
    return s, np.array([[0, 0], [160, 120], [80, 60], [0, 0]], np.float32)


def test_to_pixel_conventions():
    # catches: pixel centres off by half a pixel, y not flipped (rows bottom-up)
    got, want = check_to_pixel()
    np.testing.assert_array_equal(got, want)

"""The numpy upsample's ``weights`` rule (what benchmarks/upsample_floor.py measures
other rules with): left out, the blur's surface weights; given, it replaces them."""

from __future__ import annotations

import numpy as np

from wgpu_psrao.upsample import surface_weights, upsample_ao


def _crease(h: int = 6, w: int = 8):
    """A V-groove seen from above: the left half's normals tilt one way, the right
    half's the other, depth grows along x; every pixel covered."""
    x = np.arange(w, dtype=np.float64)
    position = np.zeros((h, w, 4), np.float32)
    position[..., 0] = x
    position[..., 3] = 1.0
    normal = np.zeros((h, w, 4), np.float32)
    tilt = np.where(x < w / 2, 1.0, -1.0) * np.sqrt(0.5)
    normal[..., 0] = tilt
    normal[..., 1] = np.sqrt(0.5)
    normal[..., 3] = 2.0 + 0.01 * x
    ao = np.linspace(0.2, 0.9, (h // 2) * (w // 2), dtype=np.float32).reshape(h // 2, w // 2)
    return ao, position, normal


def test_the_blur_weights_given_as_the_rule_are_the_default():
    ao, pos, nrm = _crease()
    sigma, power = 0.05, 16.0
    shipped = upsample_ao(ao, pos, nrm, sigma, power)
    given = upsample_ao(
        ao,
        pos,
        nrm,
        sigma,
        power,
        weights=lambda p, n, pq, nq: surface_weights(n, nq, sigma, power),
    )
    assert np.array_equal(shipped, given)


def test_a_rule_replaces_the_weights():
    ao, pos, nrm = _crease()
    sigma, power = 0.05, 16.0
    flat = upsample_ao(
        ao, pos, nrm, sigma, power, weights=lambda p, n, pq, nq: np.ones(p.shape[:2])
    )
    # equal weights: the bilinear mean of the two texels either side of an odd column
    assert np.isclose(flat[0, 3], 0.5 * (ao[0, 1] + ao[0, 2]))
    # the blur's normal weight keeps pixel 3 (left face) from texel 2 (right face)
    shipped = upsample_ao(ao, pos, nrm, sigma, power)
    assert np.isclose(shipped[0, 3], ao[0, 1])
    assert np.array_equal(flat[::2, ::2], ao)  # the marched pixels keep their own

"""The AO from its half grid to the image's (--ao-resolution half), in numpy: the
mirror of wgsl/frame/upsample_pass.wgsl, which the tests hold it to, and what
``Renderer.ao()`` brings the AO before the blur to the image with (the frame
upsamples only its last AO texture).

Half-grid texel q was marched from image pixel 2q. Pixel p takes the four texels
around it, p // 2 and the next ones towards p (bilinear weights 1 or 1/2 per axis),
each weighted by the blur's depth and normal weights against p's surface: a
joint-bilateral upsample (Kopf, Cohen, Lischinski and Uyttendaele 2007).
"""

from __future__ import annotations

import numpy as np


def surface_weights(own: np.ndarray, other: np.ndarray, sigma: float, power: float) -> np.ndarray:
    """The blur's weight of surfaces ``other`` for pixels ``own`` (normal xyz, view
    depth w): exp(-(dz / (sigma z))^2) x max(0, n . n')^power, 1 for power 0."""
    dz = (other[..., 3] - own[..., 3]) / (sigma * own[..., 3])
    agree = np.sum(own[..., :3] * other[..., :3], axis=-1)
    if power == 0.0:
        nw = np.ones_like(agree)
    else:
        nw = np.where(agree > 0.0, np.maximum(agree, 0.0) ** power, 0.0)
    return np.exp(-dz * dz) * nw


def upsample_ao(
    ao: np.ndarray,
    position: np.ndarray,
    normal: np.ndarray,
    sigma: float,
    power: float,
    weights=None,
) -> np.ndarray:
    """(H, W) float32 AO from ``ao`` on the half grid ((H + 1) // 2, (W + 1) // 2),
    with the image's ``position`` (w: covered) and ``normal`` (w: view depth), (H, W, 4).
    ``weights(own_position, own_normal, their_position, their_normal)``, float64 arrays
    like ``position`` and ``normal``, replaces the blur's surface weights (what the
    pass computes): for measuring other rules (benchmarks/upsample_floor.py)."""
    h, w = position.shape[:2]
    hh, wh = ao.shape
    assert (hh, wh) == ((h + 1) // 2, (w + 1) // 2), (ao.shape, position.shape)
    y, x = np.mgrid[0:h, 0:w]
    own = normal.astype(np.float64)
    at = position.astype(np.float64)
    covered = position[..., 3] != 0.0
    total = np.zeros((h, w))
    weight = np.zeros((h, w))
    best = np.full((h, w), -1.0)
    best_ao = np.ones((h, w))
    for dy in (0, 1):
        for dx in (0, 1):
            bx = np.where(dx == 0, 1.0 - 0.5 * (x & 1), 0.5 * (x & 1))
            by = np.where(dy == 0, 1.0 - 0.5 * (y & 1), 0.5 * (y & 1))
            qx = np.minimum(x // 2 + dx, wh - 1)
            qy = np.minimum(y // 2 + dy, hh - 1)
            use = (bx * by > 0.0) & covered & (position[2 * qy, 2 * qx, 3] != 0.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                if weights is None:
                    sw = surface_weights(own, own[2 * qy, 2 * qx], sigma, power)
                else:
                    sw = weights(at, own, at[2 * qy, 2 * qx], own[2 * qy, 2 * qx])
            sw = np.where(use, sw, 0.0)
            a = ao[qy, qx].astype(np.float64)
            total += bx * by * sw * a
            weight += bx * by * sw
            better = use & (sw > best)
            best = np.where(better, sw, best)
            best_ao = np.where(better, a, best_ao)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(weight > 1e-6, total / weight, best_ao)
    return np.where(covered, out, 1.0).astype(np.float32)

"""numpy mirror of wgsl/lib/lib_pack.wgsl: k-bit vertex packing, bit for bit.

The GPU computes in float32 without fused operations in these formulas, so the
mirror does the same arithmetic in float32 and must give identical words.
"""

from __future__ import annotations

import numpy as np


def field_mask(k: int) -> int:
    return 0xFFFFFFFF if k >= 32 else (1 << k) - 1


def quantize(x: np.ndarray, k: int) -> np.ndarray:
    """x in box units -> k-bit integers: NaN -> 0, +Inf -> max, clamp, round half up."""
    x = np.asarray(x, dtype=np.float32)
    mask = field_mask(k)
    with np.errstate(invalid="ignore"):
        xc = np.clip(x, np.float32(0), np.float32(1))
    xc = np.where(np.isnan(x), np.float32(0), xc)
    xc = np.where(np.isposinf(x), np.float32(1), xc)
    xc = np.where(np.isneginf(x), np.float32(0), xc)
    q = np.floor(np.float32(0.5) + np.float32(mask) * xc)  # float32 arithmetic, as the GPU
    # f32(mask) rounds up to 2^k for k > 24; the GPU's u32() then clamps like this min.
    # (WGSL's u32() clamps 2^32 to 2^32 - 256; x >= 1 is set to the mask exactly on both sides.)
    q = np.minimum(q.astype(np.float64), mask)
    return np.where(xc >= 1, mask, q).astype(np.uint32)


def pack_vertices(p: np.ndarray, box_min, inv_extent, bits) -> np.ndarray:
    """(..., 3) float32 positions -> (...) uint32 words (x high, then y, then z)."""
    p = np.asarray(p, dtype=np.float32)
    u = (p - np.asarray(box_min, np.float32)) * np.asarray(inv_extent, np.float32)
    bx, by, bz = (int(b) for b in bits)
    qx, qy, qz = quantize(u[..., 0], bx), quantize(u[..., 1], by), quantize(u[..., 2], bz)
    return (qx.astype(np.uint64) << (by + bz) | qy.astype(np.uint64) << bz | qz).astype(np.uint32)


def unpack_vertices(w: np.ndarray, box_min, extent, bits) -> np.ndarray:
    """(...) uint32 words -> (..., 3) float32 positions."""
    w = np.asarray(w, dtype=np.uint32)
    bx, by, bz = (int(b) for b in bits)
    qz = w & np.uint32(field_mask(bz))
    qy = (w >> np.uint32(bz)) & np.uint32(field_mask(by))
    qx = (w >> np.uint32(by + bz)) & np.uint32(field_mask(bx))
    levels = np.array([field_mask(bx), field_mask(by), field_mask(bz)], dtype=np.float32)
    u = np.stack([qx, qy, qz], axis=-1).astype(np.float32) / levels
    return np.asarray(box_min, np.float32) + np.asarray(extent, np.float32) * u


def quantization_step(extent, bits) -> np.ndarray:
    """World-space size of one quantization step per axis."""
    return np.asarray(extent, np.float64) / np.array([field_mask(int(k)) for k in bits], np.float64)


#: the fourth packed word: the triangle's id + 1 in its low ID_BITS, with
#: --packing-frame mesh its packing box's index above them (lib_pack.wgsl)
ID_BITS = 28
ID_MASK = (1 << ID_BITS) - 1


def box_of_triangles(tri: np.ndarray, firsts) -> np.ndarray:
    """The packing box of each triangle index: the last box whose first triangle is at
    or below it (renderer.packing_boxes lists the boxes by increasing first triangle)."""
    return np.searchsorted(np.asarray(firsts, np.int64), np.asarray(tri, np.int64), "right") - 1


def pack_triangles(tri_rel: np.ndarray, tri: np.ndarray, boxes, bits) -> np.ndarray:
    """(N, 3, 3) float32 camera-relative triangles of indices ``tri`` -> (N, 4) uint32
    words as the GPU stores them, ``boxes`` as renderer.packing_boxes gives them: one
    box (the scene's) leaves the id word the id + 1 alone; several add the box index."""
    firsts = [b[0] for b in boxes]
    k = box_of_triangles(tri, firsts) if len(boxes) > 1 else np.zeros(len(tri), np.int64)
    out = np.zeros((len(tri), 4), np.uint32)
    for j, (_, lo, ext) in enumerate(boxes):
        sel = k == j
        inv = (1.0 / np.asarray(ext, np.float64)).astype(np.float32)
        for v in range(3):
            out[sel, v] = pack_vertices(tri_rel[sel, v], lo, inv, bits)
    word = np.asarray(tri, np.int64) + 1
    if len(boxes) > 1:
        word |= k << ID_BITS
    out[:, 3] = word.astype(np.uint32)
    return out

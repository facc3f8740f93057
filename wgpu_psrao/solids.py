"""Which meshes bound a solid: the back layer (``--layers 2``) gives psrao a per-texel
thickness only where the front and the back surface belong to one closed mesh.

A mesh is closed when it is an oriented 2-manifold without boundary: after
welding exactly equal positions, every edge is used by exactly two of its
triangles, once in each direction. Its orientation is the sign of its signed
volume (divergence theorem): positive when the triangles wind counter-clockwise
seen from outside, the convention the raster's ``front_facing`` assumes; a
closed mesh wound the other way round is marked as flipped. Open meshes (a
plane, a bowl), meshes with a non-manifold edge and degenerate (zero-volume)
ones get code 0: no back layer, today's behaviour.

Per triangle the GPU gets one u32: 0 for an open mesh, else 2 * (mesh index + 1)
plus 1 when the mesh is flipped, so "same closed mesh" is ``a >> 1 == b >> 1``.
"""

from __future__ import annotations

import numpy as np


def mesh_is_closed(positions: np.ndarray, indices: np.ndarray) -> int:
    """+1: closed and wound outward (counter-clockwise seen from outside), -1: closed
    and wound inward, 0: open, non-manifold or of zero volume."""
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    if idx.shape[0] < 4:
        return 0
    pos = np.asarray(positions, dtype=np.float64)
    _, weld = np.unique(pos, axis=0, return_inverse=True)
    tri = weld.reshape(-1)[idx]
    directed = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    if np.any(directed[:, 0] == directed[:, 1]):
        return 0  # a collapsed edge: not a manifold
    # every directed edge exactly once, and its reverse present: each undirected edge
    # is then used by two triangles in opposite directions
    keys = directed[:, 0] * (int(weld.max()) + 1) + directed[:, 1]
    rev = directed[:, 1] * (int(weld.max()) + 1) + directed[:, 0]
    uniq = np.unique(keys)
    if uniq.size != keys.size or not np.all(np.isin(rev, uniq, assume_unique=False)):
        return 0
    p = pos[idx]
    c = p.mean(axis=(0, 1))  # about the centre: less cancellation far from the origin
    a, b, d = p[:, 0] - c, p[:, 1] - c, p[:, 2] - c
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum()) / 6.0
    scale = float(np.abs(p - c).max()) ** 3
    if not abs(volume) > 1e-12 * scale:
        return 0
    return 1 if volume > 0 else -1


def triangle_solid_codes(meshes) -> np.ndarray:
    """(T,) uint32 per triangle of the merged scene: 0 open, else 2 (mesh + 1) + flipped."""
    out = []
    for i, m in enumerate(meshes):
        closed = mesh_is_closed(m.positions, m.indices)
        code = 0 if closed == 0 else 2 * (i + 1) + (1 if closed < 0 else 0)
        out.append(np.full(m.triangle_count, code, dtype=np.uint32))
    return np.concatenate(out) if out else np.zeros(0, np.uint32)


def back_cull_mode(codes: np.ndarray) -> str | None:
    """The cull mode of the back layer's raster pass for per-triangle ``codes``
    (triangle_solid_codes): its candidates are the back faces of closed meshes in
    their own orientation, so when every closed mesh winds one way the raster can
    drop the other side's triangles before they reach the fragment stage (which
    would discard them); "none" when both orientations occur, None when no mesh is
    closed (nothing to draw: the back layer stays empty)."""
    closed = codes[codes != 0]
    if closed.size == 0:
        return None
    flipped = (closed & 1) == 1
    if flipped.all():
        return "back"  # wound inward: their back faces are the raster's front faces
    return "none" if flipped.any() else "front"

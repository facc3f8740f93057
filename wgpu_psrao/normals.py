"""Shading normals: one unit normal per triangle corner, for the final picture's Lambert term.

Only the composite's diffuse term uses them; the AO, the stored triangles and
``normal.npy`` stay geometric. A mesh whose file stores vertex normals keeps
them; any other mesh is smoothed by angle with trimesh
(``trimesh.graph.smooth_shade``): faces that meet at less than
:data:`SMOOTH_ANGLE_DEG` share averaged normals, sharper edges (a box's) stay
creased. On the GPU each corner normal is one ``u32``, octahedral-encoded
(Cigolle et al. 2014, "A Survey of Efficient Representations for Independent
Unit Vectors", JCGT 3(2)) as two 16-bit snorm values, so the buffer is never
larger than the index buffer.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

#: Faces meeting at less than this angle are smoothed together. 30 degrees, not
#: trimesh's 20: the default scene's torus has 15 degrees between neighbouring
#: faces and a 24-section pole 15 degrees, a box 90.
SMOOTH_ANGLE_DEG = 30.0


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = np.isfinite(n) & (n > 1e-30)
    return np.where(ok, v / np.where(ok, n, 1.0), fallback)


def face_normals(triangles: np.ndarray) -> np.ndarray:
    """(T, 3) unit right-hand normals of (T, 3, 3) triangles."""
    t = np.asarray(triangles, dtype=np.float64)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return _unit(n, np.array([0.0, 0.0, 1.0]))


def smooth_corner_normals(positions: np.ndarray, indices: np.ndarray, angle_deg=None):
    """(T, 3, 3) corner normals of a mesh smoothed by angle (trimesh's smooth_shade).

    Equal positions are welded first (a triangle soup has no shared edges to smooth
    across); the triangles and their corner order are those of ``indices``.
    """
    import trimesh

    positions = np.asarray(positions, dtype=np.float64)
    indices = np.asarray(indices, dtype=np.int64)
    flat = np.repeat(face_normals(positions[indices])[:, None, :], 3, axis=1)
    angle = math.radians(SMOOTH_ANGLE_DEG if angle_deg is None else angle_deg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        unique, inverse = np.unique(positions, axis=0, return_inverse=True)
        welded = inverse.reshape(-1)[indices]
        tm = trimesh.Trimesh(unique, welded, process=False)
        smooth = trimesh.graph.smooth_shade(tm, angle=angle, facet_minarea=None)
    components = smooth.metadata.get("original_components")
    if components is None or len(smooth.faces) != len(indices):
        return flat  # nothing to smooth across (no shared edges)
    order = np.concatenate([np.asarray(c, dtype=np.int64).reshape(-1) for c in components])
    if order.shape[0] != len(indices) or not np.array_equal(np.sort(order), np.arange(len(order))):
        return flat
    out = np.empty_like(flat)
    out[order] = np.asarray(smooth.vertex_normals, dtype=np.float64)[smooth.faces]
    # The split mesh must hold exactly our triangles, corner for corner.
    if not np.array_equal(np.asarray(smooth.vertices)[smooth.faces], positions[indices][order]):
        return flat
    return _unit(out, flat)


def mesh_corner_normals(mesh) -> np.ndarray:
    """(T, 3, 3) corner normals of a scene mesh: its file's vertex normals, else smoothed."""
    if getattr(mesh, "normals", None) is not None:
        flat = np.repeat(face_normals(mesh.positions[mesh.indices])[:, None, :], 3, axis=1)
        return _unit(np.asarray(mesh.normals, dtype=np.float64)[mesh.indices], flat)
    return smooth_corner_normals(mesh.positions, mesh.indices)


def scene_corner_normals(scene) -> np.ndarray:
    """(T, 3, 3) float64 corner normals of every triangle, in ``scene.merged()`` order."""
    parts = [mesh_corner_normals(m) for m in scene.meshes]
    return np.concatenate(parts) if parts else np.zeros((0, 3, 3))


def octahedral_encode(n: np.ndarray) -> np.ndarray:
    """Unit vectors (..., 3) -> uint32: two 16-bit snorm values (x low, y high) of the
    octahedral map, as WGSL's unpack2x16snorm reads them."""
    n = np.asarray(n, dtype=np.float64)
    p = n[..., :2] / np.maximum(np.abs(n).sum(axis=-1, keepdims=True), 1e-30)
    sign = np.where(p >= 0.0, 1.0, -1.0)
    folded = (1.0 - np.abs(p[..., ::-1])) * sign
    p = np.where(n[..., 2:3] < 0.0, folded, p)
    q = np.round(np.clip(p, -1.0, 1.0) * 32767.0).astype(np.int64) & 0xFFFF
    return (q[..., 0] | (q[..., 1] << 16)).astype(np.uint32)


def octahedral_decode(words: np.ndarray) -> np.ndarray:
    """The inverse of :func:`octahedral_encode` (mirrors the shader's ps_oct_decode)."""
    w = np.asarray(words, dtype=np.uint32).astype(np.int64)
    q = np.stack([w & 0xFFFF, w >> 16], axis=-1)
    p = np.maximum(np.where(q >= 0x8000, q - 0x10000, q) / 32767.0, -1.0)
    z = 1.0 - np.abs(p).sum(axis=-1)
    t = np.maximum(-z, 0.0)
    p = p - np.where(p >= 0.0, t[..., None], -t[..., None])
    v = np.concatenate([p, z[..., None]], axis=-1)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


__all__ = [
    "SMOOTH_ANGLE_DEG",
    "mesh_corner_normals",
    "octahedral_decode",
    "octahedral_encode",
    "scene_corner_normals",
    "smooth_corner_normals",
]

"""Triangle clusters with normal cones, so the compute back and peel passes skip whole
workgroups of triangles that face the wrong way (docs/march.md, "Clusters").

The compute back pass (wgsl/psrao/back_layer_pass.wgsl) keeps only the back faces
of closed meshes; the peel pass only their front faces (and open meshes' either
side). A lane that meets a triangle of the other side returns after its facing
test, but on a CPU adapter the 8 lanes of a SIMD group run in lockstep, so unless
its neighbours face the same way it has paid their vertex fetches and projections
all the same. Here the triangles are put in an order where 64 neighbours (one
workgroup) face nearly the same way and lie close together, and each such cluster
carries a bounding sphere and a cone around its members' outward normals. Before
any fetch, a workgroup tests its cluster once (meshoptimizer's meshlet cone test,
with the sphere in place of the apex): when every normal in the cone faces the eye
from every point of the sphere, no member can be a back face, and the whole
workgroup returns.

The test is conservative by a margin (CONE_MARGIN in the shader: the cosine of the
angle between a culled triangle's normal and its eye ray is at least 0.01), so it
skips only triangles whose facing the shader's own test decides the same way,
except a triangle seen within about half a degree of edge-on and smaller than a
hundredth of a pixel, whose screen area can round to either sign: the cone gives
it its geometric side. The layer does not depend on the order (its atomics keep
the nearest candidate and, at equal depth, the lowest triangle index).

The order: closed meshes' triangles first, then the open meshes' (the back pass
dispatches the closed clusters alone); within each, sorted by a normal bin (the
outward normal's cube face and a 4 x 4 cell on it) and then by the Morton code of
the centroid, and cut into clusters of 64, the last of each part padded with
NO_TRIANGLE. A cluster with a degenerate member, an open mesh's cluster or a cone
wider than ~84 degrees is never culled.
"""

from __future__ import annotations

import numpy as np

from .structs import CLUSTER

#: triangles per cluster: one workgroup of the back and peel passes
CLUSTER_SIZE = 64
#: an order entry that holds no triangle (a part's padding)
NO_TRIANGLE = 0xFFFFFFFF
#: sin_cone of a cluster that is never culled
NEVER = 2.0
#: the narrowest cone's cosine that is still tested (wider cones are never culled)
MIN_COS = 0.1
#: cells per cube face edge of the normal bins
BINS = 4
#: False: the triangles in their own order and no cluster culled (the passes as
#: they were; tests compare the two)
SORT = True


def _morton(centroids: np.ndarray) -> np.ndarray:
    """30-bit Morton codes of points in their bounding box (10 bits per axis)."""
    lo, hi = centroids.min(axis=0), centroids.max(axis=0)
    q = ((centroids - lo) / np.maximum(hi - lo, 1e-300) * 1023.0).astype(np.uint64)
    code = np.zeros(len(q), np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((q[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return code


def _normal_bins(n: np.ndarray) -> np.ndarray:
    """Per unit normal: its cube face (6) times a BINS x BINS cell on that face."""
    a = np.abs(n)
    axis = np.argmax(a, axis=1)
    rows = np.arange(len(n))
    major = np.maximum(a[rows, axis], 1e-300)
    face = 2 * axis + (n[rows, axis] < 0)
    u = n[rows, (axis + 1) % 3] / major  # in [-1, 1] on the face
    v = n[rows, (axis + 2) % 3] / major
    cell = lambda x: np.clip(((x + 1.0) * 0.5 * BINS).astype(np.int64), 0, BINS - 1)  # noqa: E731
    return (face * BINS + cell(u)) * BINS + cell(v)


def _part(select: np.ndarray, bins: np.ndarray, morton: np.ndarray) -> np.ndarray:
    """The triangles where ``select``, ordered by bin then Morton code, padded to whole
    clusters with NO_TRIANGLE."""
    idx = np.nonzero(select)[0]
    idx = idx[np.lexsort((morton[idx], bins[idx]))]
    pad = -len(idx) % CLUSTER_SIZE
    return np.concatenate([idx, np.full(pad, NO_TRIANGLE, np.int64)])


def triangle_clusters(
    positions: np.ndarray, indices: np.ndarray, codes: np.ndarray, sort: bool = True
) -> tuple[np.ndarray, np.ndarray, int]:
    """(order, clusters, closed): the order of the triangles (uint32, a whole number of
    clusters), one CLUSTER record per cluster of 64 entries, and how many clusters
    (from the first) hold the closed meshes' triangles. ``positions`` (V, 3) float64 and
    ``indices`` (T, 3) as uploaded; ``codes`` per triangle as solids.py gives them.
    ``sort=False``: the triangles in their own order and no cluster ever culled (what
    the tests compare against)."""
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    pos = np.asarray(positions, dtype=np.float64)
    codes = np.asarray(codes)
    p = pos[idx]  # (T, 3, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n[(codes & 1) == 1] *= -1.0  # a mesh wound inward: its outward normal
    length = np.linalg.norm(n, axis=1)
    unit = n / np.where(length > 0, length, 1.0)[:, None]
    closed = codes != 0
    if sort and len(idx):
        bins = _normal_bins(unit) if BINS else np.zeros(len(idx), np.int64)
        morton = _morton(p.mean(axis=1))
        order = np.concatenate([_part(closed, bins, morton), _part(~closed, bins, morton)])
        n_closed = int(np.count_nonzero(closed) + CLUSTER_SIZE - 1) // CLUSTER_SIZE
    else:
        every = np.arange(len(idx))
        order = _part(np.ones(len(idx), bool), np.zeros(len(idx), np.int64), every)
        n_closed = len(order) // CLUSTER_SIZE
    k = len(order) // CLUSTER_SIZE
    out = np.zeros(k, CLUSTER.dtype)
    out["sin_cone"] = NEVER
    if k == 0:
        return order.astype(np.uint32), out, 0
    members = order.reshape(k, CLUSTER_SIZE)
    real = members != NO_TRIANGLE
    t = np.where(real, members, members[:, :1])  # padding repeats the first member
    corners = p[t].reshape(k, CLUSTER_SIZE * 3, 3)
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    centre = 0.5 * (lo + hi)
    radius = np.linalg.norm(corners - centre[:, None], axis=2).max(axis=1)
    anchor = idx[t[:, 0], 0]
    out["anchor"] = anchor
    out["offset"] = centre - pos[anchor]
    # a sphere a hair larger than the float64 one: the float32 offset rounds
    out["radius"] = radius * (1 + 1e-5) + 1e-6 * np.abs(centre).max(axis=1)
    nu = unit[t]  # (k, 64, 3)
    axis = nu.sum(axis=1)
    axis /= np.maximum(np.linalg.norm(axis, axis=1), 1e-300)[:, None]
    cos = np.einsum("kij,kj->ki", nu, axis).min(axis=1) - 1e-4
    out["axis"] = axis
    ok = (cos > MIN_COS) & (length[t] > 0).all(axis=1) & closed[t].all(axis=1)
    if not sort:
        ok[:] = False
    out["sin_cone"] = np.where(ok, np.sqrt(np.clip(1.0 - cos * cos, 0.0, 1.0)), NEVER)
    return order.astype(np.uint32), out, n_closed

"""A bounding volume hierarchy for the GPU ray tracer (``rtao``), built in numpy.

Binned SAH (Wald 2007, "On fast Construction of SAH-based Bounding Volume
Hierarchies"): at each node the centroids are binned into ``BINS`` bins along
the axis of largest centroid extent and the split minimising
``area(L) * n(L) + area(R) * n(R)`` is taken. The build runs level by level,
vectorised over every node of a level, so a million triangles take seconds in
numpy rather than minutes in a Python recursion.

Flattened layout (what ``wgsl/peers/rtao_pass.wgsl`` traverses with a stack): node i
is two vec4f, ``(lo.xyz, a)`` and ``(hi.xyz, count)`` with ``a`` and ``count``
bit-cast u32. ``count == 0``: an inner node whose children are nodes ``a`` and
``a + 1``; ``count > 0``: a leaf holding ``order[a : a + count]``, the indices
of its triangles in the scene's index buffer. Node 0 is the root.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BINS = 16
LEAF_SIZE = 4
#: Deepest level; a node there becomes a leaf whatever its size. The WGSL
#: stack holds 64 entries and a traversal pushes at most one per level.
MAX_DEPTH = 60


@dataclass
class Bvh:
    lo: np.ndarray  # (M, 3) float64 node bounds
    hi: np.ndarray  # (M, 3)
    a: np.ndarray  # (M,) uint32: first child (inner) or first entry of order (leaf)
    count: np.ndarray  # (M,) uint32: 0 inner, else triangles in the leaf
    order: np.ndarray  # (T,) uint32 triangle indices, leaves' ranges
    depth: int

    @property
    def node_count(self) -> int:
        return int(self.lo.shape[0])

    def packed_nodes(self, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(M, 8) float32 for the GPU: bounds relative to ``origin``, rounded outwards."""
        o = np.asarray(origin, dtype=np.float64)
        with np.errstate(under="ignore"):  # nextafter(0) is a denormal
            lo = np.nextafter((self.lo - o).astype(np.float32), np.float32(-np.inf))
            hi = np.nextafter((self.hi - o).astype(np.float32), np.float32(np.inf))
        out = np.empty((self.node_count, 8), dtype=np.float32)
        out[:, 0:3] = lo
        out[:, 3] = self.a.view(np.float32)
        out[:, 4:7] = hi
        out[:, 7] = self.count.view(np.float32)
        return out


def _area(ext: np.ndarray) -> np.ndarray:
    return ext[..., 0] * ext[..., 1] + ext[..., 1] * ext[..., 2] + ext[..., 2] * ext[..., 0]


def build_bvh(triangles, leaf_size: int = LEAF_SIZE, bins: int = BINS) -> Bvh:
    """Binned-SAH BVH over ``triangles`` (T, 3, 3)."""
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    t_count = tris.shape[0]
    if t_count == 0:
        raise ValueError("a BVH needs at least one triangle")
    tlo, thi = tris.min(axis=1), tris.max(axis=1)
    cen = 0.5 * (tlo + thi)
    order = np.arange(t_count, dtype=np.int64)

    lo_list, hi_list, a_list, cnt_list = [], [], [], []
    # frontier of the current level: contiguous ranges of `order`, and their node ids
    starts = np.array([0], dtype=np.int64)
    ends = np.array([t_count], dtype=np.int64)
    ids = np.array([0], dtype=np.int64)
    next_id = 1
    depth = 0
    while starts.size:
        n = ends - starts
        seg = np.repeat(np.arange(starts.size), n)  # segment of each entry, levelwise
        off = np.concatenate([[0], np.cumsum(n)[:-1]])
        where = np.repeat(starts - off, n) + np.arange(int(n.sum()))  # entries in `order`
        idx = order[where]
        nlo = np.minimum.reduceat(tlo[idx], off, axis=0)
        nhi = np.maximum.reduceat(thi[idx], off, axis=0)
        clo = np.minimum.reduceat(cen[idx], off, axis=0)
        chi = np.maximum.reduceat(cen[idx], off, axis=0)
        cext = chi - clo
        axis = np.argmax(cext, axis=1)
        split = (n > leaf_size) & (depth < MAX_DEPTH)

        left_n = np.zeros(starts.size, dtype=np.int64)
        side = np.zeros(idx.size, dtype=bool)  # True: right child
        if split.any():
            ext_a = cext[np.arange(starts.size), axis]
            c_a = cen[idx, axis[seg]]
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = (c_a - clo[seg, axis[seg]]) / ext_a[seg]
            rel = np.where(ext_a[seg] > 0, rel, 0.0)
            b = np.clip((rel * bins).astype(np.int64), 0, bins - 1)
            key = seg * bins + b
            s_count = starts.size
            cnt = np.bincount(key, minlength=s_count * bins).reshape(s_count, bins)
            blo = np.full((s_count * bins, 3), np.inf)
            bhi = np.full((s_count * bins, 3), -np.inf)
            np.minimum.at(blo, key, tlo[idx])
            np.maximum.at(bhi, key, thi[idx])
            blo = blo.reshape(s_count, bins, 3)
            bhi = bhi.reshape(s_count, bins, 3)
            # prefix (bins 0..k) and suffix (bins k+1..) bounds and counts
            llo = np.minimum.accumulate(blo, axis=1)[:, :-1]
            lhi = np.maximum.accumulate(bhi, axis=1)[:, :-1]
            rlo = np.minimum.accumulate(blo[:, ::-1], axis=1)[:, ::-1][:, 1:]
            rhi = np.maximum.accumulate(bhi[:, ::-1], axis=1)[:, ::-1][:, 1:]
            lc = np.cumsum(cnt, axis=1)[:, :-1]
            rc = n[:, None] - lc
            valid = (lc > 0) & (rc > 0)
            lext = np.where(valid[..., None], lhi - llo, 0.0)
            rext = np.where(valid[..., None], rhi - rlo, 0.0)
            cost = np.where(valid, _area(lext) * lc + _area(rext) * rc, np.inf)
            best = np.argmin(cost, axis=1)
            has = np.isfinite(cost[np.arange(s_count), best])
            side = b > best[seg]
            left_n = lc[np.arange(s_count), best]
            # No bin split (all centroids in one bin): split at the median of the axis.
            median = split & ~has
            if median.any():
                m_entries = median[seg]
                sub = np.nonzero(m_entries)[0]
                # sort these segments' entries by centroid (segments stay in place)
                sorted_entries = sub[np.lexsort((c_a[sub], seg[sub]))]
                seg_sorted = seg[sorted_entries]
                rank = np.arange(sub.size) - np.searchsorted(seg_sorted, seg_sorted)
                idx[sub] = idx[sorted_entries]
                side[sub] = rank >= (n[seg_sorted] // 2)
                left_n[median] = n[median] // 2
            side &= split[seg]
            # partition each segment: stable sort by (segment, side)
            perm = np.argsort(seg * 2 + side, kind="stable")
            idx = idx[perm]
        order[where] = idx  # write back the partitioned entries

        # node records of this level
        a = np.zeros(starts.size, dtype=np.int64)
        count = np.where(split, 0, n)
        a[~split] = starts[~split]
        n_split = int(split.sum())
        child = next_id + 2 * np.arange(n_split)
        a[split] = child
        next_id += 2 * n_split
        lo_list.append((ids, nlo))
        hi_list.append(nhi)
        a_list.append(a)
        cnt_list.append(count)

        # next level
        s_sp, e_sp, l_sp = starts[split], ends[split], left_n[split]
        starts = np.stack([s_sp, s_sp + l_sp], axis=1).ravel()
        ends = np.stack([s_sp + l_sp, e_sp], axis=1).ravel()
        ids = np.stack([child, child + 1], axis=1).ravel()
        depth += 1

    m = next_id
    lo = np.empty((m, 3))
    hi = np.empty((m, 3))
    aa = np.empty(m, dtype=np.uint32)
    cc = np.empty(m, dtype=np.uint32)
    for (node_ids, nlo), nhi, a, count in zip(lo_list, hi_list, a_list, cnt_list, strict=True):
        lo[node_ids], hi[node_ids] = nlo, nhi
        aa[node_ids], cc[node_ids] = a, count
    return Bvh(lo, hi, aa, cc, order.astype(np.uint32), depth)


def _ray_box(o, inv, lo, hi, t_max):
    t0 = (lo - o) * inv
    t1 = (hi - o) * inv
    tmin = max(float(np.max(np.minimum(t0, t1))), 0.0)
    tmax = min(float(np.min(np.maximum(t0, t1))), t_max)
    return tmin <= tmax


def _intersect(o, d, tri, t_max):
    """Moller-Trumbore in float64 (CPU mirror for tests): t in (0, t_max] or -1."""
    e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
    pv = np.cross(d, e2)
    det = float(np.dot(e1, pv))
    if det == 0.0:
        return -1.0
    tv = o - tri[0]
    u = float(np.dot(tv, pv)) / det
    qv = np.cross(tv, e1)
    v = float(np.dot(d, qv)) / det
    t = float(np.dot(e2, qv)) / det
    if u >= 0.0 and v >= 0.0 and u + v <= 1.0 and 0.0 < t <= t_max:
        return t
    return -1.0


def closest_hit(bvh: Bvh, triangles, o, d, t_max: float = np.inf) -> tuple[float, int]:
    """CPU traversal of the flattened BVH (the WGSL algorithm): (t, triangle) or (-1, -1)."""
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    o = np.asarray(o, dtype=np.float64)
    d = np.asarray(d, dtype=np.float64)
    with np.errstate(divide="ignore"):
        inv = np.where(d != 0, 1.0 / np.where(d != 0, d, 1.0), 1e300)
    best_t, best_i = -1.0, -1
    stack = [0]
    while stack:
        node = stack.pop()
        if not _ray_box(o, inv, bvh.lo[node], bvh.hi[node], t_max):
            continue
        cnt = int(bvh.count[node])
        a = int(bvh.a[node])
        if cnt == 0:
            stack += [a + 1, a]
            continue
        for k in range(a, a + cnt):
            ti = int(bvh.order[k])
            t = _intersect(o, d, tris[ti], t_max)
            if t > 0.0:
                t_max, best_t, best_i = t, t, ti
    return best_t, best_i

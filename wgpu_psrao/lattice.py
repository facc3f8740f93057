"""Rank-1 lattices for the hemisphere directions (``--directions lattice``).

The N points of a frame are the rank-1 lattice {(i, i g mod N) / N : i < N}
(Korobov's construction), with the generator g that maximises the lattice's
minimum distance on the torus, as Dammertz and Keller (2008, "Image Synthesis
by Rank-1 Lattices") choose them for rendering. A pixel shifts the whole set by
a point of one fundamental cell, the parallelogram a b1 + b b2 (a, b in [0, 1))
of a reduced basis of the lattice (Lagrange-Gauss reduction). The lattice is
invariant under its own translations, so a shift uniform on that cell gives
the same distribution of point sets as one uniform on the whole square (the
randomly shifted lattice rule of Cranley and Patterson 1976, unbiased), while
point i of every pixel stays in the cell next to lattice point i: neighbouring
pixels march similar directions at the same time, which a CPU adapter's SIMD
lanes pay for once (docs/march.md, "The direction set").
"""

from __future__ import annotations

import math
from functools import cache
from typing import NamedTuple


class Lattice(NamedTuple):
    """A rank-1 lattice of ``n`` points on the unit square, in units of 1/n:
    point i is (i, i g mod n); ``b1``, ``b2`` a reduced basis (integer vectors,
    |b1| <= |b2|, |det| = n) whose parallelogram is a fundamental cell."""

    n: int
    g: int
    b1: tuple[int, int]
    b2: tuple[int, int]


def _dot(u: tuple[int, int], v: tuple[int, int]) -> int:
    return u[0] * v[0] + u[1] * v[1]


def reduced_basis(n: int, g: int) -> tuple[tuple[int, int], tuple[int, int]]:
    """Lagrange-Gauss reduction of the basis (1, g), (0, n) of the integer lattice
    {(i, i g) + n Z^2}: b1 a shortest non-zero vector, b2 a shortest one independent
    of it. Exact in integers."""
    u, v = (1, g % n), (0, n)
    if _dot(u, u) > _dot(v, v):
        u, v = v, u
    while True:
        # v - m u with m the integer nearest to (u . v) / (u . u), in integers
        num, den = _dot(u, v), _dot(u, u)
        m = (2 * num + den) // (2 * den)
        v = (v[0] - m * u[0], v[1] - m * u[1])
        if _dot(v, v) >= _dot(u, u):
            return u, v
        u, v = v, u


@cache
def lattice(n: int) -> Lattice:
    """The max-min-distance rank-1 lattice of ``n`` >= 1 points (ties: the smallest g)."""
    if n < 1:
        raise ValueError(f"a lattice needs at least one point (got {n})")
    if n == 1:
        return Lattice(1, 0, (1, 0), (0, 1))
    best = None
    for g in range(1, n):
        if math.gcd(g, n) != 1:
            continue  # not a full lattice of n distinct x and y coordinates
        b1, b2 = reduced_basis(n, g)
        key = _dot(b1, b1)
        if best is None or key > best[0]:
            best = (key, g, b1, b2)
    _, g, b1, b2 = best
    return Lattice(n, g, b1, b2)


#: R2's step in 0.32 fixed point (lib_sampling.wgsl PS_R2_A1, PS_R2_A2): frame k of an
#: accumulation moves the pixel's cell point by R2 point k
R2_STEP = (3242174889, 2447445413)


def sequence(lat: Lattice, j, shift, start=0):
    """Points j of a pixel's lattice sequence as lib_sequence.wgsl ps_lattice computes
    them, in float64: ``j`` (any shape) the index (frame k = j // n, point (j mod n +
    start) mod n), ``shift`` the pixel's two 0.32 fixed-point words. (..., 2) in
    [0, 1)."""
    import numpy as np

    j = np.asarray(j, dtype=np.uint64)
    n = np.uint64(lat.n)
    k = j // n
    i = (j - k * n + np.uint64(start)) % n
    sx, sy = (np.asarray(w, dtype=np.uint64) for w in shift)
    mask = np.uint64(0xFFFFFFFF)
    ax = (((sx + k * np.uint64(R2_STEP[0])) & mask) >> np.uint64(8)) / 2.0**24
    ay = (((sy + k * np.uint64(R2_STEP[1])) & mask) >> np.uint64(8)) / 2.0**24
    return _placed(lat, i, ax, ay)


def points(lat: Lattice, shift: tuple[float, float] = (0.0, 0.0)):
    """The lattice's points shifted by a b1 + b b2 (``shift`` = (a, b) in [0, 1)),
    wrapped into [0, 1)^2, in float64."""
    import numpy as np

    return _placed(lat, np.arange(lat.n, dtype=np.uint64), *shift)


def _placed(lat: Lattice, i, a, b):
    """Lattice points ``i`` moved by a b1 + b b2, wrapped into [0, 1)^2 (float64)."""
    import numpy as np

    x = i + a * lat.b1[0] + b * lat.b2[0]
    y = (i * np.uint64(lat.g)) % np.uint64(lat.n) + a * lat.b1[1] + b * lat.b2[1]
    p = np.stack(np.broadcast_arrays(x, y), axis=-1) / float(lat.n)
    return p - np.floor(p)

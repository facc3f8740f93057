"""Analytic ambient-occlusion oracles and the triangle soups that realise them.

Every oracle returns the *occlusion* O = 1 - A for cosine-weighted accessibility
A(x) (docs/method.md, "The quantity being estimated") at radius R. The formulas
are the ones listed in docs/robustness.md, section "Analytic oracles"; each
docstring repeats the short derivation so it can be checked without the doc.

Builders return ``(T, 3, 3)`` float64 arrays of triangles (vertex-major),
wound counter-clockwise when seen from the side the surface faces, so the
right-hand normal ``(b - a) x (c - a)`` points into the open half-space. They
split every face into a grid of quads (two triangles each) so that shared
edges exist where a renderer could leak.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ceiling_occlusion",
    "ceiling_triangles",
    "floor_wall_occlusion",
    "floor_wall_triangles",
    "inward_box_triangles",
    "plane_triangles",
    "quad_grid_triangles",
    "v_groove_face",
    "v_groove_occlusion",
    "v_groove_occlusion_finite",
    "v_groove_triangles",
]

_FALLOFFS = ("none", "linear", "quadratic")


# --------------------------------------------------------------------------- oracles


def ceiling_occlusion(h, R, falloff: str = "none"):
    """Occlusion of a floor point under a parallel infinite ceiling at height ``h``.

    docs/robustness.md, "Analytic oracles": with c = h/R, O = 1 - c^2 for
    h < R, else 0 (uniform direction weighting would wrongly give 1 - c).

    Derivation: a cosine-weighted direction has mu = cos(theta) with density
    2 mu on [0, 1]; it hits the ceiling at t = h/mu, i.e. within R iff mu >= c,
    so O = integral_c^1 2 mu dmu = 1 - c^2.

    ``falloff`` extends the same integral to the weighted estimators of
    :func:`wgpu_psrao.reference.reference_ao` (weight w(t) of a hit at t):
    "linear" (w = 1 - t/R) gives (1 - c)^2 and "quadratic" (w = 1 - (t/R)^2)
    gives 1 - c^2 + 2 c^2 ln(c). These two are this module's own derivation,
    not from robustness.md.
    """
    if falloff not in _FALLOFFS:
        raise ValueError(f"falloff must be one of {_FALLOFFS}, got {falloff!r}")
    c = np.asarray(h, dtype=np.float64) / np.asarray(R, dtype=np.float64)
    inside = c < 1.0
    cc = np.where(inside, c, 1.0)  # keep log() finite outside the support
    if falloff == "none":
        o = 1.0 - cc**2
    elif falloff == "linear":
        o = (1.0 - cc) ** 2
    else:
        # c^2 ln c -> 0 as c -> 0; guard log(0).
        clog = np.where(cc > 0.0, cc**2 * np.log(np.where(cc > 0.0, cc, 1.0)), 0.0)
        o = 1.0 - cc**2 + 2.0 * clog
    return _scalar_or_array(np.where(inside, o, 0.0))


def floor_wall_occlusion(d, R):
    """Occlusion of a floor point at distance ``d`` from a perpendicular infinite wall.

    docs/robustness.md, "Analytic oracles": with c = d/R,
    O = (acos(c) - c * sqrt(1 - c^2)) / pi for d < R, else 0; it tends to 1/2
    as R grows.

    Derivation (Malley's method): a cosine-weighted direction projects to a
    uniform point (x, z) of the unit disk; it moves towards the wall with speed
    |x| and hits it at t = d/|x|, within R iff x < -c. The area of that disk
    segment over pi is the formula.
    """
    c = np.asarray(d, dtype=np.float64) / np.asarray(R, dtype=np.float64)
    inside = c < 1.0
    cc = np.clip(c, 0.0, 1.0)
    o = (np.arccos(cc) - cc * np.sqrt(1.0 - cc**2)) / np.pi
    return _scalar_or_array(np.where(inside, o, 0.0))


def v_groove_occlusion(alpha):
    """Occlusion of any point on a face of an infinite V-groove of opening angle ``alpha``.

    docs/robustness.md, "Analytic oracles": O = (1 + cos(alpha)) / 2 with R
    infinite, independent of the distance to the crease. ``alpha`` is in
    radians, 0 < alpha <= pi (pi is a flat floor: O = 0).

    Derivation: a direction from a face point (with the face's normal n)
    hits the other half-plane iff it moves towards it (w . n' < 0); the
    cosine-weighted measure of {w . n > 0, w . n' < 0} is half the lune,
    (1 - n . n') / 2 = (1 + cos alpha) / 2 since n . n' = -cos(alpha).
    The other face's extension beyond the crease lies below this face's plane,
    so a point lifted off the face by a small offset sees the same set.
    """
    a = np.asarray(alpha, dtype=np.float64)
    return _scalar_or_array(0.5 * (1.0 + np.cos(a)))


def _scalar_or_array(x: np.ndarray):
    return float(x) if x.ndim == 0 else x


# --------------------------------------------------------------------------- builders


def quad_grid_triangles(origin, edge_u, edge_v, divisions: int = 4) -> np.ndarray:
    """Split the parallelogram ``origin + s*edge_u + t*edge_v`` (s, t in [0, 1]) into triangles.

    ``divisions`` x ``divisions`` quads, two triangles each, wound so the normal
    is ``edge_u x edge_v``. Returns ``(2 * divisions**2, 3, 3)`` float64.
    """
    if divisions < 1:
        raise ValueError("divisions must be >= 1")
    o = np.asarray(origin, dtype=np.float64)
    eu = np.asarray(edge_u, dtype=np.float64)
    ev = np.asarray(edge_v, dtype=np.float64)
    s = np.linspace(0.0, 1.0, divisions + 1)
    # Grid vertices (divisions+1, divisions+1, 3), indexed [i along u, j along v].
    grid = o + s[:, None, None] * eu + s[None, :, None] * ev
    p00 = grid[:-1, :-1].reshape(-1, 3)
    p10 = grid[1:, :-1].reshape(-1, 3)
    p01 = grid[:-1, 1:].reshape(-1, 3)
    p11 = grid[1:, 1:].reshape(-1, 3)
    # (p00, p10, p11) and (p00, p11, p01) both have normal eu x ev.
    t1 = np.stack([p00, p10, p11], axis=1)
    t2 = np.stack([p00, p11, p01], axis=1)
    return np.concatenate([t1, t2], axis=0)


def plane_triangles(size, center=(0.0, 0.0, 0.0), divisions: int = 4) -> np.ndarray:
    """Square ``size`` x ``size`` in the plane y = center[1], facing +y, centred at ``center``."""
    c = np.asarray(center, dtype=np.float64)
    h = 0.5 * float(size)
    # edge_u along +z, edge_v along +x: z x x = +y.
    return quad_grid_triangles(
        c + np.array([-h, 0.0, -h]), (0.0, 0.0, 2 * h), (2 * h, 0.0, 0.0), divisions
    )


def ceiling_triangles(h, size, divisions: int = 4) -> np.ndarray:
    """Floor at y = 0 (facing +y) and a parallel ceiling at y = ``h`` (facing -y).

    Both are ``size`` x ``size`` squares centred on the y axis. The oracle
    :func:`ceiling_occlusion` is exact (not just asymptotic) for floor points
    within ``size/2 - R`` of the axis: every ray hit within R lands on the
    ceiling within horizontal distance R.
    """
    s = 0.5 * float(size)
    floor = plane_triangles(size, (0.0, 0.0, 0.0), divisions)
    # edge_u along +x, edge_v along +z: x x z = -y (faces down).
    ceiling = quad_grid_triangles(
        (-s, float(h), -s), (2 * s, 0.0, 0.0), (0.0, 0.0, 2 * s), divisions
    )
    return np.concatenate([floor, ceiling], axis=0)


def floor_wall_triangles(size, divisions: int = 4) -> np.ndarray:
    """Floor y = 0 for x in [0, size] (facing +y) and a wall x = 0 for y in [0, size] (facing +x).

    Both span z in [-size/2, size/2]. :func:`floor_wall_occlusion` is exact for
    floor points (x = d, |z| small) when ``size >= d + R`` and ``size/2 >= R``.
    """
    s = float(size)
    # Floor: edge_u +z, edge_v +x -> +y.
    floor = quad_grid_triangles((0.0, 0.0, -0.5 * s), (0.0, 0.0, s), (s, 0.0, 0.0), divisions)
    # Wall: edge_u +y, edge_v +z -> y x z = +x.
    wall = quad_grid_triangles((0.0, 0.0, -0.5 * s), (0.0, s, 0.0), (0.0, 0.0, s), divisions)
    return np.concatenate([floor, wall], axis=0)


def inward_box_triangles(half, divisions: int = 3) -> np.ndarray:
    """A closed cube of half-size ``half`` around the origin, wound so every normal faces
    the inside: a point inside is fully occluded (O = 1) for any radius."""
    tris = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            normal = np.zeros(3)
            normal[axis] = -sign  # faces the inside
            u = np.zeros(3)
            u[(axis + 1) % 3] = 2 * half
            v = np.zeros(3)
            v[(axis + 2) % 3] = 2 * half
            if np.dot(np.cross(u, v), normal) < 0:
                u, v = v, u
            origin = np.zeros(3)
            origin[axis] = sign * half
            origin -= 0.5 * (u + v)
            tris.append(quad_grid_triangles(origin, u, v, divisions))
    return np.concatenate(tris)


def v_groove_face(alpha, side: int = +1) -> tuple[np.ndarray, np.ndarray]:
    """Unit up-slope direction and inward normal of one face of :func:`v_groove_triangles`.

    ``side`` = +1 is the face at x >= 0, -1 the face at x <= 0. A point at
    slant distance s from the crease and depth z along it is
    ``s * direction + (0, 0, z)``; its normal (into the groove) is ``normal``.
    """
    if side not in (1, -1):
        raise ValueError("side must be +1 or -1")
    half = 0.5 * float(alpha)
    direction = np.array([side * np.sin(half), np.cos(half), 0.0])
    normal = np.array([-side * np.cos(half), np.sin(half), 0.0])
    return direction, normal


def v_groove_triangles(alpha, length, depth, divisions: int = 4) -> np.ndarray:
    """Two planes meeting at a crease along the z axis, opening upward with angle ``alpha``.

    The crease is the z axis (y = 0), the groove is symmetric about the y axis,
    each face rises to height y = ``depth`` (slant length depth / cos(alpha/2),
    so alpha must stay below pi) and spans z in [-length/2, length/2].

    :func:`v_groove_occlusion` assumes infinite faces and R: a face point at
    slant distance s from the crease misses occluders beyond the far face's
    edges, a bias of order s / depth and s / length, so keep both large
    compared with s (and R larger than both).
    """
    a = float(alpha)
    if not 0.0 < a < np.pi:
        raise ValueError("alpha must be in (0, pi) radians")
    slant = float(depth) / np.cos(0.5 * a)
    zlo = np.array([0.0, 0.0, -0.5 * float(length)])
    zedge = np.array([0.0, 0.0, float(length)])
    faces = []
    for side in (+1, -1):
        direction, normal = v_groove_face(a, side)
        eu, ev = slant * direction, zedge
        if np.dot(np.cross(eu, ev), normal) < 0.0:
            eu, ev = ev, eu  # wind so the right-hand normal points into the groove
        faces.append(quad_grid_triangles(zlo, eu, ev, divisions))
    return np.concatenate(faces, axis=0)


def v_groove_occlusion_finite(alpha, s, z, radius, length, depth, grid: int = 1024) -> np.ndarray:
    """Occlusion at points of the x <= 0 face of :func:`v_groove_triangles` for a finite
    radius and finite faces, by deterministic quadrature (float64).

    The faces are planes, so the only occluder of a point on one face is the other
    face: a direction occludes when it meets the far face within ``radius`` and
    inside its extent. Directions are the midpoints of a ``grid`` x ``grid`` grid
    mapped to cosine-weighted directions by the concentric map (measure preserving),
    so the occlusion is the fraction of occluded cells; the error is about 2 / grid.
    As radius, length and depth grow this tends to :func:`v_groove_occlusion`.
    """
    a = float(alpha)
    slant = float(depth) / np.cos(0.5 * a)
    dir_a, n_a = v_groove_face(a, -1)
    dir_b, n_b = v_groove_face(a, +1)
    # cosine-weighted directions around n_a
    u = (np.arange(grid) + 0.5) / grid
    ux, uy = np.meshgrid(2 * u - 1, 2 * u - 1, indexing="ij")
    ux, uy = ux.ravel(), uy.ravel()
    big = np.abs(ux) > np.abs(uy)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(big, ux, uy)
        phi = np.where(big, np.pi / 4 * uy / ux, np.pi / 2 - np.pi / 4 * ux / uy)
    lx, ly = r * np.cos(phi), r * np.sin(phi)
    lz = np.sqrt(np.maximum(0.0, 1.0 - lx * lx - ly * ly))
    t_axis = np.array([0.0, 0.0, 1.0])
    b_axis = np.cross(n_a, t_axis)
    w = lx[:, None] * t_axis + ly[:, None] * b_axis + lz[:, None] * n_a
    wn = w @ n_b
    s_arr, z_arr = np.broadcast_arrays(
        np.asarray(s, dtype=np.float64), np.asarray(z, dtype=np.float64)
    )
    out = np.empty(s_arr.shape)
    for idx in np.ndindex(s_arr.shape):
        p = s_arr[idx] * dir_a + np.array([0.0, 0.0, z_arr[idx]])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -(p @ n_b) / wn
        ok = (wn < 0) & (t > 0) & (t <= radius)
        q = p + w * np.where(ok, t, 0.0)[:, None]
        sb = q @ dir_b
        ok &= (sb >= 0) & (sb <= slant) & (np.abs(q[:, 2]) <= 0.5 * float(length))
        out[idx] = ok.mean()
    return out

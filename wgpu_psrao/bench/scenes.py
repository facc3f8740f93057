"""The bench's scenes: the bundled TOML scenes by name, and the procedural ones
(the triangle sweep's height field, the density sweep's hemisphere bowl)."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np

BUNNY = Path("/usr/share/glmark2/models/bunny.obj")
#: what the bench and the benchmark scripts say where the bunny's mesh is missing
BUNNY_SKIPPED = (
    f"scene bunny skipped: {BUNNY} not installed (Debian package glmark2-data; "
    "./dev.sh psrao bench installs it where apt is usable)"
)

#: the density sweep's bowl: unit radius, AO radius larger than its diameter, so every
#: occluder of every point is inside the ray length and on screen
BOWL_AO_RADIUS = 2.5


def scene_path(name: str) -> Path:
    return Path(str(resources.files("wgpu_psrao.scenes").joinpath(f"{name}.toml")))


def terrain_scene(triangles: int):
    """A bumpy height field with about ``triangles`` triangles (the triangle sweep)."""
    from ..camera import Camera
    from ..scene import Mesh, Scene

    n = max(2, round(math.sqrt(triangles / 2)))
    g = np.linspace(-2.0, 2.0, n + 1)
    xx, zz = np.meshgrid(g, g, indexing="xy")
    yy = 0.25 * np.sin(3.0 * xx) * np.cos(2.5 * zz) + 0.1 * np.sin(7.0 * xx + 5.0 * zz)
    pos = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1)
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    b, c, d = a + 1, a + n + 1, a + n + 2
    idx = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)
    cam = Camera((0.0, 2.2, 3.6), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0).validate()
    return Scene(cam, [Mesh("terrain", pos, idx)], source=f"<terrain {2 * n * n}>")


def bowl_rings(triangles: int) -> int:
    """Rings of the bowl closest to ``triangles`` (4n segments, n rings: 4n(2n - 1) triangles)."""
    return max(2, round(math.sqrt(triangles / 8)))


def bowl_scene(triangles: int):
    """The lower half of the unit sphere, open at the top, seen from above its rim.

    n rings from the bottom pole to the rim (y = 0) and 4n segments (cells about
    square at the rim): a fan of 4n triangles at the pole and 2 per cell above,
    4n(2n - 1) in all, wound so the geometric normal faces the centre. The eye is
    above the rim's plane and within the rim's circle in x and z, so the segment
    from it to any bowl point crosses y = 0 inside the rim: the whole bowl is
    visible (no point hides another) and the frame holds all of it, so every
    occluder of every point is on screen, the case where psrao should be exact.
    """
    from ..camera import Camera
    from ..scene import Mesh, Scene

    n = bowl_rings(triangles)
    seg = 4 * n
    theta = np.linspace(0.0, math.pi / 2, n + 1)[1:]  # polar angle of rings 1..n
    phi = np.arange(seg) * (2 * math.pi / seg)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack(
        [st * np.cos(phi)[None, :], np.broadcast_to(-ct, (n, seg)), st * np.sin(phi)[None, :]],
        axis=-1,
    ).reshape(-1, 3)
    pos = np.concatenate([[[0.0, -1.0, 0.0]], ring])

    def vid(r, j):  # vertex of ring r (1..n), segment j
        return 1 + (r - 1) * seg + (j % seg)

    j = np.arange(seg)
    fan = np.stack([np.zeros(seg, np.int64), vid(1, j), vid(1, j + 1)], 1)
    cells = []
    for r in range(1, n):
        a, b, c, d = vid(r, j), vid(r, j + 1), vid(r + 1, j), vid(r + 1, j + 1)
        cells += [np.stack([a, c, b], 1), np.stack([b, c, d], 1)]
    idx = np.concatenate([fan, *cells]).astype(np.int64)
    tri = pos[idx]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    outward = np.einsum("ij,ij->i", normal, tri.mean(axis=1)) > 0  # the centre is the origin
    idx[outward] = idx[outward][:, [0, 2, 1]]
    cam = Camera((0.0, 2.2, 0.9), (0.0, -0.3, 0.0), (0.0, 1.0, 0.0), 50.0).validate()
    return Scene(
        cam,
        [Mesh("bowl", pos, idx.astype(np.uint32))],
        settings={"radius": BOWL_AO_RADIUS},
        source=f"<bowl {n}x{seg}>",
    )

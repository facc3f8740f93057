"""Analytic end-to-end scenes for the robustness suite: geometry, camera, pixel selection, oracle.

Every occluder is one large triangle, so a march step that lands anywhere on it
tests the triangle the ray really hits; the floors are quad grids. A pixel is
used only when the whole region of the occluder within R of its point projects
inside the screen (2 px margin) in front of the camera: screen-space AO cannot
see anything else (docs/method.md), and the oracle assumes it sees all of it.
"""

from __future__ import annotations

import math

import numerics_ref as ref
import numpy as np

from wgpu_psrao import oracles
from wgpu_psrao.camera import Camera
from wgpu_psrao.packing import quantization_step
from wgpu_psrao.renderer import Renderer
from wgpu_psrao.scene import Scene
from wgpu_psrao.settings import Settings

W, H = 160, 120


def project(cam: Camera, q: np.ndarray, w=W, h=H):
    r, u, f = cam.basis()
    rel = q - np.asarray(cam.eye)
    z = rel @ f
    tv = math.tan(math.radians(cam.fov_y) / 2)
    th = tv * w / h
    with np.errstate(divide="ignore", invalid="ignore"):
        px = ((rel @ r) / (z * th) * 0.5 + 0.5) * w
        py = (0.5 - (rel @ u) / (z * tv) * 0.5) * h
    return px, py, z


def on_screen(cam, q, margin=2.0):
    px, py, z = project(cam, q)
    ok = (z > 1e-3) & (px >= margin) & (px <= W - margin) & (py >= margin) & (py <= H - margin)
    return ok.all(axis=-1)


def wind(tri, normal):
    tri = np.asarray(tri, float)
    if np.cross(tri[1] - tri[0], tri[2] - tri[0]) @ normal < 0:
        tri = tri[[0, 2, 1]]
    return tri


def circle(center, e1, e2, radius, k=48):
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return center[..., None, :] + radius[..., None, None] * (
        np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2
    )


class Case:
    """One analytic scene: ``select(pos, nrm) -> mask`` and ``oracle(pos, lift_lo, lift_hi)``."""

    def __init__(self, name, tris, cam, radius, normal_axis):
        self.name, self.tris, self.cam, self.radius = name, tris, cam, radius
        self.normal_axis = normal_axis  # axis along which quantization moves the planes, or None

    def offsets(self, r: Renderer, settings: Settings, pos):
        """(lift of the ray origin along its normal, bound e on quantization's plane shift)."""
        delta = r.self_offset(settings) + 4e-7 * np.abs(pos - np.asarray(self.cam.eye)).max(-1)
        if settings.storage != "packed":
            return delta, 0.0
        _lo, ext = r.packing_frame()
        step = quantization_step(ext, settings.bits)
        # a stored plane moves by at most half a step (along its axis for axis-aligned
        # planes); the shading plane and the occluder both move
        e = step[self.normal_axis] if self.normal_axis is not None else np.linalg.norm(step)
        return delta, e


def ceiling_case(h=1.0, R=2.0):
    floor = oracles.plane_triangles(120.0, (0.0, 0.0, -40.0), divisions=4)
    ceil = wind([(-60, h, 20), (60, h, 20), (0, h, -100)], np.array([0, -1.0, 0]))
    cam = Camera(eye=(0, h / 2, 0), target=(0, h / 2, -1), up=(0, 1, 0), fov_y=90)
    c = Case("ceiling", np.concatenate([floor, ceil[None]]), cam, R, 1)

    def select(pos, nrm):
        m = nrm[..., 1] > 0.99
        rho = np.sqrt(R**2 - h**2) * np.ones(pos.shape[:-1])
        ring = circle(pos + np.array([0, h, 0]), np.eye(3)[0], np.eye(3)[2], rho)
        # Near the horizon the whole occluder region shrinks below a texel (at z = -60
        # the ceiling within R spans 0.1 px): nothing there can be marched, the
        # thesis' own limitation (far geometry packs into few texels). Use pixels
        # whose occluder region spans at least 6 texels each way.
        px, py, _ = project(cam, ring)
        resolved = (np.ptp(px, axis=-1) >= 6) & (np.ptp(py, axis=-1) >= 6)
        return (
            m & on_screen(cam, ring) & resolved & (np.abs(pos[..., 0]) < 50) & (pos[..., 2] > -80)
        )

    c.select = select
    c.oracle = lambda pos, lift, e: (
        oracles.ceiling_occlusion(h - lift + e, R) * np.ones(pos.shape[:-1]),
        oracles.ceiling_occlusion(h - lift - e, R) * np.ones(pos.shape[:-1]),
    )
    return c


def floor_wall_case(R=1.0, fine=False):
    """The floor beside a wall; ``fine`` adds, coplanar, a dense tessellation of both near
    the crease (cells 0.06 x 0.03, about a texel at 160x120): the dense-mesh case."""
    floor = oracles.quad_grid_triangles((0, 0, -20), (0, 0, 40), (40, 0, 0), 4)
    wall = wind([(0, 0, -60), (0, 0, 60), (0, 60, 0)], np.array([1.0, 0, 0]))
    parts = [floor, wall[None]]
    if fine:
        parts.append(oracles.quad_grid_triangles((0, 0, -3), (0, 0, 6), (3, 0, 0), 100))
        parts.append(oracles.quad_grid_triangles((0, 0, -3), (0, 3, 0), (0, 0, 6), 100))
    cam = Camera(eye=(2.2, 1.6, 2.2), target=(0.2, 0.0, 0.0), up=(0, 1, 0), fov_y=80)
    c = Case("floor-wall", np.concatenate(parts), cam, R, 0)

    def select(pos, nrm):
        d = pos[..., 0]
        m = (nrm[..., 1] > 0.99) & (d > 0.05 * R) & (d < 0.95 * R)
        rho = np.sqrt(np.clip(R**2 - d**2, 0, None))
        foot = pos * np.array([0, 1, 1])
        ring = circle(foot, np.eye(3)[1], np.eye(3)[2], rho)
        ring[..., 1] = np.maximum(ring[..., 1], 0)  # only the wall above the floor
        return m & on_screen(cam, ring)

    c.select = select
    # the lift is along the floor normal and does not change d; the wall moves by e
    c.oracle = lambda pos, lift, e: (
        oracles.floor_wall_occlusion(pos[..., 0] + e, R),
        oracles.floor_wall_occlusion(np.maximum(pos[..., 0] - e, 0), R),
    )
    return c


def groove_case(alpha_deg, R=1.0):
    a = math.radians(alpha_deg)
    big = 40.0
    tris = []
    for side in (1, -1):
        u, n = oracles.v_groove_face(a, side)
        tris.append(wind([(0, 0, -big), (0, 0, big), 2 * big * u], n))
    grid = oracles.quad_grid_triangles
    u1, n1 = oracles.v_groove_face(a, 1)
    # face 1 also as a quad grid (its own triangles are not occluders of itself)
    face1 = grid((0, 0, -big / 2), (0, 0, big), big * u1, 4)
    face1 = np.array([wind(t, n1) for t in face1])
    cam = Camera(eye=(0, 3.0, 0.0), target=(0, 0, 0), up=(0, 0, -1), fov_y=90)
    c = Case(f"groove{alpha_deg}", np.concatenate([face1, np.array(tris[1:])]), cam, R, None)
    u2, n2 = oracles.v_groove_face(a, -1)

    def select(pos, nrm):
        m = (nrm @ n1 > 0.999) & (pos @ u1 > 0.0)
        dist = pos @ n2
        rho = np.sqrt(np.clip(R**2 - dist**2, 0, None))
        foot = pos - dist[..., None] * n2
        ring = circle(foot, u2, np.eye(3)[2], rho)
        s2 = ring @ u2
        ring = ring + np.clip(-s2, 0, None)[..., None] * u2  # clip to the half-plane
        return m & on_screen(cam, ring) & (dist < R)

    def oracle(pos, lift, e):
        # O(s) falls monotonically with the slant s from the crease: between two
        # quadrature nodes it lies between their values (plus the quadrature error)
        s = pos @ u1
        grid_s = np.linspace(float(s.min()), float(s.max()) + 1e-9, 33)
        i = np.clip(np.searchsorted(grid_s, s) - 1, 0, len(grid_s) - 2)
        bounds = []
        for lf, pick in (
            (float(np.max(lift)) + e, np.minimum),
            (max(float(np.min(lift)) - e, 0.0), np.maximum),
        ):
            vals = [ref.groove_occlusion(si, a, R, lf, n=600) for si in grid_s]
            o = np.array([v[0] for v in vals])
            q = max(v[1] for v in vals)
            b = pick(o[i], o[i + 1])
            bounds.append(b - q if pick is np.minimum else b + q)
        return bounds[0], bounds[1]

    c.select = select
    c.oracle = oracle
    return c


def render_case(
    case: Case,
    storage: str,
    samples=64,
    steps=256,
    bits=(11, 11, 10),
    seed=0,
    r=None,
    march="linear",
    directions="auto",
    estimator="rays",
):
    s = Settings(
        march=march,
        directions=directions,
        estimator=estimator,
        width=W,
        height=H,
        storage=storage,
        bits=bits,
        samples=samples,
        steps=steps,
        radius=case.radius,
        blur=False,
        seed=seed,
    )
    scene = Scene.from_triangles(case.tris, case.cam)
    if r is None:
        r = Renderer(scene, s)
    else:
        r.set_scene(scene)
    r.render(settings=s, camera=case.cam, outputs=("ao", "surface"))
    mask, pos, nrm = r.surface()
    return r, s, r.ao().astype(np.float64), mask, pos.astype(np.float64), nrm.astype(np.float64)


def evaluate(case: Case, storage: str, n_tests: int, **kw):
    """(measured occlusion, expected range, tolerance, pixels) of the selected pixels."""
    r, s, ao, mask, pos, nrm = render_case(case, storage, **kw)
    sel = mask & case.select(pos, nrm)
    p = pos[sel]
    lift, e = case.offsets(r, s, p)
    o_lo, o_hi = case.oracle(p, lift, e)
    measured = 1.0 - ao[sel].mean()
    mid = 0.5 * (o_lo + o_hi)
    sigma = math.sqrt(np.sum(np.clip(mid * (1 - mid), 1e-12, None)) / s.samples) / sel.sum()
    z = ref.z_bound(n_tests)
    return measured, (float(o_lo.mean()), float(o_hi.mean())), z * sigma, int(sel.sum())

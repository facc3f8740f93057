"""Benchmark: where the occluders are that psrao's layers do not hold, per bench scene.

    python benchmarks/hidden_hits.py [--size 192x144] [--scenes default,thin,open,bunny]
                                     [--rays 128] [--samples 64 --steps 32]

For every covered pixel, cosine-weighted rays are traced with Embree out to the
scene's radius, and each ray's first hit is classified by where it lies against
the frame's two layers (the surface pass's front plane and the back layer's
plane of the texel it projects to, in float64, with the march's own tests):

  visible      not behind the front plane of its texel: the front layer holds it
  inside       behind the front plane, in front of the back plane: the interval
  behind back  behind the back layer (a third surface along the pixel's ray)
  no back      behind the front plane of a texel without a back layer
  off grid     outside the render grid (the image and its guard band)

A ray that hits nothing is open. A march exact on what the layers hold would be
too open by the share of "behind back" + "no back" + "off grid" (two layers) or
by "inside" more (one layer): printed beside psrao's measured bias (float
storage, no blur, linear march) against the same rays' accessibility. Where
docs/march.md's decomposition of the remaining bias comes from. Not a test:
nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from common import exits_on_error, parse_size, scene_names

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.reference import self_intersection_offset

CLASSES = ("visible", "inside", "behind back", "no back", "off grid")
# relative distance from a plane that still counts as on it (float32 planes, packed
# into a G-buffer: a few ulp; 2^-14 leaves a wide margin)
TOLERANCE = 2.0**-14


def cosine_rays(n: np.ndarray, rays: int, rng) -> np.ndarray:
    """(P, rays, 3) cosine-weighted unit directions around the unit normals ``n``."""
    u1, u2 = rng.random((len(n), rays)), rng.random((len(n), rays))
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    a = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return (
        (r * np.cos(phi))[..., None] * t1[:, None]
        + (r * np.sin(phi))[..., None] * t2[:, None]
        + np.sqrt(1.0 - u1)[..., None] * n[:, None]
    )


def classify(r: Renderer, settings, rays: int, seed: int = 0) -> dict:
    """Per class, the mean share of each covered pixel's rays whose first hit is of it;
    the pixels' mask and accessibility of the same rays."""
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    r.render(settings=settings, outputs=("ao", "surface"))
    eye = np.asarray(r.camera.eye, dtype=np.float64)
    # the layers on the render grid, camera-relative (the guard band included)
    pos = r.read_texture("position").astype(np.float64)
    nrm = r.read_texture("normal").astype(np.float64)
    bpos = r.read_texture("back_position").astype(np.float64)
    bnrm = r.read_texture("back_normal").astype(np.float64)
    g = r.guard_band(settings)
    H, W = pos.shape[:2]
    vp = r.frame_params(settings)["view_proj"].T.astype(np.float64)

    # the image's pixels (their G-buffer texels sit g in from the grid's corner)
    img = pos[g : H - g, g : W - g]
    mask = img[..., 3] > 0.5
    p = img[mask][:, :3]
    n = nrm[g : H - g, g : W - g][mask][:, :3]
    meshes = r.scene.meshes
    tris = np.concatenate(
        [np.asarray(m.positions, float)[np.asarray(m.indices).reshape(-1, 3)] for m in meshes]
    )
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, (tris - eye).astype(np.float32))
    rng = np.random.default_rng(seed)
    d = cosine_rays(n, rays, rng).reshape(-1, 3)
    mag = max(np.abs(tris - eye).max(), 1.0)
    o = np.repeat(p + n * self_intersection_offset(mag)[()], rays, axis=0)
    out = scene.run(
        o.astype(np.float32),
        d.astype(np.float32),
        dists=np.full(len(d), settings.radius, np.float32),
        output=1,
    )
    hit = out["geomID"] != -1
    x = o[hit] + d[hit] * out["tfar"][hit].astype(np.float64)[:, None]
    clip = np.c_[x, np.ones(len(x))] @ vp.T
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = (clip[:, 0] / clip[:, 3] * 0.5 + 0.5) * W
        sy = (0.5 - 0.5 * clip[:, 1] / clip[:, 3]) * H
    on = (clip[:, 3] > 0) & (sx >= 0) & (sx < W) & (sy >= 0) & (sy < H)
    cls = np.full(len(x), CLASSES.index("off grid"))
    ix, iy = sx[on].astype(int), sy[on].astype(int)
    xo = x[on]
    fp, fn = pos[iy, ix], nrm[iy, ix]
    bp, bn = bpos[iy, ix], bnrm[iy, ix]
    # lib_layers.wgsl's tests (the normals face the eye, so "behind" is the far side),
    # with a margin: a hit on the front or the back face itself lies on its plane up to
    # float32 rounding, and belongs to that layer
    eps = TOLERANCE * np.linalg.norm(xo, axis=1)
    behind_front = (fp[:, 3] > 0.5) & (np.einsum("ij,ij->i", fn[:, :3], xo - fp[:, :3]) < -eps)
    has_back = bp[:, 3] != 0
    in_front_of_back = np.einsum("ij,ij->i", bn[:, :3], xo - bp[:, :3]) > -eps
    c = np.where(
        ~behind_front,
        CLASSES.index("visible"),
        np.where(
            ~has_back,
            CLASSES.index("no back"),
            np.where(in_front_of_back, CLASSES.index("inside"), CLASSES.index("behind back")),
        ),
    )
    cls[on] = c
    per_ray = np.full(len(d), -1)
    per_ray[hit] = cls
    per_ray = per_ray.reshape(-1, rays)
    shares = {name: float((per_ray == k).mean()) for k, name in enumerate(CLASSES)}
    return {"shares": shares, "mask": mask, "accessibility": (per_ray == -1).mean(axis=1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="192x144")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--rays", type=int, default=128)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--steps", type=int, default=32)
    args = ap.parse_args()
    w, h = parse_size(args.size, "--size")
    scenes = scene_names(args.scenes)
    print(
        f"{w}x{h}, {args.rays} rays per pixel; psrao float, linear, {args.samples} x "
        f"{args.steps}, no blur; shares of all rays by their first hit"
    )
    print(
        "| scene | " + " | ".join(CLASSES) + " | two layers: expected bias | measured "
        "| one layer: expected | measured |"
    )
    print("|---|" + "---:|" * (len(CLASSES) + 4))
    for name in scenes:
        scene = load_scene(scene_path(name))
        base = scene.render_settings().replace(
            width=w,
            height=h,
            method="psrao",
            storage="float",
            layers=2,
            blur=False,
            samples=args.samples,
            steps=args.steps,
        )
        r = Renderer(scene, base)
        c = classify(r, base, args.rays)
        sh = c["shares"]
        measured = {}
        for layers in (2, 1):
            r.render(settings=base.replace(layers=layers), outputs=("ao",))
            measured[layers] = float((r.ao()[c["mask"]] - c["accessibility"]).mean())
        hidden = sh["behind back"] + sh["no back"] + sh["off grid"]
        cells = [f"{sh[k]:.4f}" for k in CLASSES]
        cells += [
            f"{hidden:.4f}",
            f"{measured[2]:+.4f}",
            f"{hidden + sh['inside']:.4f}",
            f"{measured[1]:+.4f}",
        ]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    sys.exit(exits_on_error("hidden_hits.py", main))

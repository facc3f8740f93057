"""Prototype: how much of a slice's screen line a depth pyramid could skip.

    python benchmarks/slice_skip.py [--scenes default,thin,open,bunny] [--size 160x120]
                                    [--pixels 300] [--slices 4] [--levels 5]

The slice estimator (--estimator slices) taps a slice's screen line at --steps
points a side and misses the triangles between its taps (docs/march.md, "The
slice estimator"). The hierarchical march closes the same gap for rays by
walking every texel through a (near, far) depth pyramid that skips cells the ray
passes in front of. This measures, in numpy on a render's own surface, what such
a walk would do along a slice line: per texel the view-depth range of its plane
over its pixel footprint (what hiz_base_pass.wgsl bounds), the pyramid over
2^l blocks, and for random covered pixels and slices a stackless Hi-Z walk along
each side of the line out to the radius's screen length. A cell is skipped when
the part of the slice plane above the line's span in it, between its near and
far depths (a quad), lies below the hemisphere, outside the disk of radius R, or
subtends no sector's test direction (32 sectors, one jittered test point each).
Front patches only, and no sector counted occluded: what one layer could skip at
most is more than this only through sectors already occluded (a second layer's
solid makes the quads larger, so fewer skips).

Per side: the texels on the line (a walk that visits every texel), the texels the
walk must test exactly, its iterations (every cell test, descents included) and
its skips by reason. Not a test: nothing is asserted; bad input exits 2 with one
line.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from common import exits_on_error, parse_size, positive_int, scene_names

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path

SECTORS = 32


class View:
    """A render's surface in view space and its pixel grid's eye rays."""

    def __init__(self, renderer, width: int, height: int):
        mask, position, normal = renderer.surface()
        cam = renderer.camera
        near, far = renderer.clip_planes()
        v = cam.view_matrix()
        proj = cam.projection(width / height, near, far)
        self.mask = mask
        self.w, self.h = width, height
        self.fx, self.fy = proj[0, 0], proj[1, 1]
        self.p = position[..., :3].astype(np.float64) @ v[:3, :3].T + v[:3, 3]
        self.n = normal[..., :3].astype(np.float64) @ v[:3, :3].T

    def eye_dir(self, sx: float, sy: float) -> np.ndarray:
        """The view-space direction (z = -1) through screen point (sx, sy), pixels."""
        return np.array(
            [((sx / self.w) * 2 - 1) / self.fx, (1 - (sy / self.h) * 2) / self.fy, -1.0]
        )


def pyramid(view: View, levels: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per level, the (near, far) view depth of the texels' planes over their
    footprints (empty: near = inf); level l holds 2^l x 2^l blocks."""
    near = np.full((view.h, view.w), np.inf)
    far = np.full((view.h, view.w), -np.inf)
    for y, x in zip(*np.nonzero(view.mask), strict=True):
        n, p = view.n[y, x], view.p[y, x]
        ts = [-p[2]]
        for cx, cy in ((x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)):
            den = n @ view.eye_dir(cx, cy)
            t = (n @ p) / den if abs(den) > 1e-9 else math.inf
            ts.append(t if t > 0 else math.inf)  # a grazing corner: unbounded
        near[y, x], far[y, x] = min(ts), max(ts)
    out = [(near, far)]
    for _ in range(levels):
        a, b = out[-1]
        h2, w2 = (a.shape[0] + 1) // 2, (a.shape[1] + 1) // 2
        big_a = np.full((h2 * 2, w2 * 2), np.inf)
        big_b = np.full((h2 * 2, w2 * 2), -np.inf)
        big_a[: a.shape[0], : a.shape[1]] = a
        big_b[: b.shape[0], : b.shape[1]] = b
        out.append(
            (
                big_a.reshape(h2, 2, w2, 2).min(axis=(1, 3)),
                big_b.reshape(h2, 2, w2, 2).max(axis=(1, 3)),
            )
        )
    return out


def cell_exit(s0: np.ndarray, om: np.ndarray, s: float, lvl: int) -> tuple[int, int, float]:
    """The level-lvl cell holding the line's point at s, and where the line leaves it."""
    size = 1 << lvl
    q = s0 + om * s
    cx, cy = math.floor(q[0] / size), math.floor(q[1] / size)
    outs = []
    for k, c in ((0, cx), (1, cy)):
        if om[k] > 1e-12:
            outs.append(((c + 1) * size - s0[k]) / om[k])
        elif om[k] < -1e-12:
            outs.append((c * size - s0[k]) / om[k])
    return cx, cy, min(outs)


class Side:
    """One side of a slice at origin o: the slice plane's frame (t towards this side's
    screen direction om, nh the projected normal) and its sectors' test points."""

    def __init__(self, view: View, o, n, s0, om, radius: float, u: float):
        self.view, self.o, self.s0, self.om, self.r = view, o, s0, om, radius
        d0, d1 = view.eye_dir(*s0), view.eye_dir(*(s0 + om))
        m = np.cross(d0, d1)
        m /= np.linalg.norm(m)
        npj = n - m * (n @ m)
        self.ok = np.linalg.norm(npj) > 1e-6
        self.nh = npj / max(np.linalg.norm(npj), 1e-30)
        t = np.cross(self.nh, m)
        self.t = t if (d1 * -o[2] - o) @ t >= 0 else -t
        self.tests = (np.arange(SECTORS) + u) / SECTORS

    def skip(self, sa: float, sb: float, near: float, far: float) -> str | None:
        """Why the cell over the line's span [sa, sb] with depths [near, far] can be
        skipped ('empty', 'below', 'outside', 'between'), or None."""
        if not np.isfinite(near):
            return "empty"
        far = min(far, 1e6)
        pts = []
        for s in (sa, sb):
            d = self.view.eye_dir(*(self.s0 + self.om * s))
            for z in (near, far):
                q = d * z - self.o
                pts.append(np.array([q @ self.t, q @ self.nh]))
        if max(p[1] for p in pts) <= 0:
            return "below"
        quad = [pts[0], pts[2], pts[3], pts[1]]
        dmin = math.inf
        for k in range(4):
            a, e = quad[k], quad[(k + 1) % 4] - quad[k]
            ee = e @ e
            tt = 0.0 if ee == 0 else min(max(-(a @ e) / ee, 0.0), 1.0)
            dmin = min(dmin, float(np.linalg.norm(a + e * tt)))
        if dmin > self.r:
            return "outside"
        cs = [0.5 + math.atan2(p[0], max(p[1], 0.0)) / math.pi for p in pts]
        if not np.any((self.tests >= min(cs)) & (self.tests <= max(cs))):
            return "between"
        return None


def walk(side: Side, pyr, length: float) -> dict:
    """The stackless Hi-Z walk of one side from just past o's texel out to length."""
    view, levels = side.view, len(pyr) - 1
    out = {"texels": 0, "exact": 0, "iterations": 0}
    seen = {
        (math.floor(q[0]), math.floor(q[1]))
        for q in (side.s0 + side.om * s for s in np.arange(0.75, length, 0.25))
    }
    out["texels"] = sum(0 <= x < view.w and 0 <= y < view.h for x, y in seen)
    s, lvl = 0.75, 0
    while s < length and out["iterations"] < 4000:
        q = side.s0 + side.om * s
        if not (0 <= q[0] < view.w and 0 <= q[1] < view.h):
            break
        cx, cy, s_out = cell_exit(side.s0, side.om, s, lvl)
        s_out = min(s_out, length)
        out["iterations"] += 1
        why = side.skip(s, s_out, pyr[lvl][0][cy, cx], pyr[lvl][1][cy, cx])
        if why is not None:
            out[why] = out.get(why, 0) + 1
            s, lvl = s_out + 1e-4, min(lvl + 1, levels)
        elif lvl == 0:
            out["exact"] += 1
            s, lvl = s_out + 1e-4, 1
        else:
            lvl -= 1
    return out


def measure(name: str, size, pixels: int, slices: int, levels: int) -> dict:
    scene = load_scene(scene_path(name))
    base = scene.render_settings()
    s = base.replace(width=size[0], height=size[1])
    renderer = Renderer(scene, s)
    renderer.render(settings=s, outputs=("surface",))
    view = View(renderer, *size)
    pyr = pyramid(view, levels)
    rng = np.random.default_rng(1)
    ys, xs = np.nonzero(view.mask)
    total: dict = {"sides": 0}
    for i in rng.choice(len(ys), size=min(pixels, len(ys)), replace=False):
        y, x = ys[i], xs[i]
        o, n = view.p[y, x], view.n[y, x]
        s0 = np.array([x + 0.5, y + 0.5])
        length = s.radius * view.fx * view.w / 2 / -o[2]  # R's screen length at o
        for sl in range(slices):
            phi = (sl + rng.random()) * math.pi / slices
            u = rng.random()
            for sgn in (1.0, -1.0):
                om = sgn * np.array([math.cos(phi), math.sin(phi)])
                side = Side(view, o, n, s0, om, s.radius, u)
                if not side.ok:
                    continue
                for k, v in walk(side, pyr, length).items():
                    total[k] = total.get(k, 0) + v
                total["sides"] += 1
    return total


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--size", default="160x120")
    ap.add_argument("--pixels", default="300")
    ap.add_argument("--slices", default="4")
    ap.add_argument("--levels", default="5")
    args = ap.parse_args()

    def body():
        size = parse_size(args.size, "--size")
        pixels = positive_int(args.pixels, "--pixels")
        slices = positive_int(args.slices, "--slices")
        levels = positive_int(args.levels, "--levels")
        names = scene_names(args.scenes)
        print(
            f"{size[0]}x{size[1]}, {pixels} pixels x {slices} slices, {levels} levels, "
            f"{SECTORS} sectors, front patches only; per side:"
        )
        print()
        print(
            "| scene | texels on the line | exact tests | iterations "
            "| skips: empty, below, outside, between |"
        )
        print("|---|---:|---:|---:|---|")
        for name in names:
            t = measure(name, size, pixels, slices, levels)
            n = max(t["sides"], 1)
            skips = ", ".join(
                f"{t.get(k, 0) / n:.1f}" for k in ("empty", "below", "outside", "between")
            )
            print(
                f"| {name} | {t['texels'] / n:.1f} | {t['exact'] / n:.1f} "
                f"({t['exact'] / max(t['texels'], 1):.0%}) | {t['iterations'] / n:.1f} | {skips} |"
            )

    return exits_on_error("slice_skip.py", body)


if __name__ == "__main__":
    sys.exit(main())

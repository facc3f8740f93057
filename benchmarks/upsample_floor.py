"""Benchmark: the error an upsample of the AO's half grid starts from, per scene.

    python benchmarks/upsample_floor.py [--scenes default,thin,open,bunny] [--size 192x144]
                                        [--rays 2048]

With ``--ao-resolution half`` texel q is marched from image pixel 2q and the other
three pixels of its 2 x 2 block take their AO from the four texels around them
(wgpu_psrao/upsample.py). Here the AO given to the upsample is the Embree reference
itself at those pixels, so what is left is the upsample's own error: the AO's detail
finer than two pixels, which no AO pass on the half grid, however exact, gets back.
Each rule of the neighbours' weights is measured against a second reference with
independent directions (so the first one's noise is not rewarded), over all covered
pixels and over the three quarters the half grid does not march (MAE, bias), beside
the two references' own difference there:

- ``shipped``: the frame's rule, the blur's depth and normal weights;
- ``depth only``: without the normal term (a crease's other face counts);
- ``tangent plane``: each neighbour by its distance from the pixel's tangent plane
  and the pixel's from its own (relative to sigma x depth), no normal term;
- ``sharpened``: the shipped weights to the 64th power (where the neighbours'
  surfaces agree about equally, the bilinear blend; where not, the best alone).

Not a test: nothing is asserted; bad input exits 2 with one line.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from common import exits_on_error, parse_size, positive_int, scene_names, scenes_with_reference

from wgpu_psrao.reference_cli import reference_for_renderer
from wgpu_psrao.upsample import surface_weights, upsample_ao


def tangent_plane(sigma: float):
    def weights(p, n, pq, nq):
        d = pq[..., :3] - p[..., :3]
        off = np.maximum(np.abs(np.sum(d * n[..., :3], -1)), np.abs(np.sum(d * nq[..., :3], -1)))
        r = off / (sigma * n[..., 3])
        return np.exp(-r * r)

    return weights


def sharpened(sigma: float, power: float):
    def weights(p, n, pq, nq):
        return surface_weights(n, nq, sigma, power) ** 64

    return weights


def rules(sigma: float, power: float) -> dict:
    return {
        "shipped": None,
        "depth only": lambda p, n, pq, nq: surface_weights(n, nq, sigma, 0.0),
        "tangent plane": tangent_plane(sigma),
        "sharpened": sharpened(sigma, power),
    }


def floors(names: list[str], size: tuple[int, int], rays: int) -> None:
    w, h = size
    print(f"upsample of the reference's half grid, {w}x{h}, {rays} rays, against a second one")
    print("| scene | rule | MAE | bias | MAE off the half grid | bias there | references there |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name, base, r, ref, mask in scenes_with_reference(names, w, h, rays):
        s = base.replace(width=w, height=h, method="gtao", storage="triangle-id", seed=0)
        # the same frame scenes_with_reference traced; independent directions
        r.render(settings=s, outputs=("ao", "surface"))
        other, _ = reference_for_renderer(r, s, rays=rays, seed=7)
        position = r.image_view(r.read_texture("position"))
        normal = r.image_view(r.read_texture("normal"))
        m = mask.astype(bool)
        y, x = np.mgrid[0:h, 0:w]
        off = m & (((x | y) & 1) == 1)
        first, truth = ref.ao.astype(np.float64), other.ao.astype(np.float64)
        noise = float(np.abs(first - truth)[off].mean())
        for rule, fn in rules(s.blur_depth_sigma, s.blur_normal_power).items():
            up = upsample_ao(
                first[::2, ::2].astype(np.float32),
                position,
                normal,
                s.blur_depth_sigma,
                s.blur_normal_power,
                weights=fn,
            )
            e = up.astype(np.float64) - truth
            cells = [abs(e[m]).mean(), e[m].mean(), abs(e[off]).mean(), e[off].mean()]
            row = f"{cells[0]:.4f} | {cells[1]:+.4f} | {cells[2]:.4f} | {cells[3]:+.4f}"
            print(f"| {name} | {rule} | {row} | {noise:.4f} |", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--size", default="192x144")
    ap.add_argument("--rays", default="2048")
    args = ap.parse_args()

    def body():
        size = parse_size(args.size, "--size")
        floors(scene_names(args.scenes), size, positive_int(args.rays, "--rays"))

    return exits_on_error("upsample_floor.py", body)


if __name__ == "__main__":
    sys.exit(main())

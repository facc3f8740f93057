"""Benchmark: psrao's directions marched alone against the same march in slices.

    python benchmarks/slices.py [--width 192 --height 144] [--scenes default,thin,open,bunny]
                                [--directions 1,2,4,8,16] [--slices 1,2,4,8] [--rays 2,4]
                                [--layers 2] [--frames 5] [--reference-rays 1024]

psrao (linear march, packed32, 16 steps, the scene's blur) with N cosine-weighted
directions (--slice-rays 0, the thesis) and with S slices of M rays per half-slice
(--slice-rays M: 2 M rays per slice, one march per half), each against the Embree
reference at the same points (the bench's `measure`): the AO pass's time and the
frame's (sum of passes, median of the frames), the MAE after and before the blur,
and the bias. Where docs/march.md's "Slices" figures come from. Not a test:
nothing is asserted.
"""

from __future__ import annotations

import argparse

from common import scene_names, scenes_with_reference

from wgpu_psrao.bench.grid import Config
from wgpu_psrao.bench.runner import measure, settings_of


def ints(raw: str) -> list[int]:
    return [int(x) for x in raw.split(",") if x]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=192)
    ap.add_argument("--height", type=int, default=144)
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--directions", default="1,2,4,8,16")
    ap.add_argument("--slices", default="1,2,4,8")
    ap.add_argument("--rays", default="2,4")
    ap.add_argument("--layers", type=int, default=2)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--reference-rays", type=int, default=1024)
    args = ap.parse_args()
    w, h = args.width, args.height
    runs = [(n, 0) for n in ints(args.directions)]
    runs += [(s, m) for m in ints(args.rays) for s in ints(args.slices)]
    print(
        f"{w}x{h}, psrao linear packed32 x 16 steps, {args.layers} layer(s); "
        f"Embree reference with {args.reference_rays} rays per pixel"
    )
    print("| scene | sampling | rays | AO ms | frame ms | MAE | MAE unblurred | bias |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    cfg_of = {}
    for name, base, renderer, ref, mask in scenes_with_reference(
        scene_names(args.scenes), w, h, args.reference_rays
    ):
        for n, m in runs:
            cfg = cfg_of.setdefault(
                n, Config("psrao", "packed", (11, 11, 10), n, 16, "linear", args.layers)
            )
            s = settings_of(base, cfg, w, h).replace(slice_rays=m)
            row = measure(renderer, s, cfg, ref, mask, args.frames)
            label = f"{n} directions" if m == 0 else f"{n} slices x 2 x {m}"
            rays = n if m == 0 else 2 * n * m
            print(
                f"| {name} | {label} | {rays} | {row['ao_ms']:.1f} | {row['sum_pass_ms']:.1f} "
                f"| {row['mae']:.4f} | {row['mae_unblurred']:.4f} | {row['bias']:+.4f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

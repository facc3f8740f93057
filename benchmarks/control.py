"""Benchmark: psrao's directions alone against the same directions with the depth
buffer's horizon as a control variate (--control-taps K), and GTAO beside them.

    python benchmarks/control.py [--width 192 --height 144] [--scenes default,thin,open,bunny]
                                 [--directions 1,2,4,8,16] [--taps 0,4,8] [--march linear]
                                 [--layers 2] [--blur-radius 0] [--gtao 4x16,8x16]
                                 [--frames 5] [--reference-rays 1024]

psrao (packed32, 16 steps or the hierarchical march's cap 64) with N directions and K
horizon taps per direction (K = 0: the thesis' estimator), each against the Embree
reference at the same points (the bench's `measure`): the AO pass's time and the
frame's (sum of passes, median of the frames), the MAE after and before the blur,
and the bias. Where docs/march.md's "The horizon as a control variate" figures come
from. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse

from common import scene_names, scenes_with_reference

from wgpu_psrao.bench.grid import HIERARCHICAL_CAP, Config
from wgpu_psrao.bench.runner import measure, settings_of


def ints(raw: str) -> list[int]:
    return [int(x) for x in raw.split(",") if x]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=192)
    ap.add_argument("--height", type=int, default=144)
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--directions", default="1,2,4,8,16")
    ap.add_argument("--taps", default="0,4,8")
    ap.add_argument("--march", default="linear", choices=("linear", "hierarchical"))
    ap.add_argument("--layers", type=int, default=2)
    ap.add_argument("--blur-radius", type=int, default=0, help="0: the scene's")
    ap.add_argument("--gtao", default="4x16,8x16", help="GTAO slices x steps beside them")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--reference-rays", type=int, default=1024)
    args = ap.parse_args()
    w, h = args.width, args.height
    steps = 16 if args.march == "linear" else HIERARCHICAL_CAP
    print(
        f"{w}x{h}, psrao {args.march} packed32 x {steps}, {args.layers} layer(s), blur "
        f"{args.blur_radius or 'the scene'}; Embree reference, {args.reference_rays} rays"
    )
    print("| scene | method | AO ms | frame ms | MAE | MAE unblurred | bias |")
    print("|---|---|---:|---:|---:|---:|---:|")

    def row(name, label, cfg, s, renderer, ref, mask):
        if args.blur_radius:
            s = s.replace(blur_radius=args.blur_radius)
        r = measure(renderer, s, cfg, ref, mask, args.frames)
        print(
            f"| {name} | {label} | {r['ao_ms']:.1f} | {r['sum_pass_ms']:.1f} | {r['mae']:.4f} "
            f"| {r['mae_unblurred']:.4f} | {r['bias']:+.4f} |",
            flush=True,
        )

    for name, base, renderer, ref, mask in scenes_with_reference(
        scene_names(args.scenes), w, h, args.reference_rays
    ):
        for n in ints(args.directions):
            cfg = Config("psrao", "packed", (11, 11, 10), n, steps, args.march, args.layers)
            for k in ints(args.taps):
                s = settings_of(base, cfg, w, h).replace(control_taps=k)
                label = f"psrao {n}x{steps}" + (f" cv{k}" if k else "")
                row(name, label, cfg, s, renderer, ref, mask)
        for spec in (x for x in args.gtao.split(",") if x):
            n, st = (int(x) for x in spec.split("x"))
            cfg = Config("gtao", "triangle-id", (11, 11, 10), n, st)
            row(name, f"gtao {spec}", cfg, settings_of(base, cfg, w, h), renderer, ref, mask)


if __name__ == "__main__":
    main()

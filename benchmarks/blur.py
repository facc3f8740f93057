"""Benchmark: the blur's radius against the error it leaves, per method, on the bench scenes.

    python benchmarks/blur.py [--width 192 --height 144] [--radii 2,4,8,12]
                              [--scenes default,thin,open,bunny] [--rays 1024]

Each scene is rendered as the bench renders it (its own settings), psrao with two
layers (linear march, packed32) at 1, 4 and 16 directions x 16 steps and GTAO 4 x 16,
at each blur half-width, and compared with the Embree reference at the same points
(the bench's `measure`); prints the blurred MAE and bias. psrao's remaining error is
mostly noise (benchmarks/hidden_hits.py: the geometry its two layers leave out is a
bias of at most 0.005), GTAO's mostly bias: a wider blur trades noise for blurred
contact shadows, and the two kinds of method sit at different points of that trade.
Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys

from common import exits_on_error, parse_list, scene_names, scenes_with_reference

from wgpu_psrao.bench.grid import Config
from wgpu_psrao.bench.runner import measure, settings_of


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=192)
    ap.add_argument("--height", type=int, default=144)
    ap.add_argument("--radii", default="2,4,8,12")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--rays", type=int, default=1024)
    args = ap.parse_args()
    w, h = args.width, args.height
    radii = parse_list(args.radii, "--radii")
    scenes = scene_names(args.scenes)
    configs = [Config("psrao", "packed", (11, 11, 10), n, 16, "linear", 2) for n in (1, 4, 16)]
    configs.append(Config("gtao", "triangle-id", (11, 11, 10), 4, 16))
    print(f"{w}x{h}, Embree reference with {args.rays} rays per pixel; MAE (bias) per blur radius")
    print("| scene | method | directions | " + " | ".join(f"radius {k}" for k in radii) + " |")
    print("|---|---|---|" + "---|" * len(radii))
    for name, base, renderer, ref, mask in scenes_with_reference(scenes, w, h, args.rays):
        for cfg in configs:
            cells = []
            for k in radii:
                s = settings_of(base.replace(blur_radius=k), cfg, w, h)
                m = measure(renderer, s, cfg, ref, mask, frames=1)
                cells.append(f"{m['mae']:.4f} ({m['bias']:+.4f})")
            row = f"| {name} | {cfg.label} | {cfg.samples} | " + " | ".join(cells) + " |"
            print(row, flush=True)


if __name__ == "__main__":
    sys.exit(exits_on_error("blur.py", main))

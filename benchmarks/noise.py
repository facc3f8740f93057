"""Benchmark: white against interleaved per-pixel noise, blurred and not, on the bench scenes.

    python benchmarks/noise.py [--width 192 --height 144] [--samples 1,4,16]
                               [--scenes default,thin,open,bunny] [--rays 1024]

Each scene is rendered as the bench renders it (its own settings, the blur on),
psrao with two layers (linear march, packed32) and GTAO 4 x 16, with each noise
mode, and compared with the Embree reference at the same points (the bench's
`measure`); prints the blurred and the unblurred MAE. Where docs/bench.md's
white -> interleaved figures come from. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys

from common import exits_on_error, parse_list, scene_names, scenes_with_reference

from wgpu_psrao.bench.grid import Config
from wgpu_psrao.bench.runner import measure, settings_of
from wgpu_psrao.settings import NOISES


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=192)
    ap.add_argument("--height", type=int, default=144)
    ap.add_argument("--samples", default="1,4,16")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--rays", type=int, default=1024)
    args = ap.parse_args()
    w, h = args.width, args.height
    samples = parse_list(args.samples, "--samples")
    scenes = scene_names(args.scenes)
    configs = [Config("psrao", "packed", (11, 11, 10), n, 16, "linear", 2) for n in samples]
    configs.append(Config("gtao", "triangle-id", (11, 11, 10), 4, 16))
    print(f"{w}x{h}, Embree reference with {args.rays} rays per pixel")
    print("| scene | method | directions | noise | MAE (blurred) | MAE (unblurred) |")
    print("|---|---|---|---|---|---|")
    for name, base, renderer, ref, mask in scenes_with_reference(scenes, w, h, args.rays):
        for cfg in configs:
            for noise in NOISES:
                s = settings_of(base.replace(noise=noise), cfg, w, h)
                m = measure(renderer, s, cfg, ref, mask, frames=1)
                print(
                    f"| {name} | {cfg.label} | {cfg.samples} | {noise} | {m['mae']:.4f} "
                    f"| {m['mae_unblurred']:.4f} |",
                    flush=True,
                )


if __name__ == "__main__":
    sys.exit(exits_on_error("noise.py", main))

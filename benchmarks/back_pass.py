"""Benchmark: the raster against the compute back pass, per scene, in turn.

    python benchmarks/back_pass.py [--size 192x144] [--scenes default,thin,open,bunny]
                                   [--rounds 4] [--frames 5] [--storage packed]

psrao with two layers (linear march, 4 x 16) on each bench scene: the passes'
times with `--back-pass raster` and `--back-pass compute`, measured in turn
(each round renders both), medians of the rounds' medians of frames with
[min .. max] over the rounds; the compute pass writes the back planes itself, so
compare its `back` with the raster's `back` + `back_surface`. Where docs/march.md's
figures for the compute back pass come from. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import statistics

from common import scene_names

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.bench.runner import timed_frames

PASSES = ("triangle", "back", "back_surface", "ao")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="192x144")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--storage", default="packed")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    scenes = scene_names(args.scenes)
    print(f"{w}x{h}, {args.storage}, 4 x 16, two layers; ms: median [min .. max] of {args.rounds}")
    print("| scene | triangles | back pass | " + " | ".join(PASSES) + " | sum of passes |")
    print("|---|---:|---|" + "---:|" * (len(PASSES) + 1))
    for name in scenes:
        scene = load_scene(scene_path(name))
        base = scene.render_settings().replace(
            width=w, height=h, method="psrao", storage=args.storage, layers=2, samples=4, steps=16
        )
        r = Renderer(scene, base)
        times: dict[tuple[str, str], list[float]] = {}
        for _ in range(args.rounds):
            for bp in ("raster", "compute"):
                t = timed_frames(r, base.replace(back_pass=bp), args.frames)
                for p in PASSES:
                    times.setdefault((bp, p), []).append(t["passes"].get(p, 0.0))
                times.setdefault((bp, "sum"), []).append(t["sum_pass_ms"])
        for bp in ("raster", "compute"):
            cells = []
            for p in (*PASSES, "sum"):
                v = times[(bp, p)]
                cells.append(f"{statistics.median(v):.1f} [{min(v):.1f} .. {max(v):.1f}]")
            print(f"| {name} | {r.triangle_count} | {bp} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

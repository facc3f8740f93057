"""Benchmark: what each pass costs per submission and what per pixel, per scene.

    python benchmarks/pass_floor.py [CONFIG] [--scenes default,bunny] [--sizes 16x12,96x72,192x144]
                                    [--rounds 3] [--frames 5]

CONFIG as in benchmarks/in_turn.py (settings over the scene's own, e.g.
``layers=2,samples=2,steps=1``). Each round renders the configuration at every
size in turn (so drift hits the sizes alike); per pass the median over the
rounds of its medians of frames, and a line through the sizes' times against
their pixel counts: its value at no pixels (what a submission of the pass costs
whatever the image: on a CPU adapter the submit and wait, the dispatch and the
per-triangle raster work) and its slope (microseconds per thousand pixels).
Where the cheap end of the bench's fronts comes from: a frame of few
directions is mostly such floors. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import statistics
import sys

import numpy as np
from common import parse_size, scene_names
from in_turn import parse_config

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.bench.runner import timed_frames
from wgpu_psrao.errors import PsraoError, culprit
from wgpu_psrao.settings import Settings


def parse_sizes(text: str) -> list[tuple[int, int]]:
    out = [parse_size(part, "--sizes") for part in filter(None, text.split(","))]
    if len(out) < 2:
        raise culprit("--sizes", "needs two sizes or more (a line through them)")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="")
    ap.add_argument("--scenes", default="default,bunny")
    ap.add_argument("--sizes", default="16x12,96x72,192x144")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    args = ap.parse_args()
    try:
        changes = parse_config(args.config)
        Settings().replace("CONFIG", **changes)  # a bad name or value: one line, before any run
        sizes = parse_sizes(args.sizes)
    except PsraoError as e:
        print(f"pass_floor.py: error: {e}", file=sys.stderr)
        return e.exit_code
    print(
        f"{args.config or 'the scene settings'}; ms: median of {args.rounds} rounds' medians "
        f"of {args.frames} frames; floor = the line's value at no pixels, slope in us per "
        "1,000 pixels"
    )
    for name in scene_names(args.scenes):
        scene = load_scene(scene_path(name))
        base = scene.render_settings().replace(**changes)
        r = Renderer(scene, base.replace(width=sizes[0][0], height=sizes[0][1]))
        times: dict[tuple, list[float]] = {}
        for _ in range(args.rounds):
            for w, h in sizes:
                t = timed_frames(r, base.replace(width=w, height=h), args.frames)
                for p, ms in t["passes"].items():
                    times.setdefault((p, (w, h)), []).append(ms)
        passes = list(dict.fromkeys(p for p, _ in times))
        head = " | ".join(f"{w}x{h}" for w, h in sizes)
        print(f"\n{name} ({scene.triangle_count} triangles)\n")
        print(f"| pass | {head} | floor | slope |")
        print("|---|" + "---:|" * (len(sizes) + 2))
        pixels = [float(w * h) for w, h in sizes]
        for p in passes:
            # a pass can run at some sizes only (the auto back pass follows the triangles
            # per pixel: pin back_pass in CONFIG to compare one); the line needs two
            med = [statistics.median(times[(p, s)]) if (p, s) in times else None for s in sizes]
            cells = " | ".join("-" if m is None else f"{m:.2f}" for m in med)
            have = [(n, m) for n, m in zip(pixels, med, strict=True) if m is not None]
            fit = "- | -"
            if len(have) >= 2:
                slope, floor = np.polyfit(*zip(*have, strict=True), 1)
                fit = f"{floor:.2f} | {slope * 1e6:.1f}"
            print(f"| {p} | {cells} | {fit} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark: the time each effect costs, i.e. what skipping its passes saves.

    python benchmarks/effects.py [--width 320 --height 240 --frames 7] [--march M] [--layers N]
                                [--out FILE]

Renders the default scene once per subset of effects, re-running every pass
each frame, and reports the median (and range) of frames 2..N of each pass and
of the whole frame, on the machine it runs on. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys

from common import exits_on_error

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.export import atomic_write_bytes
from wgpu_psrao.scene import EFFECTS


def measure(effects, settings, frames):
    scene = load_scene()
    scene.effects = effects
    r = Renderer(scene, settings)
    runs = []
    for _ in range(frames):
        r.invalidate()
        runs.append(r.render())
    runs = runs[1:]  # the first frame compiles shaders
    passes = runs[-1].passes
    med = {p: statistics.median(f.timings_ms[p] for f in runs) for p in passes}
    frame = [f.frame_ms for f in runs]
    mem = sum(runs[-1].gpu_memory_bytes.values())
    return passes, med, statistics.median(frame), (min(frame), max(frame)), mem, r.ctx.describe()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--march", default="linear", choices=("linear", "hierarchical"))
    ap.add_argument("--layers", type=int, default=1, choices=(1, 2))
    ap.add_argument("--out", default=None, help="write the markdown table here")
    a = ap.parse_args()
    settings = (
        load_scene()
        .render_settings()
        .replace(width=a.width, height=a.height, march=a.march, layers=a.layers)
    )
    rows, device = [], ""
    for n in range(len(EFFECTS), -1, -1):
        for effects in itertools.combinations(EFFECTS, n):
            passes, med, frame, rng, mem, device = measure(effects, settings, a.frames)
            rows.append((effects, passes, med, frame, rng, mem))
            print(
                f"{'+'.join(effects) or '(none)':<16} {frame:8.1f} ms  {', '.join(passes)}",
                flush=True,
            )
    full = rows[0][3]
    lines = [
        f"Default scene, {a.width}x{a.height}, "
        f"{settings.samples} samples x {settings.effective_steps} steps "
        f"({a.march} march, {a.layers} layer(s)), "
        f"median of {a.frames - 1} frames after a warm-up frame, on {device}.",
        f"Command: `python benchmarks/effects.py --width {a.width} --height {a.height} "
        f"--frames {a.frames} --march {a.march} --layers {a.layers}`",
        "",
        "| effects | passes that ran (median ms) | frame ms (median) | [min .. max] "
        "| saved vs all | GPU memory |",
        "|---|---|---:|---|---:|---:|",
    ]
    for effects, passes, med, frame, rng, mem in rows:
        detail = ", ".join(f"{p} {med[p]:.1f}" for p in passes)
        lines.append(
            f"| {' + '.join(effects) or '(none)'} | {detail} | {frame:.1f} | "
            f"[{rng[0]:.1f} .. {rng[1]:.1f}] | {full - frame:.1f} | {mem / 2**20:.1f} MiB |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        atomic_write_bytes(a.out, text.encode())


if __name__ == "__main__":
    sys.exit(exits_on_error("effects.py", main))

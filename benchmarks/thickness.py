"""Benchmark: vbao's error by its thickness, beside GTAO's, on the bench scenes.

    python benchmarks/thickness.py [--width 96 --height 72] [--samples 16 --steps 16]
                                   [--scenes thin,default,open,bunny]
                                   [--thickness 0.05,0.1,0.15,0.2,0.3] [--rays 256]

Each scene is rendered at its own radius (triangle-id storage, no blur) and
compared with the Embree reference at the same points; prints MAE and bias per
method and thickness, and the mean MAE over the scenes. Where the default
thickness (settings.py) comes from. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from common import exits_on_error, parse_list, scene_names

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.reference_cli import reference_for_renderer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=96)
    ap.add_argument("--height", type=int, default=72)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--steps", type=int, default=16)
    ap.add_argument("--scenes", default="thin,default,open,bunny")
    ap.add_argument("--thickness", default="0.05,0.1,0.15,0.2,0.3")
    ap.add_argument("--rays", type=int, default=256)
    args = ap.parse_args()
    thicknesses = parse_list(args.thickness, "--thickness", float)
    scenes = scene_names(args.scenes)
    mae: dict[str, list[float]] = {}
    print(f"{args.width}x{args.height}, {args.samples} x {args.steps}, {args.rays} rays")
    print("| scene | method | thickness | MAE | bias |\n|---|---|---|---|---|")
    for name in scenes:
        scene = load_scene(scene_path(name))
        base = scene.render_settings().replace(
            width=args.width,
            height=args.height,
            samples=args.samples,
            steps=args.steps,
            storage="triangle-id",
            blur=False,
        )
        r = Renderer(scene, base)
        r.render(settings=base, outputs=("ao", "surface"))
        ref, mask = reference_for_renderer(r, base, rays=args.rays, seed=1)
        runs = [("gtao", base.thickness)] + [("vbao", t) for t in thicknesses]
        for method, t in runs:
            r.render(settings=base.replace(method=method, thickness=t), outputs=("ao",))
            e = r.ao().astype(np.float64)[mask] - ref.ao[mask]
            label = "-" if method == "gtao" else f"{t:g}"
            mae.setdefault(f"{method} {label}", []).append(float(np.abs(e).mean()))
            print(f"| {name} | {method} | {label} | {np.abs(e).mean():.4f} | {e.mean():+.4f} |")
    print(f"\nmean MAE over {', '.join(scenes)}:")
    for key, values in mae.items():
        print(f"  {key}: {np.mean(values):.4f}")


if __name__ == "__main__":
    sys.exit(exits_on_error("thickness.py", main))

"""Benchmark: psrao's --adaptive against every direction, in turn, on the bench scenes.

    python benchmarks/adaptive.py [--scenes default,bunny,thin,open] [--march linear]
                                  [--directions 4,8] [--steps 16] [--storage float]
                                  [--rounds 3] [--frames 5] [--rays 1024]

192x144, two layers, the scene's own blur, float storage, 4 and 8 directions,
16 steps (or the hierarchical march's cap 64; --steps sets either): per
configuration the AO pass's median over the rounds (each round times both
variants, so drift hits them alike), its range, the sum of the passes, and the
MAE (bias) after the blur against the Embree reference at the same points.
docs/march.md, "Directions where they are needed". Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from common import (
    exits_on_error,
    measured_in_turn,
    parse_list,
    scene_names,
    scenes_with_reference,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="default,bunny,thin,open")
    ap.add_argument("--march", default="linear", choices=("linear", "hierarchical"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--rays", type=int, default=1024)
    ap.add_argument("--directions", default="4,8")
    ap.add_argument("--steps", type=int, default=0, help="0: 16, or the cap 64")
    ap.add_argument("--storage", default="float", choices=("packed", "float", "triangle-id"))
    args = ap.parse_args()
    steps = args.steps or (16 if args.march == "linear" else 64)
    directions = parse_list(args.directions, "--directions")
    print("| scene | directions | every direction: AO ms, sum ms, MAE (bias) | adaptive |")
    print("|---|---:|---|---|")
    for name, base, r, ref, mask in scenes_with_reference(
        scene_names(args.scenes), 192, 144, args.rays
    ):
        for n in directions:
            settings = [
                base.replace(
                    width=192,
                    height=144,
                    layers=2,
                    storage=args.storage,
                    samples=n,
                    steps=steps,
                    march=args.march,
                    adaptive=adaptive,
                )
                for adaptive in (False, True)
            ]
            cells = []
            for o in measured_in_turn(r, ref, mask, settings, args.rounds, args.frames):
                ao, e = o["ao"], o["err"]
                cells.append(
                    f"{statistics.median(ao):.1f} [{min(ao):.1f} .. {max(ao):.1f}], "
                    f"{statistics.median(o['sum']):.1f}, {e['mae']:.4f} ({e['bias']:+.4f})"
                )
            print(f"| {name} | {n} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    sys.exit(exits_on_error("adaptive.py", main))

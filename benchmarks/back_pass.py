"""Benchmark: the raster, the compute and the fused back pass, per scene, in turn.

    python benchmarks/back_pass.py [--size 192x144] [--scenes default,thin,open,bunny]
                                   [--rounds 4] [--frames 5] [--storage packed]

psrao with two layers (linear march, 4 x 16) on each bench scene: the passes'
times with `--back-pass raster`, `compute` and `fused`, measured in turn (each
round renders all three), medians of the rounds' medians of frames with
[min .. max] over the rounds; the compute pass writes the back planes itself,
so compare its `back` with the raster's `back` + `back_surface`; the fused one
has no back pass: its cost is in `triangle` (the fragment stage keeps the
candidates) and `surface` (which resolves them).
Where docs/march.md's figures for the back passes come from. Not a test:
nothing is asserted.
"""

from __future__ import annotations

import sys

from common import exits_on_error, in_turn_parser, parse_size, print_in_turn

PASSES = ("triangle", "surface", "back", "back_surface", "ao")


def main() -> None:
    ap = in_turn_parser(__doc__)
    ap.add_argument("--storage", default="packed")
    args = ap.parse_args()
    parse_size(args.size, "--size")  # a bad size: one line, before the table
    print(
        f"{args.size}, {args.storage}, 4 x 16, two layers; ms: median [min .. max] of {args.rounds}"
    )
    print("| scene | triangles | back pass | " + " | ".join(PASSES) + " | sum of passes |")
    print("|---|---:|---|" + "---:|" * (len(PASSES) + 1))
    changes = dict(method="psrao", storage=args.storage, layers=2, samples=4, steps=16)
    print_in_turn(args, changes, "back_pass", ("raster", "compute", "fused"), PASSES)


if __name__ == "__main__":
    sys.exit(exits_on_error("back_pass.py", main))

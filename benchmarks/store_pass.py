"""Benchmark: the triangle storage written by the fragment stage or by the surface pass.

    python benchmarks/store_pass.py [--size 192x144] [--scenes default,thin,open,bunny]
                                    [--rounds 4] [--frames 5] [--layers 2]
                                    [--back-pass raster] [--storages packed,float]

psrao (linear march, 4 x 16) on each bench scene: the passes' times with
`--store-pass fragment` (the thesis: every fragment the raster shades fetches its
triangle's vertices and writes them) and `--store-pass resolve` (the raster writes
the triangle id, the surface pass the storage, once per pixel), measured in turn
(each round renders both), medians of the rounds' medians of frames with
[min .. max] over the rounds. The textures are the same word for word
(tests/test_store_pass.py); compare `triangle` + `surface` (and `back` +
`back_surface` with a raster back pass). Where the figures in docs/frame.md and
the store_pass setting's default come from. Not a test: nothing is asserted.
"""

from __future__ import annotations

import sys

from common import exits_on_error, in_turn_parser, parse_size, print_in_turn

PASSES = ("triangle", "surface", "back", "back_surface", "ao")


def main() -> None:
    ap = in_turn_parser(__doc__)
    ap.add_argument("--layers", type=int, default=2)
    ap.add_argument("--back-pass", default="raster")
    ap.add_argument("--storages", default="packed,float")
    args = ap.parse_args()
    parse_size(args.size, "--size")  # a bad size: one line, before the table
    print(
        f"{args.size}, 4 x 16, {args.layers} layer(s), back pass {args.back_pass}; "
        f"ms: median [min .. max] of {args.rounds}"
    )
    print("| scene | triangles | storage | store pass | " + " | ".join(PASSES) + " | sum |")
    print("|---|---:|---|---|" + "---:|" * (len(PASSES) + 1))
    for storage in args.storages.split(","):
        changes = dict(
            method="psrao",
            storage=storage,
            layers=args.layers,
            back_pass=args.back_pass,
            samples=4,
            steps=16,
        )
        print_in_turn(args, changes, "store_pass", ("fragment", "resolve"), PASSES, storage)


if __name__ == "__main__":
    sys.exit(exits_on_error("store_pass.py", main))

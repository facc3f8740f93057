"""Benchmark: any settings against each other, in turn, on the bench scenes.

    python benchmarks/in_turn.py CONFIG [CONFIG ...] [--scenes default] [--size 192x144]
                                 [--rounds 3] [--frames 3] [--rays 1024] [--passes]

Each CONFIG is a comma-separated list of settings over the scene's own, e.g.
``method=psrao,layers=2,storage=packed,samples=2,steps=8`` or
``method=gtao,storage=triangle-id,samples=2,steps=8,blur_radius=2`` (names as in
Settings, values as a scene's ``[settings]`` table takes them: numbers, true/false,
words). Per scene and configuration: the AO pass and the sum of the passes (median
over the rounds, each round renders every configuration in turn, so drift hits
them alike; [min .. max] of the sum) and the MAE and bias against the Embree
reference at the same points, after the blur where the configuration blurs;
``--passes`` adds a line per configuration with every pass's median (where the
frames of two methods differ, which pass the difference is in). The
loop behind several figures of docs/march.md and the session notes. Not a test:
nothing is asserted; a bad setting exits 2 with one line naming it.
"""

from __future__ import annotations

import statistics
import sys

from common import (
    in_turn_parser,
    measured_in_turn,
    parse_size,
    scene_names,
    scenes_with_reference,
)

from wgpu_psrao.errors import PsraoError, culprit
from wgpu_psrao.settings import Settings


def parse_config(text: str) -> dict:
    """``a=1,b=x`` -> {"a": 1, "b": "x"}: ints, floats and true/false as such."""
    out: dict = {}
    for part in filter(None, text.split(",")):
        key, sep, raw = (x.strip() for x in part.partition("="))
        if not sep:
            raise culprit(f"CONFIG {text!r}", f"'{part}' is not NAME=VALUE")
        value: object = raw
        if raw in ("true", "false"):
            value = raw == "true"
        else:
            for kind in (int, float):
                try:
                    value = kind(raw)
                    break
                except ValueError:
                    pass
        out[key] = value
    return out


def main() -> int:
    ap = in_turn_parser(__doc__)
    ap.add_argument("configs", nargs="+", metavar="CONFIG")
    ap.add_argument("--rays", type=int, default=1024)
    ap.add_argument("--passes", action="store_true", help="every pass's median too")
    ap.set_defaults(scenes="default", rounds=3, frames=3)
    args = ap.parse_args()
    try:
        w, h = parse_size(args.size, "--size")
        configs = [parse_config(c) for c in args.configs]
        for c in configs:
            Settings().replace("CONFIG", **c)  # a bad name or value: one line, before any run
        runs = scenes_with_reference(scene_names(args.scenes), w, h, args.rays)
        print("| scene | configuration | AO ms | sum ms [min .. max] | MAE | bias |")
        print("|---|---|---:|---:|---:|---:|")
        pass_lines: list[str] = []
        for name, base, r, ref, mask in runs:
            settings = [base.replace("CONFIG", width=w, height=h, **c) for c in configs]
            out = measured_in_turn(r, ref, mask, settings, args.rounds, args.frames)
            for text, o in zip(args.configs, out, strict=True):
                sums, e = o["sum"], o["err"]
                print(
                    f"| {name} | {text} | {statistics.median(o['ao']):.1f} | "
                    f"{statistics.median(sums):.1f} [{min(sums):.1f} .. {max(sums):.1f}] | "
                    f"{e['mae']:.4f} | {e['bias']:+.4f} |",
                    flush=True,
                )
            if args.passes:
                for text, o in zip(args.configs, out, strict=True):
                    cells = ", ".join(
                        f"{p} {statistics.median(ms):.2f}" for p, ms in o["passes"].items()
                    )
                    pass_lines.append(f"- {name}, {text}: {cells}")
        if args.passes:  # after the table, which a line between its rows would end
            print("\nPasses, ms (medians over the rounds):\n" + "\n".join(pass_lines))
    except PsraoError as e:
        print(f"in_turn.py: error: {e}", file=sys.stderr)
        return e.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())

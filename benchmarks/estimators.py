"""Benchmark: psrao's two estimators (--estimator rays|slices) against the peers, in one run.

    python benchmarks/estimators.py --out DIR [--scenes default,thin,open,bunny]
                                    [--size 192x144] [--rounds 3]
    python benchmarks/estimators.py --from RUNS_CSV

A reduced bench grid (the bench's own runner, report and pooled first passes):
packed32, the linear march, psrao with one and two layers with either estimator,
its two-layer runs on both back grids and both AO grids, GTAO, vbao and vbao+back,
1 to 16 directions or slices, 4, 8 and 16 steps, the blur at half-widths 1 to 8
with the line and the mean; every scene. Then, at the same budgets (every time at
which any of them has a run), the checks of issue 11 for psrao's two layers with
the rays alone, the slices alone and both, and each family's best MAE within
budgets from 15 to 60 ms. ``--from`` reads a finished run's runs.csv (this
script's, or the full grid's) instead of measuring. The full grid (``psrao bench``)
runs the same estimators among everything else, which takes two hours on 2 cores;
this takes about twelve minutes there.

Not a test: nothing is asserted; bad input exits 2 with one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common import exits_on_error, parse_size, positive_int, scene_names

from wgpu_psrao.bench import checks, fronts, report
from wgpu_psrao.bench.grid import Grid
from wgpu_psrao.errors import culprit

RAYS = ("psrao+back/packed32", "psrao+back/packed32-half")
SLICES = ("psrao-s+back/packed32", "psrao-s+back/packed32-half")
#: issue 11's checks: (scene, peer, factor)
CHECKS = (
    ("default", "gtao", 0.5),
    ("open", "gtao", 1.0),
    ("open", "vbao", 1.0),
    ("open", "vbao+back", 1.0),
    ("bunny", "gtao", 1.0),
    ("bunny", "vbao", 1.0),
    ("bunny", "vbao+back", 1.0),
)
BUDGETS = (15, 20, 25, 30, 40, 50, 60)


def grid(scenes: list[str], size: tuple[int, int], rounds: int) -> Grid:
    return Grid(
        scenes=tuple(scenes),
        resolutions=(size,),
        methods=("psrao", "gtao", "vbao"),
        samples=(1, 2, 4, 8, 16),
        steps=(4, 8, 16),
        storages=("packed32",),
        triangle_counts=(),
        marches=("linear",),
        back_storages=("packed32",),
        peel_storages=(),
        adaptive_storages=(),
        half_storages=("packed32",),
        slice_storages=("packed32",),
        half_ao_methods=("psrao", "gtao", "vbao"),
        half_ao_samples=(1, 2, 4, 8, 16),
        blur_radii=(1, 2, 3, 6, 8),
        blur_fits=("mean",),
        blur_pairs=(),
        density_counts=(),
        cost_size=None,
        frames=1,
        rounds=rounds,
    )


def best(rows: list[dict], budget: float) -> float | None:
    r = fronts.best_within(rows, budget) if rows else None
    return r["mae"] if r else None


def read(path: Path) -> None:
    rows = report.read_csv(path)
    res = fronts.largest_resolution(rows)
    # pooled() moves sum_pass_ms, what the fronts read, to the pooled first passes
    rows = fronts.pooled([r for r in rows if (r["width"], r["height"]) == res])
    print(f"{path}, {res[0]}x{res[1]}, psrao two layers, packed32, the linear march:")
    for scene, peer, factor in CHECKS:
        sel = [r for r in rows if r["scene"] == scene]
        rays = [r for r in sel if r["method"] in RAYS]
        slices = [r for r in sel if r["method"] in SLICES]
        theirs = [r for r in sel if r["method"] == peer]
        if not (rays and slices and theirs):
            continue
        # the same budgets for the three: every time at which any of them has a run
        budgets = sorted({r["sum_pass_ms"] for r in rays + slices + theirs})
        n = sum(best(theirs, t) is not None for t in budgets)
        counts = [
            len(checks.front_check(x, theirs, factor, budgets)["above"])
            for x in (rays, slices, rays + slices)
        ]
        print(
            f"- {scene}: <= {factor:g} x {peer}: above at {counts[0]} (rays) / {counts[1]} "
            f"(slices) / {counts[2]} (both) of {n} budgets"
        )
    print()
    print("| scene | within ms | rays | slices | GTAO | vbao | vbao+back |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for scene in dict.fromkeys(r["scene"] for r in rows):
        sel = [r for r in rows if r["scene"] == scene]
        fams = [
            [r for r in sel if r["method"] in RAYS],
            [r for r in sel if r["method"] in SLICES],
            *([r for r in sel if r["method"] == m] for m in ("gtao", "vbao", "vbao+back")),
        ]
        for t in BUDGETS:
            cells = [best(f, t) for f in fams]
            text = " | ".join("-" if c is None else f"{c:.4f}" for c in cells)
            print(f"| {scene} | {t} | {text} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", metavar="DIR")
    ap.add_argument("--from", dest="source", metavar="RUNS_CSV")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--size", default="192x144")
    ap.add_argument("--rounds", default="3")
    args = ap.parse_args()

    def body():
        if args.source:
            path = Path(args.source)
            if not path.is_file():
                raise culprit("--from", f"no file {args.source}")
            return read(path)
        if not args.out:
            raise culprit("--out", "give the folder for the run (or --from RUNS_CSV)")
        from wgpu_psrao.bench.cli import run_bench

        size = parse_size(args.size, "--size")
        g = grid(scene_names(args.scenes), size, positive_int(args.rounds, "--rounds"))
        if run_bench(g, Path(args.out), name="estimators") != 0:
            raise culprit("--out", "the run did not finish")
        read(Path(args.out) / "runs.csv")

    return exits_on_error("estimators.py", body)


if __name__ == "__main__":
    sys.exit(main())

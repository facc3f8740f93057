"""Benchmark: psrao's two estimators (--estimator rays|slices) against the peers, in one run.

    python benchmarks/estimators.py --out DIR [--scenes default,thin,open,bunny]
                                    [--size 192x144] [--rounds 3] [--storages packed32]
    python benchmarks/estimators.py --from RUNS_CSV

A reduced bench grid (the bench's own runner, report and pooled first passes):
psrao's storages (``--storages``, the bench's keys: packed8/16/32, float,
triangle-id; default packed32), the linear march, psrao with one and two layers
with either estimator,
its two-layer runs on both back grids and both AO grids, GTAO, vbao and vbao+back,
1 to 16 directions or slices, 4, 8 and 16 steps, the blur at half-widths 1 to 8
with the line and the mean; every scene. Then, at the same budgets (every time at
which any of them has a run), the checks of issue 11 for psrao's two layers with
the rays alone, the slices alone and both, and each family's best MAE within
budgets from 15 to 60 ms; with more than one storage, the same checks for each
storage alone (which one buys which budgets). ``--from`` reads a finished run's runs.csv (this
script's, or the full grid's) instead of measuring. The full grid (``psrao bench``)
runs the same estimators among everything else, which takes two hours on 2 cores;
this takes about twelve minutes there.

Not a test: nothing is asserted; bad input exits 2 with one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common import exits_on_error, parse_list, parse_size, positive_int, scene_names

from wgpu_psrao.bench import checks, fronts, report
from wgpu_psrao.bench.grid import HALF_SUFFIX, PACKED_BITS, Grid
from wgpu_psrao.errors import culprit

#: psrao's two-layer labels, the linear march: ``psrao+back/packed32``,
#: ``psrao-s+back/triangle-id-half``
RAYS = fronts.LINEAR_BACK
SLICES = fronts.SLICES_BACK
STORAGES = (*(f"packed{b}" for b in PACKED_BITS), "float", "triangle-id")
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


def grid(
    scenes: list[str], size: tuple[int, int], rounds: int, storages: tuple[str, ...] = ("packed32",)
) -> Grid:
    return Grid(
        scenes=tuple(scenes),
        resolutions=(size,),
        methods=("psrao", "gtao", "vbao"),
        samples=(1, 2, 4, 8, 16),
        steps=(4, 8, 16),
        storages=storages,
        triangle_counts=(),
        marches=("linear",),
        back_storages=storages,
        peel_storages=(),
        adaptive_storages=(),
        half_storages=storages,
        slice_storages=storages,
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


def storage_of_label(label: str) -> str:
    """``psrao-s+back/triangle-id-half`` -> ``triangle-id``."""
    return label.partition("/")[2].removesuffix(HALF_SUFFIX)


def above_counts(fams, theirs, factor, budgets, storage: str | None = None) -> list[int]:
    """At how many of ``budgets`` each of the rays, the slices and both (their rows of
    ``storage`` alone, if given) are above ``factor`` x the peer."""
    keep = [[r for r in f if storage in (None, storage_of_label(r["method"]))] for f in fams]
    return [
        len(checks.front_check(x, theirs, factor, budgets)["above"])
        for x in (*keep, keep[0] + keep[1])
    ]


def two_layers(ours: list[dict], scene: str) -> tuple[list[dict], list[dict]]:
    """The rows of ``scene`` of psrao's two layers with the rays, and with the slices."""
    sel = [r for r in ours if r["scene"] == scene]
    return [r for r in sel if r["method"].startswith(RAYS)], [
        r for r in sel if r["method"].startswith(SLICES)
    ]


def read(path: Path) -> None:
    rows = report.read_csv(path)
    res = fronts.largest_resolution(rows)
    # pooled() moves sum_pass_ms, what the fronts read, to the pooled first passes
    rows = fronts.pooled([r for r in rows if (r["width"], r["height"]) == res])
    ours = [r for r in rows if r["method"].startswith((RAYS, SLICES))]
    storages = list(dict.fromkeys(storage_of_label(r["method"]) for r in ours))
    print(
        f"{path}, {res[0]}x{res[1]}, psrao two layers, {' and '.join(storages)}, the linear march:"
    )
    by_storage = []
    for scene, peer, factor in CHECKS:
        rays, slices = two_layers(ours, scene)
        theirs = [r for r in rows if r["scene"] == scene and r["method"] == peer]
        if not (rays and slices and theirs):
            continue
        # the same budgets for every family: every time at which any of them has a run
        budgets = sorted({r["sum_pass_ms"] for r in rays + slices + theirs})
        n = sum(best(theirs, t) is not None for t in budgets)

        c = above_counts((rays, slices), theirs, factor, budgets)
        print(
            f"- {scene}: <= {factor:g} x {peer}: above at {c[0]} (rays) / {c[1]} "
            f"(slices) / {c[2]} (both) of {n} budgets"
        )
        if len(storages) > 1:
            cells = [
                above_counts((rays, slices), theirs, factor, budgets, storage)
                for storage in storages
            ]
            by_storage.append((f"{scene} <= {factor:g} x {peer}", n, [*cells, c]))
    if by_storage:
        print()
        print("Above at, of the same budgets, by storage (rays / slices / both):")
        print()
        print(f"| check | budgets | {' | '.join(storages)} | all |")
        print("|---|---:|" + "---:|" * (len(storages) + 1))
        for name, n, cells in by_storage:
            text = " | ".join(" / ".join(map(str, c)) for c in cells)
            print(f"| {name} | {n} | {text} |")
    print()
    print("| scene | within ms | rays | slices | GTAO | vbao | vbao+back |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for scene in dict.fromkeys(r["scene"] for r in rows):
        sel = [r for r in rows if r["scene"] == scene]
        fams = [
            *two_layers(ours, scene),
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
    ap.add_argument("--storages", default="packed32")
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
        storages = tuple(parse_list(args.storages, "--storages", str))
        for key in storages:
            if key not in STORAGES:
                raise culprit("--storages", f"'{key}' is not one of {', '.join(STORAGES)}")
        rounds = positive_int(args.rounds, "--rounds")
        g = grid(scene_names(args.scenes), size, rounds, tuple(dict.fromkeys(storages)))
        if run_bench(g, Path(args.out), name="estimators") != 0:
            raise culprit("--out", "the run did not finish")
        read(Path(args.out) / "runs.csv")

    return exits_on_error("estimators.py", body)


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark analysis: two bench runs' MAE at the same configurations, by label.

    python benchmarks/compare_runs.py OLD_RUNS_CSV NEW_RUNS_CSV [--match packed]

Pairs the rows of two finished runs' runs.csv (e.g. ``git show REV:docs/figures/
bench_runs_full.csv > old.csv`` against the committed one) by scene, resolution,
label and configuration, and prints how many pairs have the same MAE (to 1e-7),
then per scene and label at the larger resolution (labels containing ``--match``,
all by default) the median of new MAE / old MAE with its 10th-90th percentiles,
and the pairs' ratio of the sum of the passes (how far the machine moved between
the runs). What docs/bench.md's "the same configurations, the new MAE over the
old" reads. Measures nothing; a missing or malformed file exits 2 with one line.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from common import exits_on_error

from wgpu_psrao.bench import fronts, report
from wgpu_psrao.errors import culprit

KEY = ("scene", "width", "height", "method", "march", "layers", "adaptive", "back_resolution",
       "samples", "steps", "blur_radius", "blur_fit")  # fmt: skip
#: columns a run before them does not have: there every row is their empty value
NEWER = ("ao_resolution",)


def read_rows(path: str) -> dict[tuple, dict]:
    try:
        rows = report.read_csv(path)
        key = lambda r: (*(r[k] for k in KEY), *(r.get(k, "") for k in NEWER))  # noqa: E731
        return {key(r): r for r in rows if fronts.finite(r["mae"])}
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise culprit(path, f"is not a bench run's runs.csv ({e})") from None


def spread(values: list[float]) -> str:
    v = sorted(values)
    return f"{statistics.median(v):.3f} ({v[len(v) // 10]:.3f}-{v[9 * len(v) // 10]:.3f})"


def compare(old_path: str, new_path: str, match: str) -> None:
    old, new = read_rows(old_path), read_rows(new_path)
    pairs = [(old[k], r) for k, r in new.items() if k in old]
    if not pairs:
        raise culprit(new_path, f"shares no configuration with {old_path}")
    same = sum(abs(a["mae"] - b["mae"]) <= 1e-7 for a, b in pairs)
    print(f"{len(pairs)} configurations in both runs, {same} with the same MAE")
    res = fronts.largest_resolution([b for _, b in pairs])
    by: dict[tuple, list[float]] = {}
    for a, b in pairs:
        if (b["width"], b["height"]) == res and match in b["method"] and a["mae"] > 0:
            by.setdefault((b["scene"], b["method"]), []).append(b["mae"] / a["mae"])
    print(f"new MAE / old MAE at {res[0]}x{res[1]}, median (10th-90th):")
    for (scene, label), ratios in sorted(by.items()):
        print(f"- {scene}, {label} ({len(ratios)}): {spread(ratios)}")
    times = [b["sum_pass_ms"] / a["sum_pass_ms"] for a, b in pairs if a["sum_pass_ms"] > 0]
    print(f"sum of the passes, new / old: {spread(times)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", metavar="OLD_RUNS_CSV")
    ap.add_argument("new", metavar="NEW_RUNS_CSV")
    ap.add_argument("--match", default="", help="only labels containing this")
    args = ap.parse_args()
    return exits_on_error("compare_runs.py", lambda: compare(args.old, args.new, args.match))


if __name__ == "__main__":
    sys.exit(main())

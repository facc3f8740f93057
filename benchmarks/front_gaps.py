"""Benchmark analysis: how far each of psrao's fronts is from its target, from a run's rows.

    python benchmarks/front_gaps.py RUNS_CSV [--unblurred] [--without-blur-radii A,B]

Reads a finished run's runs.csv (docs/figures/bench_runs_full.csv is the committed
one), pools its passes as the report does (fronts.pooled) and reads, at the table's
resolution, the checks of issues 10 and 11 that compare fronts at every budget. Per
check: the budgets where psrao is above, how many of them lie below its cheapest
frame, and at the others the factor by which its best MAE would have to fall to
meet the target (median and largest over those budgets), with the span of budgets.
``--unblurred`` first adds every configuration's unblurred frame, for every method
(the sum of its passes without the two blur passes, the MAE before the blur: what
``--no-blur`` renders), to see whether the blur's cost is what the cheap end lacks.
``--without-blur-radii A,B`` leaves out the runs blurred at those half-widths, to read
what a part of the grid's blur ladder does to the fronts within one run.
Measures nothing; a missing or malformed file exits 2 with one line.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from common import exits_on_error, parse_list

from wgpu_psrao.bench import checks, fronts, report
from wgpu_psrao.errors import culprit


def unblurred_frames(rows: list[dict]) -> list[dict]:
    """One row per configuration as if rendered without the blur."""
    out: dict = {}
    for r in rows:
        key = tuple(r.get(f) for f in fronts.CONFIG_KEY)
        if key in out or not fronts.finite(r.get("blur_ms")):
            continue
        if not fronts.finite(r.get("mae_unblurred")):
            continue
        d = r["blur_ms"]
        new = {**r, "mae": r["mae_unblurred"], "blur_radius": 0, "blur_ms": 0.0}
        for f in ("sum_pass_ms", "sum_pass_min_ms", "sum_pass_max_ms", "frame_ms"):
            if fronts.finite(r.get(f)):
                new[f] = r[f] - d
        out[key] = new
    return list(out.values())


def front_checks(rows: list[dict]) -> dict[str, tuple[dict, float]]:
    """The checks at every budget of issues 10 and 11, with each one's factor."""
    layers = checks.layer_checks(rows, budget=0.0)
    out = {"issue 11, default: two layers <= 0.5 x GTAO": (layers["default_half_gtao"], 0.5)}
    for scene, by_peer in layers.get("fronts", {}).items():
        for peer, c in by_peer.items():
            out[f"issue 11, {scene}: two layers <= {peer}"] = (c, 1.0)
    thin = checks.thin_check(rows, budget=0.0)
    if thin:
        out["issue 10, thin: hierarchical <= 0.5 x the best peer"] = (thin["fronts"], 0.5)
    bunny = [r for r in rows if r["scene"] == "bunny"]
    gtao = [r for r in bunny if r["method"] == "gtao"]
    for prefix, words in ((fronts.HIER, "one layer"), (fronts.HIER_BACK, "two layers")):
        ours = fronts.family(bunny, prefix)
        if ours and gtao:
            out[f"issue 10, bunny: hierarchical, {words} <= GTAO"] = (
                checks.front_check(ours, gtao),
                1.0,
            )
    return out


def gap_line(name: str, c: dict, factor: float) -> str:
    worse = [a for a in c["above"] if a["ours"] is not None]
    head = f"- {name}: above at {len(c['above'])} of {c['budgets']} budgets"
    if not c["above"]:
        return head
    head += f", {c['no_frame']} below psrao's cheapest frame"
    if worse:
        need = [a["ours"] / (factor * a["peer"]) for a in worse]
        lo, hi = worse[0]["budget_ms"], worse[-1]["budget_ms"]
        head += (
            f"; at the other {len(worse)} ({lo:.1f} .. {hi:.1f} ms) its MAE would have to "
            f"fall {statistics.median(need):.2f}x (median; at most {max(need):.2f}x)"
        )
    return head


def report_gaps(path: str, unblurred: bool, without: tuple[int, ...] = ()) -> None:
    try:
        rows = fronts.pooled(report.read_csv(path))
        res = fronts.largest_resolution(rows)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise culprit(path, f"is not a bench run's runs.csv ({e})") from None
    rows = [r for r in rows if (r["width"], r["height"]) == res]
    if unblurred:
        rows = rows + unblurred_frames(rows)
    kind = "with every configuration's unblurred frame" if unblurred else "as run"
    if without:
        rows = [r for r in rows if r.get("blur_radius") not in without]
        kind += ", without the runs blurred at half-width " + ", ".join(map(str, without))
    print(f"{path}, {res[0]}x{res[1]}, {kind}:")
    for name, (c, factor) in front_checks(rows).items():
        print(gap_line(name, c, factor), flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv", metavar="RUNS_CSV")
    ap.add_argument("--unblurred", action="store_true")
    ap.add_argument("--without-blur-radii", default="", metavar="A,B")
    args = ap.parse_args()

    def body():
        raw = args.without_blur_radii
        without = tuple(parse_list(raw, "--without-blur-radii")) if raw else ()
        report_gaps(args.runs_csv, args.unblurred, without)

    return exits_on_error("front_gaps.py", body)


if __name__ == "__main__":
    sys.exit(main())

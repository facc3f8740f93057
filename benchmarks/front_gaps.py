"""Benchmark analysis: how far each of psrao's fronts is from its target, from a run's rows.

    python benchmarks/front_gaps.py RUNS_CSV [--unblurred] [--without-blur-radii A,B]
                                    [--drop KEY=V,KEY=V ...]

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
what a part of the grid's blur ladder does to the fronts within one run; ``--drop
KEY=V,KEY=V`` (repeatable) leaves out the rows whose runs.csv columns hold all of
those values (``--drop ao_resolution=half,back_resolution=half``: one part of a grid
dimension), for the same question about any part of the grid.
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


def families(rows: list[dict]) -> dict[str, list[dict]]:
    """One scene's rows by the families the checks at every budget compare: psrao with
    two layers (both marches), psrao's hierarchical march (one or two layers), GTAO,
    vbao and vbao+back."""

    def method(name):
        return [r for r in rows if r["method"] == name]

    two = [r for prefix in fronts.TWO_LAYERS for r in fronts.family(rows, prefix)]
    hier = fronts.family(rows, fronts.HIER) + fronts.family(rows, fronts.HIER_BACK)
    peers = {name: method(name) for name in ("gtao", "vbao", "vbao+back")}
    return {"psrao two layers": two, "psrao-h": hier, **peers}


def check_sides(rows: list[dict]) -> dict[str, tuple[list[dict], list[dict], float]]:
    """The checks at every budget of issues 10 and 11 as (ours, the peer's rows, factor):
    the families checks.layer_checks and checks.thin_check compare (a test holds the
    two to the same verdicts)."""
    by_scene: dict[str, list[dict]] = {}
    for r in rows:
        by_scene.setdefault(r["scene"], []).append(r)
    fam = {scene: families(sel) for scene, sel in by_scene.items()}
    none = families([])

    out = {}
    f = fam.get("default", none)
    out["issue 11, default: two layers <= 0.5 x GTAO"] = (f["psrao two layers"], f["gtao"], 0.5)
    for scene in ("open", "bunny"):
        f = fam.get(scene, none)
        for peer in ("gtao", "vbao", "vbao+back"):
            out[f"issue 11, {scene}: two layers <= {peer}"] = (f["psrao two layers"], f[peer], 1.0)
    out["issue 10, thin: hierarchical <= 0.5 x the best peer"] = (
        fam.get("thin", none)["psrao-h"],
        fronts.screen_space_peers(by_scene.get("thin", [])),
        0.5,
    )
    sel = by_scene.get("bunny", [])
    for prefix, words in ((fronts.HIER, "one layer"), (fronts.HIER_BACK, "two layers")):
        out[f"issue 10, bunny: hierarchical, {words} <= GTAO"] = (
            fronts.family(sel, prefix),
            fam.get("bunny", none)["gtao"],
            1.0,
        )
    return {k: v for k, v in out.items() if v[0] and v[1]}


def front_checks(rows: list[dict]) -> dict[str, tuple[dict, float]]:
    """The checks at every budget of issues 10 and 11, with each one's factor."""
    return {
        name: (checks.front_check(ours, peer, factor), factor)
        for name, (ours, peer, factor) in check_sides(rows).items()
    }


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


def table_rows(path: str) -> tuple[list[dict], tuple[int, int]]:
    """A run's rows at the table's resolution (the largest), pooled as the report pools
    them, and that resolution; a missing or malformed file is one line naming it."""
    try:
        rows = fronts.pooled(report.read_csv(path))
        res = fronts.largest_resolution(rows)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise culprit(path, f"is not a bench run's runs.csv ({e})") from None
    return [r for r in rows if (r["width"], r["height"]) == res], res


def parse_drop(text: str) -> dict[str, str]:
    """``KEY=V,KEY=V`` -> {KEY: V}; else one line naming --drop."""
    out = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        if not (sep and key):
            raise culprit("--drop", f"'{text}' is not KEY=VALUE[,KEY=VALUE]")
        out[key] = value
    return out


def dropped(rows: list[dict], drops: list[dict[str, str]]) -> list[dict]:
    """``rows`` without those whose columns hold every value of one of ``drops`` (the
    values compared as the CSV writes them; a column no row has is an error)."""
    for d in drops:
        for key in d:
            if rows and key not in rows[0]:
                raise culprit("--drop", f"runs.csv has no column {key!r}")
    return [
        r for r in rows if not any(all(str(r.get(k, "")) == v for k, v in d.items()) for d in drops)
    ]


def report_gaps(
    path: str, unblurred: bool, without: tuple[int, ...] = (), drops: list | None = None
) -> None:
    rows, res = table_rows(path)
    if unblurred:
        rows = rows + unblurred_frames(rows)
    kind = "with every configuration's unblurred frame" if unblurred else "as run"
    if without:
        rows = [r for r in rows if r.get("blur_radius") not in without]
        kind += ", without the runs blurred at half-width " + ", ".join(map(str, without))
    if drops:
        n = len(rows)
        rows = dropped(rows, drops)
        words = "; ".join(",".join(f"{k}={v}" for k, v in d.items()) for d in drops)
        kind += f", without the {n - len(rows)} rows of {words}"
    print(f"{path}, {res[0]}x{res[1]}, {kind}:")
    for name, (c, factor) in front_checks(rows).items():
        print(gap_line(name, c, factor), flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv", metavar="RUNS_CSV")
    ap.add_argument("--unblurred", action="store_true")
    ap.add_argument("--without-blur-radii", default="", metavar="A,B")
    ap.add_argument("--drop", action="append", default=[], metavar="KEY=V,KEY=V")
    args = ap.parse_args()

    def body():
        raw = args.without_blur_radii
        without = tuple(parse_list(raw, "--without-blur-radii")) if raw else ()
        drops = [parse_drop(d) for d in args.drop]
        report_gaps(args.runs_csv, args.unblurred, without, drops)

    return exits_on_error("front_gaps.py", body)


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark: the budgets a run's checks leave within its timing spread, timed again in turn.

    python benchmarks/decide_fronts.py RUNS_CSV [--rounds 5] [--frames 3] [--rays 1024]
                                       [--checks WORD] [--plan]

A bench run times each configuration in three rounds that lie minutes apart, so two
configurations that compete at one budget were timed at different moments of a
machine whose speed drifts by tens of percent. For each check at every budget of
issues 10 and 11 (front_gaps.check_sides), the run's rows (pooled as the report
pools them, at the table's resolution) leave three kinds of budget: decided above
(ours at its fastest round still above the peer at its slowest), decided at or
below (ours at its slowest at or below the peer at its fastest), and the rest,
*contested*, within the spread. This script takes the configurations that can
decide the contested span [lo, hi]: those on either side's Pareto front under any
of the three timings (fastest round, median, slowest) with that time in the span,
and each timing's last front member below it; renders each scene's members in turn
(every round renders every member of the scene once, ``--frames`` timed frames
after a warm-up, so drift hits them alike), pools their first passes by what they
share (fronts.pooled), and reads the check again at the budgets of the members in
the span, with their new medians and with the new rounds' spread (what the run
decided outside the contested budgets stands: ``--plan`` and the first lines say
how many budgets that leaves open). The MAE is the run's (the render's
own, against a new reference, is printed beside it as a check that the same
configuration was rendered). ``--checks WORD`` keeps the checks whose name holds
WORD; ``--plan`` prints the members without rendering. Not a test: nothing is
asserted; a bad flag or file exits 2 with one line.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from common import exits_on_error, measured_in_turn, scenes_with_reference
from front_gaps import check_sides, table_rows

from wgpu_psrao.bench import fronts
from wgpu_psrao.bench.grid import PACKED_BITS, SLICES_PREFIX, Config
from wgpu_psrao.bench.runner import settings_of
from wgpu_psrao.errors import culprit

#: the three timings of a runs.csv row: its fastest round, the median, its slowest
TIMINGS = ("sum_pass_min_ms", "sum_pass_ms", "sum_pass_max_ms")

#: what makes a row one rendered frame: its configuration and its blur
ROW_KEY = (*fronts.CONFIG_KEY, "blur_radius", "blur_fit")


def row_key(r: dict) -> tuple:
    return tuple(r.get(k) for k in ROW_KEY)


def front_members(rows: list[dict], key: str) -> list[dict]:
    """The rows on the lower-left front of (``key``, MAE), by increasing ``key``."""
    out, best = [], float("inf")
    for r in sorted(rows, key=lambda r: r[key]):
        if r["mae"] < best:
            out.append(r)
            best = r["mae"]
    return out


def verdicts(ours: list[dict], peer: list[dict], factor: float, budgets: list[float]) -> list:
    """Per budget: "above" where ours at its fastest round is still above ``factor`` x
    the peer at its slowest, "below" where ours at its slowest is at or below the peer
    at its fastest, else "contested" (checks.spread_check's reading, budget by budget)."""
    fast, slow = TIMINGS[0], TIMINGS[2]
    of, os_ = fronts.timed_as(ours, fast), fronts.timed_as(ours, slow)
    pf, ps = fronts.timed_as(peer, fast), fronts.timed_as(peer, slow)
    out = []
    for t in budgets:
        o, p = fronts.best_within(of, t), fronts.best_within(ps, t)
        if p is not None and (o is None or o["mae"] > factor * p["mae"]):
            out.append("above")
            continue
        o, p = fronts.best_within(os_, t), fronts.best_within(pf, t)
        out.append(
            "below"
            if p is None or (o is not None and o["mae"] <= factor * p["mae"])
            else "contested"
        )
    return out


def contested_span(ours: list[dict], peer: list[dict], factor: float):
    """The run's budgets within its spread: (count, lo, hi), or None where every budget
    is decided."""
    budgets = sorted({r["sum_pass_ms"] for r in ours + peer})
    read = verdicts(ours, peer, factor, budgets)
    open_ = [t for t, v in zip(budgets, read, strict=True) if v == "contested"]
    return (len(open_), open_[0], open_[-1]) if open_ else None


def members(rows: list[dict], lo: float, hi: float) -> list[dict]:
    """The rows of one side that can decide a budget in [lo, hi]: on its front under one
    of the TIMINGS with that time in the span, or (``carry`` True: it holds the front
    where the span starts) that timing's last member below lo."""
    keep: dict = {}
    for key in TIMINGS:
        front = front_members(rows, key)
        inside = [r for r in front if lo <= r[key] <= hi]
        for r in inside:
            keep[row_key(r)] = {**r, "carry": False}
        for r in [r for r in front if r[key] < lo][-1:]:
            keep.setdefault(row_key(r), {**r, "carry": True})
    return list(keep.values())


def settings_of_row(base, r: dict):
    """The Settings a runs.csv row was rendered with (its configuration and blur)."""
    label = r["method"]
    layers = int(r["layers"]) if r.get("layers") not in ("", None) else 1
    if label.startswith(fronts.OURS):
        method, storage = "psrao", r["storage"]
    else:
        method, storage = label.split("+")[0], r["storage"]
    bits = PACKED_BITS[int(r["bits"])] if storage == "packed" else (11, 11, 10)
    cfg = Config(
        method=method,
        storage=storage,
        bits=bits,
        samples=int(r["samples"]),
        steps=int(r["steps"]) if r.get("steps") not in ("", None) else 1,
        march=r["march"] or "linear",
        layers=layers,
        adaptive=r.get("adaptive") in (1, True, "1", "True"),
        back_resolution=r.get("back_resolution") or "full",
        ao_resolution=r.get("ao_resolution") or "full",
        estimator="slices" if label.startswith(SLICES_PREFIX) else "rays",
    )
    if cfg.label != label:
        raise culprit("RUNS_CSV", f"row label {label!r} does not parse (read as {cfg.label!r})")
    s = settings_of(base, cfg, int(r["width"]), int(r["height"]))
    if r.get("blur_radius") in ("", None):
        return s.replace(blur=False)
    return s.replace(blur=True, blur_radius=int(r["blur_radius"]), blur_fit=r["blur_fit"])


def retimed_row(r: dict, o: dict) -> dict:
    """``r`` with the passes' and the sum's times of its in-turn rounds ``o``."""
    passes = o["passes"]

    def med(*names):
        vals = [sum(passes[n][k] for n in names if n in passes) for k in range(len(o["sum"]))]
        return statistics.median(vals)

    out = {**r, "mae_rendered": o["err"]["mae"]}
    out.update(
        triangle_ms=med("triangle"),
        surface_ms=med("surface"),
        back_ms=med("back", "back_surface", "peel"),
        hiz_ms=med("hiz"),
        ao_ms=med("ao"),
        blur_ms=med("blur_x", "blur_y"),
        sum_pass_ms=statistics.median(o["sum"]),
        sum_pass_min_ms=min(o["sum"]),
        sum_pass_max_ms=max(o["sum"]),
    )
    return out


def decide(name: str, ours: list[dict], peer: list[dict], factor: float) -> str:
    """The check with the members as timed in turn, at the budgets of the members in the
    contested span (their new times; a carry-in holds its side's front before them):
    one line."""
    budgets = sorted({r["sum_pass_ms"] for r in ours + peer if not r["carry"]})
    above = []
    for t in budgets:
        o, p = fronts.best_within(ours, t), fronts.best_within(peer, t)
        if p is not None and (o is None or o["mae"] > factor * p["mae"]):
            above.append(t)
    v = verdicts(ours, peer, factor, budgets)
    span = f" ({above[0]:.1f} .. {above[-1]:.1f} ms)" if above else ""
    return (
        f"- {name}: in turn, above at {len(above)} of the {len(budgets)} members' budgets"
        f"{span}; with the rounds' spread above at {v.count('above')}, at or below at "
        f"{v.count('below')}, within it {v.count('contested')}"
    )


def run(path: str, rounds: int, frames: int, rays: int, word: str, plan: bool) -> None:
    rows, res = table_rows(path)
    todo = []  # (name, scene, ours members, peer members, factor)
    for name, (ours, peer, factor) in check_sides(rows).items():
        if word not in name:
            continue
        span = contested_span(ours, peer, factor)
        if span is None:
            print(f"- {name}: every budget decided by the run's spread")
            continue
        n, lo, hi = span
        mo, mp = members(ours, lo, hi), members(peer, lo, hi)
        print(
            f"- {name}: {n} budgets within the run's spread, {lo:.1f} .. {hi:.1f} ms; "
            f"members {len(mo)} + {len(mp)}"
        )
        todo.append((name, ours[0]["scene"], mo, mp, factor))
    if plan or not todo:
        return
    by_scene: dict[str, dict] = {}
    for _, scene, mo, mp, *_ in todo:
        for r in mo + mp:
            by_scene.setdefault(scene, {})[row_key(r)] = r
    timed: dict[tuple, dict] = {}
    for scene, base, renderer, ref, mask in scenes_with_reference(list(by_scene), *res, rays):
        picked = list(by_scene[scene].values())
        settings = [settings_of_row(base, r) for r in picked]
        out = measured_in_turn(renderer, ref, mask, settings, rounds, frames)
        new = fronts.pooled([retimed_row(r, o) for r, o in zip(picked, out, strict=True)])
        gap = max(abs(r["mae_rendered"] - r["mae"]) for r in new)
        speed = statistics.median(
            n["sum_pass_ms"] / r["sum_pass_ms"] for n, r in zip(new, picked, strict=True)
        )
        print(
            f"{scene}: {len(picked)} configurations, {rounds} rounds of {frames} frames in turn; "
            f"their sums {speed:.2f}x the run's (median); largest |MAE rendered - MAE of the "
            f"run| {gap:.5f}",
            flush=True,
        )
        for r in new:
            timed[row_key(r)] = r
    print()
    for name, _, mo, mp, factor in todo:
        ours = [{**timed[row_key(r)], "carry": r["carry"]} for r in mo]
        peer = [{**timed[row_key(r)], "carry": r["carry"]} for r in mp]
        print(decide(name, ours, peer, factor), flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv", metavar="RUNS_CSV")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--rays", type=int, default=1024)
    ap.add_argument("--checks", default="", metavar="WORD")
    ap.add_argument("--plan", action="store_true", help="print the members, render nothing")
    args = ap.parse_args()

    def body():
        for flag, v in (
            ("--rounds", args.rounds),
            ("--frames", args.frames),
            ("--rays", args.rays),
        ):
            if v < 1:
                raise culprit(flag, f"must be at least 1 (got {v})")
        run(args.runs_csv, args.rounds, args.frames, args.rays, args.checks, args.plan)

    return exits_on_error("decide_fronts.py", body)


if __name__ == "__main__":
    sys.exit(main())

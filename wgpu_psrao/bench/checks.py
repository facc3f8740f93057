"""The targets of issues 10 and 11 read from the rows: each front against a peer's at
every budget (front_check, with the rounds' spread), the marches, the density sweep,
``thin``, the layers, the triangle sweep, the cost of the hierarchical march and the
timing itself. Each returns a dict for summary.json; report.py puts them in words."""

from __future__ import annotations

import math

import numpy as np

from .fronts import (
    FAMILIES,
    HIER,
    HIER_BACK,
    HIER_PEEL,
    LINEAR,
    LINEAR_BACK,
    LINEAR_PEEL,
    POOLED_PASSES,
    RAY_TRACER,
    TWO_LAYERS,
    best_within,
    describe,
    family,
    finite,
    is_ours,
    largest_resolution,
    screen_space_peers,
    timed_as,
)
from .grid import BACK_SUFFIX, HALF_SUFFIX

EVERY_BUDGET = "at or below at every budget"


def front_check(
    ours: list[dict], peer: list[dict], factor: float = 1.0, budgets: list[float] | None = None
) -> dict:
    """At every time budget t at which either side has a run (or at ``budgets``, to
    compare several of ours against one peer at the same ones): the best MAE of ``ours``
    within t against ``factor`` x the best of ``peer`` within t. Where the peer has a run
    within t and ours has none, ours is not at or below."""
    if budgets is None:
        budgets = {r["sum_pass_ms"] for r in ours + peer}
    budgets = sorted(budgets)
    above = []
    for t in budgets:
        o, p = best_within(ours, t), best_within(peer, t)
        if p is None:
            continue
        if o is None or o["mae"] > factor * p["mae"]:
            above.append({"budget_ms": t, "ours": o["mae"] if o else None, "peer": p["mae"]})
    # the two kinds of "above": budgets below ours' cheapest frame, where only the peer
    # has one, and budgets where ours has frames but the peer's best is better
    none = [a for a in above if a["ours"] is None]
    worse = [a for a in above if a["ours"] is not None]
    if not above:
        verdict = EVERY_BUDGET
    else:
        shown = ", ".join(f"{a['budget_ms']:.1f}" for a in above[:8])
        more = f" and {len(above) - 8} more" if len(above) > 8 else ""
        verdict = f"above at {len(above)} of {len(budgets)} budgets ({shown}{more} ms)"
        parts = []
        if none:
            cheapest = min(r["sum_pass_ms"] for r in ours) if ours else math.inf
            floor = first_passes_words(ours, peer)
            parts.append(f"{len(none)} below its cheapest frame ({cheapest:.1f} ms{floor})")
        if worse:
            lo, hi = (f"{worse[k]['budget_ms']:.1f}" for k in (0, -1))
            span = lo if lo == hi else f"{lo} .. {hi}"
            parts.append(f"{len(worse)} where its best is worse ({span} ms)")
        verdict += ": " + ", ".join(parts)
    out = {
        "verdict": verdict,
        "budgets": len(budgets),
        "above": above,
        "no_frame": len(none),
        "worse": len(worse),
    }
    spread = spread_check(ours, peer, factor, budgets)
    if spread is not None:
        out["spread"] = spread
        out["verdict"] += (
            f"; with the rounds' spread (ours at its fastest, the peer at its slowest) "
            f"above at {spread['above']} ({spread['no_frame']} below its cheapest frame), "
            f"at or below with ours at its slowest and the peer at its fastest at "
            f"{spread['below']}"
        )
    return out


def first_passes_ms(rows: list[dict]) -> float | None:
    """The cheapest of ``rows``' first passes (POOLED_PASSES: what a frame costs before
    its first direction: triangle, surface, back layer, pyramid), or None where a row
    has no triangle pass time (the checks' own unit rows); a pass a row does not run
    (no back layer, no pyramid) counts 0."""
    if not rows or not all(finite(r.get("triangle_ms")) for r in rows):
        return None
    return min(sum(r[f] for f in POOLED_PASSES if finite(r.get(f))) for r in rows)


def first_passes_words(ours: list[dict], peer: list[dict]) -> str:
    """ "; its first passes alone A ms, the peer's cheapest frame B ms" where the rows
    have the passes: the budgets below ours' cheapest frame are lost before a direction
    is marched where A alone exceeds B (docs/bench.md, "The checks")."""
    first = first_passes_ms(ours)
    if first is None:
        return ""
    cheapest = min(r["sum_pass_ms"] for r in peer)
    return f"; its first passes alone {first:.1f} ms, the peer's cheapest frame {cheapest:.1f} ms"


def spread_check(
    ours: list[dict], peer: list[dict], factor: float, budgets: list[float]
) -> dict | None:
    """front_check's budgets read against the timing spread of the rounds (runs.csv's
    sum_pass_min_ms and sum_pass_max_ms). ``above``: budgets where ours, every
    configuration timed at its fastest round, is still above ``factor`` x the peer at
    its slowest (decided by the run against ours; a subset of front_check's). ``below``:
    budgets where ours at its slowest is at or below the peer at its fastest (decided
    for ours). The rest lie within this machine's timing spread (docs/bench.md). None
    for rows without the spread (older runs)."""
    keys = ("sum_pass_min_ms", "sum_pass_max_ms")
    if not ours or not peer or any(r.get(k) in (None, "") for r in ours + peer for k in keys):
        return None
    ours_fast, ours_slow = timed_as(ours, keys[0]), timed_as(ours, keys[1])
    peer_fast, peer_slow = timed_as(peer, keys[0]), timed_as(peer, keys[1])
    above, no_frame, below = [], 0, 0
    for t in budgets:
        o, p = best_within(ours_fast, t), best_within(peer_slow, t)
        if p is not None and (o is None or o["mae"] > factor * p["mae"]):
            above.append(t)
            no_frame += o is None
        o, p = best_within(ours_slow, t), best_within(peer_fast, t)
        if p is not None and o is not None and o["mae"] <= factor * p["mae"]:
            below += 1
    return {
        "above": len(above),
        "no_frame": no_frame,
        "worse": len(above) - no_frame,
        "below": below,
        "within_spread": len(budgets) - len(above) - below,
        "above_budgets_ms": above,
    }


def pareto_checks(groups: dict[str, list[dict]]) -> dict:
    """Per scene: each march of psrao (all its storages) against each peer, front_check."""
    out = {}
    for scene, rows in groups.items():
        peers = list(dict.fromkeys(r["method"] for r in rows if not is_ours(r["method"])))
        res = {}
        for prefix in FAMILIES:
            ours = family(rows, prefix)
            if ours:
                res[prefix.rstrip("/")] = {
                    p: front_check(ours, [r for r in rows if r["method"] == p]) for p in peers
                }
        out[scene] = res
    return out


def march_checks(groups: dict[str, list[dict]]) -> dict:
    """Per scene and layer count: the hierarchical march (all its storages) against the
    linear one at equal time (front_check), what issue 10 makes the default hang on."""
    out = {}
    for scene, rows in groups.items():
        res = {}
        for layers, (hier, lin) in {1: (HIER, LINEAR), 2: (HIER_BACK, LINEAR_BACK)}.items():
            h, li = family(rows, hier), family(rows, lin)
            if h and li:
                res[layers] = front_check(h, li)
        if res:
            out[scene] = res
    return out


def scene_groups(report) -> dict[str, list[dict]]:
    """runs.csv per scene at the table's resolution, and the density sweep per tessellation."""
    groups: dict[str, list[dict]] = {}
    if report.rows:
        res = largest_resolution(report.rows)
        for r in report.rows:
            if (r["width"], r["height"]) == res:
                groups.setdefault(r["scene"], []).append(r)
    for r in report.density_rows:
        groups.setdefault(f"density {r['triangles']}", []).append(r)
    return groups


def density_check(rows: list[dict]) -> dict:
    """Each method's best MAE (over its steps) at the coarsest and the finest tessellation,
    and per configuration."""
    if not rows:
        return {}
    lo, hi = min(r["triangles"] for r in rows), max(r["triangles"] for r in rows)
    out: dict = {"coarsest_triangles": lo, "finest_triangles": hi, "methods": {}}
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        a = min((r for r in sel if r["triangles"] == lo), key=lambda r: r["mae"])
        b = min((r for r in sel if r["triangles"] == hi), key=lambda r: r["mae"])
        per = {}
        for cfg in dict.fromkeys(describe(r) for r in sel):
            x = [r for r in sel if describe(r) == cfg and r["triangles"] == lo]
            y = [r for r in sel if describe(r) == cfg and r["triangles"] == hi]
            if x and y:
                per[cfg] = {"coarsest": x[0]["mae"], "finest": y[0]["mae"]}
        out["methods"][method] = {
            "coarsest": {"mae": a["mae"], "bias": a["bias"], "config": describe(a)},
            "finest": {"mae": b["mae"], "bias": b["bias"], "config": describe(b)},
            "change": b["mae"] - a["mae"],
            "within_0.01": b["mae"] - a["mae"] <= 0.01,
            "configs": per,
        }
    return out


def thin_check(rows: list[dict], budget: float) -> dict | None:
    """On ``thin``: the hierarchical march's best MAE within the budget (every storage,
    one layer or two) against 0.5 x the best screen-space peer's (the ray tracer, which
    sees the whole scene, is reported beside it)."""
    sel = [r for r in rows if r["scene"] == "thin"]
    if not sel:
        return None
    hier, peers = family(sel, HIER) + family(sel, HIER_BACK), screen_space_peers(sel)
    ours = best_within(hier, budget)
    peer = best_within(peers, budget)
    tracer = best_within([r for r in sel if r["method"] == RAY_TRACER], budget)
    ok = ours is not None and peer is not None and ours["mae"] <= 0.5 * peer["mae"]
    return {
        "budget_ms": budget,
        "psrao-h": {"mae": ours["mae"], "method": ours["method"], "config": describe(ours)}
        if ours
        else None,
        "best_peer": {"mae": peer["mae"], "method": peer["method"], "config": describe(peer)}
        if peer
        else None,
        "ratio": ours["mae"] / peer["mae"] if ours and peer and peer["mae"] > 0 else None,
        "at_most_half": ok,
        "ray_tracer": {"mae": tracer["mae"], "config": describe(tracer)} if tracer else None,
        # the same comparison at every budget, not only the table's
        "fronts": front_check(hier, peers, 0.5),
    }


def layer_checks(rows: list[dict], budget: float) -> dict:
    """Issue 11's targets, from the rows at the table's resolution: psrao with two
    layers (both marches, every storage) at most 0.5x GTAO's MAE at equal time on the
    default scene (front_check with factor 0.5); on ``thin`` no two-layer
    configuration more than 0.002 worse than the same one with one layer (no halo
    comes back); on ``open`` and the bunny at or below GTAO's and vbao's fronts."""
    out: dict = {}
    by_scene: dict[str, list[dict]] = {}
    for r in rows:
        by_scene.setdefault(r["scene"], []).append(r)

    def two(sel):
        return [r for prefix in TWO_LAYERS for r in family(sel, prefix)]

    sel = by_scene.get("default", [])
    ours, gtao = two(sel), [r for r in sel if r["method"] == "gtao"]
    if ours and gtao:
        out["default_half_gtao"] = front_check(ours, gtao, 0.5)
    # the same with the peel layer too (--layers 3), and with either
    peel = family(sel, LINEAR_PEEL) + family(sel, HIER_PEEL)
    if peel and gtao:
        out["default_half_gtao_peel"] = front_check(peel, gtao, 0.5)
        out["default_half_gtao_either"] = front_check(ours + peel, gtao, 0.5)
    # thin: each two-layer configuration against the same one with one layer (the
    # --adaptive ones have no one-layer twin in the grid: describe() names them)
    sel = by_scene.get("thin", [])
    single = {(r["method"], describe(r)): r for r in sel}
    pairs = []
    for r in two(sel):
        # the twin of either back grid (a -half label's too: no halo on half the grid)
        twin = r["method"].replace(BACK_SUFFIX + "/", "/").removesuffix(HALF_SUFFIX)
        one = single.get((twin, describe(r)))
        if one:
            pairs.append((r["mae"] - one["mae"], r, one))
    if pairs:
        worst, r, one = max(pairs, key=lambda p: p[0])
        out["thin_no_halo"] = {
            "configurations": len(pairs),
            "worst": {
                "method": r["method"],
                "config": describe(r),
                "one_layer": one["mae"],
                "two_layers": r["mae"],
            },
            "ok": worst <= 0.002,
        }
        # A halo is a bias (too dark); the MAE of few binary directions also rises
        # where a layer finds true occlusion (E|X - p| grows with the hit rate for
        # p < 0.5), so the pair the second layer darkens most is reported beside it.
        biased = [(r["bias"] - one["bias"], r, one) for _, r, one in pairs if "bias" in r]
        if biased:
            _, r, one = min(biased, key=lambda p: p[0])
            out["thin_no_halo"]["darkest"] = {
                "method": r["method"],
                "config": describe(r),
                "one_layer_bias": one["bias"],
                "two_layers_bias": r["bias"],
            }
    for scene in ("open", "bunny"):
        sel = by_scene.get(scene, [])
        ours = two(sel)
        for peer in ("gtao", "vbao", "vbao+back"):
            pr = [r for r in sel if r["method"] == peer]
            if ours and pr:
                out.setdefault("fronts", {}).setdefault(scene, {})[peer] = front_check(ours, pr)
    return out


def triangle_check(rows: list[dict]) -> dict:
    """The triangle sweep: each method's AO time per triangle count, and the hierarchical
    march's over the linear one's for the same storage."""
    out: dict = {"ao_ms": {}, "hierarchical_over_linear": {}}
    for r in rows:
        out["ao_ms"].setdefault(r["method"], {})[r["triangles"]] = r["ao_ms"]
    for method, by_count in out["ao_ms"].items():
        if method.startswith(HIER):
            lin = out["ao_ms"].get(LINEAR + method.split("/", 1)[1], {})
            out["hierarchical_over_linear"][method] = {
                n: ms / lin[n] for n, ms in by_count.items() if lin.get(n)
            }
    return out


def cost_check(rows: list[dict]) -> dict | None:
    """The default scene's AO pass: hierarchical at its cap over linear (same run)."""
    if len(rows) < 2:
        return None
    lin = next(r for r in rows if r["march"] == "linear")
    hier = next(r for r in rows if r["march"] == "hierarchical")
    ratio = hier["ao_ms"] / lin["ao_ms"] if lin["ao_ms"] > 0 else None
    return {
        "resolution": [lin["width"], lin["height"]],
        "samples": lin["samples"],
        "linear": {"steps": lin["steps"], "ao_ms": lin["ao_ms"]},
        "hierarchical": {"cap": hier["steps"], "ao_ms": hier["ao_ms"]},
        # both marches timed in turn, round after round (medians; the rounds' range)
        "rounds": lin.get("rounds", 1),
        "ao_range_ms": {"linear": lin.get("ao_range_ms"), "hierarchical": hier.get("ao_range_ms")},
        "ratio": ratio,
        "at_most_1.5": ratio is not None and ratio <= 1.5,
    }


def timing_check(rows: list[dict]) -> dict:
    gaps = np.array([r["timing_gap_ms"] for r in rows])
    ratio = np.array([r["sum_pass_ms"] / r["frame_ms"] for r in rows if r["frame_ms"] > 0])
    return {
        "method": "each pass submitted alone and waited for (submit + wait on the CPU clock)",
        "frame_minus_sum_ms_median": float(np.median(gaps)),
        "frame_minus_sum_ms_max": float(gaps.max()),
        "sum_over_frame_min": float(ratio.min()),
        "sum_over_frame_median": float(np.median(ratio)),
    }

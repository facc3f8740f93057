"""What the rows say: Pareto fronts, the tables, the headline, the target checks, the
README section, the plots and the CSV files. Reads the rows of runner.Report only."""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np

from ..settings import Settings
from .grid import BACK_SUFFIX, HALF_SUFFIX, MARCH_PREFIX, PEEL_SUFFIX

THRESHOLDS = (0.05, 0.02)

CSV_FIELDS = [
    "scene",
    "triangles",
    "width",
    "height",
    "method",
    "storage",
    "bits",
    "march",
    "layers",
    "adaptive",
    "back_resolution",
    "samples",
    "steps",
    "blur_radius",
    "blur_fit",
    "frames",
    "rounds",
    "triangle_ms",
    "surface_ms",
    "ao_ms",
    "blur_ms",
    "back_ms",
    "hiz_ms",
    "guard_band",
    "gpu_memory_bytes",
    "sum_pass_ms",
    "sum_pass_min_ms",
    "sum_pass_max_ms",
    "sum_pass_pooled_ms",
    "frame_ms",
    "timing_gap_ms",
    "timestamp_ao_ms",
    "pixels",
    "mae",
    "rmse",
    "bias",
    "p95",
    "ssim",
    "mae_unblurred",
    "reference_rays",
    "reference_noise_mae",
    "reference_noise_measured",
]

TRIANGLE_FIELDS = [
    "triangles",
    "method",
    "width",
    "height",
    "samples",
    "steps",
    "triangle_ms",
    "ao_ms",
    "frame_ms",
    "bvh_build_s",
    "march",
]

DENSITY_FIELDS = [
    "tessellation",
    "triangles",
    "method",
    "march",
    "storage",
    "samples",
    "steps",
    "ms",
    "mae",
    "bias",
    "rmse",
    "p95",
    "mae_unblurred",
    "ao_ms",
    "width",
    "height",
    "pixels",
    "reference_rays",
    "reference_noise_mae",
    "reference_noise_measured",
]

PEER_NAMES = {
    "ssao": "SSAO",
    "hbao": "HBAO",
    "gtao": "GTAO",
    "vbao": "VBAO",
    "vbao+back": "VBAO with the back layer",
    "alchemy": "Alchemy",
    "rtao": "RTAO",
}
OURS = "psrao"  # every label of psrao starts with it, in either march
HIER = MARCH_PREFIX["hierarchical"] + "/"
LINEAR = MARCH_PREFIX["linear"] + "/"
HIER_BACK = MARCH_PREFIX["hierarchical"] + BACK_SUFFIX + "/"
LINEAR_BACK = MARCH_PREFIX["linear"] + BACK_SUFFIX + "/"
LINEAR_PEEL = MARCH_PREFIX["linear"] + PEEL_SUFFIX + "/"
HIER_PEEL = MARCH_PREFIX["hierarchical"] + PEEL_SUFFIX + "/"
EVERY_BUDGET = "at or below at every budget"
MARCH_NAMES = {
    LINEAR: "linear",
    HIER: "hierarchical",
    LINEAR_BACK: "linear, 2 layers",
    HIER_BACK: "hierarchical, 2 layers",
    LINEAR_PEEL: "linear, 3 layers",
    HIER_PEEL: "hierarchical, 3 layers",
}
#: psrao's families in the tables: each march, with one layer and with two
FAMILIES = (LINEAR, HIER, LINEAR_BACK, HIER_BACK, LINEAR_PEEL, HIER_PEEL)


def is_ours(method: str) -> bool:
    return method.startswith(OURS)


#: the peer that traces the whole scene (a BVH on the GPU): the others see only the screen
RAY_TRACER = "rtao"


def screen_space_peers(rows: list[dict]) -> list[dict]:
    return [r for r in rows if not is_ours(r["method"]) and r["method"] != RAY_TRACER]


def family(rows: list[dict], prefix: str) -> list[dict]:
    """The rows of every storage of one march (``psrao/`` or ``psrao-h/``)."""
    return [r for r in rows if r["method"].startswith(prefix)]


# ---------------------------------------------------------------------- pooled passes
#: The passes whose work a configuration's samples, steps, blur and --adaptive leave
#: alone: a scene's configurations that share what does change it (pool_key) do the
#: same work there, so their times of it are measurements of one thing.
POOLED_PASSES = ("triangle_ms", "surface_ms", "back_ms", "hiz_ms")

#: what makes two runs.csv rows one configuration (its blur variants share its passes)
CONFIG_KEY = (
    "scene", "width", "height", "method", "storage", "bits", "march", "layers",
    "adaptive", "back_resolution", "samples", "steps",
)  # fmt: skip


def pool_key(row: dict, field: str) -> tuple:
    """What the work of pass ``field`` depends on in a runs.csv row: the scene, the
    render size and guard band; psrao's storage, its bits and the layer count (with
    the fused back pass the front pass keeps the back layer's candidates), or the peer
    itself; the pyramid also the march."""
    key = (row["scene"], row["width"], row["height"], row.get("guard_band", ""))
    if is_ours(row["method"]):
        # the back layer's grid (--back-resolution; "" in runs before it) changes it too
        key += ("psrao", row["storage"], row["bits"], row["layers"], row.get("back_resolution", ""))
    else:
        key += (row["method"],)
    return key + ((row["march"],) if field == "hiz_ms" else ())


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def pooled(rows: list[dict]) -> list[dict]:
    """``rows`` with each of POOLED_PASSES the median over the distinct configurations
    that share its pool_key, and the frame's sums (the sum of the passes, its rounds'
    min and max, the wall clock) moved by as much; ``sum_pass_pooled_ms`` the new sum.
    Why (docs/bench.md, "Pooled passes"): one configuration's median of three rounds
    still carries the machine's speed at its moments, and a front takes each method's
    cheapest frames, so a method with many cheap configurations is timed by its
    luckiest first pass. On the bunny (run of d1852a3) GTAO's cheapest frame had a
    triangle pass of 35.8 ms, its 40 configurations' median 44.4 ms."""
    first: dict = {}
    for r in rows:
        first.setdefault(tuple(r.get(k) for k in CONFIG_KEY), r)
    pools: dict = defaultdict(list)
    for r in first.values():
        for f in POOLED_PASSES:
            if _finite(r.get(f)):
                pools[f, pool_key(r, f)].append(r[f])
    median = {k: statistics.median(v) for k, v in pools.items()}
    out = []
    for r in rows:
        new = dict(r)
        delta = 0.0
        for f in POOLED_PASSES:
            if _finite(r.get(f)):
                new[f] = median[f, pool_key(r, f)]
                delta += new[f] - r[f]
        for f in ("sum_pass_ms", "sum_pass_min_ms", "sum_pass_max_ms", "frame_ms"):
            if _finite(r.get(f)):
                new[f] = r[f] + delta
        new["sum_pass_pooled_ms"] = new["sum_pass_ms"]
        out.append(new)
    return out


# ---------------------------------------------------------------------- selection
def pareto(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Lower-left front of (time, error) points, by increasing time."""
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def cheapest(rows: list[dict], threshold: float) -> dict | None:
    ok = [r for r in rows if r["mae"] <= threshold]
    return min(ok, key=lambda r: r["sum_pass_ms"]) if ok else None


def best_within(rows: list[dict], budget_ms: float) -> dict | None:
    ok = [r for r in rows if r["sum_pass_ms"] <= budget_ms]
    return min(ok, key=lambda r: r["mae"]) if ok else None


# the blur half-width a configuration's description leaves unsaid (settings.py's default)
DEFAULT_BLUR_RADIUS = Settings().blur_radius
DEFAULT_BLUR_FIT = Settings().blur_fit


def describe(r: dict) -> str:
    """``4x16``: samples x steps; ``4x16 b2`` where the run's blur half-width is not
    the default (Grid.blur_radii), ``4x16 b2 mean`` where its estimate is not either
    (Grid.blur_fits); ``8x16 adaptive`` for psrao's --adaptive."""
    steps = f"x{r['steps']}" if r["steps"] != "" else ""
    adaptive = " adaptive" if r.get("adaptive") in (1, True) else ""
    blur = r.get("blur_radius", "")
    extra = f" b{blur}" if blur not in ("", None, DEFAULT_BLUR_RADIUS) else ""
    fit = r.get("blur_fit", "")
    extra += f" {fit}" if fit not in ("", None, DEFAULT_BLUR_FIT) else ""
    return f"{r['samples']}{steps}{adaptive}{extra}"


def describe_ours(r: dict) -> str:
    """``float, 1x16``: psrao's storage (from the label) and its configuration."""
    return f"{r['method'].split('/', 1)[1]}, {describe(r)}"


def budget_for(rows: list[dict]) -> float:
    """The time budget of the table: the median frame time over all runs (rounded)."""
    t = sorted(r["sum_pass_ms"] for r in rows)
    b = t[len(t) // 2]
    return float(f"{b:.2g}")


def largest_resolution(rows: list[dict]) -> tuple[int, int]:
    return max({(r["width"], r["height"]) for r in rows}, key=lambda x: x[0] * x[1])


# ---------------------------------------------------------------------- the table
def make_table(report, budget_ms: float | None) -> tuple[str, dict]:
    rows = report.rows
    res = largest_resolution(rows)
    rows = [r for r in rows if (r["width"], r["height"]) == res]
    budget = budget_ms if budget_ms is not None else budget_for(rows)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    lines = [
        f"Resolution {res[0]}x{res[1]}; time = sum of the passes ({timing_of(rows[0])}); "
        "configuration = samples x steps "
        f"(for {HIER}*: x the iteration cap). '-': no configuration of the sweep reaches it.",
        "",
    ]
    summary: dict = {"resolution": list(res), "budget_ms": budget, "cells": {}}
    for scene in scenes:
        lines += [
            f"### {scene}",
            "",
            f"| method | MAE <= {THRESHOLDS[0]}: ms (config) | MAE <= {THRESHOLDS[1]}: ms (config) "
            f"| best MAE within {budget:g} ms (config) |",
            "|---|---|---|---|",
        ]
        for method in methods:
            sel = [r for r in rows if r["scene"] == scene and r["method"] == method]
            if not sel:
                continue
            cells = []
            cell_data = {}
            for th in THRESHOLDS:
                c = cheapest(sel, th)
                cells.append(f"{c['sum_pass_ms']:.1f} ({describe(c)})" if c else "-")
                cell_data[f"cheapest_{th}"] = (
                    {"ms": c["sum_pass_ms"], "mae": c["mae"], "config": describe(c)} if c else None
                )
            b = best_within(sel, budget)
            cells.append(f"{b['mae']:.4f} ({describe(b)})" if b else "-")
            cell_data["best_within_budget"] = (
                {"ms": b["sum_pass_ms"], "mae": b["mae"], "config": describe(b)} if b else None
            )
            summary["cells"].setdefault(scene, {})[method] = cell_data
            lines.append(f"| {method} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines), summary


def headline(summary: dict) -> str:
    """One sentence: what accuracy costs for psrao against the best peer."""
    th = THRESHOLDS[0]
    key = f"cheapest_{th}"
    parts = []
    for scene, methods in summary["cells"].items():
        ours = {m: c[key] for m, c in methods.items() if is_ours(m) and c[key]}
        peers = {m: c[key] for m, c in methods.items() if not is_ours(m) and c[key]}
        o = min(ours.items(), key=lambda kv: kv[1]["ms"]) if ours else None
        p = min(peers.items(), key=lambda kv: kv[1]["ms"]) if peers else None
        o_txt = f"{o[0]} {o[1]['ms']:.1f} ms" if o else "psrao never"
        p_txt = f"{p[0]} {p[1]['ms']:.1f} ms" if p else "no peer"
        parts.append(f"{scene}: {o_txt} vs {p_txt}")
    return f"Time to reach MAE <= {th} ({'; '.join(parts)})."


# ---------------------------------------------------------------------- target checks
def front_check(ours: list[dict], peer: list[dict], factor: float = 1.0) -> dict:
    """At every time budget t at which either side has a run: the best MAE of ``ours``
    within t against ``factor`` x the best of ``peer`` within t. Where the peer has a run
    within t and ours has none, ours is not at or below."""
    budgets = sorted({r["sum_pass_ms"] for r in ours + peer})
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
    if not rows or not all(_finite(r.get("triangle_ms")) for r in rows):
        return None
    return min(sum(r[f] for f in POOLED_PASSES if _finite(r.get(f))) for r in rows)


def first_passes_words(ours: list[dict], peer: list[dict]) -> str:
    """ "; its first passes alone A ms, the peer's cheapest frame B ms" where the rows
    have the passes: the budgets below ours' cheapest frame are lost before a direction
    is marched where A alone exceeds B (docs/bench.md, "The checks")."""
    first = first_passes_ms(ours)
    if first is None:
        return ""
    cheapest = min(r["sum_pass_ms"] for r in peer)
    return f"; its first passes alone {first:.1f} ms, the peer's cheapest frame {cheapest:.1f} ms"


def _timed(rows: list[dict], key: str) -> list[dict]:
    """``rows`` with ``key`` as the time the checks read (their ``sum_pass_ms``)."""
    return [{**r, "sum_pass_ms": r[key]} for r in rows]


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
    ours_fast, ours_slow = _timed(ours, keys[0]), _timed(ours, keys[1])
    peer_fast, peer_slow = _timed(peer, keys[0]), _timed(peer, keys[1])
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
        return family(sel, LINEAR_BACK) + family(sel, HIER_BACK)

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


def back_pass_note(row: dict) -> str:
    """The back pass a hidden-geometry variant ran, after its name (none: one layer)."""
    return f" ({row['back_pass']} back pass)" if row.get("back_pass") else ""


def hidden_markdown(rows: list[dict]) -> list[str]:
    """What the guard band and the layers behind the front cost, per scene (issue 11)."""
    if not rows:
        return []
    lines = [
        "## What the guard band and the layers behind the front cost",
        "",
        "psrao, linear march, packed32, per scene at the table's resolution; guard band "
        "in texels per side; with the fused back pass (auto from one triangle per render "
        "pixel) the back layer's cost is in the triangle and surface passes. "
        + (
            f"The variants are measured in turn, {rows[0]['rounds']} times: each time "
            "is the median of the rounds' medians of frames, [min .. max] over the rounds."
            if "rounds" in rows[0]
            else "Each time is the median of the timed frames (one round)."
        ),
        "",
        "| scene | variant | guard band | triangle ms | surface ms | back, back_surface, peel ms "
        "| AO ms | sum of passes ms | GPU memory MiB |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]

    def ms(r, key):
        lo_hi = r.get(key.replace("_ms", "_range_ms"))
        spread = f" [{lo_hi[0]:.1f} .. {lo_hi[1]:.1f}]" if lo_hi and r[key] else ""
        return f"{r[key]:.1f}{spread}"

    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['variant']}{back_pass_note(r)} | {r['guard_band']} | "
            f"{ms(r, 'triangle_ms')} | "
            f"{ms(r, 'surface_ms') if 'surface_ms' in r else '-'} | "
            f"{ms(r, 'back_ms')} | {ms(r, 'ao_ms')} | {ms(r, 'sum_pass_ms')} | "
            f"{r['gpu_memory_bytes'] / 2**20:.2f} |"
        )
    return [*lines, ""]


#: how the verdicts' second reading (spread_check) is meant
SPREAD_WORDS = (
    "Each verdict is read twice: as measured (each configuration at the median of its "
    "rounds), and against the rounds' spread: 'above' counts the budgets where psrao, "
    "every configuration at its fastest round, is still above the peer at its slowest "
    "(decided against psrao by this run), 'at or below' those where psrao at its slowest "
    "is at or below the peer at its fastest (decided for it); the rest lie within the "
    'machine\'s timing spread (docs/bench.md, "Run to run").'
)


def checks_markdown(checks: dict) -> list[str]:
    lines = ["## Checks against the targets of issue 10", ""]
    pc = checks.get("pareto", {})
    if pc:
        lines += [
            "Pareto check: at each time budget at which either has a run, the best MAE of "
            "each psrao march (all its storages) within it against each peer's within it.",
            "",
            SPREAD_WORDS,
            "",
            "| scene | march | peer | verdict |",
            "|---|---|---|---|",
        ]
        for scene, marches in pc.items():
            for march, peers in marches.items():
                for peer, c in peers.items():
                    lines.append(f"| {scene} | {march} | {peer} | {c['verdict']} |")
        lines.append("")
    mc = checks.get("march", {})
    if mc:
        lines += [
            "March check: at each time budget at which either has a run, the best MAE of "
            "the hierarchical march (all its storages) within it against the linear "
            "march's, with the same layer count.",
            "",
            "| scene | layers | hierarchical against linear |",
            "|---|---|---|",
        ]
        for scene, by_layers in mc.items():
            for layers, c in by_layers.items():
                lines.append(f"| {scene} | {layers} | {c['verdict']} |")
        lines.append("")
    d = checks.get("density")
    if d:
        lines += [
            f"Density sweep: best MAE (over the steps) at the coarsest "
            f"({d['coarsest_triangles']:,} triangles) and the finest "
            f"({d['finest_triangles']:,}) tessellation.",
            "",
            "| method | coarsest | finest | change | within 0.01 |",
            "|---|---|---|---|---|",
        ]
        for m, c in d["methods"].items():
            lines.append(
                f"| {m} | {c['coarsest']['mae']:.4f} ({c['coarsest']['config']}) | "
                f"{c['finest']['mae']:.4f} ({c['finest']['config']}) | {c['change']:+.4f} | "
                f"{'yes' if c['within_0.01'] else 'no'} |"
            )
        lines.append("")
    t = checks.get("thin")
    if t:
        o, p = t["psrao-h"], t["best_peer"]
        o_txt = f"{o['mae']:.4f} ({o['method']}, {o['config']})" if o else "no run"
        p_txt = f"{p['mae']:.4f} ({p['method']}, {p['config']})" if p else "no run"
        lines += [
            f"thin, within {t['budget_ms']:g} ms: psrao-h {o_txt} against the best "
            f"screen-space peer {p_txt}: {'at most' if t['at_most_half'] else 'more than'} 0.5x.",
            "",
        ]
        if "fronts" in t:  # summaries written before 2026-12-22 have no fronts
            lines += [
                f"thin at every budget, psrao-h against 0.5x that peer: {t['fronts']['verdict']}.",
                "",
            ]
    c = checks.get("cost")
    if c:
        lines += [
            f"Cost, default scene at {c['resolution'][0]}x{c['resolution'][1]}, "
            f"{c['samples']} directions: AO pass {c['hierarchical']['ao_ms']:.1f} ms "
            f"hierarchical (cap {c['hierarchical']['cap']}) against "
            f"{c['linear']['ao_ms']:.1f} ms linear ({c['linear']['steps']} steps): ratio "
            f"{c['ratio']:.2f} ({'at most' if c['at_most_1.5'] else 'more than'} 1.5)"
            + (f"; the two in turn, medians of {c['rounds']} rounds." if c["rounds"] > 1 else "."),
            "",
        ]
    tri = checks.get("triangles", {}).get("hierarchical_over_linear", {})
    for m, by_count in tri.items():
        ratios = ", ".join(f"{n:,}: {x:.2f}" for n, x in sorted(by_count.items()))
        lines += [f"Triangle sweep, AO time of {m} over the linear march's: {ratios}.", ""]
    return [
        *lines,
        *layers_markdown(checks.get("layers") or {}),
        *hidden_markdown(checks.get("hidden") or []),
    ]


def layers_markdown(c: dict) -> list[str]:
    """The section of issue 11's accuracy targets (layer_checks)."""
    if not c:
        return []
    lines = [
        "## Checks against the targets of issue 11",
        "",
        "psrao with two layers: both marches, every storage.",
        "",
        SPREAD_WORDS,
        "",
    ]
    if "default_half_gtao" in c:
        v = c["default_half_gtao"]["verdict"]
        lines += [f"default, at most 0.5x GTAO's MAE at equal time: {v}.", ""]
    if "default_half_gtao_peel" in c:
        v = c["default_half_gtao_peel"]["verdict"]
        e = c["default_half_gtao_either"]["verdict"]
        lines += [
            f"default, the same with three layers: {v}; with two or three: {e}.",
            "",
        ]
    if "thin_no_halo" in c:
        t, w = c["thin_no_halo"], c["thin_no_halo"]["worst"]
        lines += [
            f"thin, each of {t['configurations']} two-layer configurations against the same "
            f"with one layer: at worst {w['method']} {w['config']}, {w['two_layers']:.4f} "
            f"against {w['one_layer']:.4f}: {'at most' if t['ok'] else 'more than'} 0.002 "
            "worse.",
            "",
        ]
        if "darkest" in t:
            k = t["darkest"]
            lines += [
                f"thin, the pair the second layer darkens most (bias): {k['method']} "
                f"{k['config']}, {k['two_layers_bias']:+.4f} against {k['one_layer_bias']:+.4f}.",
                "",
            ]
    for scene, peers in c.get("fronts", {}).items():
        for peer, f in peers.items():
            lines.append(f"{scene}, against {_peer(peer)}'s front: {f['verdict']}.")
        lines.append("")
    return lines


# ---------------------------------------------------------------------- README section
def _peer(method: str) -> str:
    return PEER_NAMES.get(method, method)


def _scene_name(scene: str, rows: list[dict]) -> str:
    if scene == "thin":
        return "thin (pole before a wall)"
    if scene == "bunny":
        return f"bunny ({rows[0]['triangles']:,} triangles)"
    return scene


def readme_section(report, summary: dict, checks: dict, grid_name: str, machine: str) -> str:
    """The README's "What accuracy costs in time" section, generated from this run."""
    res = tuple(summary["resolution"])
    budget = summary["budget_ms"]
    rows = [r for r in report.rows if (r["width"], r["height"]) == res]
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    storages = sorted({r["method"].split("/", 1)[1] for r in rows if is_ours(r["method"])})
    marches = [MARCH_NAMES[p] for p in (LINEAR, HIER) if family(rows, p)]
    back = ", each also with the back layer" if family(rows, LINEAR_BACK) else ""
    if family(rows, LINEAR_PEEL) and family(rows, HIER_PEEL):
        back += " and with the peel layer"
    elif family(rows, LINEAR_PEEL):
        back += " (the linear one also with the peel layer)"
    if any(r.get("adaptive") in (1, True) for r in rows):
        back += " (the layered ones also with `--adaptive`)"
    present = [m for m in PEER_NAMES if any(r["method"] == m for r in rows)]
    names = [
        "a BVH ray tracer on the GPU (RTAO)" if m == RAY_TRACER else PEER_NAMES[m] for m in present
    ]
    peer_list = _join(names) if names else "no peer"
    blurs = _blur_sweep(report.rows)
    text = [
        "## What accuracy costs in time",
        "",
        f"`psrao bench` sweeps methods (psrao with the {' and the '.join(marches)} march "
        f"in {len(storages)} storage variants{back}, {peer_list}, all in this renderer over "
        f"the same first pass) x samples x steps{blurs} "
        f"x {_n(len({(r['width'], r['height']) for r in report.rows}), 'resolution')} x "
        f"{_n(len(scenes), 'scene')}, plus a density sweep (one hemisphere bowl at "
        f"{_n(len({r['triangles'] for r in report.density_rows}), 'tessellation')}), "
        "and measures "
        f"each against an Embree ground truth (`psrao reference`, "
        f"{rows[0]['reference_rays'] if rows else '?'} rays per pixel). Grid `{grid_name}`: "
        f"{summary['seconds']:.0f} s on {machine} ([docs/bench.md](docs/bench.md), data in "
        f"`docs/figures/bench_*`).",
        "",
        f"**In one sentence:** {accuracy_sentence(rows, scenes, budget, res)}",
        "",
        "![error versus time](docs/figures/bench_error_vs_time.png)",
        "",
    ]
    if report.triangle_rows:
        text += [
            triangle_sentence(report.triangle_rows),
            "",
            "![AO pass time versus triangles](docs/figures/bench_ao_time_vs_triangles.png)",
            "",
        ]
    if report.density_rows:
        text += [
            density_sentence(report.density_rows, checks.get("density", {})),
            "",
            "![error versus triangles](docs/figures/bench_error_vs_triangles.png)",
            "",
        ]
    text += [
        f"| scene ({res[0]}x{res[1]}) | march | psrao: MAE <= {THRESHOLDS[0]} | "
        f"psrao: MAE <= {THRESHOLDS[1]} | best screen-space peer within {budget:g} ms | "
        f"RTAO within {budget:g} ms | psrao within {budget:g} ms |",
        "|---|---|---|---|---|---|---|",
    ]
    for scene in scenes:
        sel = [r for r in rows if r["scene"] == scene]
        bp = best_within(screen_space_peers(sel), budget)
        bt = best_within([r for r in sel if r["method"] == RAY_TRACER], budget)
        for prefix in FAMILIES:
            ours = family(sel, prefix)
            if not ours:
                continue
            cells = []
            for th in THRESHOLDS:
                c = cheapest(ours, th)
                cells.append(f"{c['sum_pass_ms']:.1f} ms ({describe_ours(c)})" if c else "-")
            bo = best_within(ours, budget)
            cells.append(f"{_peer(bp['method'])} {bp['mae']:.4f}" if bp else "-")
            cells.append(f"{bt['mae']:.4f}" if bt else "-")
            if bo is None:
                cells.append("-")
            elif bp is None or bo["mae"] <= bp["mae"]:
                cells.append(f"**{bo['mae']:.4f}**")
            else:
                cells.append(f"{bo['mae']:.4f}")
            text.append(
                f"| {_scene_name(scene, sel)} | {MARCH_NAMES[prefix]} | " + " | ".join(cells) + " |"
            )
    text += ["", "Bold: psrao at least as accurate as every screen-space peer within the budget."]
    cost = checks.get("cost")
    if cost and cost.get("ratio") is not None:
        w, h = cost["resolution"]
        text += [
            "",
            f"What the hierarchical march costs: the default scene's AO pass at {w}x{h}, "
            f"{cost['samples']} directions, takes {cost['hierarchical']['ao_ms']:.1f} ms with "
            f"the hierarchical march (cap {cost['hierarchical']['cap']}) against "
            f"{cost['linear']['ao_ms']:.1f} ms with the linear march "
            f"({cost['linear']['steps']} steps), {cost['ratio']:.2f}x, in the same run.",
        ]
    text += ["", "The full table, for every method, is in [docs/bench.md](docs/bench.md).", ""]
    return "\n".join(text)


def _blur_sweep(rows: list[dict]) -> str:
    """The blurs the grid measured, for the readme: each estimate with its half-widths."""
    by_fit: dict[str, set[int]] = {}
    for r in rows:
        if r.get("blur_radius", "") != "":
            by_fit.setdefault(r["blur_fit"], set()).add(int(r["blur_radius"]))
    if sum(len(v) for v in by_fit.values()) < 2:
        return ""
    each = [f"{f} at {', '.join(map(str, sorted(v)))}" for f, v in sorted(by_fit.items())]
    return f" x blurs (estimate at half-widths: {'; '.join(each)})"


def _n(k: int, noun: str) -> str:
    return f"{k} {noun}{'' if k == 1 else 's'}"


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def accuracy_sentence(rows: list[dict], scenes: list[str], budget: float, res) -> str:
    """Where psrao is at least as accurate as the best screen-space peer within the
    budget, where not, where the ray tracer beats both, and who reaches MAE <= 0.02 first."""
    better, worse, traced, first_ours, first_peer, nobody = [], [], [], [], [], []
    for scene in scenes:
        sel = [r for r in rows if r["scene"] == scene]
        ours = [r for r in sel if is_ours(r["method"])]
        peers = screen_space_peers(sel)
        o, p = best_within(ours, budget), best_within(peers, budget)
        t = best_within([r for r in sel if r["method"] == RAY_TRACER], budget)
        if o and p:
            txt = f"{scene} ({o['method']} {o['mae']:.4f} vs {_peer(p['method'])} {p['mae']:.4f})"
            (better if o["mae"] <= p["mae"] else worse).append(txt)
        if o and t and t["mae"] < o["mae"] and (p is None or t["mae"] < p["mae"]):
            traced.append(f"{scene} ({t['mae']:.4f})")
        every = [r for r in sel if not is_ours(r["method"])]
        co, cp = cheapest(ours, THRESHOLDS[1]), cheapest(every, THRESHOLDS[1])
        if co and (cp is None or co["sum_pass_ms"] <= cp["sum_pass_ms"]):
            vs = f"{_peer(cp['method'])} {cp['sum_pass_ms']:.1f} ms" if cp else "no peer at all"
            first_ours.append(f"{scene} ({co['method']} {co['sum_pass_ms']:.1f} ms vs {vs})")
        elif cp:
            vs = f"psrao {co['sum_pass_ms']:.1f} ms" if co else "psrao never"
            first_peer.append(f"{scene} ({_peer(cp['method'])} {cp['sum_pass_ms']:.1f} ms vs {vs})")
        else:
            nobody.append(scene)
    parts = []
    if better:
        parts.append(f"psrao is at least as accurate as every screen-space peer on {_join(better)}")
    if worse:
        who = "and " if better else "psrao is "
        parts.append(f"{who}less accurate than the best screen-space peer on {_join(worse)}")
    head = f"within {budget:g} ms per frame at {res[0]}x{res[1]}, " + ", ".join(parts)
    tail = []
    if traced:
        tail.append(
            f"the GPU ray tracer, which sees the whole scene, beats both on {_join(traced)}"
        )
    if first_ours:
        tail.append(f"psrao reaches MAE <= {THRESHOLDS[1]} first on {_join(first_ours)}")
    if first_peer:
        it = "it" if first_ours else f"MAE <= {THRESHOLDS[1]}"
        tail.append(f"a peer reaches {it} first on {_join(first_peer)}")
    if nobody:
        tail.append(f"nothing reaches MAE <= {THRESHOLDS[1]} on {_join(nobody)}")
    return head + ("; " + "; ".join(tail) if tail else "") + "."


def triangle_sentence(rows: list[dict]) -> str:
    lo, hi = min(r["triangles"] for r in rows), max(r["triangles"] for r in rows)
    r0 = rows[0]

    def span(method: str, key: str = "ao_ms") -> tuple[float, float] | None:
        a = [r[key] for r in rows if r["method"] == method and r["triangles"] == lo]
        b = [r[key] for r in rows if r["method"] == method and r["triangles"] == hi]
        return (a[0], b[0]) if a and b else None

    parts = []
    for label in (LINEAR + "packed32", HIER + "packed32"):
        s = span(label)
        if s:
            st = next(r["steps"] for r in rows if r["method"] == label)
            what = f"cap {st}" if label.startswith(HIER) else f"{st} steps"
            name = MARCH_NAMES[label.split("/")[0] + "/"]
            parts.append(
                f"{name} march ({what}) {s[0]:.1f} ms at {lo:,} triangles, {s[1]:.1f} ms at {hi:,}"
            )
    head = (
        f"psrao's AO pass (packed, 32 bits; {r0['width']}x{r0['height']}, "
        f"{r0['samples']} directions) takes, with the " + "; with the ".join(parts)
        if parts
        else f"At {r0['width']}x{r0['height']}, {r0['samples']} samples"
    )
    extra = []
    for method, key, name in (
        ("rtao", "ao_ms", "the GPU ray tracer"),
        ("gtao", "triangle_ms", "the raster pass"),
    ):
        s = span(method, key)
        if s:
            extra.append(f"{name} from {s[0]:.1f} to {s[1]:.1f} ms")
    return head + (f"; {_join(extra)}" if extra else "") + "."


def density_sentence(rows: list[dict], d: dict) -> str:
    r0 = rows[0]
    parts = [
        f"{m} {c['coarsest']['mae']:.4f} -> {c['finest']['mae']:.4f}"
        for m, c in d.get("methods", {}).items()
        if is_ours(m) or m == "gtao"
    ]
    return (
        f"On a hemisphere bowl seen from inside (every occluder on screen; "
        f"{r0['width']}x{r0['height']}, {r0['samples']} directions, best MAE over the steps), "
        f"from {d['coarsest_triangles']:,} to {d['finest_triangles']:,} triangles the MAE goes: "
        + "; ".join(parts)
        + "."
    )


# ---------------------------------------------------------------------- plots
def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: Path) -> None:
    """Every plot's last step: lay it out, write the PNG, free the figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _colors(plt, methods: list[str]) -> dict:
    """One colour per method, shared by the two marches of one psrao storage."""
    cmap = plt.get_cmap("tab10")
    base = {
        m: m.replace(HIER, LINEAR).replace(BACK_SUFFIX, "").replace(PEEL_SUFFIX, "")
        for m in methods
    }
    index = {b: i for i, b in enumerate(dict.fromkeys(base.values()))}
    return {m: cmap(index[base[m]] % 10) for m in methods}


def _style(method: str) -> dict:
    """Hierarchical psrao dashed, so the two marches of one storage read as a pair; the
    back layer thicker, the peel layer dotted."""
    style = {"ls": "--"} if method.startswith((HIER, HIER_BACK)) else {}
    if PEEL_SUFFIX in method:
        return {"ls": "-." if method.startswith(HIER_PEEL) else ":", "lw": 2.6}
    return {**style, "lw": 2.6} if BACK_SUFFIX in method else style


def _log_x(ax) -> None:
    """A log time axis labelled at 1, 2 and 5 of each decade in plain numbers: the
    default labels every minor tick on axes that span less than a decade, and on a
    narrow panel they run into each other."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def plot_error_vs_time(report, path: Path) -> None:
    plt = _pyplot()
    rows = report.rows
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    res_all = sorted({(r["width"], r["height"]) for r in rows}, key=lambda x: x[0] * x[1])
    colors = _colors(plt, methods)
    fig, axes = plt.subplots(
        len(res_all), len(scenes), figsize=(4.2 * len(scenes), 3.6 * len(res_all)), squeeze=False
    )
    for i, res in enumerate(res_all):
        for j, scene in enumerate(scenes):
            ax = axes[i][j]
            for m in methods:
                sel = [
                    r
                    for r in rows
                    if r["scene"] == scene and r["method"] == m and (r["width"], r["height"]) == res
                ]
                if not sel:
                    continue
                pts = [(r["sum_pass_ms"], r["mae"]) for r in sel]
                ax.scatter(*zip(*pts, strict=True), s=9, color=colors[m], alpha=0.35)
                front = pareto(pts)
                ax.step(
                    *zip(*front, strict=True),
                    where="post",
                    color=colors[m],
                    label=m,
                    **{"lw": 1.6, **_style(m)},
                )
            for th in THRESHOLDS:
                ax.axhline(th, color="grey", lw=0.6, ls=":")
            _log_x(ax)
            ax.set_yscale("log")
            ax.set_title(f"{scene}, {res[0]}x{res[1]}", fontsize=9)
            ax.set_xlabel("frame time, sum of passes (ms)", fontsize=8)
            ax.set_ylabel("MAE vs reference", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=6, loc="upper right")
    fig.suptitle(
        "Error versus time (dots: every run; lines: each method's Pareto front; "
        "dashed: psrao's hierarchical march)",
        fontsize=10,
    )
    _save(plt, fig, path)


def plot_triangles(report, path: Path) -> None:
    plt = _pyplot()
    rows = report.triangle_rows
    methods = list(dict.fromkeys(r["method"] for r in rows))
    colors = _colors(plt, methods)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for m in methods:
        sel = sorted((r["triangles"], r["ao_ms"]) for r in rows if r["method"] == m)
        ax.plot(*zip(*sel, strict=True), marker="o", label=m, color=colors[m], **_style(m))
    sel = sorted({(r["triangles"], r["triangle_ms"]) for r in rows if r["method"] == "gtao"})
    if sel:
        ax.plot(*zip(*sel, strict=True), ls=":", color="grey", label="raster pass (triangle-id)")
    r0 = rows[0]
    caps = sorted({r["steps"] for r in rows if r["method"].startswith(HIER)})
    cap_txt = f"; {HIER}*: cap {', '.join(map(str, caps))}" if caps else ""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("triangles")
    ax.set_ylabel("AO pass time (ms)")
    ax.set_title(
        f"AO pass time vs triangle count ({r0['width']}x{r0['height']}, "
        f"{r0['samples']} samples x {r0['steps']} steps{cap_txt})",
        fontsize=9,
    )
    ax.legend(fontsize=7)
    _save(plt, fig, path)


def plot_density(report, path: Path) -> None:
    """MAE versus the bowl's triangle count, one line per method and steps."""
    plt = _pyplot()
    rows = report.density_rows
    methods = list(dict.fromkeys(r["method"] for r in rows))
    colors = _colors(plt, methods)
    fig, ax = plt.subplots(figsize=(6.8, 4.4))
    for m in methods:
        steps = list(dict.fromkeys(r["steps"] for r in rows if r["method"] == m))
        for k, st in enumerate(steps):
            sel = sorted(
                (r["triangles"], r["mae"]) for r in rows if r["method"] == m and r["steps"] == st
            )
            label = f"{m} x{st}" if st != "" else m
            style = {"ls": ("-", "-.", ":")[k % 3]}
            if m.startswith(HIER):
                style = {"ls": ("--", (0, (6, 2, 1, 2)), ":")[k % 3]}
            ax.plot(
                *zip(*sel, strict=True),
                marker="os^v"[k % 4],
                ms=4,
                color=colors[m],
                label=label,
                **style,
            )
    r0 = rows[0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("triangles of the hemisphere bowl")
    ax.set_ylabel("MAE vs reference")
    ax.set_title(
        f"Error vs tessellation, bowl seen from inside ({r0['width']}x{r0['height']}, "
        f"{r0['samples']} directions)",
        fontsize=9,
    )
    ax.legend(fontsize=6, ncol=2)
    _save(plt, fig, path)


# ---------------------------------------------------------------------- files
def _parse(v: str):
    """A CSV cell back as csv_bytes wrote it: an int, a float, or the text ('' stays '')."""
    for kind in (int, float):
        try:
            return kind(v)
        except ValueError:
            pass
    return v


def timing_of(row: dict) -> str:
    """How a runs.csv row's times were taken (runner.retimed), in words."""
    frames, rounds = row["frames"], row.get("rounds") or 1
    each = f"{frames} frame{'s' if frames != 1 else ''} after a warm-up"
    if rounds == 1:
        out = f"median of {each}"
    else:
        out = f"median over {rounds} rounds minutes apart, each the median of {each}"
    if "sum_pass_pooled_ms" in row:
        out += (
            "; the triangle, surface, back and pyramid passes pooled: the median over the "
            "configurations that share their work"
        )
    return out


def parse_csv(text: str) -> list[dict]:
    return [{k: _parse(v) for k, v in r.items()} for r in csv.DictReader(io.StringIO(text))]


def read_csv(path, missing_ok: bool = False) -> list[dict]:
    """The rows of a run's CSV file ([] for a sweep the run skipped, when missing_ok)."""
    path = Path(path)
    if missing_ok and not path.exists():
        return []
    return parse_csv(path.read_text())


def density_from_csv(rows: list[dict]) -> list[dict]:
    """density.csv's rows as the checks read them: its "ms" is the sum of the passes."""
    return _timed(rows, "ms")


def round_trip(report):
    """``report`` with its rows as the CSV files hold them (numbers to 6 digits)."""
    from dataclasses import replace

    def again(rows, fields):
        return parse_csv(csv_bytes(rows, fields).decode())

    return replace(
        report,
        rows=again(report.rows, CSV_FIELDS),
        triangle_rows=again(report.triangle_rows, TRIANGLE_FIELDS),
        density_rows=density_from_csv(again(report.density_rows, DENSITY_FIELDS)),
    )


def csv_bytes(rows: list[dict], fields: list[str]) -> bytes:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue().encode()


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

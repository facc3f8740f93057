"""What the rows say in words and files: the table and its headline, the checks'
section, the README section and its sentences, and the CSV files (read back by
--report-from). The numbers come from fronts.py and checks.py; the plots from
plots.py. Reads the rows of runner.Report only."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from .fronts import (
    FAMILIES,
    HIER,
    HIER_BACK,
    HIER_PEEL,
    LINEAR,
    LINEAR_BACK,
    LINEAR_PEEL,
    RAY_TRACER,
    SLICES,
    SLICES_BACK,
    best_within,
    budget_for,
    cheapest,
    describe,
    describe_ours,
    family,
    is_ours,
    largest_resolution,
    screen_space_peers,
    timed_as,
)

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
    "ao_resolution",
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
MARCH_NAMES = {
    LINEAR: "linear",
    HIER: "hierarchical",
    LINEAR_BACK: "linear, 2 layers",
    HIER_BACK: "hierarchical, 2 layers",
    LINEAR_PEEL: "linear, 3 layers",
    HIER_PEEL: "hierarchical, 3 layers",
    SLICES: "slices",
    SLICES_BACK: "slices, 2 layers",
}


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
    if family(rows, SLICES) or family(rows, SLICES_BACK):
        back += ", and the slice estimator (`--estimator slices`) with one and two layers"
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
    return timed_as(rows, "ms")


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

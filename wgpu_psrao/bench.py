"""``psrao bench [--quick]``: what accuracy costs in time, for psrao and its peers.

For every scene x resolution the bench renders a reference (Embree, the whole
scene, wgpu_psrao.reference_cli.reference_for_renderer, at the exact surface of
a triangle-id render), then sweeps methods x samples x steps x storage. Each
configuration is rendered ``1 + FRAMES`` times with every pass forced to run
(the first frame is the warm-up: pipeline creation, LLVM compilation); the time
of each pass is the median over the timed frames of its submit + wait on the
CPU clock (FrameResult.wall_ms), checked against the wall clock of the whole
``render()`` call. The error is that of the final AO (blurred when the scene
blurs) against the reference over the pixels both cover.

Outputs (default folder ``bench-out/``, documented in docs/bench.md):
``runs.csv`` (every run), ``triangles.csv`` (the triangle-count sweep),
``error_vs_time.png``, ``ao_time_vs_triangles.png``, ``table.md`` and
``summary.json`` (the headline numbers, the device, the timing check).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InputError

FRAMES = 5
REFERENCE_RAYS = 1024
THRESHOLDS = (0.05, 0.02)
BUNNY = Path("/usr/share/glmark2/models/bunny.obj")

#: bits per axis for the packed storage, by total bits per vertex
PACKED_BITS = {8: (3, 3, 2), 16: (6, 5, 5), 32: (11, 11, 10)}


@dataclass(frozen=True)
class Grid:
    scenes: tuple[str, ...]
    resolutions: tuple[tuple[int, int], ...]
    methods: tuple[str, ...]
    samples: tuple[int, ...]
    steps: tuple[int, ...]
    storages: tuple[str, ...]  # psrao storage keys: packed8/16/32, float, triangle-id
    triangle_counts: tuple[int, ...]
    sweep_samples: int = 16
    sweep_steps: int = 16
    sweep_size: tuple[int, int] = (96, 72)
    frames: int = FRAMES
    reference_rays: int = REFERENCE_RAYS


ALL_METHODS = ("psrao", "ssao", "hbao", "gtao", "alchemy", "rtao")
SCENES = ("default", "thin", "open", "bunny")

FULL = Grid(
    scenes=SCENES,
    resolutions=((96, 72), (192, 144)),
    methods=ALL_METHODS,
    samples=(1, 4, 16, 64),
    steps=(1, 4, 16, 32),
    storages=("packed8", "packed16", "packed32", "float", "triangle-id"),
    triangle_counts=(1_000, 10_000, 100_000, 300_000, 1_000_000),
)
QUICK = Grid(
    scenes=SCENES,
    resolutions=((48, 36), (80, 60)),
    methods=ALL_METHODS,
    samples=(4, 16),
    steps=(4, 16),
    storages=("packed8", "packed16", "packed32", "float", "triangle-id"),
    triangle_counts=(1_000, 10_000, 100_000),
    sweep_size=(80, 60),
)
TINY = Grid(
    scenes=("thin",),
    resolutions=((24, 18), (32, 24)),
    methods=ALL_METHODS,
    samples=(4,),
    steps=(4,),
    storages=("packed32", "triangle-id"),
    triangle_counts=(1_000, 4_000),
    sweep_samples=4,
    sweep_steps=4,
    sweep_size=(32, 24),
    frames=5,
    reference_rays=64,
)
GRIDS = {"full": FULL, "quick": QUICK, "tiny": TINY}

CSV_FIELDS = [
    "scene",
    "triangles",
    "width",
    "height",
    "method",
    "storage",
    "bits",
    "samples",
    "steps",
    "frames",
    "triangle_ms",
    "surface_ms",
    "ao_ms",
    "blur_ms",
    "sum_pass_ms",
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
]


@dataclass
class Config:
    method: str
    storage: str  # settings storage mode
    bits: tuple[int, int, int]
    samples: int
    steps: int

    @property
    def label(self) -> str:
        if self.method != "psrao":
            return self.method
        if self.storage == "packed":
            return f"psrao/packed{sum(self.bits)}"
        return f"psrao/{self.storage}"


@dataclass
class Report:
    rows: list[dict] = field(default_factory=list)
    triangle_rows: list[dict] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)


# ---------------------------------------------------------------------- configs
def uses_steps(method: str) -> bool:
    from .passes import AO_PASSES

    return getattr(AO_PASSES[method], "uses_steps", True)


def configs(grid: Grid) -> list[Config]:
    """Every configuration of one scene and resolution (steps only where a method reads them)."""
    out = []
    for method in grid.methods:
        if method == "psrao":
            storages = grid.storages
        else:
            storages = ("triangle-id",)  # exact G-buffer at the cheapest storage
        steps = grid.steps if uses_steps(method) else (grid.steps[0],)
        for key in storages:
            if key.startswith("packed"):
                storage, bits = "packed", PACKED_BITS[int(key.removeprefix("packed"))]
            else:
                storage, bits = key, (11, 11, 10)
            for samples in grid.samples:
                for st in steps:
                    out.append(Config(method, storage, bits, samples, st))
    return out


def scene_path(name: str) -> Path:
    return Path(str(resources.files("wgpu_psrao.scenes").joinpath(f"{name}.toml")))


# ---------------------------------------------------------------------- metrics
def ssim_masked(a: np.ndarray, b: np.ndarray, mask: np.ndarray, sigma: float = 1.5) -> float:
    """Mean SSIM (Wang, Bovik, Sheikh, Simoncelli 2004; Gaussian window, sigma 1.5,
    data range 1) over the masked pixels; the images are 1 off the mask."""
    from scipy.ndimage import gaussian_filter

    x = np.where(mask, a, 1.0).astype(np.float64)
    y = np.where(mask, b, 1.0).astype(np.float64)
    c1, c2 = 0.01**2, 0.03**2

    def g(z):
        return gaussian_filter(z, sigma, mode="nearest", truncate=3.5)

    mx, my = g(x), g(y)
    vx = g(x * x) - mx * mx
    vy = g(y * y) - my * my
    cxy = g(x * y) - mx * my
    s = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
    return float(s[mask].mean()) if mask.any() else 1.0


def errors(ao: np.ndarray, ref: np.ndarray, mask: np.ndarray) -> dict:
    e = (ao.astype(np.float64) - ref.astype(np.float64))[mask]
    if e.size == 0:
        return {"mae": 0.0, "rmse": 0.0, "bias": 0.0, "p95": 0.0, "ssim": 1.0}
    return {
        "mae": float(np.abs(e).mean()),
        "rmse": float(np.sqrt((e * e).mean())),
        "bias": float(e.mean()),
        "p95": float(np.percentile(np.abs(e), 95)),
        "ssim": ssim_masked(ao, ref, mask),
    }


# ---------------------------------------------------------------------- timing
def timed_frames(renderer, settings, frames: int, outputs=("ao",)) -> dict:
    """Warm-up + ``frames`` renders with every pass forced; medians per pass.

    ``sum_pass_ms`` is the median over frames of the sum of the passes' submit +
    wait times, ``frame_ms`` the median wall clock of the whole render() call
    measured here, around it; their gap is the CPU work between submissions.
    """
    per_pass: dict[str, list[float]] = {}
    sums, walls, stamps = [], [], []
    for i in range(frames + 1):
        renderer.invalidate()  # force every pass to run (see docs/bench.md)
        t0 = time.perf_counter()
        frame = renderer.render(settings=settings, outputs=outputs, submit="pass")
        wall = (time.perf_counter() - t0) * 1e3
        if i == 0:
            continue
        for name, ms in frame.wall_ms.items():
            per_pass.setdefault(name, []).append(ms)
        sums.append(sum(frame.wall_ms.values()))
        walls.append(wall)
        stamps.append(renderer.last_timestamps_ms.get("ao", float("nan")))
    med = {name: statistics.median(v) for name, v in per_pass.items()}
    return {
        "passes": med,
        "sum_pass_ms": statistics.median(sums),
        "frame_ms": statistics.median(walls),
        "timestamp_ao_ms": statistics.median(stamps) if stamps else float("nan"),
    }


# ---------------------------------------------------------------------- the sweep
def run_scene(name, grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    from .reference_cli import reference_for_renderer
    from .renderer import Renderer
    from .scene import load_scene

    scene = load_scene(scene_path(name))
    base = scene.render_settings()
    renderer = None
    for w, h in grid.resolutions:
        t0 = time.perf_counter()
        s_ref = base.replace(width=w, height=h, method="gtao", storage="triangle-id", seed=0)
        if renderer is None:
            renderer = Renderer(scene, s_ref)
        renderer.render(settings=s_ref, outputs=("ao", "surface"))
        ref, ref_mask = reference_for_renderer(renderer, s_ref, rays=grid.reference_rays, seed=1)
        ref_noise = (
            float(ref.stderr[ref_mask].mean() * math.sqrt(2 / math.pi)) if ref_mask.any() else 0.0
        )
        log(
            f"{name} {w}x{h}: {scene.triangle_count} triangles, reference {grid.reference_rays} "
            f"rays in {time.perf_counter() - t0:.1f} s (noise MAE ~{ref_noise:.4f})"
        )
        for cfg in configs(grid):
            s = base.replace(
                width=w,
                height=h,
                method=cfg.method,
                storage=cfg.storage,
                bits=cfg.bits,
                samples=cfg.samples,
                steps=cfg.steps,
            )
            t = timed_frames(renderer, s, grid.frames, outputs=("ao", "surface"))
            mask, _, _ = renderer.surface()
            m = mask & ref_mask
            blurred = "blur_x" in t["passes"]
            final = renderer.ao(blurred=blurred)
            err = errors(final, ref.ao, m)
            raw = errors(renderer.ao(), ref.ao, m)["mae"] if blurred else err["mae"]
            p = t["passes"]
            report.rows.append(
                {
                    "scene": name,
                    "triangles": scene.triangle_count,
                    "width": w,
                    "height": h,
                    "method": cfg.label,
                    "storage": cfg.storage,
                    "bits": sum(cfg.bits) if cfg.storage == "packed" else "",
                    "samples": cfg.samples,
                    "steps": cfg.steps if uses_steps(cfg.method) else "",
                    "frames": grid.frames,
                    "triangle_ms": p.get("triangle", 0.0),
                    "surface_ms": p.get("surface", 0.0),
                    "ao_ms": p.get("ao", 0.0),
                    "blur_ms": p.get("blur_x", 0.0) + p.get("blur_y", 0.0),
                    "sum_pass_ms": t["sum_pass_ms"],
                    "frame_ms": t["frame_ms"],
                    "timing_gap_ms": t["frame_ms"] - t["sum_pass_ms"],
                    "timestamp_ao_ms": t["timestamp_ao_ms"],
                    "pixels": int(m.sum()),
                    **err,
                    "mae_unblurred": raw,
                    "reference_rays": grid.reference_rays,
                    "reference_noise_mae": ref_noise,
                }
            )
            done[0] += 1
            bar(done[0], total)


def terrain_scene(triangles: int):
    """A bumpy height field with about ``triangles`` triangles (the triangle sweep)."""
    from .camera import Camera
    from .scene import Mesh, Scene

    n = max(2, round(math.sqrt(triangles / 2)))
    g = np.linspace(-2.0, 2.0, n + 1)
    xx, zz = np.meshgrid(g, g, indexing="xy")
    yy = 0.25 * np.sin(3.0 * xx) * np.cos(2.5 * zz) + 0.1 * np.sin(7.0 * xx + 5.0 * zz)
    pos = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1)
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    b, c, d = a + 1, a + n + 1, a + n + 2
    idx = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)
    cam = Camera((0.0, 2.2, 3.6), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0).validate()
    return Scene(cam, [Mesh("terrain", pos, idx)], source=f"<terrain {2 * n * n}>")


def run_triangle_sweep(grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    from .renderer import Renderer
    from .settings import Settings

    w, h = grid.sweep_size
    methods = [("psrao", "packed", PACKED_BITS[32]), ("psrao", "triangle-id", (11, 11, 10))]
    methods += [(m, "triangle-id", (11, 11, 10)) for m in grid.methods if m != "psrao"]
    for count in grid.triangle_counts:
        scene = terrain_scene(count)
        t0 = time.perf_counter()
        renderer = None
        for method, storage, bits in methods:
            s = Settings(
                width=w,
                height=h,
                method=method,
                storage=storage,
                bits=bits,
                samples=grid.sweep_samples,
                steps=grid.sweep_steps,
                radius=0.3,
            )
            if renderer is None:
                renderer = Renderer(scene, s)
            t = timed_frames(renderer, s, grid.frames)
            label = Config(method, storage, bits, 0, 0).label
            extra = {}
            if method == "rtao":
                extra["bvh_build_s"] = renderer.ao_passes["rtao"].build_seconds
            report.triangle_rows.append(
                {
                    "triangles": scene.triangle_count,
                    "method": label,
                    "width": w,
                    "height": h,
                    "samples": grid.sweep_samples,
                    "steps": grid.sweep_steps,
                    "triangle_ms": t["passes"].get("triangle", 0.0),
                    "ao_ms": t["passes"].get("ao", 0.0),
                    "frame_ms": t["frame_ms"],
                    "bvh_build_s": extra.get("bvh_build_s", ""),
                }
            )
            done[0] += 1
            bar(done[0], total)
        log(f"triangles {scene.triangle_count}: {time.perf_counter() - t0:.1f} s")


# ---------------------------------------------------------------------- analysis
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


def describe(r: dict) -> str:
    steps = f"x{r['steps']}" if r["steps"] != "" else ""
    return f"{r['samples']}{steps}"


def budget_for(rows: list[dict]) -> float:
    """The time budget of the table: the median frame time over all runs (rounded)."""
    t = sorted(r["sum_pass_ms"] for r in rows)
    b = t[len(t) // 2]
    return float(f"{b:.2g}")


def make_table(report: Report, budget_ms: float | None) -> tuple[str, dict]:
    rows = report.rows
    res = max({(r["width"], r["height"]) for r in rows}, key=lambda x: x[0] * x[1])
    rows = [r for r in rows if (r["width"], r["height"]) == res]
    budget = budget_ms if budget_ms is not None else budget_for(rows)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    lines = [
        f"Resolution {res[0]}x{res[1]}; time = sum of the passes (median of "
        f"{rows[0]['frames']} frames after a warm-up); configuration = samples x steps. "
        f"'-': no configuration of the sweep reaches it.",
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
        ours = {m: c[key] for m, c in methods.items() if m.startswith("psrao") and c[key]}
        peers = {m: c[key] for m, c in methods.items() if not m.startswith("psrao") and c[key]}
        o = min(ours.items(), key=lambda kv: kv[1]["ms"]) if ours else None
        p = min(peers.items(), key=lambda kv: kv[1]["ms"]) if peers else None
        o_txt = f"{o[0]} {o[1]['ms']:.1f} ms" if o else "psrao never"
        p_txt = f"{p[0]} {p[1]['ms']:.1f} ms" if p else "no peer"
        parts.append(f"{scene}: {o_txt} vs {p_txt}")
    return f"Time to reach MAE <= {th} ({'; '.join(parts)})."


def plot_error_vs_time(report: Report, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = report.rows
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    res_all = sorted({(r["width"], r["height"]) for r in rows}, key=lambda x: x[0] * x[1])
    cmap = plt.get_cmap("tab10")
    colors = {m: cmap(i % 10) for i, m in enumerate(methods)}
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
                ax.step(*zip(*front, strict=True), where="post", color=colors[m], label=m, lw=1.6)
            for th in THRESHOLDS:
                ax.axhline(th, color="grey", lw=0.6, ls=":")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{scene}, {res[0]}x{res[1]}", fontsize=9)
            ax.set_xlabel("frame time, sum of passes (ms)", fontsize=8)
            ax.set_ylabel("MAE vs reference", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(
        "Error versus time (dots: every run; lines: each method's Pareto front)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_triangles(report: Report, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = report.triangle_rows
    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for m in methods:
        sel = sorted((r["triangles"], r["ao_ms"]) for r in rows if r["method"] == m)
        ax.plot(*zip(*sel, strict=True), marker="o", label=m)
    sel = sorted({(r["triangles"], r["triangle_ms"]) for r in rows if r["method"] == "gtao"})
    if sel:
        ax.plot(*zip(*sel, strict=True), ls="--", color="grey", label="raster pass (triangle-id)")
    r0 = rows[0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("triangles")
    ax.set_ylabel("AO pass time (ms)")
    ax.set_title(
        f"AO pass time vs triangle count ({r0['width']}x{r0['height']}, "
        f"{r0['samples']} samples x {r0['steps']} steps)",
        fontsize=9,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="the small grid (< 3 min, 2 cores)")
    parser.add_argument("--grid", choices=sorted(GRIDS), help="grid by name (overrides --quick)")
    parser.add_argument(
        "--out", default="bench-out", metavar="DIR", help="output folder [default bench-out]"
    )
    parser.add_argument(
        "--scenes", metavar="A,B", help=f"subset of the scenes ({','.join(SCENES)})"
    )
    parser.add_argument("--methods", metavar="A,B", help=f"subset of {','.join(ALL_METHODS)}")
    parser.add_argument(
        "--budget-ms", type=float, default=None, help="time budget of the table [default: median]"
    )
    parser.add_argument(
        "--no-triangle-sweep", action="store_true", help="skip the triangle-count sweep"
    )


def _subset(raw: str | None, known: tuple[str, ...], flag: str) -> tuple[str, ...] | None:
    if not raw:
        return None
    items = tuple(x.strip() for x in raw.split(",") if x.strip())
    bad = [x for x in items if x not in known]
    if bad or not items:
        raise InputError(
            f"{flag}: unknown {', '.join(bad) or '(empty)'} (known: {', '.join(known)})"
        )
    return items


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .export import check_output_dir

    name = args.grid or ("quick" if args.quick else "full")
    grid = GRIDS[name]
    scenes = _subset(args.scenes, SCENES, "--scenes")
    methods = _subset(args.methods, ALL_METHODS, "--methods")
    if scenes:
        grid = replace(grid, scenes=scenes)
    if methods:
        grid = replace(grid, methods=methods)
    if args.no_triangle_sweep:
        grid = replace(grid, triangle_counts=())
    out = check_output_dir(args.out, "--out")
    if args.budget_ms is not None and not args.budget_ms > 0:
        raise InputError("--budget-ms: must be > 0")
    return run_bench(grid, out, name, args.budget_ms)


def run_bench(grid: Grid, out: Path, name: str = "custom", budget_ms=None, stream=None) -> int:
    from .export import write_directory
    from .gpu import get_context
    from .progress import ProgressBar

    stream = stream or sys.stdout

    def log(text: str) -> None:
        print(text, file=stream, flush=True)

    t_start = time.perf_counter()
    report = Report()
    scenes = []
    for s in grid.scenes:
        if s == "bunny" and not BUNNY.exists():
            msg = f"scene bunny skipped: {BUNNY} not installed (Debian package glmark2-data)"
            report.notices.append(msg)
            log(msg)
            continue
        scenes.append(s)
    n_cfg = len(configs(grid)) * len(grid.resolutions)
    n_sweep = len(grid.triangle_counts) * (len([m for m in grid.methods if m != "psrao"]) + 2)
    total = n_cfg * len(scenes) + n_sweep
    ctx = get_context()
    log(
        f"psrao bench ({name}): {total} configurations, {len(scenes)} scenes, "
        f"{len(grid.resolutions)} resolutions, {grid.frames} timed frames each, "
        f"on {ctx.describe()}"
    )
    done = [0]
    with ProgressBar(label="bench", force=True, stream=sys.stderr) as bar:
        for s in scenes:
            run_scene(s, grid, report, bar, done, total, log)
        if grid.triangle_counts:
            run_triangle_sweep(grid, report, bar, done, total, log)

    files: dict[str, bytes] = {"runs.csv": csv_bytes(report.rows, CSV_FIELDS)}
    table, summary = make_table(report, budget_ms)
    summary["headline"] = headline(summary)
    summary["timing_check"] = timing_check(report.rows)
    summary["device"] = ctx.summary()
    summary["machine"] = {"cpus": _cpus(), "platform": platform.platform()}
    summary["grid"] = name
    summary["notices"] = report.notices
    summary["seconds"] = time.perf_counter() - t_start
    tmp = Path(out)
    tmp.mkdir(parents=True, exist_ok=True)
    plot_error_vs_time(report, tmp / ".error_vs_time.png")
    files["error_vs_time.png"] = (tmp / ".error_vs_time.png").read_bytes()
    (tmp / ".error_vs_time.png").unlink()
    if report.triangle_rows:
        fields = list(report.triangle_rows[0].keys())
        files["triangles.csv"] = csv_bytes(report.triangle_rows, fields)
        plot_triangles(report, tmp / ".tri.png")
        files["ao_time_vs_triangles.png"] = (tmp / ".tri.png").read_bytes()
        (tmp / ".tri.png").unlink()
    tc = summary["timing_check"]
    md = [
        "# psrao bench: accuracy versus time",
        "",
        f"Grid `{name}`, device {ctx.describe()} ({_cpus()} CPUs), "
        f"{summary['seconds']:.0f} s. Reference: Embree, {grid.reference_rays} rays per pixel.",
        "",
        summary["headline"],
        "",
        f"Timing check: frame wall clock minus the sum of the passes, median "
        f"{tc['frame_minus_sum_ms_median']:.2f} ms, max {tc['frame_minus_sum_ms_max']:.2f} ms; "
        f"sum / frame >= {tc['sum_over_frame_min']:.3f}.",
        "",
        *(f"Notice: {n}" for n in report.notices),
        "",
        table,
    ]
    files["table.md"] = "\n".join(md).encode()
    files["summary.json"] = json.dumps(summary, indent=2, default=str).encode()
    write_directory(out, files)
    log(summary["headline"])
    log(f"wrote {', '.join(files)} to {out} in {summary['seconds']:.0f} s")
    return 0


def _cpus() -> int:
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1

"""``psrao bench`` flags, and the run that writes every output file."""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

from ..errors import InputError
from ..settings import Settings
from . import checks as ck
from . import fronts, plots
from . import report as rp
from .grid import ALL_METHODS, GRIDS, MARCHES, SCENES, Grid, configs
from .runner import (
    Report,
    cost_configs,
    density_configs,
    run_cost_check,
    run_density_sweep,
    run_scene,
    run_triangle_sweep,
    triangle_methods,
)
from .scenes import BUNNY, BUNNY_SKIPPED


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
        "--marches", metavar="A,B", help=f"psrao's marches, subset of {','.join(MARCHES)}"
    )
    parser.add_argument(
        "--blur-radii",
        metavar="A,B",
        help="the blur half-widths (px) each blurred run is blurred at again, besides its "
        "scene's own [default: the grid's; full 1,2,8]",
    )
    parser.add_argument(
        "--no-blur-sweep",
        action="store_true",
        help="only each scene's own blur half-width and estimate (no other half-widths, "
        "estimates or extra pairs such as the full grid's parabola at 4, 8, 12 and 16)",
    )
    parser.add_argument(
        "--budget-ms", type=float, default=None, help="time budget of the table [default: median]"
    )
    parser.add_argument(
        "--no-triangle-sweep", action="store_true", help="skip the triangle-count sweep"
    )
    parser.add_argument(
        "--no-density-sweep", action="store_true", help="skip the tessellation-density sweep"
    )
    parser.add_argument(
        "--report-from",
        metavar="DIR",
        help="measure nothing: rebuild the table, the checks, the README section and the "
        "plots from the files of a finished run in DIR (runs.csv, triangles.csv, "
        "density.csv, summary.json), into --out",
    )


def _subset(raw: str | None, known: tuple[str, ...], flag: str) -> tuple[str, ...] | None:
    if raw is None:
        return None
    items = tuple(x.strip() for x in raw.split(",") if x.strip())
    bad = [x for x in items if x not in known]
    if bad or not items:
        raise InputError(
            f"{flag}: unknown {', '.join(bad) or '(empty)'} (known: {', '.join(known)})"
        )
    return items


def _radii(raw: str, flag: str) -> tuple[int, ...]:
    """Blur half-widths, each validated as the blur_radius setting validates it."""
    items = [x.strip() for x in raw.split(",") if x.strip()]
    if not items:
        raise InputError(f"{flag}: no half-width given (e.g. 1,2,8)")
    s = Settings()
    out = [s.replace(flag, blur_radius=int(x) if x.isdigit() else x).blur_radius for x in items]
    return tuple(dict.fromkeys(out))


# the flags that choose what a run measures: meaningless with --report-from
MEASURE_FLAGS = {
    "quick": "--quick",
    "grid": "--grid",
    "scenes": "--scenes",
    "methods": "--methods",
    "marches": "--marches",
    "blur_radii": "--blur-radii",
    "no_blur_sweep": "--no-blur-sweep",
    "no_triangle_sweep": "--no-triangle-sweep",
    "no_density_sweep": "--no-density-sweep",
}


def run(args: argparse.Namespace) -> int:
    from ..export import check_output_dir

    if args.report_from is not None:
        given = [flag for key, flag in MEASURE_FLAGS.items() if getattr(args, key)]
        if given:
            raise InputError(f"{given[0]}: --report-from measures nothing; drop {given[0]}")
    name = args.grid or ("quick" if args.quick else "full")
    grid = GRIDS[name]
    scenes = _subset(args.scenes, SCENES, "--scenes")
    methods = _subset(args.methods, ALL_METHODS, "--methods")
    marches = _subset(args.marches, MARCHES, "--marches")
    if scenes:
        grid = replace(grid, scenes=scenes)
    if methods:
        grid = replace(grid, methods=methods)
    if marches:
        grid = replace(grid, marches=marches)
    if args.blur_radii is not None and args.no_blur_sweep:
        raise InputError("--blur-radii: give it or --no-blur-sweep, not both")
    if args.blur_radii is not None:
        grid = replace(grid, blur_radii=_radii(args.blur_radii, "--blur-radii"))
    if args.no_blur_sweep:
        grid = replace(grid, blur_radii=(), blur_fits=(), blur_pairs=())
    if args.no_triangle_sweep:
        grid = replace(grid, triangle_counts=())
    if args.no_density_sweep:
        grid = replace(grid, density_counts=())
    if args.budget_ms is not None and not args.budget_ms > 0:
        raise InputError("--budget-ms: must be > 0")
    out = check_output_dir(args.out, "--out")
    if args.report_from is not None:
        return rebuild_report(Path(args.report_from), out, args.budget_ms)
    return run_bench(grid, out, name, args.budget_ms)


def _png(plot, report: Report, out: Path, name: str) -> bytes:
    """Draw into a hidden file beside the outputs, return its bytes (written atomically later)."""
    tmp = out / f".{name}"
    plot(report, tmp)
    try:
        return tmp.read_bytes()
    finally:
        tmp.unlink()


def run_bench(grid: Grid, out: Path, name: str = "custom", budget_ms=None, stream=None) -> int:
    from ..gpu import get_context
    from ..progress import ProgressBar

    stream = stream or sys.stdout

    def log(text: str) -> None:
        print(text, file=stream, flush=True)

    t_start = time.perf_counter()
    report = Report()
    scenes = []
    for s in grid.scenes:
        if s == "bunny" and not BUNNY.exists():
            report.notices.append(BUNNY_SKIPPED)
            log(BUNNY_SKIPPED)
            continue
        scenes.append(s)
    n_cfg = len(configs(grid)) * len(grid.resolutions) * len(scenes)
    n_tri = len(grid.triangle_counts) * len(triangle_methods(grid))
    n_den = len(grid.density_counts) * len(density_configs(grid))
    configurations = n_cfg + n_tri + n_den + len(cost_configs(grid))
    total = configurations + n_cfg * (grid.rounds - 1)  # the bar: each round of a scene's
    ctx = get_context()
    log(
        f"psrao bench ({name}): {configurations} configurations, {len(scenes)} scenes, "
        f"{len(grid.resolutions)} resolutions, {len(grid.density_counts)} tessellations, "
        f"{grid.rounds} rounds of {grid.frames} timed frames each, on {ctx.describe()}"
    )
    done = [0]
    with ProgressBar(label="bench", force=True, stream=sys.stderr) as bar:
        for s in scenes:
            run_scene(s, grid, report, bar, done, total, log)
        if grid.triangle_counts:
            run_triangle_sweep(grid, report, bar, done, total, log)
        if grid.density_counts:
            run_density_sweep(grid, report, bar, done, total, log)
        run_cost_check(grid, report, bar, done, total, log)

    # The report reads what the files hold (numbers to 6 digits), so a rebuild from
    # them (--report-from) writes the same report.
    report = rp.round_trip(report)
    meta = {
        "device": ctx.summary(),
        "machine": {"cpus": _cpus(), "platform": platform.platform()},
        "grid": name,
        "seconds": time.perf_counter() - t_start,
        "reference_rays": grid.reference_rays,
    }
    return write_report(report, out, meta, ck.cost_check(report.cost_rows), budget_ms, log)


#: the columns of runs.csv a report cannot do without (a run of any version has them;
#: later columns, such as the rounds' spread, are read where they are there)
RUNS_REQUIRED = (
    "scene", "width", "height", "method", "samples", "steps", "sum_pass_ms", "mae",
    "reference_rays",
)  # fmt: skip


def _check_runs(rows: list[dict]) -> None:
    """runs.csv as a report reads it: some rows, each with RUNS_REQUIRED."""
    if not rows:
        raise ValueError("runs.csv has no runs")
    missing = [k for k in RUNS_REQUIRED if k not in rows[0]]
    if missing:
        raise ValueError(f"runs.csv lacks the column(s) {', '.join(missing)}")


def rebuild_report(src: Path, out: Path, budget_ms=None, stream=None) -> int:
    """``--report-from``: the report of the finished run in ``src``, rebuilt from its
    files (what was measured is read back, nothing is measured again)."""
    stream = stream or sys.stdout
    try:
        summary = json.loads((src / "summary.json").read_text())
        report = Report(
            rows=rp.read_csv(src / "runs.csv"),
            triangle_rows=rp.read_csv(src / "triangles.csv", missing_ok=True),
            density_rows=rp.density_from_csv(rp.read_csv(src / "density.csv", missing_ok=True)),
            layer_rows=summary["checks"].get("hidden") or [],
            notices=summary.get("notices", []),
        )
        meta = {k: summary[k] for k in ("device", "machine", "grid", "seconds")}
        _check_runs(report.rows)
        rays = report.rows[0]["reference_rays"]
        meta["reference_rays"] = rays
        cost = summary["checks"].get("cost")
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise InputError(f"--report-from {src}: not the files of a bench run ({e})") from None
    return write_report(report, out, meta, cost, budget_ms, lambda t: print(t, file=stream))


def write_report(report: Report, out: Path, meta: dict, cost, budget_ms, log) -> int:
    """Every output file of a run from its rows: the CSVs, the table and its checks,
    summary.json, the README section and the plots, written atomically."""
    from ..export import write_directory

    name = meta["grid"]
    files: dict[str, bytes] = {}
    summary: dict = {"resolution": None, "budget_ms": budget_ms, "cells": {}}
    table = ""
    if report.rows:
        # runs.csv keeps each configuration's own pass times and adds the pooled sum;
        # everything after reads the pooled rows (fronts.pooled, docs/bench.md)
        raw = report.rows
        report = replace(report, rows=fronts.pooled(raw))
        both = [
            {**r, "sum_pass_pooled_ms": p["sum_pass_ms"]}
            for r, p in zip(raw, report.rows, strict=True)
        ]
        files["runs.csv"] = rp.csv_bytes(both, rp.CSV_FIELDS)
        table, summary = rp.make_table(report, budget_ms)
        summary["headline"] = rp.headline(summary)
        summary["timing_check"] = ck.timing_check(raw)
    res = tuple(summary["resolution"] or ())
    checks = {
        "pareto": ck.pareto_checks(ck.scene_groups(report)),
        "march": ck.march_checks(ck.scene_groups(report)),
        "density": ck.density_check(report.density_rows),
        "triangles": ck.triangle_check(report.triangle_rows),
        "cost": cost,
        "hidden": report.layer_rows,
    }
    if report.rows:
        big = [r for r in report.rows if (r["width"], r["height"]) == res]
        checks["thin"] = ck.thin_check(big, summary["budget_ms"])
        checks["layers"] = ck.layer_checks(big, summary["budget_ms"])
    summary["checks"] = checks
    summary["device"] = meta["device"]
    summary["machine"] = meta["machine"]
    summary["grid"] = name
    summary["notices"] = report.notices
    summary["seconds"] = meta["seconds"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if report.rows:
        files["error_vs_time.png"] = _png(
            plots.plot_error_vs_time, report, out, "error_vs_time.png"
        )
    if report.triangle_rows:
        files["triangles.csv"] = rp.csv_bytes(report.triangle_rows, rp.TRIANGLE_FIELDS)
        files["ao_time_vs_triangles.png"] = _png(plots.plot_triangles, report, out, "tri.png")
    if report.density_rows:
        files["density.csv"] = rp.csv_bytes(report.density_rows, rp.DENSITY_FIELDS)
        files["error_vs_triangles.png"] = _png(plots.plot_density, report, out, "density.png")
    device = meta["device"]
    machine = f"{device['device']} via {device['backend_type']}, {meta['machine']['cpus']} CPUs"
    md = [
        "# psrao bench: accuracy versus time",
        "",
        f"Grid `{name}`, device {machine}, {summary['seconds']:.0f} s. "
        f"Reference: Embree, {meta['reference_rays']} rays per pixel.",
        "",
    ]
    if report.rows:
        tc = summary["timing_check"]
        md += [
            summary["headline"],
            "",
            f"Timing check: frame wall clock minus the sum of the passes, median "
            f"{tc['frame_minus_sum_ms_median']:.2f} ms, max {tc['frame_minus_sum_ms_max']:.2f} "
            f"ms; sum / frame >= {tc['sum_over_frame_min']:.3f}.",
            "",
        ]
    md += [*(f"Notice: {n}" for n in report.notices), "", table, *rp.checks_markdown(checks)]
    files["table.md"] = "\n".join(md).encode()
    if report.rows:
        files["readme.md"] = rp.readme_section(report, summary, checks, name, machine).encode()
    files["summary.json"] = json.dumps(summary, indent=2, default=str).encode()
    write_directory(out, files)
    if report.rows:
        log(summary["headline"])
    log(f"wrote {', '.join(files)} to {out} in {summary['seconds']:.0f} s")
    return 0


def _cpus() -> int:
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1

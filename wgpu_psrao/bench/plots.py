"""The bench's figures: error against time (the Pareto fronts per scene), AO time
against the triangle count, and error against the tessellation (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

from .fronts import HIER, HIER_BACK, HIER_PEEL, LINEAR, pareto
from .grid import BACK_SUFFIX, PEEL_SUFFIX
from .report import THRESHOLDS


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

"""Timing and the sweeps: the scenes x resolutions x configurations, the triangle-count
sweep and the density sweep. Every row is measured here; fronts, checks,
report and plots only read rows."""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .grid import PACKED_BITS, Config, Grid, configs, interleaved, storage_of, uses_steps
from .scenes import bowl_rings, bowl_scene, scene_path, terrain_scene


@dataclass
class Report:
    rows: list[dict] = field(default_factory=list)  # runs.csv
    triangle_rows: list[dict] = field(default_factory=list)  # triangles.csv
    density_rows: list[dict] = field(default_factory=list)  # density.csv
    cost_rows: list[dict] = field(default_factory=list)  # summary.json checks.cost
    layer_rows: list[dict] = field(default_factory=list)  # checks.hidden: layers, guard band
    notices: list[str] = field(default_factory=list)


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
def timed_frames(renderer, settings, frames: int, outputs=("ao",), stage=None) -> dict:
    """Warm-up + ``frames`` renders with every pass forced (with ``stage``: that stage's
    passes and the later ones, Renderer.invalidate); medians per pass.

    ``sum_pass_ms`` is the median over frames of the sum of the passes' submit +
    wait times, ``frame_ms`` the median wall clock of the whole render() call
    measured here, around it; their gap is the CPU work between submissions.
    """
    per_pass: dict[str, list[float]] = {}
    sums, walls, stamps = [], [], []
    for i in range(frames + 1):
        renderer.invalidate(stage)  # force the passes to run (see docs/bench.md)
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


def hidden_layers_ms(passes: dict) -> float:
    """runs.csv ``back_ms``: the passes of the layers behind the front one (the back
    layer's and its surface pass; with three layers the peel pass too)."""
    return sum(passes.get(p, 0.0) for p in ("back", "back_surface", "peel"))


def settings_of(base, cfg: Config, width: int, height: int):
    return base.replace(
        width=width,
        height=height,
        method=cfg.method,
        storage=cfg.storage,
        bits=cfg.bits,
        samples=cfg.samples,
        steps=cfg.steps,
        march=cfg.march,
        estimator=cfg.estimator,
        layers=cfg.layers,
        adaptive=cfg.adaptive,
        back_resolution=cfg.back_resolution,
        ao_resolution=cfg.ao_resolution,
    )


class ReferenceNoise(NamedTuple):
    """How far the bench's reference is from the truth, as a MAE over the mask.

    estimated: sqrt(2 / pi) x the mean per-pixel standard error, the Monte Carlo
    formula, which overstates the error of the reference's R2 directions (a
    randomised quasi-Monte Carlo set converges faster than independent rays);
    measured: the MAE between the reference and a second one with independent
    directions (other per-pixel shifts), over sqrt(2): for two independent errors
    of the same spread E|a - b| = sqrt(2) E|a| (exact for Gaussian ones)."""

    estimated: float
    measured: float


def reference(renderer, base, width: int, height: int, rays: int, measure_noise: bool = True):
    """Embree reference at the exact surface of a triangle-id render, its mask and its
    noise (ReferenceNoise; measured 0 where ``measure_noise`` is off: no second trace)."""
    from ..reference_cli import reference_for_renderer

    s_ref = base.replace(width=width, height=height, method="gtao", storage="triangle-id", seed=0)
    renderer.render(settings=s_ref, outputs=("ao", "surface"))
    ref, ref_mask = reference_for_renderer(renderer, s_ref, rays=rays, seed=1)
    m = ref_mask.astype(bool)
    if not m.any():
        return ref, ref_mask, ReferenceNoise(0.0, 0.0)
    estimated = float(ref.stderr[m].mean() * math.sqrt(2 / math.pi))
    measured = 0.0
    if measure_noise:
        other, _ = reference_for_renderer(renderer, s_ref, rays=rays, seed=2)
        diff = ref.ao[m].astype(np.float64) - other.ao[m].astype(np.float64)
        measured = float(np.abs(diff).mean() / math.sqrt(2))
    return ref, ref_mask, ReferenceNoise(estimated, measured)


def noise_fields(grid: Grid, noise: ReferenceNoise) -> dict:
    """runs.csv's and density.csv's reference columns."""
    return {
        "reference_rays": grid.reference_rays,
        "reference_noise_mae": noise.estimated,
        "reference_noise_measured": noise.measured,
    }


def noise_words(noise: ReferenceNoise) -> str:
    return f"noise MAE {noise.measured:.4f} measured, {noise.estimated:.4f} by the standard error"


# what timed_frames returns besides the per-pass medians
_FRAME_KEYS = ("sum_pass_ms", "frame_ms", "timestamp_ao_ms")


def timed_fields(t: dict) -> dict:
    """timed_frames' result as the TIMED_FIELDS of a runs.csv row."""
    p = t["passes"]
    return {
        "triangle_ms": p.get("triangle", 0.0),
        "surface_ms": p.get("surface", 0.0),
        "ao_ms": p.get("ao", 0.0),
        "blur_ms": p.get("blur_x", 0.0) + p.get("blur_y", 0.0),
        "back_ms": hidden_layers_ms(p),
        "hiz_ms": p.get("hiz", 0.0),
        "sum_pass_ms": t["sum_pass_ms"],
        "frame_ms": t["frame_ms"],
        "timestamp_ao_ms": t["timestamp_ao_ms"],
    }


#: the fields of a runs.csv row that come from timed_frames, as timed_fields names them
#: (the rest: the configuration and the AO's errors, the same in every round)
TIMED_FIELDS = tuple(timed_fields({"passes": {}, **dict.fromkeys(_FRAME_KEYS, 0.0)}))


def measure(renderer, settings, cfg: Config, ref, ref_mask, frames: int) -> dict:
    """One configuration: per-pass medians and the final AO's errors against the reference."""
    t = timed_frames(renderer, settings, frames, outputs=("ao", "surface"))
    mask, _, _ = renderer.surface()
    m = mask & ref_mask
    blurred = "blur_x" in t["passes"]
    err = errors(renderer.ao(blurred=blurred), ref.ao, m)
    raw = errors(renderer.ao(), ref.ao, m)["mae"] if blurred else err["mae"]
    timed = timed_fields(t)
    return {
        "method": cfg.label,
        "storage": cfg.storage,
        "bits": sum(cfg.bits) if cfg.storage == "packed" else "",
        "march": cfg.march_column,
        "layers": cfg.layers if cfg.method == "psrao" or cfg.layers >= 2 else "",
        "adaptive": 1 if cfg.adaptive else "",
        "back_resolution": cfg.back_resolution_column,
        "ao_resolution": cfg.ao_resolution_column,
        "samples": cfg.samples,
        "steps": cfg.steps if uses_steps(cfg.method) else "",
        "blur_radius": settings.blur_radius if blurred else "",
        "blur_fit": settings.blur_fit if blurred else "",
        "frames": frames,
        "rounds": 1,
        **timed,
        "guard_band": renderer.guard_band(settings),
        "gpu_memory_bytes": renderer.res.total_bytes(),
        "timing_gap_ms": timed["frame_ms"] - timed["sum_pass_ms"],
        "sum_pass_min_ms": timed["sum_pass_ms"],  # over the rounds (retimed): one so far
        "sum_pass_max_ms": timed["sum_pass_ms"],
        "pixels": int(m.sum()),
        **err,
        "mae_unblurred": raw,
    }


def blurred_again(
    renderer, settings, row: dict, radius: int, ref, ref_mask, frames: int, fit: str = ""
) -> dict:
    """``row``'s configuration with the blur at half-width ``radius`` (and estimate
    ``fit``, its own where empty) instead: the same AO (its passes do not run again), the
    two blur passes timed alone as ``measure`` times them (per-pass medians), the rest of
    the frame's time that of ``row``'s run."""
    blur = blur_again(renderer, settings, radius, ref, ref_mask, frames, fit)
    return with_blur(row, blur)


def blur_again(renderer, settings, radius: int, ref, ref_mask, frames: int, fit: str = "") -> dict:
    """What blurred_again measures: the errors, the half-width, the estimate and the two
    blur passes' time of the AO rendered last blurred again at half-width ``radius``."""
    s = settings.replace(blur_radius=radius, blur_fit=fit or settings.blur_fit)
    p = timed_frames(renderer, s, frames, outputs=("ao", "surface"), stage="blur")["passes"]
    mask, _, _ = renderer.surface()
    err = errors(renderer.ao(blurred=True), ref.ao, mask & ref_mask)
    blur_ms = p.get("blur_x", 0.0) + p.get("blur_y", 0.0)
    return {**err, "blur_radius": radius, "blur_fit": s.blur_fit, "blur_ms": blur_ms}


def blur_variants(settings, grid: Grid) -> list[tuple[int, str]]:
    """The (half-width, estimate) pairs a blurred configuration is blurred with again:
    its own and the grid's half-widths x its own and the grid's estimates, then the
    grid's extra pairs, each once, but its own pair (measure's run)."""
    radii = dict.fromkeys((settings.blur_radius, *grid.blur_radii))
    fits = dict.fromkeys((settings.blur_fit, *grid.blur_fits))
    pairs = dict.fromkeys([*((k, f) for k in radii for f in fits), *grid.blur_pairs])
    own = (settings.blur_radius, settings.blur_fit)
    return [p for p in pairs if p != own]


def with_blur(row: dict, blur: dict) -> dict:
    """``row`` with the blur of ``blur`` (blur_again): its errors and its blur's time, the
    rest of the frame's time ``row``'s."""
    delta = blur["blur_ms"] - row["blur_ms"]
    return {
        **row,
        **blur,
        "sum_pass_ms": row["sum_pass_ms"] + delta,
        "sum_pass_min_ms": row["sum_pass_min_ms"] + delta,
        "sum_pass_max_ms": row["sum_pass_max_ms"] + delta,
        "frame_ms": row["frame_ms"] + delta,
    }


def retimed(row: dict, rounds: list[dict]) -> dict:
    """``row`` with each of its TIMED_FIELDS the median over ``rounds`` (timed_fields of
    every round, the row's own first) and ``rounds`` their count: a configuration
    timed in rounds that lie minutes apart is timed at several of the machine's speeds,
    where its frames of one round all share one (docs/bench.md, "Rounds")."""
    out = {**row, "rounds": len(rounds)}
    for k in TIMED_FIELDS:
        values = [r[k] for r in rounds if math.isfinite(r[k])]
        out[k] = statistics.median(values) if values else math.nan
    out["timing_gap_ms"] = out["frame_ms"] - out["sum_pass_ms"]
    sums = [r["sum_pass_ms"] for r in rounds]
    out["sum_pass_min_ms"], out["sum_pass_max_ms"] = min(sums), max(sums)  # the spread
    return out


def medians_and_ranges(times: dict[str, list[float]]) -> dict:
    """Per ``*_ms`` key its median over the rounds, and ``*_range_ms`` [min, max]."""
    out: dict = {}
    for key, values in times.items():
        out[key] = statistics.median(values)
        out[key.replace("_ms", "_range_ms")] = [min(values), max(values)]
    return out


# ---------------------------------------------------------------------- the sweeps
def run_scene(name, grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    from ..renderer import Renderer
    from ..scene import load_scene

    scene = load_scene(scene_path(name))
    base = scene.render_settings()
    renderer = None
    for w, h in grid.resolutions:
        t0 = time.perf_counter()
        if renderer is None:
            renderer = Renderer(scene, base.replace(width=w, height=h))
        ref, ref_mask, ref_noise = reference(renderer, base, w, h, grid.reference_rays)
        log(
            f"{name} {w}x{h}: {scene.triangle_count} triangles, reference {grid.reference_rays} "
            f"rays twice in {time.perf_counter() - t0:.1f} s ({noise_words(ref_noise)})"
        )
        where = {"scene": name, "triangles": scene.triangle_count, "width": w, "height": h}
        also = noise_fields(grid, ref_noise)
        # Round 1 measures every configuration (time, errors, the other blur half-widths),
        # each later round times them all again in the same order.
        runs = []
        for cfg in configs(grid):
            s = settings_of(base, cfg, w, h)
            row = measure(renderer, s, cfg, ref, ref_mask, grid.frames)
            blurs = []
            if row["blur_radius"] != "":
                blurs = [
                    blur_again(renderer, s, k, ref, ref_mask, grid.frames, f)
                    for k, f in blur_variants(s, grid)
                ]
            runs.append((s, row, blurs, [{k: row[k] for k in TIMED_FIELDS}]))
            done[0] += 1
            bar(done[0], total)
        for _ in range(1, grid.rounds):
            for s, _, _, rounds in runs:
                t = timed_frames(renderer, s, grid.frames, outputs=("ao", "surface"))
                rounds.append(timed_fields(t))
                done[0] += 1
                bar(done[0], total)
        for _, row, blurs, rounds in runs:
            row = retimed(row, rounds)
            report.rows.append({**where, **row, **also})
            for blur in blurs:
                report.rows.append({**where, **with_blur(row, blur), **also})
        if (w, h) == max(grid.resolutions, key=lambda r: r[0] * r[1]):
            report.layer_rows += hidden_geometry_costs(renderer, base, grid, name, w, h)


# what the hidden-geometry additions cost per scene: (label, layers, guard band, the
# back layer's grid: --back-resolution)
HIDDEN_VARIANTS = (
    ("one layer, no guard band", 1, 0, "full"),
    ("one layer", 1, -1, "full"),
    ("two layers", 2, -1, "full"),
    ("two layers, back layer on half the grid", 2, -1, "half"),
    ("three layers", 3, -1, "full"),
)


# rounds of the hidden-geometry costs: the variants measured in turn, so a change of the
# machine's speed during the measurement falls on all of them alike
HIDDEN_ROUNDS = 3


def hidden_geometry_costs(renderer, base, grid: Grid, scene: str, w: int, h: int) -> list[dict]:
    """psrao (linear, packed32, the cost check's directions x steps) with and without the
    guard band and the back layer: per-pass times and GPU memory (issue 11). The
    variants are measured in turn, HIDDEN_ROUNDS times; each time is the median over
    the rounds of the rounds' medians of frames, with the rounds' min and max."""
    settings = [
        base.replace(
            width=w,
            height=h,
            method="psrao",
            storage="packed",
            bits=PACKED_BITS[32],
            samples=grid.cost_samples,
            steps=grid.cost_steps,
            march="linear",
            layers=layers,
            guard_band=guard,
            back_resolution=grid_of_back,
        )
        for _, layers, guard, grid_of_back in HIDDEN_VARIANTS
    ]
    times: list[dict[str, list[float]]] = [{} for _ in HIDDEN_VARIANTS]
    memory = [0] * len(HIDDEN_VARIANTS)
    for _ in range(HIDDEN_ROUNDS):
        for k, s in enumerate(settings):
            got = timed_fields(timed_frames(renderer, s, grid.frames, outputs=("ao",)))
            for key in ("triangle_ms", "surface_ms", "back_ms", "ao_ms", "sum_pass_ms"):
                times[k].setdefault(key, []).append(got[key])
            memory[k] = renderer.res.total_bytes()
    out = []
    for k, (label, *_) in enumerate(HIDDEN_VARIANTS):
        plan = renderer.plan(settings[k], ("ao",))
        row = {
            "scene": scene,
            "variant": label,
            "guard_band": renderer.guard_band(settings[k]),
            "back_pass": plan.back_pass if plan.back else None,  # "auto" resolved
        }
        row |= medians_and_ranges(times[k])
        row["gpu_memory_bytes"] = memory[k]
        row["rounds"] = HIDDEN_ROUNDS
        out.append(row)
    return out


def triangle_methods(grid: Grid) -> list[Config]:
    """The triangle sweep's methods: psrao packed32 and triangle-id in each march, the peers."""
    out = []
    if "psrao" in grid.methods:
        for march in grid.marches:
            steps = grid.sweep_cap if march == "hierarchical" else grid.sweep_steps
            for storage, bits in (("packed", PACKED_BITS[32]), ("triangle-id", (11, 11, 10))):
                out.append(Config("psrao", storage, bits, grid.sweep_samples, steps, march))
    for m in grid.methods:
        if m != "psrao":
            out.append(Config(m, "triangle-id", (11, 11, 10), grid.sweep_samples, grid.sweep_steps))
    return out


def run_triangle_sweep(grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    from ..renderer import Renderer
    from ..settings import Settings

    w, h = grid.sweep_size
    for count in grid.triangle_counts:
        scene = terrain_scene(count)
        t0 = time.perf_counter()
        renderer = None
        for cfg in triangle_methods(grid):
            s = settings_of(Settings(radius=0.3), cfg, w, h)
            if renderer is None:
                renderer = Renderer(scene, s)
            t = timed_frames(renderer, s, grid.sweep_frames)
            bvh = renderer.ao_passes["rtao"].build_seconds if cfg.method == "rtao" else ""
            report.triangle_rows.append(
                {
                    "triangles": scene.triangle_count,
                    "method": cfg.label,
                    "width": w,
                    "height": h,
                    "samples": cfg.samples,
                    "steps": cfg.steps,
                    "triangle_ms": t["passes"].get("triangle", 0.0),
                    "ao_ms": t["passes"].get("ao", 0.0),
                    "frame_ms": t["frame_ms"],
                    "bvh_build_s": bvh,
                    "march": cfg.march_column,
                }
            )
            done[0] += 1
            bar(done[0], total)
        log(f"triangles {scene.triangle_count}: {time.perf_counter() - t0:.1f} s")


def cost_configs(grid: Grid) -> list[Config]:
    """The cost check: the default scene's storage, linear at ``cost_steps``, hierarchical
    at ``cost_cap`` (psrao only, both marches in the grid)."""
    if grid.cost_size is None or "psrao" not in grid.methods or len(grid.marches) < 2:
        return []
    from ..scene import load_scene

    base = load_scene(scene_path("default")).render_settings()
    n = grid.cost_samples
    return [
        Config("psrao", base.storage, base.bits, n, grid.cost_steps, "linear"),
        Config("psrao", base.storage, base.bits, n, grid.cost_cap, "hierarchical"),
    ]


def run_cost_check(grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    """AO-pass time of the default scene at ``grid.cost_size`` in both marches (same run)."""
    from ..renderer import Renderer
    from ..scene import load_scene

    cfgs = cost_configs(grid)
    if not cfgs:
        return
    scene = load_scene(scene_path("default"))
    base = scene.render_settings()
    w, h = grid.cost_size
    renderer = Renderer(scene, base.replace(width=w, height=h))
    # both marches in turn, round after round: a drift of the machine's speed falls on both
    times: list[dict[str, list[float]]] = [{"ao_ms": [], "sum_pass_ms": []} for _ in cfgs]
    for _ in range(grid.rounds):
        for cfg, got in zip(cfgs, times, strict=True):
            t = timed_frames(renderer, settings_of(base, cfg, w, h), grid.frames)
            got["ao_ms"].append(t["passes"].get("ao", 0.0))
            got["sum_pass_ms"].append(t["sum_pass_ms"])
    for cfg, got in zip(cfgs, times, strict=True):
        report.cost_rows.append(
            {
                "method": cfg.label,
                "march": cfg.march,
                "width": w,
                "height": h,
                "samples": cfg.samples,
                "steps": cfg.steps,
                "rounds": grid.rounds,
                **medians_and_ranges(got),
            }
        )
        done[0] += 1
        bar(done[0], total)
    a, b = report.cost_rows[-2:]
    log(f"cost {w}x{h}: AO {a['ao_ms']:.1f} ms linear, {b['ao_ms']:.1f} ms hierarchical")


def density_configs(grid: Grid) -> list[Config]:
    """The density sweep's configurations at ``grid.density_samples`` directions: psrao in
    each march and ``grid.density_storages``, every peer of ``grid.methods``; in the
    order they are run (interleaved)."""
    out, n = [], grid.density_samples
    for method in grid.methods:
        if method == "psrao":
            for march in grid.marches:
                steps = grid.density_caps if march == "hierarchical" else grid.density_steps
                for key in grid.density_storages:
                    storage, bits = storage_of(key)
                    out += [Config(method, storage, bits, n, st, march) for st in steps]
        else:
            steps = grid.density_steps if uses_steps(method) else grid.density_steps[:1]
            out += [Config(method, "triangle-id", (11, 11, 10), n, st) for st in steps]
    return interleaved(out)


def run_density_sweep(grid: Grid, report: Report, bar, done: list, total: int, log) -> None:
    """One hemisphere bowl at each of ``grid.density_counts`` tessellations, same camera,
    each with its own Embree reference at ``grid.density_size``."""
    from ..renderer import Renderer

    w, h = grid.density_size
    for count in grid.density_counts:
        scene = bowl_scene(count)
        base = scene.render_settings()
        t0 = time.perf_counter()
        renderer = Renderer(scene, base.replace(width=w, height=h))
        ref, ref_mask, ref_noise = reference(renderer, base, w, h, grid.reference_rays)
        for cfg in density_configs(grid):
            s = settings_of(base, cfg, w, h)
            row = measure(renderer, s, cfg, ref, ref_mask, grid.sweep_frames)
            report.density_rows.append(
                {
                    "tessellation": f"{bowl_rings(count)}x{4 * bowl_rings(count)}",
                    "triangles": scene.triangle_count,
                    "width": w,
                    "height": h,
                    **row,
                    "ms": row["sum_pass_ms"],
                    **noise_fields(grid, ref_noise),
                }
            )
            done[0] += 1
            bar(done[0], total)
        log(
            f"density {scene.triangle_count} triangles: reference {noise_words(ref_noise)}, "
            f"{time.perf_counter() - t0:.1f} s"
        )

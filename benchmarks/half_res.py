"""Benchmark estimate: the AO on half the grid, upsampled, against the full-grid fronts.

    python benchmarks/half_res.py RUNS_CSV [--scenes default,thin,open] [--rays 1024]

A frame that marches and blurs the AO at (W/2) x (H/2) and brings it to W x H with a
joint-bilateral upsample (the four nearest half-grid values, bilinear weights times
the depth and normal weights of the blur) pays the first passes at W x H and the AO
and blur passes on a quarter of the pixels. The renderer has no such frame; this
script estimates one from two real renders and a finished bench run:

- the error: the AO and blur of a (W/2) x (H/2) render (its own first passes, so the
  march reads a coarser G-buffer than a half-grid AO pass over the full one would:
  the estimate leans pessimistic), upsampled here in float64 with the 192x144
  render's depths and normals, against the Embree reference at W x H;
- the cost: from RUNS_CSV (pooled, as the report reads it) the label's first passes
  at W x H, its AO and blur passes at (W/2) x (H/2) for the same configuration, and
  for the upsample one blur axis at half-width 1 at W x H (four taps against three;
  the pass is not built, so this is a guess, said as one).

Each half-grid row is printed beside the label's best full-grid MAE within the same
cost in the same run, so a line whose ``half`` is below ``full at that cost`` is
where such a frame would move the front. The grid's two resolutions must be W x H
and (W/2) x (H/2) (the full grid's 192x144 and 96x72). Measures nothing but the
errors; bad input exits 2 with one line.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys

import numpy as np
from common import exits_on_error, scene_names, scenes_with_reference

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import checks, fronts, report, scene_path
from wgpu_psrao.bench.runner import errors
from wgpu_psrao.errors import culprit

FULL, HALF = (192, 144), (96, 72)
#: (label in runs.csv, settings, samples x steps) of the half-grid frames tried
CONFIGS = (
    ("psrao+back/packed32-half", dict(method="psrao", layers=2, storage="packed",
                                      back_resolution="half"), ((1, 8), (2, 8), (4, 8), (8, 8))),
    ("gtao", dict(method="gtao", layers=1, storage="triangle-id"), ((2, 8), (4, 8))),
)  # fmt: skip
HALF_BLURS = (1, 2, 4)  # half-widths on the half grid (2x as wide in image pixels)


def depth_normal(r) -> tuple[np.ndarray, np.ndarray]:
    nrm = r.image_view(r.read_texture("normal")).astype(np.float64)
    return nrm[..., 3], nrm[..., :3]


def upsample(lo_ao, lo_z, lo_n, hi_z, hi_n, depth_sigma: float, power: float) -> np.ndarray:
    """Joint-bilateral upsample of a half-grid AO: each image pixel from the four
    half-grid texels around its centre, bilinear weights (plus a little, so an edge
    that rejects the nearest still takes the others) times the blur's depth and normal
    weights; where none agrees, the nearest texel."""
    h, w = hi_z.shape
    hl, wl = lo_z.shape
    ys, xs = np.mgrid[0:h, 0:w]
    u = (xs + 0.5) * wl / w - 0.5
    v = (ys + 0.5) * hl / h - 0.5
    x0, y0 = np.floor(u).astype(int), np.floor(v).astype(int)
    fx, fy = u - x0, v - y0
    num, den = np.zeros((h, w)), np.zeros((h, w))
    for dy in (0, 1):
        for dx in (0, 1):
            xi, yi = np.clip(x0 + dx, 0, wl - 1), np.clip(y0 + dy, 0, hl - 1)
            bw = (fx if dx else 1 - fx) * (fy if dy else 1 - fy)
            z = lo_z[yi, xi]
            dz = (z - hi_z) / (depth_sigma * np.maximum(hi_z, 1e-9))
            agree = np.clip((lo_n[yi, xi] * hi_n).sum(-1), 0.0, 1.0)
            wgt = np.where(z > 0, (bw + 1e-3) * np.exp(-dz * dz) * agree**power, 0.0)
            num += wgt * lo_ao[yi, xi]
            den += wgt
    xi = np.clip(np.rint(u).astype(int), 0, wl - 1)
    yi = np.clip(np.rint(v).astype(int), 0, hl - 1)
    return np.where(den > 1e-12, num / np.maximum(den, 1e-300), lo_ao[yi, xi])


def median_of(rows: list[dict], field: str, **match) -> float | None:
    vals = [r[field] for r in matching(rows, **match) if fronts.finite(r[field])]
    return statistics.median(vals) if vals else None


def matching(rows: list[dict], **match) -> list[dict]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def frame_cost(rows, scene, label, n, steps, b, fit) -> float | None:
    """The estimated half-grid frame's sum of passes from the run's pooled rows: the
    first passes as the checks read them (checks.first_passes_ms) at the full grid."""
    at = dict(scene=scene, method=label, samples=n, steps=steps)
    first = checks.first_passes_ms(matching(rows, **at, width=FULL[0], height=FULL[1]))
    half = dict(at, width=HALF[0], height=HALF[1], blur_radius=b, blur_fit=fit)
    ao = median_of(rows, "ao_ms", **half)
    blur = median_of(rows, "blur_ms", **half)
    up = median_of(rows, "blur_ms", scene=scene, method=label, width=FULL[0], blur_radius=1)
    if None in (first, ao, blur, up):
        return None
    return first + ao + blur + up / 2


def best_full(rows, scene, label, budget) -> dict | None:
    mine = [r for r in rows if r["scene"] == scene and r["method"] == label]
    return fronts.best_within([r for r in mine if r["width"] == FULL[0]], budget)


def full_surface(r_full, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The full grid's depths, normals and covered pixels for settings ``s`` (its
    method and storage: the samples and the blur leave them alone)."""
    r_full.render(settings=s.replace(width=FULL[0], height=FULL[1]), outputs=("surface",))
    return (*depth_normal(r_full), r_full.surface()[0])


def half_error(r_half, s, full, ref, mask) -> dict:
    """The error against ``ref`` of settings ``s``'s half-grid AO, blurred and
    upsampled with ``full``'s depths and normals (full_surface)."""
    hi_z, hi_n, covered = full
    r_half.render(settings=s, outputs=("ao", "surface"))
    lo_z, lo_n = depth_normal(r_half)
    lo_ao = r_half.ao(blurred=True).astype(np.float64)
    up = upsample(lo_ao, lo_z, lo_n, hi_z, hi_n, s.blur_depth_sigma, s.blur_normal_power)
    return errors(up.astype(np.float32), ref.ao, mask & covered)


HEADER = (
    "| label | config | half: MAE | bias | est. sum ms | full at that cost: MAE | its config |\n"
    "|---|---|---:|---:|---:|---:|---|"
)


def estimate(runs_csv: str, names: list[str], rays: int) -> None:
    try:
        rows = fronts.pooled(report.read_csv(runs_csv))
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise culprit(runs_csv, f"is not a bench run's runs.csv ({e})") from None
    for name, base, r_full, ref, mask in scenes_with_reference(names, *FULL, rays):
        half = base.replace(width=HALF[0], height=HALF[1])
        r_half = Renderer(load_scene(scene_path(name)), half)
        print(f"{name} ({FULL[0]}x{FULL[1]}; half grid {HALF[0]}x{HALF[1]}, mean blur):")
        print(HEADER)
        for label, kw, ladder in CONFIGS:
            full = full_surface(r_full, half.replace(**kw))
            for (n, steps), b in itertools.product(ladder, HALF_BLURS):
                s = half.replace(samples=n, steps=steps, blur=True, blur_radius=b, **kw)
                e = half_error(r_half, s.replace(blur_fit="mean"), full, ref, mask)
                cost = frame_cost(rows, name, label, n, steps, b, "mean")
                best = best_full(rows, name, label, cost) if cost is not None else None
                cells = [label, f"{n}x{steps} b{b}", f"{e['mae']:.4f}", f"{e['bias']:+.4f}"]
                cells.append(f"{cost:.1f}" if cost is not None else "-")
                cells += [f"{best['mae']:.4f}", fronts.describe(best)] if best else ["-", "-"]
                print("| " + " | ".join(cells) + " |", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv", metavar="RUNS_CSV")
    ap.add_argument("--scenes", default="default,thin,open")
    ap.add_argument("--rays", type=int, default=1024)
    args = ap.parse_args()

    def body():
        estimate(args.runs_csv, scene_names(args.scenes), args.rays)

    return exits_on_error("half_res.py", body)


if __name__ == "__main__":
    sys.exit(main())

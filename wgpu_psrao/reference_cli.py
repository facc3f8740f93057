"""``psrao reference SCENE [render flags] --export DIR``: Embree ground truth for a render.

Renders the scene (outputs "ao" and "surface"), then traces, for every covered
pixel of that render, ``--rays`` cosine-weighted rays against the *whole*
scene from the render's own surface point and normal, with the render's radius
and falloff and a self-intersection offset of at least the renderer's
``self_offset`` (wgpu_psrao.reference.reference_ao). Writes into DIR the
render's export (ao.npy, mask.npy, position.npy, normal.npy, meta.json, ...)
plus:

- ``reference_ao.npy``: (H, W) float32 accessibility A(x) in [0, 1], 1 off the mask;
- ``reference_stderr.npy``: (H, W) float32 per-pixel Monte Carlo standard error
  (sample deviation / sqrt(rays); the R2 directions converge faster than
  independent rays, so it overstates the reference's error, about fourfold at
  1024 rays: docs/bench.md, "The ground truth");
- ``meta.json`` gains a ``"reference"`` entry: rays, seed, offset, time, mean and
  max standard error, and the render's error against the reference.

Python API: :func:`reference_for_renderer`.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from .errors import InputError

DEFAULT_RAYS = 256


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .cli import add_settings_arguments

    parser.add_argument(
        "scene", nargs="?", help="scene TOML or mesh file (default: the bundled scene)"
    )
    parser.add_argument("--export", metavar="DIR", help="output directory (required)")
    parser.add_argument(
        "--rays",
        default=str(DEFAULT_RAYS),
        metavar="N",
        help=f"reference rays per pixel [2..65536; default {DEFAULT_RAYS}]",
    )
    parser.add_argument(
        "--reference-seed",
        default="0",
        metavar="SEED",
        help="seed of the reference's directions [default 0]",
    )
    add_settings_arguments(parser)


def _int_arg(raw: str, flag: str, lo: int, hi: int) -> int:
    try:
        value = int(raw)
    except (TypeError, ValueError):
        raise InputError(f"{flag}: must be an integer (got {raw!r})") from None
    if not lo <= value <= hi:
        raise InputError(f"{flag}: must be in [{lo}, {hi}] (got {value})")
    return value


def reference_for_renderer(
    renderer, settings, rays: int = DEFAULT_RAYS, seed: int = 0, progress=None
):
    """Reference of the renderer's last frame (it must hold the "surface" output).

    Returns the :class:`~wgpu_psrao.reference.ReferenceResult` and the mask.
    """
    from .reference import reference_ao

    mask, position, normal = renderer.surface()
    result = reference_ao(
        renderer.scene.triangles(),
        position,
        normal,
        mask,
        settings.radius,
        rays=rays,
        falloff=settings.falloff,
        seed=seed,
        progress=progress,
        min_offset=renderer.pixel_offsets(settings),
    )
    return result, mask


def reference_meta(result, mask, ao) -> dict:
    """The ``"reference"`` entry of meta.json."""
    m = mask.astype(bool)
    err = (ao.astype(np.float64) - result.ao.astype(np.float64))[m]
    se = result.stderr.astype(np.float64)[m]
    off = np.asarray(result.offset, dtype=np.float64)
    off = off[m] if off.ndim else np.array([float(off)])
    n = int(m.sum())
    return {
        "rays": result.rays,
        "files": ["reference_ao.npy", "reference_stderr.npy"],
        "definition": "A(x) = fraction of cosine-weighted directions with no hit within the "
        "radius (weighted by the falloff), traced with Embree against the whole scene",
        "pixels": n,
        "seconds": result.seconds,
        "stderr_mean": float(se.mean()) if n else 0.0,
        "stderr_max": float(se.max()) if n else 0.0,
        "offset_min": float(off.min()) if off.size else 0.0,
        "offset_max": float(off.max()) if off.size else 0.0,
        "render_error": {
            "mae": float(np.abs(err).mean()) if n else 0.0,
            "rmse": float(np.sqrt((err**2).mean())) if n else 0.0,
            "bias": float(err.mean()) if n else 0.0,
        },
    }


def run(args: argparse.Namespace) -> int:
    from .cli import load_scene_arg, settings_from_args
    from .export import check_output_dir, export_files, npy_bytes, write_directory
    from .progress import ProgressBar
    from .renderer import Renderer

    if not args.export:
        raise InputError("--export: give an output directory")
    rays = _int_arg(args.rays, "--rays", 2, 65536)
    seed = _int_arg(args.reference_seed, "--reference-seed", 0, 2**63 - 1)
    out = check_output_dir(args.export, "--export")
    scene = load_scene_arg(args.scene)
    settings = settings_from_args(args, scene.render_settings())

    t0 = time.perf_counter()
    renderer = Renderer(scene, settings)
    frame = renderer.render(outputs=("ao", "surface"))
    files = export_files(renderer, frame, settings)
    with ProgressBar(label="reference") as bar:
        result, mask = reference_for_renderer(renderer, settings, rays, seed, progress=bar)
    ao = renderer.ao(blurred=frame.plan.blur)
    meta = json.loads(files["meta.json"])
    meta["reference"] = reference_meta(result, mask, ao)
    meta["reference"]["seed"] = seed
    meta["reference"]["render_error"]["compared"] = "ao_blurred" if frame.plan.blur else "ao"
    files["reference_ao.npy"] = npy_bytes(result.ao.astype(np.float32))
    files["reference_stderr.npy"] = npy_bytes(result.stderr.astype(np.float32))
    files["meta.json"] = json.dumps(meta, indent=2).encode()
    write_directory(out, files)
    ref = meta["reference"]
    print(f"exported {', '.join(files)} to {out}")
    print(
        f"reference: {rays} rays x {ref['pixels']} pixels in {result.seconds:.2f} s, "
        f"Monte Carlo error (standard error) mean {ref['stderr_mean']:.4f}, "
        f"max {ref['stderr_max']:.4f}"
    )
    e = ref["render_error"]
    print(
        f"{settings.method} render vs reference: MAE {e['mae']:.4f}, RMSE {e['rmse']:.4f}, "
        f"bias {e['bias']:+.4f}; total {time.perf_counter() - t0:.2f} s"
    )
    return 0

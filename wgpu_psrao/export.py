"""Atomic output: every file is written to a temporary sibling and renamed into place.

A failing run never leaves a partial file and never changes an existing one.
An export directory is assembled in a temporary sibling directory, and a run's
outputs (its PNG, its export directory) are all staged before any of them is
moved into place (write_outputs).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .errors import culprit


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    write_outputs(files={path: data})


def _staged_file(p: Path, data: bytes) -> Path:
    """``data`` in a temporary sibling of ``p`` (what ``os.replace`` then moves in)."""
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise culprit(str(p), "is a directory, expected a file name")
    if not parent.is_dir():
        raise culprit(str(p), f"directory {parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=parent)
    try:
        # mkstemp makes the file private (0600); the output gets the mode open() gives
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def _staged_directory(out: Path, files: dict[str, bytes]) -> Path:
    """``files`` in a temporary sibling directory of ``out``."""
    parent = out.parent if str(out.parent) else Path(".")
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    try:
        for name, data in files.items():
            with open(stage / name, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return stage


def write_outputs(
    files: dict[str | Path, bytes] | None = None,
    directories: dict[str | Path, dict[str, bytes]] | None = None,
) -> None:
    """Write a run's every output all or nothing: each file (``files``: path -> bytes)
    and each directory's files (``directories``: path -> {name: bytes}) are first staged
    in temporary siblings, and only once all of them are written are they moved into
    place (``os.replace``, atomic per file). So a run that fails to write one output
    (a full disk, a directory that cannot be made) leaves every existing one as it was,
    the PNG beside an export directory too. An OSError exits 2 naming the path."""
    staged: list[tuple[Path, Path]] = []  # (temporary file, final path)
    stages: list[tuple[Path, Path, list[str]]] = []  # (temporary dir, final dir, names)
    current = ""
    try:
        for path, data in (files or {}).items():
            current = str(path)
            staged.append((_staged_file(Path(path), data), Path(path)))
        for path, contents in (directories or {}).items():
            current = str(path)
            stages.append((_staged_directory(Path(path), contents), Path(path), list(contents)))
        for tmp, p in staged:
            current = str(p)
            os.replace(tmp, p)
        for stage, out, names in stages:
            current = str(out)
            out.mkdir(exist_ok=True)
            for name in names:
                os.replace(stage / name, out / name)
    except OSError as e:
        raise culprit(current, f"cannot write ({e.strerror})") from None
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        for stage, _, _ in stages:
            shutil.rmtree(stage, ignore_errors=True)


def png_bytes(rgba: np.ndarray) -> bytes:
    import imageio.v3 as iio

    return iio.imwrite("<bytes>", np.ascontiguousarray(rgba), extension=".png")


def npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def check_output_path(path: str | Path, flag: str, suffix: str | None = None) -> Path:
    """Validate an output file path before any work is done."""
    p = Path(path)
    if p.is_dir():
        raise culprit(f"{flag} {p}", "is a directory, expected a file name")
    if suffix and p.suffix.lower() != suffix:
        raise culprit(f"{flag} {p}", f"must end in {suffix}")
    return _check_writable_parent(p, flag)


def check_output_dir(path: str | Path, flag: str) -> Path:
    """Validate an output directory (it may exist) before any work is done."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise culprit(f"{flag} {p}", "exists and is not a directory")
    return _check_writable_parent(p, flag)


def _check_writable_parent(p: Path, flag: str) -> Path:
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise culprit(f"{flag} {p}", f"directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise culprit(f"{flag} {p}", f"directory {parent} is not writable")
    return p


def write_directory(out_dir: str | Path, files: dict[str, bytes]) -> list[Path]:
    """Write ``files`` into ``out_dir`` all or nothing (write_outputs)."""
    write_outputs(directories={out_dir: files})
    return [Path(out_dir) / name for name in files]


def export_files(renderer, frame, settings) -> dict[str, bytes]:
    """The files of ``render --export``, following what the frame has: ao.npy (+
    ao_blurred.npy) where it has AO, mask.npy, position.npy, normal.npy,
    shading_normal.npy where it has smooth shading, iterations.npy with the
    "iterations" view, meta.json (listing them)."""
    plan = frame.plan
    mask, position, normal = renderer.surface()
    files = {}
    if plan.ao:
        files["ao.npy"] = npy_bytes(renderer.ao().astype(np.float32))
    if plan.blur:
        files["ao_blurred.npy"] = npy_bytes(renderer.ao(blurred=True).astype(np.float32))
    files["mask.npy"] = npy_bytes(mask)
    files["position.npy"] = npy_bytes(position)
    files["normal.npy"] = npy_bytes(normal)
    if plan.smooth:
        files["shading_normal.npy"] = npy_bytes(renderer.shading_normal())
    if plan.counts_iterations:
        files["iterations.npy"] = npy_bytes(renderer.iterations())
    meta = metadata(renderer, frame, settings)
    meta["files"] = [*files, "meta.json"]
    files["meta.json"] = json.dumps(meta, indent=2).encode()
    return files


def directions_used(settings) -> dict | None:
    """meta.json ``directions``: the set the AO's directions came from; None for the
    methods that read none (lattice.py, lib_sequence.wgsl)."""
    from .lattice import lattice
    from .settings import SEQUENCE_METHODS

    if settings.method not in SEQUENCE_METHODS:
        return None
    used = settings.effective_directions
    if used != "lattice":
        return {"set": used}
    lat = lattice(settings.samples)
    return {"set": used, "points": lat.n, "g": lat.g, "b1": list(lat.b1), "b2": list(lat.b2)}


def metadata(renderer, frame, settings) -> dict:
    cam = renderer.camera
    w, h = settings.width, settings.height
    params = renderer.frame_params(settings)
    near, far = renderer.clip_planes()
    return {
        "width": w,
        "height": h,
        "scene": renderer.scene.source,
        "camera": cam.as_dict(),
        "view_matrix": cam.view_matrix().tolist(),
        "projection_matrix": cam.projection(w / h, near, far).tolist(),
        "projection_convention": "WebGPU clip z in [0, 1], reverse-Z (near -> 1), "
        "right-handed view space looking down -z",
        "settings": settings.as_dict(),
        "steps_used": settings.effective_steps,
        # the direction set (--directions resolved) and, for the lattice, its generator
        # and reduced basis (units of 1/samples: lattice.py)
        "directions": directions_used(settings),
        # texels the first passes rendered beyond each image edge (the setting resolved)
        "guard_band": renderer.guard_band(settings),
        # how the back layer was found (--back-pass resolved), None without one
        "back_pass": back_pass(renderer),
        # the hierarchical march's counts: directions the iteration cap cut short
        "march": renderer.march_stats(),
        "effects": list(renderer.scene.effects),
        "passes": frame.passes,
        "accumulate": {
            "frames": frame.accumulated,
            "directions_per_pixel": frame.accumulated * settings.samples,
        },
        "submission": frame.submission,
        "queue_ms": frame.queue_ms,
        "timings_ms": frame.timings_ms,
        "wall_ms": frame.wall_ms,
        "timing_method": frame.timing_method,
        "frame_ms": frame.frame_ms,
        "self_offset": float(params["self_offset"]),
        "packing_box": {
            "min_camera_relative": params["box_min"][:3].tolist(),
            "extent": params["box_extent"][:3].tolist(),
        },
        # the boxes the packed storage quantizes in (--packing-frame): the scene's one,
        # or one per mesh from its first triangle on (the id word's high bits say which)
        # (and each box's self_offset: with a box per mesh, psrao offsets a pixel's rays
        # by its own mesh's box's)
        "packing_boxes": [
            {
                "first_triangle": int(first),
                "min_camera_relative": lo.tolist(),
                "extent": e.tolist(),
                "self_offset": off,
            }
            for (first, lo, e), off in zip(
                renderer.packing_boxes(settings), renderer.box_offsets(settings), strict=True
            )
        ],
        "triangle_count": renderer.triangle_count,
        "gpu_memory_bytes": frame.gpu_memory_bytes,
        "gpu_memory_total_bytes": sum(frame.gpu_memory_bytes.values()),
        "adapter": renderer.ctx.summary(),
    }


def back_pass(renderer) -> str | None:
    """The back pass the last frame ran ("raster", "compute" or "fused"; settings.back_pass
    "auto" resolved), None when it held no back layer."""
    plan = getattr(renderer, "last_plan", None)
    return plan.back_pass if plan is not None and plan.back else None

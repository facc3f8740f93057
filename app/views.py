"""The views the GUI offers and the error heatmap against the Embree reference.

Renderer views (``Settings.view``) are drawn by its composite pass; the error
view is the GUI's own: |A_gpu - A_ref| needs the CPU reference
(:func:`wgpu_psrao.reference.reference_ao`), traced in a background thread on
request, with progress. The reference belongs to one camera, image size,
radius and falloff; when any of them changes the heatmap is marked stale
(and kept on screen) until it is computed again.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from wgpu_psrao.settings import VIEWS

ERROR_VIEW = "error"
ALL_VIEWS = (*VIEWS, ERROR_VIEW)
VIEW_LABELS = {
    "final": "final (AO x shading)",
    "ao": "ambient occlusion",
    "normal": "normals",
    "depth": "depth",
    "ids": "triangle ids",
    "vertex0": "stored vertex 0",
    "vertex1": "stored vertex 1",
    "vertex2": "stored vertex 2",
    "iterations": "march iterations",
    "back_depth": "back layer depth",
    "peel_depth": "peel layer depth",
    ERROR_VIEW: "error vs Embree reference",
}
VIEW_HELP = {
    "final": "the picture: AO times ambient + Lambert shading",
    "ao": "the ambient accessibility A(x) the AO pass computed (white = open)",
    "normal": "the geometric normal of each pixel's triangle, n * 0.5 + 0.5",
    "depth": "view depth, near = white, far = black",
    "ids": "each pixel's triangle id as a hashed colour",
    "vertex0": "vertex 0 of each pixel's stored triangle as a colour in the packing box "
    "(quantization shows as bands)",
    "vertex1": "vertex 1 of the stored triangle as a colour in the packing box",
    "vertex2": "vertex 2 of the stored triangle as a colour in the packing box",
    "iterations": "hierarchical march: mean traversal iterations per direction as a heatmap, "
    "log scale from 1 (dark blue) to the cap (red: the cap cuts directions short there); "
    "needs march = hierarchical",
    "back_depth": "the back layer (layers = 2 or 3): the view depth of the nearest back face "
    "behind the front surface of the same closed mesh, on the depth view's scale; dark red "
    "where there is none (open meshes such as the floor); needs layers = 2",
    "peel_depth": "the peel layer (layers = 3): the view depth of the nearest triangle behind "
    "each pixel's solid (what the box hides of the step, the sphere of the floor), on the "
    "depth view's scale; dark blue where there is none; needs layers = 3",
    ERROR_VIEW: "signed error A_gpu - A_ref per pixel: red = GPU too open (misses occlusion "
    "the Embree reference sees, e.g. hidden or off-screen occluders), blue = GPU too dark, "
    "white = agrees; computed on request, stale after a camera move",
}


class Cancelled(Exception):
    pass


@dataclass
class ReferenceJob:
    key: tuple
    total: int = 1
    done: int = 0
    started: float = field(default_factory=time.perf_counter)
    result: np.ndarray | None = None
    error: str | None = None
    cancel: bool = False
    thread: threading.Thread | None = None

    @property
    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    @property
    def fraction(self) -> float:
        return self.done / max(self.total, 1)


def reference_key(renderer, settings) -> tuple:
    """What the reference depends on: geometry, camera, size, radius, falloff."""
    return (
        renderer._geometry_version,
        renderer.camera,
        (settings.width, settings.height),
        settings.radius,
        settings.falloff,
    )


class ErrorHeatmap:
    def __init__(self) -> None:
        self.job: ReferenceJob | None = None
        self.mask: np.ndarray | None = None
        self.reference: np.ndarray | None = None  # A_ref of the finished job
        self.reference_key: tuple | None = None
        self.image: np.ndarray | None = None  # (H, W, 4) uint8
        self.stats: dict[str, float] = {}
        self.scale = 0.25  # |error| drawn at full colour

    # --------------------------------------------------------------- status
    def stale(self, key: tuple) -> bool:
        return self.reference_key is not None and self.reference_key != key

    def running(self) -> bool:
        return self.job is not None and self.job.running

    # ---------------------------------------------------------------- work
    def request(self, renderer, settings, rays: int, threads: int | None = None) -> None:
        """Trace the reference for the current surface in a background thread."""
        from wgpu_psrao.reference import reference_ao

        self.cancel()
        mask, pos, nrm = renderer.surface()
        tris = renderer.scene.triangles()
        # The shading points lie on the *stored* triangles (quantized when packed), up
        # to the renderer's error bound from the true surface: start the reference's
        # rays at least that far out, as the GPU's own secondary rays do.
        min_offset = renderer.self_offset(settings)
        job = ReferenceJob(key=reference_key(renderer, settings), total=int(mask.sum()))

        def progress(done: int, total: int) -> None:
            job.done, job.total = done, total
            if job.cancel:
                raise Cancelled

        def work() -> None:
            try:
                res = reference_ao(
                    tris,
                    pos,
                    nrm,
                    mask,
                    settings.radius,
                    rays=rays,
                    falloff=settings.falloff,
                    seed=settings.seed,
                    progress=progress,
                    threads=threads,
                    min_offset=min_offset,
                )
                job.result = res.ao
                job.done = job.total
            except Cancelled:
                job.error = "cancelled"
            except Exception as e:  # shown in the panel; the GUI keeps running
                job.error = f"reference failed: {type(e).__name__}: {e}"

        job.thread = threading.Thread(target=work, name="psrao-reference", daemon=True)
        self.job = job
        self._pending_mask = mask
        job.thread.start()

    def cancel(self) -> None:
        if self.job is not None and self.job.running:
            self.job.cancel = True
            self.job.thread.join(timeout=30)

    def poll(self) -> bool:
        """Take a finished job's result; True when a new reference arrived."""
        job = self.job
        if job is None or job.running or job.result is None:
            return False
        self.reference, self.reference_key, self.mask = job.result, job.key, self._pending_mask
        job.result = None
        return True

    def update(self, gpu_ao: np.ndarray) -> None:
        """Heatmap of ``gpu_ao`` against the reference (same size only)."""
        if self.reference is None or gpu_ao.shape != self.reference.shape:
            return
        err = np.where(self.mask, gpu_ao.astype(np.float64) - self.reference, 0.0)
        m = self.mask
        n = max(int(m.sum()), 1)
        self.stats = {
            "mean_abs": float(np.abs(err[m]).sum() / n),
            "rmse": float(np.sqrt((err[m] ** 2).sum() / n)),
            "max_abs": float(np.abs(err[m]).max()) if m.any() else 0.0,
            "bias": float(err[m].sum() / n),
            "pixels": float(m.sum()),
        }
        self.image = heatmap_rgba(err, m, self.scale)


def heatmap_rgba(err: np.ndarray, mask: np.ndarray, scale: float) -> np.ndarray:
    """Diverging map: blue (negative: GPU too dark) - white (0) - red (positive: GPU too
    open); dark grey off the mask."""
    t = np.clip(err / max(scale, 1e-12), -1.0, 1.0)
    pos, neg = np.clip(t, 0, 1), np.clip(-t, 0, 1)
    rgb = np.empty((*err.shape, 3))
    rgb[..., 0] = 1.0 - neg * 0.85
    rgb[..., 1] = 1.0 - (pos + neg) * 0.85
    rgb[..., 2] = 1.0 - pos * 0.85
    rgb[~mask] = 0.18
    out = np.empty((*err.shape, 4), dtype=np.uint8)
    out[..., :3] = np.round(rgb * 255).astype(np.uint8)
    out[..., 3] = 255
    return out

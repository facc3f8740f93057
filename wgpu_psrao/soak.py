"""A soak run: many offscreen frames with changing settings and periodic resizes.

    python -m wgpu_psrao.soak --frames 10000 --resize-every 100

Reports host RSS, GPU bytes held, buffers/textures created and pipelines
compiled, so a leak or a per-frame allocation shows as a number.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from .renderer import Renderer
from .scene import load_scene
from .settings import FALLOFFS, VIEWS


def rss_mib() -> float:
    """Current resident set size of this process (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return 0.0


def soak(frames: int = 10000, resize_every: int = 100, size: tuple[int, int] = (64, 48)) -> dict:
    scene = load_scene()
    base = scene.render_settings().replace(width=size[0], height=size[1], samples=1, steps=1)
    r = Renderer(scene, base)
    sizes = [size, (size[0] + 8, size[1] + 6)]
    bits = [(11, 11, 10), (8, 8, 8), (10, 12, 10)]
    warmup = 2 * resize_every
    created_prev = r.res.created
    between = 0
    gpu_bytes: dict[tuple[int, int], set[int]] = {}
    rss_start = rss_end = 0.0
    pipelines_after_warmup = 0
    t0 = time.perf_counter()
    for i in range(frames):
        w, h = sizes[(i // resize_every) % 2]
        s = base.replace(
            width=w,
            height=h,
            radius=0.2 + 0.05 * (i % 9),
            samples=1 + i % 4,
            steps=1 + i % 3,
            seed=i,
            bits=bits[i % 3],
            falloff=FALLOFFS[(i // 7) % 3],
            blur=(i // 5) % 2 == 0,
            view=VIEWS[i % 2],  # final / ao: both read the AO (no texture churn)
        )
        frame = r.render(settings=s, outputs=("image", "ao", "surface"))
        if i == warmup:
            rss_start = rss_mib()
            pipelines_after_warmup = r.pipeline_creations
        if i >= warmup:
            resized = i % resize_every == 0
            blur_toggle = i % 5 == 0  # the blur's textures come and go with the setting
            if not resized and not blur_toggle:
                between += r.res.created - created_prev
            if frame.plan.blur:
                gpu_bytes.setdefault((w, h), set()).add(r.res.total_bytes())
        created_prev = r.res.created
    rss_end = rss_mib()
    spread = max((max(v) - min(v) for v in gpu_bytes.values()), default=0)
    return {
        "frames": frames,
        "resize_every": resize_every,
        "seconds": time.perf_counter() - t0,
        "rss_mib_after_warmup": rss_start,
        "rss_mib_at_end": rss_end,
        "rss_growth_mib": rss_end - rss_start,
        "pipelines_after_warmup": pipelines_after_warmup,
        "pipelines_at_end": r.pipeline_creations,
        "allocations_between_resizes": between,
        "gpu_bytes_by_size": {f"{k[0]}x{k[1]}": sorted(v) for k, v in gpu_bytes.items()},
        "gpu_bytes_spread": spread,
        "resources_created": r.res.created,
        "device": r.ctx.describe(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=10000)
    ap.add_argument("--resize-every", type=int, default=100)
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--height", type=int, default=48)
    a = ap.parse_args()
    print(json.dumps(soak(a.frames, a.resize_every, (a.width, a.height)), indent=2))


if __name__ == "__main__":
    main()

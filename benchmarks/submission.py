"""Frame wall time of the two submission modes, interleaved frame by frame.

    python benchmarks/submission.py [--width 640 --height 480 --frames 10]

"pass": one command buffer per pass, each submitted and waited for (what
``--frames`` and the bench use); "frame": every pass in one command buffer, one
submission, one wait. Every pass is forced to run (invalidate) and the two
modes alternate, so a change of machine load hits both alike. Prints the median
and [min .. max] of the render() call's wall time over the frames after one
warm-up frame each.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from common import exits_on_error

from wgpu_psrao import Renderer, load_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--frames", type=int, default=10)
    a = ap.parse_args()
    scene = load_scene()
    r = Renderer(scene, scene.render_settings().replace(width=a.width, height=a.height))
    times: dict[str, list[float]] = {"pass": [], "frame": []}
    for i in range(a.frames + 1):
        for mode in times:
            r.invalidate()
            f = r.render(submit=mode)
            if i:
                times[mode].append(f.frame_ms)
    print(f"{r.ctx.describe()}, {a.width}x{a.height}, {a.frames} frames per mode")
    check = getattr(r.ctx, "timestamp_check", None)
    if check is not None:
        print(check.describe())
    for mode, v in times.items():
        print(f"  {mode:<5} median {statistics.median(v):8.2f} ms  [{min(v):.2f} .. {max(v):.2f}]")


if __name__ == "__main__":
    sys.exit(exits_on_error("submission.py", main))

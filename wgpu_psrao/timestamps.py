"""Whether a device's GPU timestamps can be trusted, checked once per device.

A frame submitted as one command buffer has no per-pass wall clock; its pass
times can only come from timestamp queries, and those are not always what a
pass costs: wgpu-py exposes no timestamp period, so ticks are read as
nanoseconds (true on the Vulkan drivers measured, not on every device), and
lavapipe's leave out work its driver does on the CPU at dispatch (it re-compiles
a shader whose loop bound is a uniform at every dispatch: the blur passes measure
0.0 ms by timestamps against 4.4 ms submit + wait).

The check, once per device, on two measurements:

1. a probe: one submission of :data:`PROBE_PASSES` compute passes of known busy
   work (wgsl/tools/timestamp_probe.wgsl), after a warm-up, the work grown until the
   submission takes at least :data:`PROBE_MIN_MS` on the wall clock; the passes'
   timestamp durations must sum to between :data:`LOW` and :data:`HIGH` times
   that wall time (submit to the mapped result);
2. the renderer's first frame on the device, submitted pass by pass: each pass's
   timestamp duration must be within ``REL * wall + ABS_MS`` of its own submit +
   wait time, and their sum within [LOW, HIGH] of the frame's (less ABS_MS).

Both pass: trusted. Until the frame was seen the renderer times pass by pass.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

PROBE_MIN_MS = 20.0  # the probe submission's minimum wall time
PROBE_PASSES = 8  # as many as a frame has; short passes are where timestamps go wrong
LOW, HIGH = 0.8, 1.05  # the stated tolerance: sum of timestamps / wall time
REL, ABS_MS = 0.25, 1.0  # per pass: |timestamps - wall| <= REL * wall + ABS_MS
_WORKGROUPS = 64
_MAX_ITERATIONS = 1 << 26


@dataclass(frozen=True)
class ProbeResult:
    timestamps_ms: float  # sum of the probe passes' timestamp durations
    wall_ms: float  # the probe submission: submit to mapped result, CPU clock
    iterations: int

    @property
    def ratio(self) -> float:
        return self.timestamps_ms / self.wall_ms if self.wall_ms > 0 else 0.0

    @property
    def ok(self) -> bool:
        return LOW <= self.ratio <= HIGH


@dataclass(frozen=True)
class TimestampCheck:
    trusted: bool
    probe: ProbeResult
    passes: dict[str, tuple[float, float]] = field(default_factory=dict)  # (stamps, wall)
    reason: str = ""

    def describe(self) -> str:
        verdict = "trusted" if self.trusted else "not trusted"
        p = self.probe
        return (
            f"timestamps {verdict}: probe {p.timestamps_ms:.2f} ms by timestamps vs "
            f"{p.wall_ms:.2f} ms wall (ratio {p.ratio:.3f}, needs {LOW}..{HIGH})"
            + (f"; {self.reason}" if self.reason else "")
        )


def verdict(ctx) -> bool | None:
    """True/False once the device was checked, None before (or without timestamps: False)."""
    if not ctx.has_timestamps:
        return False
    check = getattr(ctx, "timestamp_check", None)
    return None if check is None else check.trusted


def check_frame(ctx, stamps: dict[str, float], wall: dict[str, float]) -> TimestampCheck:
    """Decide from a frame submitted pass by pass (and the probe, run now); cached."""
    cached = getattr(ctx, "timestamp_check", None)
    if cached is not None:
        return cached
    probe = _probe(ctx.device)
    bad = [
        f"{name} {stamps[name]:.2f} ms by timestamps vs {w:.2f} ms wall"
        for name, w in wall.items()
        if abs(stamps.get(name, 0.0) - w) > REL * w + ABS_MS
    ]
    total_s, total_w = sum(stamps.values()), sum(wall.values())
    sum_ok = LOW * total_w - ABS_MS <= total_s <= HIGH * total_w + ABS_MS
    reason = "; ".join(bad[:3])
    if not sum_ok:
        reason = f"frame {total_s:.2f} ms by timestamps vs {total_w:.2f} ms wall" + (
            f"; {reason}" if reason else ""
        )
    check = TimestampCheck(
        probe.ok and not bad and sum_ok,
        probe,
        {name: (stamps.get(name, 0.0), w) for name, w in wall.items()},
        reason,
    )
    ctx.timestamp_check = check
    return check


def _probe(device) -> ProbeResult:
    import wgpu

    from .shaders import compile_shader

    usage = wgpu.BufferUsage
    module = compile_shader(device, "timestamp_probe.wgsl")
    pipeline = device.create_compute_pipeline(
        label="psrao:timestamp-probe",
        layout="auto",
        compute={"module": module, "entry_point": "main"},
    )
    n_q = 2 * PROBE_PASSES
    iterations = device.create_buffer(
        label="psrao:probe-iterations", size=16, usage=usage.STORAGE | usage.COPY_DST
    )
    sink = device.create_buffer(
        label="psrao:probe-sink", size=_WORKGROUPS * 256, usage=usage.STORAGE
    )
    queries = device.create_query_set(label="psrao:probe-queries", type="timestamp", count=n_q)
    resolved = device.create_buffer(
        label="psrao:probe-resolved", size=8 * n_q, usage=usage.QUERY_RESOLVE | usage.COPY_SRC
    )
    readback = device.create_buffer(
        label="psrao:probe-readback", size=8 * n_q, usage=usage.MAP_READ | usage.COPY_DST
    )
    bind_group = device.create_bind_group(
        label="psrao:timestamp-probe",
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": iterations, "offset": 0, "size": 16}},
            {"binding": 1, "resource": {"buffer": sink, "offset": 0, "size": sink.size}},
        ],
    )

    def run(n: int) -> tuple[float, float]:
        device.queue.write_buffer(iterations, 0, np.array([n, 0, 0, 0], np.uint32).tobytes())
        enc = device.create_command_encoder(label="psrao:timestamp-probe")
        for i in range(PROBE_PASSES):
            cp = enc.begin_compute_pass(
                label="psrao:timestamp-probe",
                timestamp_writes={
                    "query_set": queries,
                    "beginning_of_pass_write_index": 2 * i,
                    "end_of_pass_write_index": 2 * i + 1,
                },
            )
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, bind_group)
            cp.dispatch_workgroups(_WORKGROUPS, 1, 1)
            cp.end()
        enc.resolve_query_set(queries, 0, n_q, resolved, 0)
        enc.copy_buffer_to_buffer(resolved, 0, readback, 0, 8 * n_q)
        cmd = enc.finish()
        t0 = time.perf_counter()
        device.queue.submit([cmd])
        readback.map_sync(wgpu.MapMode.READ)
        wall = (time.perf_counter() - t0) * 1e3
        ticks = np.frombuffer(readback.read_mapped(), dtype=np.uint64).astype(np.int64)
        readback.unmap()
        spans = np.maximum(ticks[1::2] - ticks[0::2], 0)
        return float(spans.sum()) / 1e6, wall

    n = 64
    try:
        run(n)  # warm-up: a first dispatch may include the driver's own compilation
        while True:
            stamps, wall = run(n)
            if wall >= PROBE_MIN_MS or n >= _MAX_ITERATIONS:
                break
            n = int(min(_MAX_ITERATIONS, n * max(2.0, 1.5 * PROBE_MIN_MS / max(wall, 1e-3))))
    finally:
        for obj in (iterations, sink, resolved, readback, queries):
            obj.destroy()
    return ProbeResult(stamps, wall, n)


__all__ = [
    "ABS_MS",
    "HIGH",
    "LOW",
    "PROBE_MIN_MS",
    "REL",
    "ProbeResult",
    "TimestampCheck",
    "check_frame",
    "verdict",
]

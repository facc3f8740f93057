"""The ``rtao`` peer: a full-scene GPU ray tracer over a CPU-built BVH.

The accuracy ceiling on the GPU: it sees every triangle (hidden and
off-screen ones too) with the reference's estimator, and costs a BVH
traversal per ray. Mapping: samples = rays per pixel, steps unused,
radius = ray length.
"""

from __future__ import annotations

from ..bvh import build_bvh
from .base import (
    AO_IO_BINDINGS,
    FRAME_BINDING,
    FRAME_COUNTS_BINDING,
    MESH_BINDINGS,
    Binding,
    ComputePass,
    sequence_defines,
)
from .occlusion import FALLOFF_CODES


class RtaoPass(ComputePass):
    name = "ao"
    shader = "rtao_pass.wgsl"
    stage = "ao"
    render_grid = True  # as every AO pass: reads the render grid, writes the image's
    ao_grid = True  # with --ao-resolution half: over the AO's half grid
    uses_steps = False

    def __init__(self) -> None:
        self._bvh = None
        self._bvh_version = None  # renderer geometry version the BVH was built for
        self._uploaded = None  # (geometry version, eye) of the node bounds on the GPU
        self.build_seconds = 0.0

    def bindings(self, plan):
        return [
            FRAME_BINDING,
            *MESH_BINDINGS,
            FRAME_COUNTS_BINDING,
            Binding(5, "bvh_nodes", "storage_ro"),
            Binding(6, "bvh_order", "storage_ro"),
            *AO_IO_BINDINGS,
        ]

    def constants(self, plan):
        return {"FALLOFF": FALLOFF_CODES[plan.falloff]}

    def defines(self, plan):
        return sequence_defines(plan)

    def bvh_for(self, r):
        """The BVH of the renderer's scene (built once per geometry version)."""
        import time

        if self._bvh_version != r._geometry_version or self._bvh is None:
            t0 = time.perf_counter()
            positions, indices = r._positions64, r.scene.merged()[1]
            self._bvh = build_bvh(positions[indices])
            self.build_seconds = time.perf_counter() - t0
            self._bvh_version = r._geometry_version
            self._uploaded = None
        return self._bvh

    def prepare(self, r, plan) -> None:
        import wgpu

        bvh = self.bvh_for(r)
        usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        key = (r._geometry_version, tuple(r.camera.eye))
        missing = "bvh_nodes" not in r.res or "bvh_order" not in r.res
        if missing or self._uploaded is None or self._uploaded[0] != key[0]:
            # new buffers: the renderer's bind groups are keyed by their creation
            nodes = bvh.packed_nodes(r.camera.eye)
            r.res.buffer("bvh_nodes", nodes.nbytes, usage, data=nodes.tobytes())
            r.res.buffer("bvh_order", bvh.order.nbytes, usage, data=bvh.order.tobytes())
            self._uploaded = key
        elif self._uploaded != key:
            # the eye moved: same buffer objects (bind groups stay valid), new bounds
            nodes = bvh.packed_nodes(r.camera.eye)
            r.device.queue.write_buffer(r.res.get("bvh_nodes"), 0, nodes.tobytes())
            self._uploaded = key


__all__ = ["RtaoPass"]

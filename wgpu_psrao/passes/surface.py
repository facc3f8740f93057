"""Surface pass: each pixel's point and normal from its own stored triangle."""

from __future__ import annotations

from .base import FRAME_BINDING, MESH_BINDINGS, Binding, ComputePass, storage_bindings


class SurfacePass(ComputePass):
    name = "surface"
    shader = "surface_pass.wgsl"
    stage = "surface"

    def bindings(self, plan):
        out = [FRAME_BINDING, *MESH_BINDINGS, *storage_bindings(plan.storage)]
        out = list({b.index: b for b in out}.values())
        return [
            *out,
            Binding(20, "position", "store_rgba32float"),
            Binding(21, "normal", "store_rgba32float"),
        ]

    def defines(self, plan):
        return {"STORAGE": plan.storage.replace("-", "_")}

"""Surface pass: each pixel's point and normal from its own stored triangle."""

from __future__ import annotations

from .base import FRAME_BINDING, MESH_BINDINGS, Binding, ComputePass, storage_bindings


class SurfacePass(ComputePass):
    name = "surface"
    shader = "surface_pass.wgsl"
    stage = "surface"
    render_grid = True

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


class BackSurfacePass(SurfacePass):
    """The back layer's plane per texel: its point and normal (facing the eye) from the
    back layer's stored triangle, as the surface pass does for the front."""

    name = "back_surface"

    def bindings(self, plan):
        from ..frame import BACK

        out = [FRAME_BINDING, *MESH_BINDINGS]
        for b in storage_bindings(plan.storage):
            res = b.resource if b.resource in ("positions", "indices") else BACK + b.resource
            out.append(Binding(b.index, res, b.kind))
        out = list({b.index: b for b in out}.values())
        return [
            *out,
            Binding(20, "back_position", "store_rgba32float"),
            Binding(21, "back_normal", "store_rgba32float"),
        ]

"""Surface pass: each pixel's point and normal from its own stored triangle; with
``--store-pass resolve`` it first writes the triangle storage from the raster's ids."""

from __future__ import annotations

from .base import (
    FRAME_BINDING,
    MESH_BINDINGS,
    Binding,
    ComputePass,
    storage_bindings,
    store_bindings,
)


def resolve_bindings(storage: str, prefix: str = "") -> list[Binding]:
    """What a surface pass resolves with: the raster's triangle ids and the storage mode's
    textures it writes, the back layer's with ``prefix``."""
    return [Binding(13, prefix + "tri_id", "tex_uint"), *store_bindings(storage, prefix)]


class SurfacePass(ComputePass):
    name = "surface"
    shader = "surface_pass.wgsl"
    stage = "surface"
    render_grid = True
    prefix = ""  # of the layer's resources (frame.BACK for the back layer)
    planes = ("position", "normal")

    def bindings(self, plan):
        out = [FRAME_BINDING, *MESH_BINDINGS]
        if plan.resolve:
            out += resolve_bindings(plan.storage, self.prefix)
        else:
            for b in storage_bindings(plan.storage):
                shared = b.resource in ("positions", "indices", "frame")  # not the layer's own
                out.append(
                    Binding(b.index, b.resource if shared else self.prefix + b.resource, b.kind)
                )
        if self.resolves_back(plan):
            out += fused_back_bindings(plan.storage)
        if self.tags_meshes(plan):
            from .triangle import SOLID_BINDING

            out.append(SOLID_BINDING)
        out = list({b.index: b for b in out}.values())
        return [
            *out,
            Binding(20, self.planes[0], "store_rgba32float"),
            Binding(21, self.planes[1], "store_rgba32float"),
        ]

    def resolves_back(self, plan) -> bool:
        """Whether this pass also resolves the back layer the front pass kept (the front
        surface pass with --back-pass fused)."""
        return plan.fused_back

    def tags_meshes(self, plan) -> bool:
        """Whether position.w holds 1 + the texel's closed-mesh code (the front surface
        pass with --back-resolution half: a texel's check of its block's back plane,
        wgsl/psrao/lib_back.wgsl)."""
        return plan.back and plan.back_half

    def defines(self, plan):
        mode = plan.storage.upper().replace("-", "_")
        return {
            "STORAGE": plan.storage.replace("-", "_"),
            f"STORAGE_{mode}": 1,
            "RESOLVE": int(plan.resolve),
            "FUSED_BACK": int(self.resolves_back(plan)),
            "STORE_BACK": int(self.resolves_back(plan)),
            "BACK_HALF": int(self.tags_meshes(plan)),
        }

    def prepare(self, r, plan) -> None:
        """With the fused back pass (the triangle pass made the word) or the mesh tags:
        the solid codes."""
        if self.resolves_back(plan) or self.tags_meshes(plan):
            from .triangle import solid_codes

            solid_codes(r)


def fused_back_bindings(storage: str) -> list[Binding]:
    """What the surface pass resolves the fused back pass's candidates with: the solid
    codes, the front depth, the per-pixel word, and what it writes of the back layer
    (wgsl/frame/surface_pass.wgsl, FUSED_BACK)."""
    from .triangle import BACK_KEY_BUFFER, FRONT_DEPTH_BINDING, SOLID_BINDING, back_layer_writes

    return [SOLID_BINDING, FRONT_DEPTH_BINDING, BACK_KEY_BUFFER, *back_layer_writes(storage)]


class BackSurfacePass(SurfacePass):
    """The back layer's plane per texel: its point and normal (facing the eye) from the
    back layer's stored triangle, as the surface pass does for the front (and, with
    ``--store-pass resolve``, its storage from the back raster's ids)."""

    name = "back_surface"
    prefix = "back_"  # frame.BACK
    planes = ("back_position", "back_normal")

    def resolves_back(self, plan) -> bool:
        return False

    def tags_meshes(self, plan) -> bool:
        return False  # the raster back pass's layer is on the render grid

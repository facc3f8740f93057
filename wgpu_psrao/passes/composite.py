"""Composite pass: the picture (AO times diffuse shading) or a debug view."""

from __future__ import annotations

from .base import FRAME_BINDING, Binding, ComputePass, storage_bindings


class CompositePass(ComputePass):
    name = "composite"
    shader = "composite_pass.wgsl"
    stage = "composite"

    @staticmethod
    def reads(plan) -> dict[str, bool]:
        view = plan.view
        return {
            "triangles": view == "ids" or view.startswith("vertex"),
            "normal": view
            in ("final", "ao", "normal", "depth", "iterations", "back_depth", "peel_depth"),
            "ao": plan.ao and view in ("final", "ao"),
            "iterations": view == "iterations",
            "back_depth": view == "back_depth",
            "peel_depth": view == "peel_depth",
            "shading_normal": plan.smooth and plan.shading and view == "final",
        }

    def bindings(self, plan):
        reads = self.reads(plan)
        out = [FRAME_BINDING]
        if reads["triangles"]:
            out += storage_bindings(plan.storage)
        if reads["normal"]:
            out.append(Binding(21, "normal", "tex_float"))
        if reads["shading_normal"]:
            out.append(Binding(22, "shading_normal", "tex_float"))
        if reads["ao"]:
            out.append(Binding(33, plan.ao_final, "tex_float"))
        if reads["iterations"]:
            out.append(Binding(34, "ao_iterations", "tex_float"))
        if reads["back_depth"]:
            out.append(Binding(35, "back_normal", "tex_float"))
        if reads["peel_depth"]:
            from .base import MESH_BINDINGS

            out += [*MESH_BINDINGS, Binding(36, "peel_tri_id", "tex_uint")]
        return [*out, Binding(40, "color", "store_rgba8unorm")]

    def defines(self, plan):
        reads = self.reads(plan)
        view = plan.view
        d = {
            "READS_TRIANGLES": int(reads["triangles"]),
            "READS_NORMAL": int(reads["normal"]),
            "READS_AO": int(reads["ao"]),
            "SHADING": int(plan.shading),
            "SMOOTH": int(reads["shading_normal"]),
            "VIEW_" + ("VERTEX" if view.startswith("vertex") else view.upper()): 1,
        }
        if reads["back_depth"]:
            d["BACK_HALF"] = int(plan.back_half)  # the back layer per 2 x 2 block
        if reads["iterations"]:
            d["AO_HALF"] = int(plan.ao_half)  # the march's counts on the AO's grid
        if reads["triangles"]:
            d["STORAGE"] = plan.storage.replace("-", "_")
        if view.startswith("vertex"):
            d["VERTEX_INDEX"] = int(view[-1])
        return d

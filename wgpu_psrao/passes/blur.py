"""Blur passes: separable depth- and normal-aware blur of the AO (x, then y)."""

from __future__ import annotations

from .base import FRAME_BINDING, Binding, ComputePass


class BlurPass(ComputePass):
    shader = "blur_pass.wgsl"
    stage = "blur"

    def __init__(self, axis: int) -> None:
        self.axis = axis
        self.name = "blur_x" if axis == 0 else "blur_y"
        self.dst = "ao_tmp" if axis == 0 else "ao_blurred"

    def bindings(self, plan):
        # x reads the AO before the blur: one frame's, or the accumulated mean
        src = plan.ao_raw if self.axis == 0 else "ao_tmp"
        return [
            FRAME_BINDING,
            Binding(21, "normal", "tex_float"),
            Binding(31, src, "tex_float"),
            Binding(32, self.dst, "store_r32float"),
        ]

    def constants(self, plan):
        return {"AXIS": self.axis, "FIT": int(plan.blur_fit == "linear")}

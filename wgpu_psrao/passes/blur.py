"""Blur passes: separable depth- and normal-aware blur of the AO (x, then y)."""

from __future__ import annotations

from .base import FRAME_BINDING, Binding, ComputePass


class BlurPass(ComputePass):
    shader = "blur_pass.wgsl"
    stage = "blur"

    def __init__(self, axis: int) -> None:
        self.axis = axis
        self.name = "blur_x" if axis == 0 else "blur_y"
        self.src, self.dst = ("ao", "ao_tmp") if axis == 0 else ("ao_tmp", "ao_blurred")

    def bindings(self, plan):
        return [
            FRAME_BINDING,
            Binding(21, "normal", "tex_float"),
            Binding(31, self.src, "tex_float"),
            Binding(32, self.dst, "store_r32float"),
        ]

    def constants(self, plan):
        return {"AXIS": self.axis}

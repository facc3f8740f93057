"""Blur passes: separable depth- and normal-aware blur of the AO (x, then y)."""

from __future__ import annotations

from ..settings import BLUR_FITS
from .base import FRAME_BINDING, Binding, ComputePass


class BlurPass(ComputePass):
    shader = "blur_pass.wgsl"
    stage = "blur"
    ao_grid = True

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
        # FIT: the estimate's index in settings.BLUR_FITS (mean 0, linear 1, quadratic 2)
        return {"AXIS": self.axis, "FIT": BLUR_FITS.index(plan.blur_fit)}

"""Upsample pass: the AO from its half grid to the image's (--ao-resolution half).

Each image pixel takes the four half-grid texels around it, bilinear weights times
the blur's depth and normal weights against its own surface (a joint-bilateral
upsample, Kopf et al. 2007); the numpy mirror is wgpu_psrao/upsample.py.
"""

from __future__ import annotations

from ..frame import AO_UPSAMPLED
from .base import FRAME_BINDING, Binding, ComputePass


class UpsamplePass(ComputePass):
    name = "upsample"
    shader = "upsample_pass.wgsl"
    stage = "blur"  # its weights are the blur's (blur_depth_sigma, blur_normal_power)

    def bindings(self, plan):
        return [
            FRAME_BINDING,
            Binding(20, "position", "tex_float"),
            Binding(21, "normal", "tex_float"),
            Binding(31, plan.ao_blurred_or_raw, "tex_float"),
            Binding(32, AO_UPSAMPLED, "store_r32float"),
        ]

    def defines(self, plan):
        return {"AO_HALF": 1}  # the AO's grid as the passes before wrote it


__all__ = ["UpsamplePass"]

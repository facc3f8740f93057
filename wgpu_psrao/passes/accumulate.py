"""Accumulate pass: the running mean of the AO over frames, before the blur.

Frame k of an accumulation (FrameParams.frame_index = k, the renderer counts)
adds this frame's AO to a running sum texture and writes sum / (k + 1); frame 0
starts the sum. Everything stays on the GPU: no read-back between frames.
"""

from __future__ import annotations

from .base import FRAME_BINDING, Binding, ComputePass


class AccumulatePass(ComputePass):
    name = "accumulate"
    shader = "accumulate_pass.wgsl"
    stage = "accumulate"
    ao_grid = True

    def bindings(self, plan):
        return [
            FRAME_BINDING,
            Binding(30, "ao", "tex_float"),
            Binding(34, "ao_sum", "rw_r32float"),
            Binding(35, "ao_mean", "store_r32float"),
        ]


__all__ = ["AccumulatePass"]

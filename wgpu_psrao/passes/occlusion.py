"""AO pass: the thesis' screen-space march with exact ray-triangle tests (3.2.2)."""

from __future__ import annotations

from .base import (
    AO_IO_BINDINGS,
    FRAME_BINDING,
    FRAME_COUNTS_BINDING,
    ComputePass,
    storage_bindings,
)

FALLOFF_CODES = {"none": 0, "linear": 1, "quadratic": 2}


class AoPass(ComputePass):
    name = "ao"
    shader = "ao_pass.wgsl"
    stage = "ao"

    def bindings(self, plan):
        return [
            FRAME_BINDING,
            FRAME_COUNTS_BINDING,
            *storage_bindings(plan.storage),
            *AO_IO_BINDINGS,
        ]

    def defines(self, plan):
        return {"STORAGE": plan.storage.replace("-", "_")}

    def constants(self, plan):
        return {"FALLOFF": FALLOFF_CODES[plan.falloff]}

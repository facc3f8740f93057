"""AO pass: the thesis' screen-space march with exact ray-triangle tests (3.2.2).

``march = "linear"`` is the thesis' march (wgsl/psrao/ao_pass.wgsl, kept unchanged so
the thesis stays reproducible); ``"hierarchical"`` visits every texel the ray
crosses through the depth pyramid and tests each texel's closed surface patch
as well (wgsl/psrao/ao_hiz_pass.wgsl, docs/march.md).
"""

from __future__ import annotations

from ..structs import MARCH_STATS
from .base import (
    AO_IO_BINDINGS,
    FRAME_BINDING,
    FRAME_COUNTS_BINDING,
    MESH_BINDINGS,
    Binding,
    ComputePass,
    sequence_defines,
    storage_bindings,
)

FALLOFF_CODES = {"none": 0, "linear": 1, "quadratic": 2}

#: --adaptive: the tile whose pixels' first directions decide whether a pixel marches
#: its others (the AO shaders' ADAPTIVE workgroup size); chosen from a numpy model of
#: the rule on the bench scenes at 4, 8 and 16 (docs/march.md)
ADAPTIVE_TILE = 16

HIZ_BINDINGS = [
    Binding(40, "hiz", "tex_float"),
    Binding(41, "hiz_patch", "tex_float"),
    Binding(42, "march_stats", "storage_rw"),
]


# the back layer's planes (--layers 2), as the back surface pass writes them
BACK_BINDINGS = [
    Binding(22, "back_position", "tex_float"),
    Binding(23, "back_normal", "tex_float"),
]


# the peel layer's triangle ids (--layers 3), tested against the mesh buffers
PEEL_BINDING = Binding(24, "peel_tri_id", "tex_uint")


class AoPass(ComputePass):
    name = "ao"
    shader = "ao_pass.wgsl"
    stage = "ao"
    render_grid = True  # G-buffer reads and projections there; the AO on the image's grid
    ao_grid = True  # with --ao-resolution half: over the AO's half grid

    def shader_for(self, plan) -> str:
        if plan.estimator == "slices":
            return "ao_slice_pass.wgsl"
        return "ao_hiz_pass.wgsl" if plan.hiz else "ao_pass.wgsl"

    def bindings(self, plan):
        out = [
            FRAME_BINDING,
            FRAME_COUNTS_BINDING,
            *storage_bindings(plan.storage),
            *AO_IO_BINDINGS,
        ]
        if plan.back:
            out += BACK_BINDINGS
        if plan.peel:
            out += [*MESH_BINDINGS, PEEL_BINDING]
            out = list({b.index: b for b in out}.values())
        if plan.hiz:
            out += HIZ_BINDINGS
            if plan.view == "iterations":
                out.append(Binding(43, "ao_iterations", "store_r32float"))
        return out

    def defines(self, plan):
        d = {"STORAGE": plan.storage.replace("-", "_"), "LAYERS": int(plan.back)}
        d["BACK_HALF"] = int(plan.back and plan.back_half)
        d.update(sequence_defines(plan))
        if plan.peel:
            d["PEEL"] = 1
        if plan.adaptive:
            d["ADAPTIVE"] = 1
        if plan.hiz:
            d["ITERATIONS"] = int(plan.view == "iterations")
        return d

    def workgroup(self, plan) -> int:
        # --adaptive: a tile shares its pixels' first directions through workgroup memory
        return ADAPTIVE_TILE if plan.adaptive else 8

    def prepare(self, r, plan) -> None:
        if not plan.hiz:
            return
        if "march_stats" not in r.res:
            import wgpu

            u = wgpu.BufferUsage
            size = MARCH_STATS.dtype.itemsize
            r.res.buffer("march_stats", size, u.STORAGE | u.COPY_SRC | u.COPY_DST)
        # the counts are per dispatch: zero them before it
        r.device.queue.write_buffer(r.res.get("march_stats"), 0, MARCH_STATS.zeros().tobytes())

    def constants(self, plan):
        return {"FALLOFF": FALLOFF_CODES[plan.falloff]}

"""Depth pyramid pass: the patches (``hiz_patch``: each texel's plane and mask)
and level 0 of the pyramid from the surface, then one reduction dispatch per
coarser level (wgsl/psrao/hiz_base_pass.wgsl, wgsl/psrao/hiz_reduce_pass.wgsl).

Mip l of the ``hiz`` texture is pyramid level l. Each level is its own compute
pass over single-mip views (read mip l - 1, write mip l), so no dispatch reads
and writes one subresource. The AO pass of the hierarchical march reads every
mip.
"""

from __future__ import annotations

from ..gpu import mip_sizes
from .base import FRAME_BINDING, Binding, ComputePass

BASE_BINDINGS = [
    FRAME_BINDING,
    Binding(20, "position", "tex_float"),
    Binding(21, "normal", "tex_float"),
    Binding(40, "hiz", "store_rg32float"),
    Binding(41, "hiz_patch", "store_rgba32float"),
]
REDUCE_BINDINGS = [Binding(0, "hiz", "tex_float"), Binding(1, "hiz", "store_rg32float")]


# Coarsest cell: 2^(MAX_LEVELS - 1) = 128 texels. Coarser cells would rarely be
# skipped whole by an occlusion ray of radius R, and cost padding.
MAX_LEVELS = 8


def hiz_levels(size: tuple[int, int]) -> int:
    """Levels of the pyramid of an image of ``size``, level 0 (the texels) included:
    at most MAX_LEVELS, at least 2, the coarsest cell no larger than the image's
    shorter side where it can be."""
    return max(2, min(MAX_LEVELS, min(size).bit_length()))


def hiz_size(size: tuple[int, int]) -> tuple[int, int]:
    """Size of level 0: the image padded to a multiple of the coarsest cell. Every
    level then halves exactly (WebGPU's mips round sizes down) and cell c of
    level l covers texels [c 2^l, (c + 1) 2^l); the base pass marks the padding
    empty."""
    cell = 1 << (hiz_levels(size) - 1)
    return (-(-size[0] // cell) * cell, -(-size[1] // cell) * cell)


class HizPass(ComputePass):
    name = "hiz"
    shader = "hiz_base_pass.wgsl"
    stage = "surface"  # reads only the surface: re-runs when it does

    def __init__(self) -> None:
        super().__init__()
        # (texture generation, render size) whose level-0 padding holds empty cells
        self._padded: tuple | None = None

    def base_groups(self, r, plan) -> tuple[int, int]:
        """Workgroups of the base pass: over the padded level 0 the first time a
        texture serves a render size, over the image after that. Nothing else writes
        the padding, so its empty cells stay; skipping them saves a CPU adapter the
        workgroups (192x144 pads to 256x256: 1,024 groups, 432 over the image; thin's
        hiz pass 4.8 -> 3.4 ms)."""
        key = (r.res.generation("hiz"), plan.render_size)
        w, h = plan.render_size if key == self._padded else hiz_size(plan.render_size)
        self._padded = key
        return (w + 7) // 8, (h + 7) // 8

    def bindings(self, plan):
        from .base import MESH_BINDINGS, storage_bindings
        from .occlusion import BACK_BINDINGS, PEEL_BINDING

        out = [
            *BASE_BINDINGS,
            *(BACK_BINDINGS if plan.back else []),
            *storage_bindings(plan.storage),
            *([*MESH_BINDINGS, PEEL_BINDING] if plan.peel else []),
        ]
        return list({b.index: b for b in out}.values())

    def defines(self, plan):
        d = {"LAYERS": int(plan.back), "STORAGE": plan.storage.replace("-", "_")}
        d["BACK_HALF"] = int(plan.back and plan.back_half)
        if plan.peel:
            d["PEEL"] = 1  # the far bounds reach the peel triangles
        return d

    def create_pipeline(self, r, plan):
        return super().create_pipeline(r, plan), self._reduce_pipeline(r)

    def _reduce_pipeline(self, r):
        import wgpu

        layout = r.bind_group_layout(REDUCE_BINDINGS, wgpu.ShaderStage.COMPUTE)
        return r.device.create_compute_pipeline(
            label="psrao:hiz_reduce",
            layout=r.device.create_pipeline_layout(
                label="psrao:hiz_reduce", bind_group_layouts=[layout]
            ),
            compute={"module": r.shader_module("hiz_reduce_pass.wgsl", {}), "entry_point": "main"},
        )

    def _level_groups(self, r, reduce_pipeline, levels: int) -> list:
        """One bind group per reduced level, over single-mip views of the live texture."""
        key = ("hiz_levels", r.res.generation("hiz"), levels)
        if key not in r._bind_groups:
            tex = r.res.get("hiz")
            groups = []
            for level in range(1, levels):
                src = tex.create_view(base_mip_level=level - 1, mip_level_count=1)
                dst = tex.create_view(base_mip_level=level, mip_level_count=1)
                groups.append(
                    r.device.create_bind_group(
                        label=f"psrao:hiz_reduce{level}",
                        layout=reduce_pipeline.get_bind_group_layout(0),
                        entries=[
                            {"binding": 0, "resource": src},
                            {"binding": 1, "resource": dst},
                        ],
                    )
                )
            r._bind_groups[key] = groups
        return r._bind_groups[key]

    def encode(self, r, plan, encoder, timestamp_writes) -> None:
        base_pipeline, reduce_pipeline = r.pipeline(self, plan)
        sizes = mip_sizes(hiz_size(plan.render_size), hiz_levels(plan.render_size))
        # The base pass writes mip 0 through a single-mip view (a storage binding
        # must name one mip).
        base_group = r.bind_group(self, plan, base_pipeline, views={"hiz": {"mip_level_count": 1}})
        groups = self._level_groups(r, reduce_pipeline, len(sizes))
        last = len(sizes) - 1
        for level, (w, h) in enumerate(sizes):
            kw = {}
            span = {}
            # one timed span over all levels: begins with the first, ends with the last
            for end, key in (
                (0, "beginning_of_pass_write_index"),
                (last, "end_of_pass_write_index"),
            ):
                if timestamp_writes and level == end:
                    span[key] = timestamp_writes[key]
            if span:
                kw["timestamp_writes"] = {"query_set": timestamp_writes["query_set"], **span}
            cp = encoder.begin_compute_pass(label=f"psrao:hiz{level}", **kw)
            if level == 0:
                cp.set_pipeline(base_pipeline)
                cp.set_bind_group(0, base_group)
                cp.dispatch_workgroups(*self.base_groups(r, plan), 1)
            else:
                cp.set_pipeline(reduce_pipeline)
                cp.set_bind_group(0, groups[level - 1])
                cp.dispatch_workgroups((w + 7) // 8, (h + 7) // 8, 1)
            cp.end()

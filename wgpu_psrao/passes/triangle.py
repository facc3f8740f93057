"""Triangle pass: rasterize the scene, store each pixel's triangle (thesis 3.2.1)."""

from __future__ import annotations

from .base import FRAME_BINDING, MESH_BINDINGS, Pass

# colour targets of each storage mode: (resource, format)
TARGETS = {
    "packed": [("tri_packed", "rgba32uint")],
    "float": [
        ("tri_v0", "rgba32float"),
        ("tri_v1", "rgba32float"),
        ("tri_v2", "rgba32float"),
        ("tri_id", "r32uint"),
    ],
    "triangle-id": [("tri_id", "r32uint")],
}


class TrianglePass(Pass):
    name = "triangle"
    shader = "triangle_pass.wgsl"
    stage = "triangle"

    def bindings(self, plan):
        return [FRAME_BINDING, *MESH_BINDINGS]

    def defines(self, plan):
        mode = plan.storage.upper().replace("-", "_")
        return {"PRIMITIVE_INDEX": int(plan.primitive_index), f"STORAGE_{mode}": 1}

    def create_pipeline(self, r, plan):
        import wgpu

        module = r.shader_module(self.shader, self.defines(plan))
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        layout = r.bind_group_layout(self.bindings(plan), vis)
        return r.device.create_render_pipeline(
            label="psrao:triangle",
            layout=r.device.create_pipeline_layout(
                label="psrao:triangle", bind_group_layouts=[layout]
            ),
            vertex={"module": module, "entry_point": "vs_main", "buffers": []},
            primitive={"topology": "triangle-list", "cull_mode": "none"},
            depth_stencil={
                "format": "depth32float",
                "depth_write_enabled": True,
                "depth_compare": "greater",  # reverse-Z
            },
            fragment={
                "module": module,
                "entry_point": "fs_main",
                "targets": [{"format": fmt} for _, fmt in TARGETS[plan.storage]],
            },
        )

    def encode(self, r, plan, encoder, timestamp_writes):
        pipeline = r.pipeline(self, plan)
        bind_group = r.bind_group(self, plan, pipeline)
        attachments = [
            {
                "view": r.res.get(name).create_view(),
                "load_op": "clear",
                "store_op": "store",
                "clear_value": (0, 0, 0, 0),
            }
            for name, _ in TARGETS[plan.storage]
        ]
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        rp = encoder.begin_render_pass(
            label="psrao:triangle",
            color_attachments=attachments,
            depth_stencil_attachment={
                "view": r.res.get("depth").create_view(),
                "depth_clear_value": 0.0,
                "depth_load_op": "clear",
                "depth_store_op": "store",
            },
            **kw,
        )
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, bind_group)
        rp.draw(3 * r.triangle_count, 1, 0, 0)  # non-indexed: vertex pulling
        rp.end()

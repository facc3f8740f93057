"""Triangle pass: rasterize the scene, store each pixel's triangle (thesis 3.2.1)."""

from __future__ import annotations

from .base import FRAME_BINDING, FRAME_COUNTS_BINDING, MESH_BINDINGS, Binding, Pass, scene_buffer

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
# the G-buffer target of smooth shading: interpolated corner normals (normals.py)
SHADING_TARGET = ("shading_normal", "rgba16float")
CORNER_NORMALS_BINDING = Binding(4, "corner_normals", "storage_ro")
# per triangle its closed mesh (solids.py): the back layer's passes, and the front
# pass that keeps the back layer's candidates (--back-pass fused) in the back
# passes' per-pixel 64-bit word (depth, winner)
SOLID_BINDING = Binding(5, "tri_solid", "storage_ro")
BACK_KEY_BUFFER = Binding(40, "back_key", "storage_rw")


def targets(storage: str, smooth: bool = False) -> list[tuple[str, str]]:
    """Colour targets of a frame: the storage mode's, then the shading normal."""
    return [*TARGETS[storage], *([SHADING_TARGET] if smooth else [])]


class TrianglePass(Pass):
    name = "triangle"
    shader = "triangle_pass.wgsl"
    stage = "triangle"
    depth = "depth"  # the depth attachment

    def targets(self, plan) -> list[tuple[str, str]]:
        return targets(plan.raster_storage, plan.smooth)

    def keeps_back_candidates(self, plan) -> bool:
        """Whether this raster pass's fragment stage keeps the back layer's candidates
        (the front pass with --back-pass fused)."""
        return plan.fused_back

    def bindings(self, plan):
        out = [FRAME_BINDING, *MESH_BINDINGS, *([CORNER_NORMALS_BINDING] if plan.smooth else [])]
        if plan.raster_storage == "packed":  # the fragment stage packs: lib_pack's boxes
            out.append(FRAME_COUNTS_BINDING)
        return out + ([SOLID_BINDING, BACK_KEY_BUFFER] if self.keeps_back_candidates(plan) else [])

    def defines(self, plan):
        # what the fragment stage writes: with --store-pass resolve the ids alone
        mode = plan.raster_storage.upper().replace("-", "_")
        return {
            "PRIMITIVE_INDEX": int(plan.primitive_index),
            f"STORAGE_{mode}": 1,
            "SMOOTH": int(plan.smooth),
            "BACK_KEY": int(self.keeps_back_candidates(plan)),
            "FACING": int(self.keeps_back_candidates(plan)),
            "BACK_HALF": int(self.keeps_back_candidates(plan) and plan.back_half),
        }

    def prepare(self, r, plan) -> None:
        """The corner normals buffer (only for smooth shading); with the fused back
        pass the solid codes and the per-pixel word it keeps the candidates in."""
        if self.keeps_back_candidates(plan):
            solid_codes(r)
            back_atomics(r, plan, (BACK_KEY_BUFFER,))
        if not plan.smooth:
            return
        from ..normals import octahedral_encode, scene_corner_normals

        scene_buffer(
            r,
            "corner_normals",
            lambda scene: octahedral_encode(scene_corner_normals(scene)).reshape(-1),
        )

    def create_pipeline(self, r, plan):
        import wgpu

        module = r.shader_module(self.shader, self.defines(plan))
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        layout = r.bind_group_layout(self.bindings(plan), vis)
        return r.device.create_render_pipeline(
            label=f"psrao:{self.name}",
            layout=r.device.create_pipeline_layout(
                label=f"psrao:{self.name}", bind_group_layouts=[layout]
            ),
            vertex={"module": module, "entry_point": "vs_main", "buffers": []},
            primitive={"topology": "triangle-list", "cull_mode": self.cull_mode() or "none"},
            depth_stencil={
                "format": "depth32float",
                "depth_write_enabled": True,
                "depth_compare": "greater",  # reverse-Z
            },
            fragment={
                "module": module,
                "entry_point": "fs_main",
                "targets": [{"format": fmt} for _, fmt in self.targets(plan)],
            },
        )

    def cull_mode(self) -> str | None:
        """Which faces the raster drops; None: draw nothing. The front layer keeps
        both sides (open meshes are seen from either)."""
        return "none"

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
            for name, _ in self.targets(plan)
        ]
        if self.keeps_back_candidates(plan):
            encoder.clear_buffer(r.res.get(BACK_KEY_BUFFER.resource))
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        rp = encoder.begin_render_pass(
            label=f"psrao:{self.name}",
            color_attachments=attachments,
            depth_stencil_attachment={
                "view": r.res.get(self.depth).create_view(),
                "depth_clear_value": 0.0,
                "depth_load_op": "clear",
                "depth_store_op": "store",
            },
            **kw,
        )
        rp.set_pipeline(pipeline)
        rp.set_bind_group(0, bind_group)
        if self.cull_mode() is not None:
            rp.draw(3 * r.triangle_count, 1, 0, 0)  # non-indexed: vertex pulling
        rp.end()


# what the back layer's pass binds besides the front pass's (wgsl/frame/triangle_pass.wgsl)
FRONT_DEPTH_BINDING = Binding(6, "depth", "tex_depth")


class BackTrianglePass(TrianglePass):
    """The back layer (``--layers 2``): the nearest back face behind the front layer that
    belongs to the front triangle's closed mesh, in the same storage mode (solids.py)."""

    name = "back"
    depth = "back_depth"

    def __init__(self) -> None:
        self._cull: str | None = "none"  # of the scene prepared last (back_cull_mode)

    def cull_mode(self) -> str | None:
        return self._cull

    def keeps_back_candidates(self, plan) -> bool:
        return False

    def pipeline_key(self, plan) -> tuple:
        return (*super().pipeline_key(plan), self._cull)

    def targets(self, plan) -> list[tuple[str, str]]:
        from ..frame import BACK

        return [(BACK + name, fmt) for name, fmt in TARGETS[plan.raster_storage]]

    def bindings(self, plan):
        from .base import storage_bindings

        out = [FRAME_BINDING, *MESH_BINDINGS, SOLID_BINDING, FRONT_DEPTH_BINDING]
        out += storage_bindings(plan.storage)  # the front layer's triangle ids
        return list({b.index: b for b in out}.values())

    def defines(self, plan):
        return {
            **super().defines(plan),
            "SMOOTH": 0,
            "BACK": 1,
            "FACING": 1,
            "STORAGE": plan.storage.replace("-", "_"),  # how it reads the front's ids
        }

    def prepare(self, r, plan) -> None:
        """Per triangle, which closed mesh it belongs to, and so which faces the raster
        can cull (solids.py)."""
        from ..solids import back_cull_mode

        self._cull = back_cull_mode(solid_codes(r))


# the compute back pass's per-pixel atomics (wgsl/psrao/back_layer_pass.wgsl): one
# 64-bit word (depth, winner) where the device has 64-bit atomics, else two phases
BACK_DEPTH_BUFFER = Binding(40, "back_depth_bits", "storage_rw")
BACK_WINNER_BUFFER = Binding(41, "back_winner", "storage_rw")
BACK_BIG_LIST = Binding(42, "back_big", "storage_rw")
# WebGPU's default max-compute-workgroups-per-dimension: wider dispatches take rows
MAX_GROUPS = 65535
# the big-triangle dispatches' workgroups of 64 (the shader shares a big triangle's
# pixel centres over all their lanes): more lanes only add set-up work on a CPU
# adapter (256 lanes: thin 3.2 ms, 4096: 5.3 ms at 192x144)
BIG_GROUPS = 4


class BackComputePass(BackTrianglePass):
    """The back layer found in compute (``--back-pass compute``): the same layer as
    BackTrianglePass, each triangle's pixel centres tested by one invocation, the
    nearest candidate kept by atomics, then written in the storage mode's textures
    (wgsl/psrao/back_layer_pass.wgsl). No raster pipeline, no depth attachment."""

    shader = "back_layer_pass.wgsl"
    ENTRY_POINTS = ("depth_main", "depth_big", "winner_main", "winner_big", "resolve_main")

    @staticmethod
    def atomics(plan) -> tuple[Binding, ...]:
        """The per-pixel atomics buffers of ``plan`` (8 bytes per render pixel either way),
        as FramePlan.buffers lists them."""
        words = (BACK_KEY_BUFFER, BACK_DEPTH_BUFFER, BACK_WINNER_BUFFER)
        return tuple(b for b in words if b.resource in plan.buffers())

    def entry_points(self, plan) -> tuple[str, ...]:
        """With 64-bit atomics one phase: the winner's dispatches are not needed."""
        if plan.atomic64:
            return ("depth_main", "depth_big", "resolve_main")
        return self.ENTRY_POINTS

    @staticmethod
    def front_reads(plan) -> list[Binding]:
        """What the compute back and peel passes read of the scene and the front layer."""
        from .base import storage_bindings

        out = [FRAME_BINDING, *MESH_BINDINGS, SOLID_BINDING, FRONT_DEPTH_BINDING]
        return out + storage_bindings(plan.storage)  # the front layer's triangle ids

    def bindings(self, plan):

        # the back planes too: the frame needs no back surface pass after this one
        out = [*self.front_reads(plan), *self.atomics(plan), BACK_BIG_LIST]
        out += back_layer_writes(plan.storage)
        return list({b.index: b for b in out}.values())

    def defines(self, plan):
        mode = plan.storage.upper().replace("-", "_")
        return {
            f"STORAGE_{mode}": 1,
            "STORAGE": plan.storage.replace("-", "_"),
            "ATOMIC64": int(plan.atomic64),
            "STORE_BACK": 1,  # its resolve writes the back layer (lib_store.wgsl)
            # the back layer on a half grid (--back-resolution half): this pass finds
            # it there; the peel pass reads it there (lib_back.wgsl)
            "BACK_HALF": int(plan.back_half),
            "HALF_GRID": int(plan.back_half),
        }

    def prepare(self, r, plan) -> None:
        """The solid codes (as the raster pass), the two per-pixel atomics buffers on the
        render grid and the big-triangle list; the renderer releases them on a resize
        and when a plan does not hold this pass (FramePlan.buffers)."""
        import wgpu

        super().prepare(r, plan)
        back_atomics(r, plan, self.atomics(plan))
        usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        # the big triangles' count and room for every triangle: never full
        size = 4 * (r.triangle_count + 1)
        if BACK_BIG_LIST.resource not in r.res or r.res.get(BACK_BIG_LIST.resource).size < size:
            r.res.buffer(BACK_BIG_LIST.resource, size, usage)

    def grid(self, plan) -> tuple[int, int]:
        """The grid this pass finds its layer on (its resolve's dispatch)."""
        return plan.back_size

    def pipeline_key(self, plan) -> tuple:
        return (self.name, self.shader, tuple(sorted(self.defines(plan).items())))

    def create_pipeline(self, r, plan):
        import wgpu

        module = r.shader_module(self.shader, self.defines(plan))
        layout = r.bind_group_layout(self.bindings(plan), wgpu.ShaderStage.COMPUTE)
        pipeline_layout = r.device.create_pipeline_layout(
            label=f"psrao:{self.name}", bind_group_layouts=[layout]
        )
        return tuple(
            r.device.create_compute_pipeline(
                label=f"psrao:{self.name}:{entry}",
                layout=pipeline_layout,
                compute={"module": module, "entry_point": entry},
            )
            for entry in self.entry_points(plan)
        )

    def encode(self, r, plan, encoder, timestamp_writes):
        pipelines = r.pipeline(self, plan)
        bind_group = r.bind_group(self, plan, pipelines[0])
        for b in self.atomics(plan):
            encoder.clear_buffer(r.res.get(b.resource))
        encoder.clear_buffer(r.res.get(BACK_BIG_LIST.resource), 0, 4)  # the count
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        # One compute pass: WebGPU makes each dispatch's writes visible to the next.
        cp = encoder.begin_compute_pass(label=f"psrao:{self.name}", **kw)
        cp.set_bind_group(0, bind_group)
        groups = (r.triangle_count + 63) // 64
        if self.cull_mode() is not None and groups:  # None: no closed mesh, nothing to find
            width = min(groups, MAX_GROUPS)
            # the depth phase, then the winner: each over every triangle, then the big ones
            for k, pipeline in enumerate(pipelines[:-1]):
                cp.set_pipeline(pipeline)
                if k % 2 == 0:
                    cp.dispatch_workgroups(width, (groups + width - 1) // width, 1)
                else:
                    cp.dispatch_workgroups(BIG_GROUPS, 1, 1)
        cp.set_pipeline(pipelines[-1])
        w, h = self.grid(plan)
        cp.dispatch_workgroups((w + 7) // 8, (h + 7) // 8, 1)
        cp.end()


class PeelPass(BackComputePass):
    """The peel layer (``--layers 3``): per pixel the nearest triangle of any mesh (of a
    closed one its front faces) behind the pixel's solid (behind the back plane, else
    the front depth), found as the compute back pass finds the back layer and stored
    as its id alone
    (wgsl/psrao/back_layer_pass.wgsl with PEEL). It reuses the back pass's per-pixel
    atomics: the back layer is resolved into its textures before this pass runs."""

    name = "peel"

    def cull_mode(self) -> str | None:
        return "none"  # every triangle is a candidate

    def bindings(self, plan):
        from ..frame import BACK

        back_ids = BACK + ("tri_packed" if plan.storage == "packed" else "tri_id")
        out = self.front_reads(plan)
        out += [Binding(22, "back_position", "tex_float"), Binding(24, back_ids, "tex_uint")]
        if plan.back_half:  # the back plane's checks: the texel's tag, the plane's depth
            out += [Binding(20, "position", "tex_float"), Binding(23, "back_normal", "tex_float")]
        out += [*self.atomics(plan), BACK_BIG_LIST, Binding(53, "peel_tri_id", "store_r32uint")]
        return list({b.index: b for b in out}.values())

    def defines(self, plan):
        return {**super().defines(plan), "PEEL": 1, "STORE_BACK": 0, "HALF_GRID": 0}

    def grid(self, plan) -> tuple[int, int]:
        return plan.render_size  # the peel layer is per render pixel


def solid_codes(r):
    """The scene's per-triangle solid codes (solids.py), as array and storage buffer."""
    from ..solids import triangle_solid_codes

    scene_buffer(r, SOLID_BINDING.resource, lambda scene: triangle_solid_codes(scene.meshes))
    return r.scene_arrays[SOLID_BINDING.resource][1]


def back_atomics(r, plan, words) -> None:
    """The back passes' per-pixel atomics ``words`` on the render grid: 8 bytes per
    pixel in all (one 64-bit word, or two 32-bit ones); the renderer releases them on
    a resize and when a plan holds no pass that uses them (FramePlan.buffers)."""
    import wgpu

    # the back layer's grid, but the peel pass reuses them per render pixel
    w, h = plan.render_size if plan.peel else plan.back_size
    usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
    for b in words:
        if b.resource not in r.res:
            r.res.buffer(b.resource, 8 * w * h // len(words), usage)


def back_layer_writes(storage: str) -> list[Binding]:
    """What a pass that resolves the back layer writes (lib_store.wgsl, STORE_BACK): its
    storage, its id (but for packed storage) and its plane."""
    from ..frame import BACK
    from .base import store_bindings

    out = store_bindings(storage, BACK, first=56)
    if storage != "packed":
        out.append(Binding(53, BACK + "tri_id", "store_r32uint"))
    return [
        *out,
        Binding(54, "back_position", "store_rgba32float"),
        Binding(55, "back_normal", "store_rgba32float"),
    ]

"""What every pass shares: binding descriptions, layouts, pipelines by key."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..frame import FramePlan
    from ..renderer import Renderer


@dataclass(frozen=True)
class Binding:
    index: int
    resource: str
    kind: str  # uniform | storage_ro | storage_rw | tex_float | tex_uint | store_<fmt> | rw_<fmt>


def storage_bindings(storage: str) -> list[Binding]:
    """Bindings of the triangle storage as read by storage_<mode>.wgsl (packed: with the
    frame as storage, where lib_pack.wgsl reads the packing boxes)."""
    if storage == "packed":
        return [Binding(10, "tri_packed", "tex_uint"), FRAME_COUNTS_BINDING]
    if storage == "float":
        return [
            Binding(10, "tri_v0", "tex_float"),
            Binding(11, "tri_v1", "tex_float"),
            Binding(12, "tri_v2", "tex_float"),
            Binding(13, "tri_id", "tex_uint"),
        ]
    return [*MESH_BINDINGS, Binding(13, "tri_id", "tex_uint")]


def store_bindings(storage: str, prefix: str = "", first: int = 50) -> list[Binding]:
    """The storage mode's textures as a compute pass writes them (lib_store.wgsl; the id
    apart), the back layer's with ``prefix``; from binding ``first`` (56: the back
    layer's beside the front's, STORE_BACK)."""
    if storage == "packed":
        return [Binding(first, prefix + "tri_packed", "store_rgba32uint"), FRAME_COUNTS_BINDING]
    if storage == "float":
        return [Binding(first + k, f"{prefix}tri_v{k}", "store_rgba32float") for k in range(3)]
    return []


def unique(bindings: list[Binding]) -> list[Binding]:
    """``bindings`` with each index once (the first): helpers such as storage_bindings
    and a pass's own list may both name the frame's storage view."""
    return list({b.index: b for b in bindings}.values())


FRAME_BINDING = Binding(0, "frame", "uniform")
# the frame buffer again, as storage: loop counts read from it (see lib_frame.wgsl)
FRAME_COUNTS_BINDING = Binding(3, "frame", "storage_ro")
# what every AO pass reads and writes, as lib_ao.wgsl declares it
AO_IO_BINDINGS = [
    Binding(20, "position", "tex_float"),
    Binding(21, "normal", "tex_float"),
    Binding(30, "ao", "store_r32float"),
]
MESH_BINDINGS = [Binding(1, "positions", "storage_ro"), Binding(2, "indices", "storage_ro")]


def layout_entry(b: Binding, visibility: int) -> dict:
    import wgpu

    if b.kind == "uniform":
        return {"binding": b.index, "visibility": visibility, "buffer": {"type": "uniform"}}
    if b.kind == "storage_ro":
        return {
            "binding": b.index,
            "visibility": visibility,
            "buffer": {"type": "read-only-storage"},
        }
    if b.kind == "storage_rw":
        # WebGPU forbids writable storage in the vertex stage
        visibility &= ~wgpu.ShaderStage.VERTEX
        return {"binding": b.index, "visibility": visibility, "buffer": {"type": "storage"}}
    if b.kind == "tex_depth":
        return {"binding": b.index, "visibility": visibility, "texture": {"sample_type": "depth"}}
    if b.kind in ("tex_float", "tex_uint"):
        sample = "unfilterable-float" if b.kind == "tex_float" else "uint"
        return {"binding": b.index, "visibility": visibility, "texture": {"sample_type": sample}}
    if b.kind.startswith(("store_", "rw_")):
        write_only = b.kind.startswith("store_")
        return {
            "binding": b.index,
            "visibility": visibility,
            "storage_texture": {
                "access": wgpu.StorageTextureAccess.write_only
                if write_only
                else wgpu.StorageTextureAccess.read_write,
                "format": b.kind.split("_", 1)[1],
            },
        }
    raise ValueError(b.kind)


def sequence_defines(plan) -> dict:
    """The define of the passes that include lib_sequence.wgsl: which direction set."""
    return {"LATTICE": int(plan.directions == "lattice")}


class Pass:
    """A pass: its bindings, its shader defines and how to encode it."""

    name: str = ""
    shader: str = ""
    stage: str = ""  # the settings stage that re-runs it

    def bindings(self, plan: FramePlan) -> list[Binding]:
        raise NotImplementedError

    def shader_for(self, plan: FramePlan) -> str:
        """The shader file of this pass for ``plan`` (part of the pipeline key)."""
        return self.shader

    def defines(self, plan: FramePlan) -> dict:
        return {}

    #: the pass runs per texel of the AO's grid (the AO passes, the running mean, the
    #: blur): with --ao-resolution half one texel per 2 x 2 block of the image, and the
    #: shader's AO_HALF define set (lib_frame.wgsl ps_ao_size, ps_ao_gbuffer_texel)
    ao_grid = False

    def shader_defines(self, plan: FramePlan) -> dict:
        """``defines`` and, for a pass on the AO's grid, AO_HALF."""
        d = self.defines(plan)
        return {**d, "AO_HALF": int(plan.ao_half)} if self.ao_grid else d

    def constants(self, plan: FramePlan) -> dict:
        return {}

    def pipeline_key(self, plan: FramePlan) -> tuple:
        return (
            self.name,
            self.shader_for(plan),
            tuple(sorted(self.shader_defines(plan).items())),
            tuple(sorted(self.constants(plan).items())),
        )

    def prepare(self, r: Renderer, plan: FramePlan) -> None:
        """Create what this pass alone needs (e.g. a BVH) through ``r.res``; cached there."""

    def encode(self, r: Renderer, plan: FramePlan, encoder, timestamp_writes) -> None:
        raise NotImplementedError


class ComputePass(Pass):
    """A full-screen compute pass with square workgroups (8x8 unless ``workgroup`` says),
    over the image's grid or, for the passes that build or read the G-buffer itself, the
    render grid (guard band included); a pass on the AO's grid over its half grid with
    --ao-resolution half (``grid``)."""

    render_grid = False

    def grid(self, plan: FramePlan) -> tuple[int, int]:
        """The texels the pass dispatches over."""
        if self.ao_grid and plan.ao_half:
            return plan.ao_size
        return plan.render_size if self.render_grid else plan.size

    def workgroup(self, plan: FramePlan) -> int:
        """The side of the pass's square workgroups (its shader's @workgroup_size)."""
        return 8

    def create_pipeline(self, r: Renderer, plan: FramePlan):
        import wgpu

        module = r.shader_module(self.shader_for(plan), self.shader_defines(plan))
        layout = r.bind_group_layout(self.bindings(plan), wgpu.ShaderStage.COMPUTE)
        return r.device.create_compute_pipeline(
            label=f"psrao:{self.name}",
            layout=r.device.create_pipeline_layout(
                label=f"psrao:{self.name}", bind_group_layouts=[layout]
            ),
            compute={"module": module, "entry_point": "main", "constants": self.constants(plan)},
        )

    def encode(self, r: Renderer, plan: FramePlan, encoder, timestamp_writes) -> None:
        pipeline = r.pipeline(self, plan)
        bind_group = r.bind_group(self, plan, pipeline)
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=f"psrao:{self.name}", **kw)
        cp.set_pipeline(pipeline)
        cp.set_bind_group(0, bind_group)
        w, h = self.grid(plan)
        k = self.workgroup(plan)
        cp.dispatch_workgroups((w + k - 1) // k, (h + k - 1) // k, 1)
        cp.end()


def scene_buffer(r, name: str, compute) -> None:
    """Storage buffer ``name`` holding ``compute(scene)`` (a numpy array): computed
    once per scene geometry (for every pass that binds it: one pass of a frame
    must not release what another has encoded), uploaded again after a resize
    released it."""
    import wgpu

    version = r._geometry_version
    cached = r.scene_arrays.get(name)
    if cached is None or cached[0] != version:
        cached = r.scene_arrays[name] = (version, compute(r.scene))
        r.res.release(name)
    if name not in r.res:
        data = cached[1]
        usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        r.res.buffer(name, data.nbytes, usage, data=data.tobytes())

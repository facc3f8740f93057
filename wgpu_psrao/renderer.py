"""The renderer: a scene on the GPU, and frames assembled from the passes a render needs.

Resources are created for what the frame plan lists and kept across frames;
pipelines are cached by a key of what changes shader code; a pass re-runs only
when an input it depends on changed (its signature), so moving an AO slider
re-runs AO and what follows, and a view change only the composite.

With ``accumulate`` N > 1 each render adds one more AO frame to a running mean
(the accumulate pass), until N frames are in it; a change of anything the AO
depends on starts the mean again. A frame is submitted either as one command
buffer (``submit="frame"``: timed by GPU timestamps where the device's are
trusted, timestamps.py) or one submission per pass, each waited for and timed
on the wall clock (``submit="pass"``: ``--frames`` and the bench). ``"auto"``
is "frame" where timestamps are trusted, else "pass".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .camera import Camera
from .errors import DeviceError, InputError, culprit
from .frame import (
    AO_UPSAMPLED,
    BACK,
    FRAME_BUFFERS,
    MIPMAPPED,
    OUTPUTS,
    TEXTURES,
    FramePlan,
    make_plan,
    on_ao_grid,
    on_render_grid,
    pass_writes,
)
from .gpu import (
    FORMAT_BYTES,
    GpuContext,
    ResourceTracker,
    context_for_device,
    get_context,
    texture_bytes,
)
from .lattice import lattice
from .packing import ID_MASK, box_of_triangles, quantization_step
from .passes import (
    AO_PASSES,
    AccumulatePass,
    BackComputePass,
    BackSurfacePass,
    BackTrianglePass,
    BlurPass,
    CompositePass,
    HizPass,
    Pass,
    PeelPass,
    SurfacePass,
    TrianglePass,
    UpsamplePass,
)
from .passes.base import layout_entry, unique
from .passes.hiz import hiz_levels, hiz_size
from .requirements import check_plan
from .scene import Scene
from .settings import NOISES, STAGES, Settings
from .shaders import compile_shader
from .structs import FRAME_PARAMS, MARCH_STATS, PACK_BOXES

SUBMIT_MODES = ("auto", "frame", "pass")
#: bytes of a vertex in the positions buffer: a vec4f (lib_mesh.wgsl), w unused
POSITION_BYTES = 16


# Most passes one frame times with GPU timestamps (two queries each): a frame has
# at most 10 (triangle, surface, back, back_surface, hiz, ao, accumulate, blur_x,
# blur_y, composite).
MAX_TIMED_PASSES = 16


@dataclass
class FrameResult:
    """What one render did: the passes that ran, their times, what the GPU holds."""

    plan: FramePlan
    passes: list[str]
    timings_ms: dict[str, float]  # per pass that ran (GPU timestamps when trusted)
    wall_ms: dict[str, float]  # per pass: submit + wait on the CPU clock (submission "pass")
    frame_ms: float  # whole render() call on the CPU clock
    # "wall" (per pass, CPU clock), "timestamp" (GPU) or "frame" (one submission on a
    # device whose timestamps are not trusted: no per-pass times, only queue_ms)
    timing_method: str
    gpu_memory_bytes: dict[str, int] = field(default_factory=dict)
    spread_ms: dict[str, tuple[float, float]] | None = None  # set when aggregated
    frame_count: int = 1
    submission: str = "pass"  # "pass": one submission per pass; "frame": one per frame
    queue_ms: float = 0.0  # submit + wait of the frame's submissions, CPU clock
    accumulated: int = 0  # frames in the AO mean after this render (0: no AO)


# what texture() hands out: output name -> the renderer's texture
GPU_OUTPUTS = {
    "ao": "ao",
    "ao_blurred": "ao_blurred",
    AO_UPSAMPLED: AO_UPSAMPLED,
    "image": "color",
    "position": "position",
    "normal": "normal",
}


class Renderer:
    """A scene on a GPU device, rendered into frames.

    ``device``: a ``wgpu.GPUDevice`` of the caller's (pygfx's, an application's) to
    render on instead of psrao's own; its limits are checked for each frame plan
    (a DeviceError names what is missing). ``context``: a GpuContext (tests).
    """

    def __init__(
        self,
        scene: Scene,
        settings: Settings | None = None,
        context: GpuContext | None = None,
        device=None,
    ):
        if context is not None and device is not None:
            raise InputError("Renderer: give device= or context=, not both")
        self.ctx = context or (context_for_device(device) if device is not None else get_context())
        self._checked_plans: set[FramePlan] = set()
        self.device = self.ctx.device
        self.res = ResourceTracker(self.device)
        self.passes: dict[str, Pass] = {
            p.name: p
            for p in (
                TrianglePass(),
                SurfacePass(),
                BackTrianglePass(),
                BackSurfacePass(),
                PeelPass(),
                HizPass(),
                AccumulatePass(),
                BlurPass(0),
                BlurPass(1),
                UpsamplePass(),
                CompositePass(),
            )
        }
        self.ao_passes: dict[str, Pass] = {name: cls() for name, cls in AO_PASSES.items()}
        # the back layer's pass by settings.back_pass (both named "back")
        self.back_passes: dict[str, Pass] = {
            "raster": self.passes["back"],
            "compute": BackComputePass(),
        }
        self._modules: dict[tuple, object] = {}
        self._layouts: dict[tuple, object] = {}
        self._pipelines: dict[tuple, object] = {}
        self._bind_groups: dict[tuple, object] = {}
        self.pipeline_creations = 0
        self._signatures: dict[str, tuple] = {}
        # (image size, guard band, back_half, ao_half)
        self._textures_size: tuple | None = None
        self._uniform_bytes = b""
        self.last_timestamps_ms: dict[str, float] = {}
        self._geometry_version = 0
        # arrays computed from the scene for the passes' storage buffers, by buffer:
        # (geometry version, array), shared by every pass that binds the buffer
        self.scene_arrays: dict[str, tuple] = {}
        self._uploaded_eye: tuple | None = None
        self.res.buffer(
            "frame", FRAME_PARAMS.dtype.itemsize, _usage("UNIFORM", "STORAGE", "COPY_DST")
        )
        self.res.buffer("sync", 16, _usage("COPY_SRC"))
        if self.ctx.has_timestamps:
            self._query_set = self.device.create_query_set(
                label="psrao:timestamps", type="timestamp", count=2 * MAX_TIMED_PASSES
            )
            self.res.buffer(
                "timestamps", 2 * MAX_TIMED_PASSES * 8, _usage("QUERY_RESOLVE", "COPY_SRC")
            )
        self.settings = (settings or scene.render_settings()).validate()
        self.camera = scene.camera
        self.set_scene(scene)
        try:  # a device short of a limit fails here, not in the middle of a frame
            self.plan(self.settings, OUTPUTS)
        except InputError:
            pass  # settings that no plan allows: render() names them

    # ------------------------------------------------------------------ scene
    def set_scene(self, scene: Scene) -> None:
        positions, indices, offsets = scene.merged()
        limit = self.ctx.limits.get("max-storage-buffer-binding-size", 128 << 20)
        if positions.shape[0] * POSITION_BYTES > limit:
            positions, indices = weld(positions, indices)
        for name, nbytes in (
            ("positions", positions.shape[0] * POSITION_BYTES),
            ("indices", indices.size * 4),
        ):
            if nbytes > limit:
                raise InputError(
                    f"{scene.source}: the scene's {name} take {nbytes / 2**20:.1f} MiB, over this "
                    f"device's max-storage-buffer-binding-size of {limit / 2**20:.0f} MiB "
                    f"({scene.triangle_count} triangles)"
                )
        self.scene = scene
        self.camera = scene.camera
        self._positions64 = positions
        self._bounds = (positions.min(axis=0), positions.max(axis=0))
        self._mesh_bounds = mesh_bounds(positions, indices, offsets)
        self.triangle_count = int(indices.shape[0])
        self.mesh_offsets = offsets
        self.res.buffer(
            "positions", positions.shape[0] * POSITION_BYTES, _usage("STORAGE", "COPY_DST")
        )
        self.res.buffer(
            "indices", indices.size * 4, _usage("STORAGE"), data=indices.astype(np.uint32).tobytes()
        )
        self._uploaded_eye = None
        self._geometry_version += 1
        self._bind_groups.clear()
        self._signatures.clear()

    def invalidate(self, stage: str | None = None) -> None:
        """Make the next render re-run every pass (for timing whole frames), or with
        ``stage`` (settings.STAGES) the passes of that stage and of every later one
        (the bench times a blur alone); an accumulation starts again when the AO's
        stage is among them."""
        if stage is not None and stage not in STAGES:
            raise ValueError(f"unknown stage {stage!r} (known: {', '.join(STAGES)})")
        if stage is None or self.last_plan is None:
            self._signatures.clear()
            self._accumulation = None
            return
        later = set(STAGES[STAGES.index(stage) :])
        for name in list(self._signatures):
            if self.pass_for(name, self.last_plan).stage in later:
                del self._signatures[name]
        if "ao" in later:
            self._accumulation = None

    def set_camera(self, camera: Camera) -> None:
        self.camera = camera.validate()

    def _upload_positions(self) -> None:
        """Camera-relative positions: world minus eye in float64, then float32."""
        eye = tuple(self.camera.eye)
        if eye == self._uploaded_eye:
            return
        rel = np.zeros((self._positions64.shape[0], 4), dtype=np.float32)  # vec4f, w unused
        rel[:, :3] = self._positions64 - np.asarray(eye, dtype=np.float64)
        self.device.queue.write_buffer(self.res.get("positions"), 0, rel.tobytes())
        self._uploaded_eye = eye

    # --------------------------------------------------------------- uniforms
    def packing_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """Box holding every vertex, camera-relative, as float32 (min, extent)."""
        return self._packing_box(*self._bounds)

    def packing_boxes(self, settings: Settings) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """The packed storage's quantization boxes as (first triangle, min, extent),
        camera-relative float32, by increasing first triangle: with --packing-frame
        scene the one box around every vertex (the thesis' frame, packing_frame), with
        mesh one per mesh around its own vertices, the meshes from the PACK_BOXES-th on
        sharing the last (lib_frame.wgsl, ps_pack_box_of, finds a triangle's box)."""
        if settings.packing_frame == "scene" or not self._mesh_bounds:
            return [(0, *self.packing_frame())]
        return [(first, *self._packing_box(lo, hi)) for first, lo, hi in self._mesh_bounds]

    def _packing_box(self, lo_world, hi_world) -> tuple[np.ndarray, np.ndarray]:
        eye = np.asarray(self.camera.eye, dtype=np.float64)
        # min(p - eye) == fl(min(p) - eye): subtraction is monotonic, so the world
        # bounds (computed once per scene) give the camera-relative ones exactly.
        lo, hi = lo_world - eye, hi_world - eye
        span = hi - lo
        # A flat scene has zero extent along an axis; keep the box non-degenerate.
        span = np.maximum(span, max(span.max(), 1e-30) * 1e-6)
        lo32 = np.nextafter(lo.astype(np.float32), np.float32(-np.inf))
        ext32 = np.nextafter((span * (1 + 1e-6)).astype(np.float32), np.float32(np.inf))
        return lo32, ext32

    def _box_corners(self) -> np.ndarray:
        lo, hi = self._bounds
        return np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])

    def clip_planes(self) -> tuple[float, float]:
        """Near and far distances: far just beyond the scene's farthest box corner,
        near 1e-5 of it (reverse-Z float depth keeps precision over that range)."""
        rel = self._box_corners() - np.asarray(self.camera.eye)
        far = max(float(np.linalg.norm(rel, axis=1).max()) * 1.01, 1e-30)
        return far * 1e-5, far

    def self_offset(self, settings: Settings) -> float:
        """Secondary-ray offset along the normal: the error bound of the stored geometry.

        packed: a vertex moves by at most half a quantization step per axis, so a
        point on a stored triangle moves by at most |step| / 2; the shading point and
        a neighbouring stored triangle can both move: 2 * |step| / 2 = |step|
        (robustness.md, "Self-intersection"). Plus float32 rounding of the largest
        camera-relative coordinate (2^-21 relative, a few ulp).
        """
        return max(self.box_offsets(settings))

    def box_offsets(self, settings: Settings) -> list[float]:
        """self_offset per packing box (packing_boxes): with --packing-frame mesh a
        pixel's own mesh's box bounds how far its shading point and its mesh's
        neighbouring triangles move, so psrao's march offsets a pixel by its own box's
        (lib_march.wgsl, ps_pixel_offset); self_offset, the largest, is every other
        pass's and a scene frame's."""
        lo, ext = self.packing_frame()
        float_term = float(2.0**-21 * max(np.abs(lo).max(), np.abs(lo + ext).max()))
        boxes = self.packing_boxes(settings)
        if settings.storage != "packed":
            return [float_term] * len(boxes)
        steps = [quantization_step(e, settings.bits) for _, _, e in boxes]
        return [float(np.linalg.norm(step)) + float_term for step in steps]

    def pixel_offsets(self, settings: Settings) -> float | np.ndarray:
        """The last frame's secondary-ray offset per pixel, as psrao's march takes it
        (the reference's min_offset): self_offset, or with a box per mesh each covered
        pixel's own box's (box_offsets) from the raster's triangle ids."""
        offsets = self.box_offsets(settings)
        if settings.storage != "packed" or len(offsets) == 1:
            return offsets[0]

        if "tri_id" in self.res:
            ids = self.read_texture("tri_id").astype(np.int64)
        else:
            ids = (self.read_texture("tri_packed")[..., 3] & np.uint32(ID_MASK)).astype(np.int64)
        g = self.guard_band(settings)
        if g:
            ids = ids[g:-g, g:-g]
        firsts = [b[0] for b in self.packing_boxes(settings)]
        k = box_of_triangles(np.maximum(ids - 1, 0), firsts)
        return np.where(ids > 0, np.asarray(offsets)[k], max(offsets))

    def guard_band(self, settings: Settings) -> int:
        """The guard band in texels: the setting, or for -1 (auto) the AO radius
        projected at the distance of the camera's target, rounded up, at most 1/16 of
        the image's larger side (occluders farther out than that rarely reach into the
        image; the band costs every first pass (1 + 2g/W)(1 + 2g/H) of its pixels)."""
        if settings.guard_band >= 0:
            return settings.guard_band
        cam = self.camera
        d = float(np.linalg.norm(np.subtract(cam.target, cam.eye)))
        px_per_unit = 0.5 * settings.height / (d * math.tan(math.radians(cam.fov_y) / 2))
        cap = max(settings.width, settings.height) // 16
        return int(min(math.ceil(settings.radius * px_per_unit), cap))

    def frame_params(self, settings: Settings) -> np.ndarray:
        w, h = settings.width, settings.height
        cam = self.camera
        u = FRAME_PARAMS.zeros()
        lo, ext = self.packing_frame()
        near, far = self.clip_planes()
        corners = self._box_corners() - np.asarray(cam.eye)
        depths = corners @ cam.basis()[2]
        proj = cam.projection(w / h, near, far)
        rx, ry, rz = cam.ray_vectors(w / h)
        g = self.guard_band(settings)
        if g:
            # The guard band widens the frustum by g pixels on every side, keeping the
            # pixel size: the image's pixel centres stay where they were.
            sx, sy = (w + 2 * g) / w, (h + 2 * g) / h
            proj = proj.copy()
            proj[0, 0] /= sx
            proj[1, 1] /= sy
            rx, ry = rx * sx, ry * sy
        view_proj = proj @ cam.view_rotation()
        u["view_proj"] = view_proj.T.astype(np.float32)  # numpy [col][row] = WGSL column-major
        u["ray_x"][:3], u["ray_y"][:3], u["ray_z"][:3] = rx, ry, rz
        u["box_min"][:3] = lo
        u["box_extent"][:3] = ext
        u["box_inv_extent"][:3] = (1.0 / ext.astype(np.float64)).astype(np.float32)
        light = np.asarray(self.scene.light_dir, dtype=np.float64)
        u["light_dir"][:3] = light / np.linalg.norm(light)
        u["bits"][:3] = settings.bits
        offsets = self.box_offsets(settings)
        if settings.storage == "packed" and settings.packing_frame == "mesh":
            boxes = self.packing_boxes(settings)
            u["pack_count"] = len(boxes)
            for k, ((first, box_lo, box_ext), off) in enumerate(zip(boxes, offsets, strict=True)):
                u["pack_first"][k // 4][k % 4] = first
                u["pack_min"][k][3] = off  # the box's self_offset (ps_pixel_offset)
                u["pack_min"][k][:3] = box_lo
                u["pack_extent"][k][:3] = box_ext
                u["pack_inv_extent"][k][:3] = (1.0 / box_ext.astype(np.float64)).astype(np.float32)
        u["size"] = (w + 2 * g, h + 2 * g)  # the render grid
        u["guard"] = g
        u["samples"], u["radius"] = settings.samples, settings.radius
        u["steps"] = settings.effective_steps
        u["self_offset"] = max(offsets)  # self_offset, from the boxes computed once
        u["seed"] = settings.seed
        u["noise"] = NOISES.index(settings.noise)
        lat = lattice(max(settings.samples, 1))
        u["lattice_g"] = lat.g
        u["lattice_basis"] = (*lat.b1, *lat.b2)
        u["tri_count"] = self.triangle_count
        u["near"] = near
        u["depth_lo"] = max(float(depths.min()), near)
        u["depth_hi"] = max(float(depths.max()), near * 2)
        u["blur_radius"] = settings.blur_radius
        u["blur_depth_sigma"] = settings.blur_depth_sigma
        u["blur_normal_power"] = settings.blur_normal_power
        u["ambient"] = settings.ambient
        u["hiz_levels"] = hiz_levels((w + 2 * g, h + 2 * g))
        u["frame_index"] = getattr(self, "_frame_index", 0)
        u["thickness"] = settings.thickness
        return u

    # ------------------------------------------------------- pipelines & c.
    def shader_module(self, name: str, defines: dict):
        key = (name, tuple(sorted(defines.items())))
        if key not in self._modules:
            self._modules[key] = compile_shader(self.device, name, defines)
        return self._modules[key]

    def bind_group_layout(self, bindings, visibility: int):
        bindings = unique(bindings)
        key = (tuple(bindings), visibility)
        if key not in self._layouts:
            self._layouts[key] = self.device.create_bind_group_layout(
                label="psrao:layout", entries=[layout_entry(b, visibility) for b in bindings]
            )
        return self._layouts[key]

    def pipeline(self, p: Pass, plan: FramePlan):
        key = p.pipeline_key(plan)
        if key not in self._pipelines:
            self._pipelines[key] = _device_call(
                lambda: p.create_pipeline(self, plan), f"pipeline {p.name}"
            )
            self.pipeline_creations += 1
        return self._pipelines[key]

    def bind_group(self, p: Pass, plan: FramePlan, pipeline, views: dict | None = None):
        """The bind group of a pass's bindings; ``views`` gives a texture's view
        arguments (e.g. one mip of the depth pyramid) by resource name."""
        bindings = unique(p.bindings(plan))
        views = views or {}
        # keyed by the live creation of every bound resource: a re-created buffer or
        # texture (a resize, a new scene, a pass's own buffers) gets a new bind group
        key = (
            p.pipeline_key(plan),
            tuple(self.res.generation(b.resource) for b in bindings),
            tuple(sorted((k, tuple(sorted(v.items()))) for k, v in views.items())),
        )
        if key not in self._bind_groups:
            entries = []
            for b in bindings:
                obj = self.res.get(b.resource)
                if b.kind in ("uniform", "storage_ro", "storage_rw"):
                    resource = {"buffer": obj, "offset": 0, "size": obj.size}
                else:
                    resource = obj.create_view(**views.get(b.resource, {}))
                entries.append({"binding": b.index, "resource": resource})
            self._bind_groups[key] = self.device.create_bind_group(
                label=f"psrao:{p.name}", layout=pipeline.get_bind_group_layout(0), entries=entries
            )
        return self._bind_groups[key]

    # ---------------------------------------------------------------- textures
    def _ensure_textures(self, plan: FramePlan) -> None:
        max_dim = self.ctx.limits.get("max-texture-dimension-2d", 8192)
        w, h = plan.render_size
        if w > max_dim or h > max_dim:
            band = f" ({w}x{h} with the {plan.guard}-texel guard band)" if plan.guard else ""
            raise culprit(
                "--width/--height",
                f"{plan.size[0]}x{plan.size[1]}{band} exceeds this device's "
                f"max-texture-dimension-2d {max_dim}",
            )
        # the grids every texture and frame buffer is sized by (the back layer's may be
        # half the render grid: --back-resolution)
        grids = (plan.size, plan.guard, plan.back_half, plan.ao_half)
        if grids != self._textures_size:
            self.res.release_all(keep={"frame", "sync", "positions", "indices", "timestamps"})
            self._textures_size = grids
            self._bind_groups.clear()
            self._signatures.clear()
        wanted = plan.textures()
        # Hold exactly what this plan needs: a texture of an earlier plan goes, and so
        # does a frame buffer (a pass creates those it needs in its prepare()).
        held = plan.buffers()
        for name in [n for n in self.res.items if n in FRAME_BUFFERS and n not in held]:
            self.res.release(name)
            self._bind_groups.clear()
        for name in [n for n in self.res.items if n in TEXTURES and n not in wanted]:
            self.res.release(name)
            self._bind_groups.clear()
        for name in wanted:
            if name not in self.res:
                fmt = TEXTURES[name]
                size, mips = texture_shape(name, plan)
                self.res.texture(name, size, fmt, _texture_usage(fmt), mips=mips)
                self._bind_groups.clear()
                # a new texture holds nothing yet: the pass that writes it must run
                for writer in [p for p in plan.pass_names() if name in pass_writes(p, plan)]:
                    self._signatures.pop(writer, None)

    def scene_buffer_bytes(self) -> int:
        return sum(self.res.bytes()[n] for n in ("positions", "indices"))

    @staticmethod
    def memory_estimate(plan: FramePlan) -> dict[str, int]:
        """Bytes each texture of ``plan`` needs, computed before allocating."""
        return {name: _texture_bytes(name, plan) for name in plan.textures()}

    # ------------------------------------------------------------------ render
    def plan(
        self, settings: Settings | None = None, outputs: tuple[str, ...] = ("image",)
    ) -> FramePlan:
        s = settings or self.settings
        plan = make_plan(
            s,
            self.scene.effects,
            outputs,
            self.ctx.has_primitive_index,
            self.guard_band(s),
            self.triangle_count,
            self.ctx.has_atomic64,
        )
        if plan not in self._checked_plans:
            check_plan(self, plan)
            self._checked_plans.add(plan)
        return plan

    def render(
        self,
        settings: Settings | None = None,
        camera: Camera | None = None,
        outputs: tuple[str, ...] = ("image",),
        submit: str = "auto",
    ) -> FrameResult:
        """Render one frame, re-running only the passes whose inputs changed.

        ``submit``: "frame" (all passes in one command buffer), "pass" (one
        submission per pass, each timed on the wall clock) or "auto" ("frame"
        where the device's timestamps are trusted, else "pass").
        """
        import wgpu

        if submit not in SUBMIT_MODES:
            raise culprit("submit", f"must be one of {', '.join(SUBMIT_MODES)} (got {submit!r})")
        try:
            return self._render(settings, camera, outputs, submit)
        except wgpu.GPUError as e:
            text = " ".join(
                x.strip() for x in str(e).split("Caused by:")[-1].splitlines() if x.strip()
            )
            if "lost" in text.lower():
                self.ctx.lost.append(text)
                raise DeviceError(
                    f"the GPU device was lost ({text[:200]}); create a new Renderer"
                ) from None
            raise DeviceError(f"GPU validation error: {text[:300]}") from None

    def _render(self, settings, camera, outputs, submit="auto") -> FrameResult:
        t_start = time.perf_counter()
        if settings is not None:
            self.settings = settings.validate()
        if camera is not None:
            self.set_camera(camera)
        s = self.settings
        plan = self.plan(s, outputs)
        self._ensure_textures(plan)
        self._upload_positions()

        # A pass's signature holds what it reads: its stage's settings and its
        # upstream pass's signature, so a change re-runs the pass and all after it.
        sigs: dict[str, tuple] = {}
        upstream: tuple = ()
        frame_index = 0
        for name in plan.pass_names():
            sig = self._signature(name, plan, s, upstream)
            if name == "ao" and plan.accumulate:
                frame_index = self._accumulation_frame(sig, s.accumulate)
                sig = (sig, frame_index)  # each accumulation frame is a new AO frame
            upstream = sigs[name] = sig
        self._frame_index = frame_index
        params = self.frame_params(s).tobytes()
        if params != self._uniform_bytes:
            self.device.queue.write_buffer(self.res.get("frame"), 0, params)
            self._uniform_bytes = params
        to_run = [name for name in plan.pass_names() if self._signatures.get(name) != sigs[name]]
        if plan.fused_back and "surface" in to_run and "triangle" not in to_run:
            # with the fused back pass the surface pass resolves what the front pass's
            # fragment stage kept, in a word the peel pass reuses: they run together
            to_run.insert(0, "triangle")
        timings, wall, method, mode, queue_ms = self._run(plan, to_run, submit)
        for name in to_run:
            self._signatures[name] = sigs[name]
        if plan.accumulate and "accumulate" in to_run:
            self._accumulation = (self._accumulation[0], frame_index + 1)
        self.last_plan = plan
        return FrameResult(
            plan=plan,
            passes=to_run,
            timings_ms=timings,
            wall_ms=wall,
            frame_ms=(time.perf_counter() - t_start) * 1e3,
            timing_method=method,
            gpu_memory_bytes=self.res.bytes(),
            submission=mode,
            queue_ms=queue_ms,
            accumulated=self.accumulated(plan),
        )

    def _accumulation_frame(self, ao_signature: tuple, cap: int) -> int:
        """The accumulation frame this render's AO is: the number of frames already in
        the running mean, which starts again (0) when what the AO depends on changed
        (its signature, or a re-created sum texture) or the cap fell below it."""
        key = (ao_signature, self.res.generation("ao_sum"), self.res.generation("ao_mean"))
        state = getattr(self, "_accumulation", None)
        if state is None or state[0] != key or state[1] > cap:
            state = self._accumulation = (key, 0)
        # at the cap the last frame's signature repeats: nothing re-runs
        return min(state[1], cap - 1)

    def accumulated(self, plan: FramePlan | None = None) -> int:
        """Frames in the AO the renderer holds: the running mean's count with
        accumulation, 1 for a single AO frame, 0 without AO."""
        plan = plan or getattr(self, "last_plan", None)
        if plan is None or not plan.ao:
            return 0
        if not plan.accumulate:
            return 1
        state = getattr(self, "_accumulation", None)
        return state[1] if state else 0

    def _signature(self, name: str, plan: FramePlan, s: Settings, upstream: tuple) -> tuple:
        stage = self.pass_for(name, plan).stage
        if name == "triangle":
            bits = (s.bits, s.packing_frame) if plan.storage == "packed" else None
            return (
                self._geometry_version,
                self.camera,
                plan.size,
                plan.storage,
                bits,
                plan.primitive_index,
                plan.resolve,
                plan.fused_back,  # its fragment stage keeps the back layer's candidates
            )
        if name == "composite":
            return (upstream, s.stage_key(stage), plan, self.scene.light_dir)
        if name == "accumulate":
            # not the cap: raising it continues the mean, the AO's signature counts frames
            return (upstream,)
        return (upstream, s.stage_key(stage), plan.storage)

    def pass_for(self, name: str, plan: FramePlan) -> Pass:
        """The pass object for a plan's pass name (the AO pass depends on the method)."""
        if name == "ao":
            return self.ao_passes[plan.method]
        if name == "back":
            return self.back_passes[plan.back_pass]
        return self.passes[name]

    def _wait_idle(self) -> None:
        # wgpu-py 0.32's on_submitted_work_done_sync fails (a cffi callback
        # signature mismatch); mapping a tiny buffer waits for the queue as well.
        self.device.queue.read_buffer(self.res.get("sync"), 0, 16)

    def timestamps_trusted(self) -> bool | None:
        """Whether this device's timestamps are trusted: None until its first frame
        submitted pass by pass was checked (timestamps.py), False without them."""
        from .timestamps import verdict

        return verdict(self.ctx)

    def _run(self, plan: FramePlan, names: list[str], submit: str = "pass"):
        """Encode and submit ``names``: (timings, wall, timing method, submission, queue ms)."""
        if not names:
            return {}, {}, "wall", "pass", 0.0
        trusted = self.timestamps_trusted()
        mode = submit if submit != "auto" else ("frame" if trusted else "pass")
        if mode == "frame":
            return self._run_frame(plan, names, bool(trusted))
        timings, wall, method = self._run_passes(plan, names, trusted)
        return timings, wall, method, "pass", sum(wall.values())

    def _run_frame(self, plan: FramePlan, names: list[str], trusted: bool):
        """Every pass in one command buffer, one submission, one wait."""
        import wgpu

        use_ts = self.ctx.has_timestamps and len(names) <= MAX_TIMED_PASSES
        enc = self.device.create_command_encoder(label="psrao:frame")
        for i, name in enumerate(names):
            self._encode_pass(enc, plan, name, i if use_ts else None)
        if use_ts:
            nbytes = 2 * MAX_TIMED_PASSES * 8
            if "timestamps_read" not in self.res:  # a resize releases it
                self.res.buffer("timestamps_read", nbytes, _usage("MAP_READ", "COPY_DST"))
            readback = self.res.get("timestamps_read")
            enc.resolve_query_set(self._query_set, 0, 2 * len(names), self.res.get("timestamps"), 0)
            enc.copy_buffer_to_buffer(self.res.get("timestamps"), 0, readback, 0, nbytes)
        cmd = _device_call(enc.finish, "frame")
        t0 = time.perf_counter()
        self.device.queue.submit([cmd])
        if use_ts:
            readback.map_sync(wgpu.MapMode.READ)
            ticks = np.frombuffer(readback.read_mapped(), dtype=np.uint64).copy()
            readback.unmap()
        else:
            self._wait_idle()
        queue_ms = (time.perf_counter() - t0) * 1e3
        if not use_ts:
            return {}, {}, "frame", "frame", queue_ms
        stamps = _durations_ms(ticks, names)
        self.last_timestamps_ms = stamps
        if not trusted:
            return {}, {}, "frame", "frame", queue_ms
        return stamps, {}, "timestamp", "frame", queue_ms

    def _encode_pass(self, enc, plan: FramePlan, name: str, slot: int | None) -> None:
        """Prepare and encode one pass; ``slot`` i times it with queries 2i, 2i + 1."""
        tw = None
        if slot is not None:
            tw = {
                "query_set": self._query_set,
                "beginning_of_pass_write_index": 2 * slot,
                "end_of_pass_write_index": 2 * slot + 1,
            }
        p = self.pass_for(name, plan)
        p.prepare(self, plan)
        _device_call(lambda: p.encode(self, plan, enc, tw), name)

    def _run_passes(self, plan: FramePlan, names: list[str], trusted: bool):
        """One submission per pass, each waited for: per-pass wall-clock times."""
        q = self.device.queue
        use_ts = self.ctx.has_timestamps and names and len(names) <= MAX_TIMED_PASSES
        wall: dict[str, float] = {}
        for i, name in enumerate(names):
            enc = self.device.create_command_encoder(label=f"psrao:{name}")
            self._encode_pass(enc, plan, name, i if use_ts else None)
            cmd = _device_call(enc.finish, name)
            t0 = time.perf_counter()
            q.submit([cmd])
            self._wait_idle()
            wall[name] = (time.perf_counter() - t0) * 1e3
        if not use_ts:
            return dict(wall), wall, "wall"
        enc = self.device.create_command_encoder(label="psrao:resolve")
        enc.resolve_query_set(self._query_set, 0, 2 * len(names), self.res.get("timestamps"), 0)
        q.submit([enc.finish()])
        ticks = np.frombuffer(q.read_buffer(self.res.get("timestamps")), dtype=np.uint64)
        stamps = _durations_ms(ticks, names)
        self.last_timestamps_ms = stamps
        if trusted is None:
            from .timestamps import check_frame

            trusted = check_frame(self.ctx, stamps, wall).trusted
        if not trusted:
            # e.g. lavapipe's leave out the driver's own work at dispatch (timestamps.py)
            return dict(wall), wall, "wall"
        return stamps, wall, "timestamp"

    # ---------------------------------------------------------------- readback
    def read_texture(self, name: str, level: int = 0) -> np.ndarray:
        """A frame texture's mip ``level`` as numpy, its whole grid (G-buffer textures
        include the guard band: ``image_view`` crops them to the image)."""
        fmt = TEXTURES[name]
        w, h = (max(1, n >> level) for n in self.res.get(name).size[:2])
        bpp = FORMAT_BYTES[fmt]
        data = self.device.queue.read_texture(
            {"texture": self.res.get(name), "mip_level": level},
            {"bytes_per_row": w * bpp, "rows_per_image": h},
            (w, h, 1),
        )
        dtype, comps = {
            "r32uint": (np.uint32, 1),
            "r32float": (np.float32, 1),
            "rgba8unorm": (np.uint8, 4),
            "rg32float": (np.float32, 2),
            "rgba16float": (np.float16, 4),
            "rgba32uint": (np.uint32, 4),
            "rgba32float": (np.float32, 4),
        }[fmt]
        arr = np.frombuffer(data, dtype=dtype).reshape(h, w, comps)
        return arr[..., 0] if comps == 1 else arr

    def texture(self, name: str = "ao"):
        """An output of the last render as the ``wgpu.GPUTexture`` itself, on
        ``self.device``: for compositing on the GPU, without a copy through the host.

        ``name``: "ao" (r32float accessibility in [0, 1], 1 = open, before blur),
        "ao_blurred" (r32float, when the blur ran), both on the AO's grid (with
        --ao-resolution half one texel per 2 x 2 block), "ao_full" (r32float, with
        --ao-resolution half: the last of them upsampled to the image), "image"
        (rgba8unorm, the view),
        "position" (rgba32float: camera-relative surface point, world minus eye, with
        w = 1 where the pixel sees geometry, else 0), "normal" (rgba32float: unit
        world-space normal, w = view depth). Row 0 is the top of the image, as in
        WebGPU's framebuffer coordinates. Usage flags: STORAGE_BINDING |
        TEXTURE_BINDING | COPY_SRC, and RENDER_ATTACHMENT on the rgba32float ones;
        sample them with textureLoad (r32float and rgba32float are filterable only
        with the device feature "float32-filterable").

        The texture stays the renderer's: it is rewritten by later renders, and a
        render of another size or a plan without this output destroys it, so take
        it again after each render (this call is cheap).
        """
        if name not in GPU_OUTPUTS:
            raise culprit("texture", f"unknown output {name!r} (known: {', '.join(GPU_OUTPUTS)})")
        resource = GPU_OUTPUTS[name]
        if resource not in self.res:
            raise culprit(
                "texture",
                f"the last render made no {name!r} texture (render with outputs that "
                f"include it: 'ao' for ao/ao_blurred, and --ao-resolution half for ao_full; "
                f"'image' for image)",
            )
        return self.res.get(resource)

    def image(self) -> np.ndarray:
        return self.read_texture("color")

    def ao(self, blurred: bool = False) -> np.ndarray:
        """(H, W) float32: the AO before the blur (the accumulated mean where the last
        frame accumulated), or after it. With --ao-resolution half both on the image's
        grid: the frame's upsampled AO, or for the AO before a blur the same upsample
        in numpy (wgpu_psrao/upsample.py: the frame upsamples only its last AO)."""
        plan = getattr(self, "last_plan", None)
        raw = plan.ao_raw if plan is not None else "ao"
        name = "ao_blurred" if blurred else raw
        if plan is None or not plan.ao_half:
            return self.read_texture(name).copy()
        if name == plan.ao_blurred_or_raw:
            return self.read_texture(plan.ao_final).copy()
        from .upsample import upsample_ao

        s = self.settings
        return upsample_ao(
            self.read_texture(name),
            self.image_view(self.read_texture("position")),
            self.image_view(self.read_texture("normal")),
            s.blur_depth_sigma,
            s.blur_normal_power,
        )

    def image_view(self, arr: np.ndarray) -> np.ndarray:
        """The image's part of a render-grid array (without the guard band)."""
        g = self.plan().guard
        if not g:
            return arr
        w, h = self.settings.width, self.settings.height
        return arr[g : g + h, g : g + w]

    def shading_normal(self) -> np.ndarray:
        """(H, W, 3) float32: the unit interpolated vertex normal the final picture is
        shaded with, on the camera's side of the geometric normal (0 where masked out)."""
        sn = self.image_view(self.read_texture("shading_normal"))[..., :3].astype(np.float32)
        nrm = self.image_view(self.read_texture("normal"))
        pos = self.image_view(self.read_texture("position"))
        geo = nrm[..., :3]
        mask = pos[..., 3] > 0.5
        length = np.linalg.norm(sn, axis=-1, keepdims=True)
        ok = mask & (length[..., 0] > 0.5)
        out = np.where(ok[..., None], sn / np.where(length > 0, length, 1.0), geo)
        out = np.where((np.sum(out * geo, axis=-1) < 0)[..., None], -out, out)
        out[~mask] = 0.0
        return out.astype(np.float32)

    def iterations(self) -> np.ndarray:
        """(H, W) float32: per pixel, the hierarchical march's traversal iterations per
        direction (its directions' mean; 0 where no pixel is marched), what the
        "iterations" view shows as a heatmap. Only after a render with that view."""
        plan = getattr(self, "last_plan", None)
        if plan is None or not plan.counts_iterations:
            raise culprit(
                "iterations", "the last render did not count them (render with view 'iterations')"
            )
        its = self.read_texture("ao_iterations")
        if plan.ao_half:  # on the AO's half grid: each value for its 2 x 2 block
            h, w = plan.size[1], plan.size[0]
            its = its.repeat(2, axis=0).repeat(2, axis=1)[:h, :w]
        return its.copy()

    def march_stats(self) -> dict | None:
        """What the last hierarchical AO pass counted: directions the iteration cap cut
        short (``cut_short``), pixels marched, the most iterations of one pixel (all
        its directions) and the directions marched; None when no such pass ran."""
        if "march_stats" not in self.res or not self.plan().hiz:
            return None
        raw = self.device.queue.read_buffer(self.res.get("march_stats"))
        stats = np.frombuffer(raw, dtype=MARCH_STATS.dtype, count=1)[0]
        pixels = int(stats["pixels"])
        return {
            "cut_short": int(stats["cut_short"]),
            "pixels": pixels,
            "directions": pixels * self.settings.samples,
            "max_iterations_per_pixel": int(stats["max_iterations"]),
            "cap": self.settings.effective_steps,
        }

    def cut_short_notice(self) -> str | None:
        """One line for the user when the last hierarchical AO pass's iteration cap cut
        more than CUT_SHORT_NOTICE of its directions short (they count as open, so the
        AO is too bright there); None otherwise."""
        stats = self.march_stats()
        if not stats or not stats["directions"]:
            return None
        share = stats["cut_short"] / stats["directions"]
        if share <= CUT_SHORT_NOTICE:
            return None
        return (
            f"the hierarchical march's iteration cap ({stats['cap']}, --steps) cut "
            f"{share:.1%} of its directions short; they count as open: raise --steps "
            "(0: auto)"
        )

    def surface(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """mask (H, W) bool, world position (H, W, 3) float32, unit normal (H, W, 3) float32."""
        pos = self.image_view(self.read_texture("position"))
        nrm = self.image_view(self.read_texture("normal"))
        mask = pos[..., 3] > 0.5
        world = pos[..., :3].astype(np.float64) + np.asarray(self.camera.eye, dtype=np.float64)
        world[~mask] = 0.0
        normal = nrm[..., :3].copy()
        normal[~mask] = 0.0
        return mask, world.astype(np.float32), normal


# the share of cut-short directions above which a render says so (Renderer.cut_short_notice):
# at the auto cap the bench scenes cut at most a few in a thousand (docs/bench.md)
CUT_SHORT_NOTICE = 0.01


def texture_shape(name: str, plan: FramePlan) -> tuple[tuple[int, int], int]:
    """(level-0 size, mip levels) of a frame texture of ``plan``: the G-buffer on the
    render grid (the guard band included), the AO and the colour on the image's."""
    if name in MIPMAPPED:
        return hiz_size(plan.render_size), hiz_levels(plan.render_size)
    if name.startswith(BACK):
        return plan.back_size, 1  # the render grid, or half of it (--back-resolution)
    if on_ao_grid(name):
        return plan.ao_size, 1  # the image's grid, or half of it (--ao-resolution)
    return (plan.render_size if on_render_grid(name) else plan.size), 1


def _texture_bytes(name: str, plan: FramePlan) -> int:
    shape, mips = texture_shape(name, plan)
    return texture_bytes(shape, TEXTURES[name], mips)


def mesh_bounds(positions: np.ndarray, indices: np.ndarray, offsets) -> list[tuple]:
    """Per mesh (the meshes from the PACK_BOXES-th on as one), the world bounds of the
    vertices its triangles use: (first triangle, min, max), float64; meshes without
    triangles are left out."""
    out = []
    firsts = [int(o) for o in offsets[:-1]]
    ends = [int(o) for o in offsets[1:]]
    if len(firsts) > PACK_BOXES:
        firsts, ends = firsts[:PACK_BOXES], [*ends[: PACK_BOXES - 1], ends[-1]]
    for first, end in zip(firsts, ends, strict=True):
        if end > first:
            p = positions[indices[first:end].reshape(-1)]
            out.append((first, p.min(axis=0), p.max(axis=0)))
    return out


def weld(positions: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Share exactly equal vertices: a triangle soup (STL, say) stores each vertex about
    six times; welded, a soup that overflowed the positions buffer may fit. Triangles
    and their corner order are unchanged; only the indices are remapped."""
    unique, inverse = np.unique(positions, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)[indices].astype(np.uint32)


def _usage(*names: str) -> int:
    import wgpu

    flags = 0
    for n in names:
        flags |= getattr(wgpu.BufferUsage, n)
    return flags


def _texture_usage(fmt: str) -> int:
    import wgpu

    u = wgpu.TextureUsage
    if fmt == "depth32float":
        # the front depth is also read by the back layer's pass
        return u.RENDER_ATTACHMENT | u.TEXTURE_BINDING
    if fmt in ("rgba32uint", "r32uint", "rgba16float") or fmt == "rgba32float":
        # triangle storage is a render target; surface textures are storage-written
        return u.RENDER_ATTACHMENT | u.STORAGE_BINDING | u.TEXTURE_BINDING | u.COPY_SRC
    return u.STORAGE_BINDING | u.TEXTURE_BINDING | u.COPY_SRC


def _durations_ms(ticks: np.ndarray, names: list[str]) -> dict[str, float]:
    # wgpu-py has no wrapper for the timestamp period: ticks are read as ns (true on
    # lavapipe and the Vulkan drivers measured; the device check in timestamps.py
    # fails where they are not)
    return {
        name: float(max(int(ticks[2 * i + 1]) - int(ticks[2 * i]), 0)) / 1e6
        for i, name in enumerate(names)
    }


def _device_call(fn, what: str):
    import wgpu

    try:
        return fn()
    except wgpu.GPUError as e:
        text = str(e).split("Caused by:")[-1].strip().splitlines()
        raise DeviceError(
            f"GPU error in {what}: {' '.join(x.strip() for x in text if x.strip())[:300]}"
        ) from None


def render_scene(scene: Scene, settings: Settings | None = None, outputs=("image",)):
    """One-shot convenience: (renderer, frame result)."""
    r = Renderer(scene, settings)
    return r, r.render(outputs=outputs)


__all__ = ["GPU_OUTPUTS", "FrameResult", "Renderer", "render_scene"]

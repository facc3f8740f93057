"""What a frame asks of a wgpu device, derived from the passes it runs.

psrao needs no optional feature: ``primitive-index`` (the triangle pass's main
path; without it a flat ``vertex_index / 3`` gives the same ids) and
``timestamp-query`` (per-pass GPU times; without it the wall clock) are used
when the device has them. The limits are counted from the bindings and colour
targets of the passes a plan runs, so they follow the passes as they change;
the scene's storage buffers (``max-storage-buffer-binding-size``) and the image
size (``max-texture-dimension-2d``) are checked where those are known
(Renderer.set_scene, Renderer._ensure_textures).

A device that falls short gets a :class:`~wgpu_psrao.errors.DeviceError` naming
every limit it lacks, the value needed and what needs it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .errors import DeviceError
from .gpu import FORMAT_BYTES

if TYPE_CHECKING:
    from .frame import FramePlan

OPTIONAL_FEATURES = {
    "primitive-index": "the triangle pass's main path (else a flat vertex_index / 3)",
    "timestamp-query": "per-pass GPU times (else the wall clock)",
}

WORKGROUP = (8, 8)  # every compute pass's @workgroup_size (wgsl/*_pass.wgsl)


def plan_limits(renderer, plan: FramePlan) -> dict[str, tuple[int, str]]:
    """limit -> (the least value ``plan`` needs, what needs it)."""
    from .passes.triangle import TARGETS
    from .structs import FRAME_PARAMS

    need: dict[str, tuple[int, str]] = {}

    def at_least(limit: str, value: int, why: str) -> None:
        if value > need.get(limit, (0, ""))[0]:
            need[limit] = (value, why)

    kinds = {
        "max-uniform-buffers-per-shader-stage": ("uniform",),
        "max-storage-buffers-per-shader-stage": ("storage_ro", "storage_rw"),
        "max-sampled-textures-per-shader-stage": ("tex_float", "tex_uint"),
    }
    at_least("max-bind-groups", 1, "every pass uses bind group 0")
    for name in plan.pass_names():
        bindings = renderer.pass_for(name, plan).bindings(plan)
        what = f"the {name} pass"
        for limit, ks in kinds.items():
            at_least(limit, sum(b.kind in ks for b in bindings), what)
        at_least(
            "max-storage-textures-per-shader-stage",
            sum(b.kind.startswith("store_") for b in bindings),
            what,
        )
        at_least("max-bindings-per-bind-group", max(b.index for b in bindings) + 1, what)
    at_least("max-uniform-buffer-binding-size", FRAME_PARAMS.dtype.itemsize, "the frame uniform")
    targets = TARGETS[plan.raster_storage]  # with --store-pass resolve the ids alone
    why = f"storage '{plan.storage}': the triangle pass writes {len(targets)} colour target(s)"
    at_least("max-color-attachments", len(targets), why)
    at_least("max-color-attachment-bytes-per-sample", sum(FORMAT_BYTES[f] for _, f in targets), why)
    wx, wy = WORKGROUP
    at_least("max-compute-invocations-per-workgroup", wx * wy, "8x8 compute workgroups")
    at_least("max-compute-workgroup-size-x", wx, "8x8 compute workgroups")
    at_least("max-compute-workgroup-size-y", wy, "8x8 compute workgroups")
    w, h = plan.render_size
    at_least(
        "max-compute-workgroups-per-dimension",
        (max(w, h) + wx - 1) // wx,
        f"a {w}x{h} image in 8x8 workgroups",
    )
    return need


def missing_limits(limits: dict, need: dict[str, tuple[int, str]]) -> list[str]:
    """One phrase per limit of ``limits`` below ``need``."""
    out = []
    for limit, (value, why) in need.items():
        have = limits.get(limit)
        if have is None or have < value:
            shown = "absent" if have is None else str(have)
            out.append(f"{limit} is {shown}, needs {value} ({why})")
    return out


def check_plan(renderer, plan: FramePlan) -> None:
    """Raise DeviceError when the renderer's device cannot run ``plan``."""
    missing = missing_limits(renderer.ctx.limits, plan_limits(renderer, plan))
    if not missing:
        return
    hint = ""
    if any(m.startswith("max-color-attachment") for m in missing) and plan.storage == "float":
        hint = "; --store-pass resolve, or storage 'packed' or 'triangle-id', needs less"
    raise DeviceError(
        f"device {renderer.ctx.describe()}: {'; '.join(missing)}{hint} (create the device "
        "with required_limits set from adapter.limits, as wgpu_psrao.gpu.create_context does)"
    )

"""What a frame needs: the passes, pipelines and resources for the effects and outputs asked.

The renderer creates and runs exactly what the plan lists: without the effect
"ao" there is no triangle storage beyond a visibility buffer and no AO pass; a
debug view adds only what it reads; an export of the AO needs no composite.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import culprit
from .settings import Settings

# "shading_normal": the interpolated vertex normals of the composite's Lambert term
OUTPUTS = ("image", "ao", "surface", "shading_normal")


# textures on the render grid (the image and the guard band around it); the rest
# (the AO, its blur and mean, the colour) are on the image's grid
def on_render_grid(name: str) -> bool:
    return not (name.startswith("ao") or name == "color")


# the AO brought to the image's grid from the AO's half grid (--ao-resolution half)
AO_UPSAMPLED = "ao_full"


def on_ao_grid(name: str) -> bool:
    """The AO's textures (the AO, its mean, its blur, the march's counts): the image's
    grid, or with --ao-resolution half half of it (FramePlan.ao_size)."""
    return name.startswith("ao") and name != AO_UPSAMPLED


# prefix of the back layer's resources (the front layer's names after it)
BACK = "back_"
# the back layer's plane per pixel (the back surface pass, or the compute back pass)
BACK_PLANES = ("back_position", "back_normal")

# textures with a mip chain (the depth pyramid: one level per mip, passes/hiz.py)
MIPMAPPED = {"hiz"}

# buffers a pass creates for its frame (passes/triangle.py BackComputePass); the
# renderer releases them when a plan does not hold that pass
FRAME_BUFFERS = ("back_key", "back_depth_bits", "back_winner", "back_big")

# texture resource -> its format
TEXTURES = {
    "depth": "depth32float",
    "tri_packed": "rgba32uint",
    "tri_v0": "rgba32float",
    "tri_v1": "rgba32float",
    "tri_v2": "rgba32float",
    "tri_id": "r32uint",
    "position": "rgba32float",
    "normal": "rgba32float",
    "shading_normal": "rgba16float",
    "back_depth": "depth32float",
    "back_tri_packed": "rgba32uint",
    "back_tri_v0": "rgba32float",
    "back_tri_v1": "rgba32float",
    "back_tri_v2": "rgba32float",
    "back_tri_id": "r32uint",
    "back_position": "rgba32float",
    "back_normal": "rgba32float",
    "peel_tri_id": "r32uint",
    "hiz": "rg32float",
    "hiz_patch": "rgba32float",
    "ao": "r32float",
    "ao_iterations": "r32float",
    "ao_sum": "r32float",
    "ao_mean": "r32float",
    "ao_tmp": "r32float",
    "ao_blurred": "r32float",
    AO_UPSAMPLED: "r32float",
    "color": "rgba8unorm",
}


@dataclass(frozen=True)
class FramePlan:
    size: tuple[int, int]
    storage: str  # effective storage mode
    primitive_index: bool
    ao: bool
    blur: bool
    shading: bool
    composite: bool
    view: str
    falloff: str
    method: str = "psrao"
    march: str = "linear"  # psrao's march (settings.MARCHES)
    estimator: str = "rays"  # psrao's directions: one march each, or slices (settings)
    adaptive: bool = False  # psrao: directions after the first only in tiles that need them
    layers: int = 1  # psrao's scene layers (2: the back layer)
    guard: int = 0  # guard band: extra texels on every side of the first passes
    back_pass: str = "raster"  # how the back layer is found: "raster", "compute" or "fused"
    store_pass: str = "fragment"  # which pass writes the triangle storage (settings)
    atomic64: bool = False  # the device has 64-bit atomicMax (GpuContext.has_atomic64)
    back_half: bool = False  # the back layer on a half grid (--back-resolution half)
    ao_half: bool = False  # the AO on a half grid, upsampled (--ao-resolution half)

    @property
    def render_size(self) -> tuple[int, int]:
        """The first passes' grid: the image and the guard band around it."""
        return (self.size[0] + 2 * self.guard, self.size[1] + 2 * self.guard)

    accumulate: bool = False  # a running mean of the AO over frames (settings.accumulate > 1)
    smooth: bool = False  # the triangle pass writes interpolated vertex normals
    blur_fit: str = "linear"  # the blur's estimate (settings.BLUR_FITS; make_plan sets it)
    directions: str = "r2"  # the AO's direction set, resolved (Settings.effective_directions)

    @property
    def ao_raw(self) -> str:
        """The AO before the blur: one frame's, or the running mean of several."""
        return "ao_mean" if self.accumulate else "ao"

    @property
    def ao_blurred_or_raw(self) -> str:
        """The AO's last texture on its own grid: after the blur, else before it."""
        return "ao_blurred" if self.blur else self.ao_raw

    @property
    def ao_final(self) -> str:
        """The AO on the image's grid: with --ao-resolution half the upsampled one."""
        return AO_UPSAMPLED if self.ao_half else self.ao_blurred_or_raw

    @property
    def ao_size(self) -> tuple[int, int]:
        """The AO's grid: the image's, or with --ao-resolution half one texel per 2 x 2
        block of it (lib_frame.wgsl ps_ao_size)."""
        w, h = self.size
        return ((w + 1) // 2, (h + 1) // 2) if self.ao_half else (w, h)

    @property
    def resolve(self) -> bool:
        """The surface passes write the triangle storage from the raster's triangle ids
        (--store-pass resolve; triangle-id storage is the ids alone either way)."""
        return self.store_pass == "resolve" and self.storage != "triangle-id"

    @property
    def raster_storage(self) -> str:
        """The storage the raster passes' fragment stage writes: the ids alone when the
        surface passes resolve the rest."""
        return "triangle-id" if self.resolve else self.storage

    @property
    def back(self) -> bool:
        """The frame holds the back layer: psrao with two layers reads it, and vbao
        takes its taps' thickness from it."""
        return self.ao and self.method in ("psrao", "vbao") and self.layers >= 2

    @property
    def fused_back(self) -> bool:
        """The front pass keeps the back layer's candidates (--back-pass fused): its
        fragment stage writes the back passes' per-pixel word, the surface pass
        resolves it; the frame has no back pass."""
        return self.back and self.back_pass == "fused"

    @property
    def back_size(self) -> tuple[int, int]:
        """The back layer's grid: the render grid, or with --back-resolution half one
        texel per 2 x 2 block of it (lib_back.wgsl)."""
        w, h = self.render_size
        return ((w + 1) // 2, (h + 1) // 2) if self.back_half else (w, h)

    @property
    def peel(self) -> bool:
        """The frame holds the peel layer: psrao with three layers."""
        return self.ao and self.method == "psrao" and self.layers == 3

    @property
    def hiz(self) -> bool:
        """The frame builds a depth pyramid: psrao's hierarchical march reads it."""
        return self.ao and self.method == "psrao" and self.march == "hierarchical"

    @property
    def counts_iterations(self) -> bool:
        """The hierarchical march writes its iterations per direction (the view's)."""
        return self.hiz and self.view == "iterations"

    def pass_names(self) -> list[str]:
        names = ["triangle", "surface"]
        if self.back:
            # the compute back pass writes the back planes itself (its resolve); the
            # fused one is the front pass's fragment stage and the surface pass
            names += {"raster": ["back", "back_surface"], "compute": ["back"], "fused": []}[
                self.back_pass
            ]
        if self.peel:
            names.append("peel")
        if self.hiz:
            names.append("hiz")
        if self.ao:
            names.append("ao")
        if self.accumulate:
            names.append("accumulate")
        if self.blur:
            names += ["blur_x", "blur_y"]
        if self.ao_half:
            names.append("upsample")
        if self.composite:
            names.append("composite")
        return names

    def buffers(self) -> list[str]:
        """The FRAME_BUFFERS this plan's passes use: the compute back pass's atomics
        (one 64-bit word per pixel, or two 32-bit ones) and its big-triangle list."""
        if not ((self.back and self.back_pass != "raster") or self.peel):
            return []
        words = ["back_key"] if self.atomic64 else ["back_depth_bits", "back_winner"]
        # the fused back pass lists no big triangles (the raster walks them), the peel does
        return [*words, *(["back_big"] if self.peel or not self.fused_back else [])]

    def textures(self) -> list[str]:
        from .passes.triangle import TARGETS, targets

        stored = [n for n, _ in TARGETS[self.storage]]
        raster = [n for n, _ in targets(self.raster_storage, self.smooth)]
        names = ["depth", *dict.fromkeys([*raster, *stored]), "position", "normal"]
        if self.back:
            # the raster back pass's depth attachment; the compute one keeps its
            # per-pixel atomics in buffers of its own (passes/triangle.py)
            if self.back_pass == "raster":
                raster = [n for n, _ in TARGETS[self.raster_storage]]
                names += ["back_depth", *(BACK + n for n in dict.fromkeys([*raster, *stored]))]
            else:
                names += [BACK + n for n in stored]
            names += ["back_position", "back_normal"]
        if self.peel:
            names.append("peel_tri_id")
        if self.hiz:
            names += ["hiz", "hiz_patch"]
        if self.ao:
            names.append("ao")
        if self.view == "iterations":
            names.append("ao_iterations")
        if self.accumulate:
            names += ["ao_sum", "ao_mean"]
        if self.blur:
            names += ["ao_tmp", "ao_blurred"]
        if self.ao_half:
            names.append(AO_UPSAMPLED)
        if self.composite:
            names.append("color")
        return names


def pass_writes(name: str, plan: FramePlan) -> tuple[str, ...]:
    """The textures a pass of ``plan`` writes (see the table in passes/__init__.py)."""
    from .passes.triangle import TARGETS, targets

    if name == "triangle":
        return ("depth", *(n for n, _ in targets(plan.raster_storage, plan.smooth)))
    # what the surface passes resolve from the raster's ids (--store-pass resolve)
    resolved = tuple(n for n, _ in TARGETS[plan.storage]) if plan.resolve else ()
    if name == "back":
        if plan.back_pass != "raster":  # it resolves the storage and the planes itself
            return (*(BACK + n for n, _ in TARGETS[plan.storage]), *BACK_PLANES)
        return ("back_depth", *(BACK + n for n, _ in TARGETS[plan.raster_storage]))
    return {
        "surface": (
            "position",
            "normal",
            *resolved,
            *(BACK + n for n, _ in TARGETS[plan.storage] if plan.fused_back),
            *(BACK_PLANES if plan.fused_back else ()),
        ),
        "back_surface": (*BACK_PLANES, *(BACK + n for n in resolved)),
        "peel": ("peel_tri_id",),
        "hiz": ("hiz", "hiz_patch"),
        "ao": ("ao", "ao_iterations"),
        "accumulate": ("ao_sum", "ao_mean"),
        "blur_x": ("ao_tmp",),
        "blur_y": ("ao_blurred",),
        "upsample": (AO_UPSAMPLED,),
        "composite": ("color",),
    }[name]


# the views that show what only some settings make: per setting the values that make
# it (the first is what the GUI switches to when the view is chosen), and what it shows
VIEW_NEEDS = {
    "iterations": {"method": ("psrao",), "march": ("hierarchical",)},
    "back_depth": {"method": ("psrao", "vbao"), "layers": (2, 3)},
    "peel_depth": {"method": ("psrao",), "layers": (3,)},
}
VIEW_SHOWS = {
    "iterations": "the hierarchical march",
    "back_depth": "the back layer",
    "peel_depth": "the peel layer",
}


def view_has_data(settings: Settings) -> bool:
    """Whether ``settings`` make what their view shows (VIEW_NEEDS; the effect "ao" apart)."""
    return all(getattr(settings, k) in v for k, v in VIEW_NEEDS.get(settings.view, {}).items())


def make_plan(
    settings: Settings,
    effects: tuple[str, ...],
    outputs: tuple[str, ...],
    primitive_index: bool,
    guard: int | None = None,
    triangles: int = 0,
    atomic64: bool = False,
) -> FramePlan:
    """The plan of a frame; ``guard`` is the guard band in texels once resolved (an
    auto band depends on the camera: Renderer.guard_band), else the setting's;
    ``triangles`` the scene's count, for the auto back pass (back_pass_for)."""
    for o in outputs:
        if o not in OUTPUTS:
            raise culprit("outputs", f"unknown output {o!r} (known: {', '.join(OUTPUTS)})")
    image = "image" in outputs
    view = settings.view
    if view == "ao" and "ao" not in effects:
        raise culprit(
            Settings.flag_of("view"), "view 'ao' needs the effect \"ao\" in the scene's effects"
        )
    needs = VIEW_NEEDS.get(view)
    if needs and not ("ao" in effects and view_has_data(settings)):
        said = ", ".join(
            f"{Settings.flag_of(k)} {' or '.join(map(str, v))}" for k, v in needs.items()
        )
        raise culprit(
            Settings.flag_of("view"),
            f"view '{view}' shows {VIEW_SHOWS[view]}: it needs {said} and the effect \"ao\"",
        )
    if settings.method == "psrao" and settings.estimator == "slices":
        check_slices(settings)
    wants_ao = "ao" in outputs or (image and view in ("final", "ao", *VIEW_NEEDS))
    ao = "ao" in effects and wants_ao
    blur = ao and "blur" in effects and settings.blur
    # Without AO the triangle storage is only a visibility buffer (4 bytes/pixel).
    storage = settings.storage if "ao" in effects else "triangle-id"
    shading = "shading" in effects
    # Smooth normals feed the final picture's Lambert term (and their export); written
    # for every image, whatever the view, so a view change re-runs only the composite.
    smooth = shading and (image or "shading_normal" in outputs)
    guard = max(settings.guard_band, 0) if guard is None else guard
    return FramePlan(
        size=(settings.width, settings.height),
        storage=storage,
        primitive_index=primitive_index,
        ao=ao,
        blur=blur,
        shading=shading,
        composite=image,
        view=view,
        falloff=settings.falloff,
        method=settings.method,
        march=settings.march,
        estimator=settings.estimator if settings.method == "psrao" else "rays",
        adaptive=settings.adaptive and settings.method == "psrao",
        layers=settings.layers,
        back_pass=back_pass_for(settings, triangles, guard, atomic64),
        back_half=settings.back_resolution == "half" and settings.layers >= 2,
        ao_half=ao and settings.ao_resolution == "half",
        store_pass=settings.store_pass,
        atomic64=atomic64,
        guard=guard,
        accumulate=ao and settings.accumulate > 1,
        smooth=smooth,
        blur_fit=settings.blur_fit,
        directions=settings.effective_directions,
    )


def slice_conflicts(settings: Settings) -> dict:
    """The settings the slice estimator (ao_slice_pass.wgsl) cannot run with, each with
    the nearest value it can: its slices march the linear way, a sector is occluded
    or not (no falloff weight), and it reads at most the back layer. The GUI switches
    them; a render names the first (check_slices)."""
    want = {"march": "linear", "falloff": "none", "adaptive": False}
    out = {k: v for k, v in want.items() if getattr(settings, k) != v}
    if settings.layers > 2:
        out["layers"] = 2
    return out


def check_slices(settings: Settings) -> None:
    """Exit 2 naming the first setting --estimator slices cannot run with."""
    conflicts = slice_conflicts(settings)
    if not conflicts:
        return
    key = next(iter(conflicts))
    want = {"layers": "1 or 2", "adaptive": "off"}.get(key, getattr(Settings(), key))
    name = Settings.flag_of(key)
    got = getattr(settings, key)
    raise culprit(name, f"{Settings.flag_of('estimator')} slices needs {name} {want} (got {got})")


# the auto back pass: compute from this many triangles per render pixel, with the
# device's 64-bit atomics (one phase: on every bench scene at least as fast as the
# raster back pass and its surface pass) and without them (two phases); with them,
# fused from FUSED_BACK_FROM; measured with benchmarks/back_pass.py (docs/march.md,
# "The back layer in compute", "The back layer kept by the front pass")
COMPUTE_BACK_FROM = {True: 0.0, False: 1.0}
FUSED_BACK_FROM = 1.0


def back_pass_for(
    settings: Settings, triangles: int, guard: int | None = None, atomic64: bool = False
) -> str:
    """The back pass of ``settings.back_pass``; "auto": the compute pass where the
    scene has at least COMPUTE_BACK_FROM triangles per render pixel. The raster
    pass pays every triangle's set-up, the compute one a little per triangle and
    the rest per covered pixel centre of its large triangles, and it writes the
    back planes itself (192x144, 64-bit atomics, raster back + back surface ->
    compute: the bunny 17.1 -> 7.1 ms, the default scene 6.9 -> 4.1, `open` 3.3 ->
    3.0, `thin` 3.8 -> 3.8; with two phases the bunny took 9.1 ms and the default
    scene 4.1 before the planes moved in, so they keep a threshold). From
    FUSED_BACK_FROM triangles per pixel (64-bit atomics) the fused pass: the front
    pass's fragment stage keeps the candidates (every fragment shaded, the depth
    test after it) and the surface pass resolves them, so no triangle is walked
    twice (triangle + surface + back passes, compute -> fused: the bunny 57.2 ->
    48.0 ms; the default scene 20.3 -> 20.9, `thin` 14.4 -> 13.7, `open` 12.4 ->
    12.3: below one triangle per pixel the compute pass's walk costs little)."""
    if settings.back_pass == "fused" and not atomic64:
        return "compute"  # the front pass's fragment stage keeps one 64-bit word per pixel
    half = settings.back_resolution == "half"
    if settings.back_pass != "auto":
        # the raster back pass draws the render grid: a half grid is found in compute
        return "compute" if half and settings.back_pass == "raster" else settings.back_pass
    g = max(settings.guard_band, 0) if guard is None else guard
    pixels = (settings.width + 2 * g) * (settings.height + 2 * g)
    if atomic64 and triangles >= FUSED_BACK_FROM * pixels:
        return "fused"
    if half or triangles >= COMPUTE_BACK_FROM[atomic64] * pixels:
        return "compute"
    return "raster"

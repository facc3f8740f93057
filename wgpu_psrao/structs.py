"""GPU structs defined once: each spec generates both its WGSL text and its numpy dtype.

WGSL's layout rules (WGSL spec, "Alignment and Size") decide the offsets; the
dtype reproduces them exactly so a ``np.ndarray`` of that dtype can be written
to a uniform buffer as is. ``tests/test_structs.py`` checks the offsets on the
GPU by reading every field back from a shader.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# type name -> (size, align, numpy base type, element count)
_TYPES: dict[str, tuple[int, int, str, int]] = {
    "f32": (4, 4, "<f4", 1),
    "u32": (4, 4, "<u4", 1),
    "i32": (4, 4, "<i4", 1),
    "atomic<u32>": (4, 4, "<u4", 1),
    "vec2f": (8, 8, "<f4", 2),
    "vec2u": (8, 8, "<u4", 2),
    "vec3f": (12, 16, "<f4", 3),
    "vec4f": (16, 16, "<f4", 4),
    "vec4u": (16, 16, "<u4", 4),
    "vec4i": (16, 16, "<i4", 4),
    "mat4x4f": (64, 16, "<f4", 16),
}


def _round_up(x: int, a: int) -> int:
    return (x + a - 1) // a * a


def type_info(ftype: str) -> tuple[int, int, str, tuple[int, ...]]:
    """(size, align, numpy base type, numpy shape) of a WGSL type of _TYPES, or of a
    fixed-size ``array<T, N>`` of a 16-byte vector type (its stride is the vector's
    size, as WGSL's uniform address space requires)."""
    if ftype.startswith("array<"):
        elem, n = (x.strip() for x in ftype[len("array<") : -1].split(","))
        size, align, base, count = _TYPES[elem]
        assert size == align == 16, "uniform arrays of 16-byte vectors only"
        return size * int(n), align, base, (int(n), count)
    size, align, base, count = _TYPES[ftype]
    shape = (4, 4) if ftype == "mat4x4f" else ((count,) if count > 1 else ())
    return size, align, base, shape


@dataclass(frozen=True)
class StructSpec:
    name: str
    fields: tuple[tuple[str, str, str], ...]  # (name, wgsl type, comment)

    def layout(self) -> tuple[list[tuple[str, str, int]], int]:
        offset, align_max, out = 0, 1, []
        for fname, ftype, _ in self.fields:
            size, align, _, _ = type_info(ftype)
            offset = _round_up(offset, align)
            out.append((fname, ftype, offset))
            offset += size
            align_max = max(align_max, align)
        return out, _round_up(offset, align_max)

    @property
    def dtype(self) -> np.dtype:
        fields, size = self.layout()
        names, formats, offsets = [], [], []
        for fname, ftype, off in fields:
            _, _, base, shape = type_info(ftype)  # a mat4x4f is [column][row]
            names.append(fname)
            formats.append((base, shape) if shape else base)
            offsets.append(off)
        return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": size})

    def wgsl(self) -> str:
        lines = [f"struct {self.name} {{"]
        for (fname, ftype, comment), (_, _, off) in zip(self.fields, self.layout()[0], strict=True):
            lines.append(f"    {fname}: {ftype},  // @{off} {comment}".rstrip())
        lines.append("}")
        return "\n".join(lines)

    def zeros(self) -> np.ndarray:
        return np.zeros((), dtype=self.dtype)


#: packing boxes of --packing-frame mesh: one per mesh, the meshes from the 16th on
#: sharing the last (lib_pack.wgsl, renderer.packing_boxes)
PACK_BOXES = 16

# Numeric settings of a frame: one uniform buffer read by every pass.
# Positions on the GPU are camera-relative (world minus eye, done in float64 on
# the CPU), so the camera sits at the origin of this space.
FRAME_PARAMS = StructSpec(
    "FrameParams",
    (
        ("view_proj", "mat4x4f", "camera-relative world -> clip (reverse-Z)"),
        ("ray_x", "vec4f", "right * tan(fov_y / 2) * aspect"),
        ("ray_y", "vec4f", "up * tan(fov_y / 2)"),
        ("ray_z", "vec4f", "forward (unit)"),
        ("box_min", "vec4f", "packing frame: minimum corner, camera-relative"),
        ("box_extent", "vec4f", "packing frame: extent per axis (> 0)"),
        ("box_inv_extent", "vec4f", "1 / box_extent, rounded in float64"),
        ("light_dir", "vec4f", "unit direction towards the light"),
        ("bits", "vec4u", "bits per axis x, y, z of the packed storage"),
        ("size", "vec2u", "render target size in pixels"),
        ("samples", "u32", "hemisphere directions per pixel"),
        ("steps", "u32", "march steps per direction"),
        ("radius", "f32", "AO radius, world units"),
        ("self_offset", "f32", "secondary ray origin offset along the normal"),
        ("seed", "u32", "noise seed"),
        ("tri_count", "u32", "triangles in the scene"),
        ("near", "f32", "near plane distance"),
        ("depth_lo", "f32", "depth view: distance mapped to white"),
        ("depth_hi", "f32", "depth view: distance mapped to black"),
        ("blur_radius", "u32", "blur half-width in pixels"),
        ("blur_depth_sigma", "f32", "blur: relative depth difference tolerated"),
        ("blur_normal_power", "f32", "blur: exponent on the normal agreement"),
        ("ambient", "f32", "composite: ambient share of the shading"),
        ("hiz_levels", "u32", "depth pyramid levels (hierarchical march)"),
        ("frame_index", "u32", "accumulation: frames already in the running AO mean"),
        ("thickness", "f32", "vbao: constant thickness of every depth sample, world units"),
        ("guard", "u32", "guard band: extra texels on every side of the render grid"),
        ("noise", "u32", "per-pixel noise: 0 white, 1 interleaved (read from ps_frame_counts)"),
        ("lattice_g", "u32", "--directions lattice: generator g of the rank-1 lattice"),
        ("lattice_basis", "vec4i", "and its reduced basis b1 (xy), b2 (zw), units of 1/samples"),
        ("pack_count", "u32", "--packing-frame mesh: packing boxes in pack_*; 0: box_* alone"),
        ("pack_first", f"array<vec4u, {PACK_BOXES // 4}>", "box k's first triangle, [k/4][k%4]"),
        ("pack_min", f"array<vec4f, {PACK_BOXES}>", "box k's minimum corner (w: its self_offset)"),
        ("pack_extent", f"array<vec4f, {PACK_BOXES}>", "box k's extent per axis (> 0)"),
        ("pack_inv_extent", f"array<vec4f, {PACK_BOXES}>", "1 / pack_extent, in float64"),
    ),
)

# What the hierarchical march counts per AO dispatch (read back for meta.json).
MARCH_STATS = StructSpec(
    "MarchStats",
    (
        ("cut_short", "atomic<u32>", "directions the iteration cap ended early"),
        ("pixels", "atomic<u32>", "pixels marched"),
        ("max_iterations", "atomic<u32>", "most iterations of one pixel (all its directions)"),
        ("pad0", "u32", ""),
    ),
)

ALL_STRUCTS = (FRAME_PARAMS, MARCH_STATS)


def wgsl_structs() -> str:
    """WGSL text for every host-shared struct (the virtual include ``structs.wgsl``)."""
    return "\n\n".join(s.wgsl() for s in ALL_STRUCTS) + "\n"

"""The passes of a frame, each over named resources held by the renderer.

| pass      | kind    | reads                                   | writes                  |
|-----------|---------|-----------------------------------------|-------------------------|
| triangle  | raster  | frame, positions, indices               | triangle storage, depth |
| surface   | compute | frame, triangle storage (+ mesh)        | position, normal        |
| back      | raster  | frame, mesh, solids, depth, front ids    | back_* storage, depth   |
| back      | compute | the same (--back-pass compute)           | back_* storage, planes  |
| back_surf.| compute | frame, back_* storage (+ mesh)          | back_position, _normal  |
| hiz       | compute | frame, position, normal                 | hiz (mips), hiz_patch   |
| ao        | compute | frame, position, normal, triangle stor. | ao                      |
| accumulate| compute | frame, ao, ao_sum                       | ao_sum, ao_mean         |
| blur_x/y  | compute | frame, normal, ao (ao_mean) / ao_tmp    | ao_tmp / ao_blurred     |
| upsample  | compute | frame, position, normal, the AO's last  | ao_full                 |
| composite | compute | frame, what its view reads              | color                   |

With --ao-resolution half the AO, its mean and its blur are on a half grid (one
texel per 2 x 2 block) and the upsample pass brings the last of them to the image.
With --back-pass fused the triangle pass's fragment stage also writes back_key,
and the surface pass resolves it into the back_* storage and planes (no back pass).
The triangle pass also writes shading_normal (rgba16float) when the final picture
is shaded smoothly (FramePlan.smooth), from the corner_normals buffer.

Triangle storage per mode: packed -> tri_packed (rgba32uint); float -> tri_v0..2
(rgba32float) + tri_id (r32uint); triangle-id -> tri_id (r32uint) and the mesh
buffers.
"""

from .accumulate import AccumulatePass
from .base import Binding, Pass, storage_bindings
from .blur import BlurPass
from .composite import CompositePass
from .hiz import HizPass
from .occlusion import AoPass
from .peers import AlchemyPass, GtaoPass, HbaoPass, SsaoPass, VbaoPass
from .rtao import RtaoPass
from .surface import BackSurfacePass, SurfacePass
from .triangle import BackComputePass, BackTrianglePass, PeelPass, TrianglePass
from .upsample import UpsamplePass

# The AO pass of each method (settings.METHODS); every one reads the same first
# passes (triangle, surface) and writes the "ao" texture.
AO_PASSES: dict[str, type[Pass]] = {
    "psrao": AoPass,
    "ssao": SsaoPass,
    "hbao": HbaoPass,
    "gtao": GtaoPass,
    "vbao": VbaoPass,
    "alchemy": AlchemyPass,
    "rtao": RtaoPass,
}

__all__ = [
    "AO_PASSES",
    "AccumulatePass",
    "AoPass",
    "BackComputePass",
    "BackSurfacePass",
    "BackTrianglePass",
    "Binding",
    "BlurPass",
    "CompositePass",
    "HizPass",
    "Pass",
    "PeelPass",
    "SurfacePass",
    "TrianglePass",
    "UpsamplePass",
    "storage_bindings",
]

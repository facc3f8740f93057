"""The peer AO methods: screen-space passes over the same first passes as psrao.

Each reads the frame uniform, the "position" and "normal" G-buffer textures
of the surface pass (camera-relative points, geometric normals, linear view
depth in normal.w) and writes "ao". See docs/bench.md, "The peers", for what
each implements and how samples, steps and radius map onto it.

| method  | samples          | steps                 | radius                 |
|---------|------------------|-----------------------|------------------------|
| ssao    | kernel points    | unused                | kernel radius (world)  |
| hbao    | directions       | steps per direction   | world, projected       |
| gtao    | slices           | samples per side      | world, projected       |
| vbao    | slices           | samples per side      | world, projected       |
| alchemy | spiral taps      | unused                | world, projected disk  |
"""

from __future__ import annotations

from .base import (
    AO_IO_BINDINGS,
    FRAME_BINDING,
    FRAME_COUNTS_BINDING,
    ComputePass,
    sequence_defines,
)
from .occlusion import FALLOFF_CODES

#: Mean bias (method minus ground truth) on a 90-degree V-groove seen along its
#: bisector, near the crease (slant distance <= 0.35 R), 32 samples x 16 steps:
#: the (low, high) range each method is documented to stay in (tests/test_peers.py,
#: docs/bench.md). Measured on lavapipe; see docs/bench.md for the reasons.
GROOVE_BIAS: dict[str, tuple[float, float]] = {
    "ssao": (0.15, 0.25),  # measured +0.19..+0.20: short kernel points cannot reach
    "hbao": (-0.05, 0.0),  # measured -0.019: uniform, not cosine, solid-angle measure
    "gtao": (-0.02, 0.03),  # measured +0.009: cosine-weighted slices, near exact
    # measured +0.009 at the default thickness 0.15 (+0.020 at 0.1, +0.09 at 0.05):
    # GTAO's integral, plus light between the samples' thickness intervals
    "vbao": (-0.01, 0.03),
    "alchemy": (-0.27, -0.18),  # measured -0.22..-0.23: its 1/|v|^2 weight near the crease
    "rtao": (-0.01, 0.01),  # measured +0.001..+0.003: the reference's estimator
}

GBUFFER_BINDINGS = [
    FRAME_BINDING,
    FRAME_COUNTS_BINDING,  # loop counts (samples, steps) read from storage: lib_frame.wgsl
    *AO_IO_BINDINGS,
]


class ScreenSpacePass(ComputePass):
    """A peer that reads only the G-buffer."""

    name = "ao"
    stage = "ao"
    render_grid = True  # as psrao's AO pass: reads the render grid, writes the image's
    ao_grid = True  # with --ao-resolution half: over the AO's half grid
    uses_steps = True  # whether the steps setting changes what the pass computes

    def bindings(self, plan):
        return list(GBUFFER_BINDINGS)

    def constants(self, plan):
        return {"FALLOFF": FALLOFF_CODES[plan.falloff]}


class SsaoPass(ScreenSpacePass):
    """Normal-oriented hemisphere SSAO with a range check (Crytek / Chapman)."""

    shader = "ssao_pass.wgsl"
    uses_steps = False

    def defines(self, plan):
        return sequence_defines(plan)


class HbaoPass(ScreenSpacePass):
    """Horizon-based AO (Bavoil, Sainz, Dimitrov 2008)."""

    shader = "hbao_pass.wgsl"


class GtaoPass(ScreenSpacePass):
    """Ground-truth AO (Jimenez et al. 2016), as XeGTAO structures it."""

    shader = "gtao_pass.wgsl"


class VbaoPass(ScreenSpacePass):
    """GTAO with a visibility bitmask and a constant thickness (Therrien et al. 2023);
    with --layers 2 a sample's thickness reaches the back layer's face behind it."""

    shader = "vbao_pass.wgsl"

    def bindings(self, plan):
        from .occlusion import BACK_BINDINGS

        return [*GBUFFER_BINDINGS, *(BACK_BINDINGS if plan.back else [])]

    def defines(self, plan):
        return {"LAYERS": int(plan.back), "BACK_HALF": int(plan.back and plan.back_half)}


class AlchemyPass(ScreenSpacePass):
    """Alchemy AO / scalable ambient obscurance (McGuire et al. 2011, 2012)."""

    shader = "alchemy_pass.wgsl"
    uses_steps = False
    #: SAO's intensity sigma, in units of R. The papers leave it to the artist
    #: (SAO's code defaults to 1 in world units); set here so that the method is
    #: unbiased on the floor-beside-a-wall oracle of robustness.md (docs/bench.md,
    #: "The peers", the calibration), a different geometry from the tests' V-groove.
    SIGMA = 0.75

    def constants(self, plan):
        # no FALLOFF: the (R^2 - v.v)^3 weight is the method's own
        return {"SAO_SIGMA": float(self.SIGMA)}


__all__ = ["AlchemyPass", "GtaoPass", "HbaoPass", "ScreenSpacePass", "SsaoPass", "VbaoPass"]

"""``psrao bench [--quick]``: what accuracy costs in time, for psrao and its peers.

For every scene x resolution the bench renders a reference (Embree, the whole
scene, wgpu_psrao.reference_cli.reference_for_renderer, at the exact surface of
a triangle-id render), then sweeps methods x samples x steps x storage x
psrao's march. Each configuration is rendered ``1 + grid.frames`` times per round
with every pass forced to run (the first frame is the warm-up: pipeline creation,
LLVM compilation), in ``grid.rounds`` rounds over the scene's configurations, and
its blur again at the grid's other half-widths; the time of each pass is the
median over the rounds of the medians over the timed frames of its submit + wait
on the CPU clock (FrameResult.wall_ms), checked against the wall clock of the
whole ``render()`` call. The error is that of the final AO
(blurred when the scene blurs) against the reference over the pixels both
cover. Two more sweeps: the AO time against the triangle count (a height
field, 1k to 1M triangles) and the error against the tessellation (one
hemisphere bowl seen from inside, about 100 to 100,000 triangles, each with
its own reference).

The rooms: grid.py (what is swept), scenes.py (the procedural scenes),
runner.py (timing, the sweeps), fronts.py (labels, pooled passes, Pareto
fronts), checks.py (the targets), report.py (tables, words, CSV), plots.py (the
figures), cli.py (the flags, the output files). Outputs: docs/bench.md.
"""

from __future__ import annotations

from .checks import front_check
from .cli import add_arguments, run, run_bench
from .fronts import best_within, cheapest, pareto, pooled
from .grid import (
    ALL_METHODS,
    FRAMES,
    FULL,
    GRIDS,
    HALF_SUFFIX,
    MARCH_PREFIX,
    MARCHES,
    PACKED_BITS,
    QUICK,
    REFERENCE_RAYS,
    SCENES,
    TINY,
    Config,
    Grid,
    configs,
    interleaved,
    uses_steps,
)
from .report import CSV_FIELDS, DENSITY_FIELDS, THRESHOLDS, TRIANGLE_FIELDS
from .runner import (
    Report,
    blurred_again,
    density_configs,
    errors,
    measure,
    reference,
    settings_of,
    ssim_masked,
    timed_frames,
    triangle_methods,
)
from .scenes import BUNNY, bowl_scene, scene_path, terrain_scene

__all__ = [
    "ALL_METHODS",
    "BUNNY",
    "CSV_FIELDS",
    "DENSITY_FIELDS",
    "FRAMES",
    "FULL",
    "GRIDS",
    "HALF_SUFFIX",
    "MARCHES",
    "MARCH_PREFIX",
    "PACKED_BITS",
    "QUICK",
    "REFERENCE_RAYS",
    "SCENES",
    "THRESHOLDS",
    "TINY",
    "TRIANGLE_FIELDS",
    "Config",
    "Grid",
    "Report",
    "add_arguments",
    "best_within",
    "blurred_again",
    "bowl_scene",
    "cheapest",
    "configs",
    "density_configs",
    "errors",
    "front_check",
    "interleaved",
    "measure",
    "pareto",
    "pooled",
    "reference",
    "run",
    "run_bench",
    "scene_path",
    "settings_of",
    "ssim_masked",
    "terrain_scene",
    "timed_frames",
    "triangle_methods",
    "uses_steps",
]

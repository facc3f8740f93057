"""What the bench sweeps: the grids (full, quick, tiny) and the configurations of one run."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..settings import HIERARCHICAL_CAP

FRAMES = 5
#: the full grid's timing: ROUNDS rounds over a scene's configurations, ROUND_FRAMES
#: timed frames each (after a warm-up): as many renders as one round of FRAMES
ROUNDS = 3
ROUND_FRAMES = 1
REFERENCE_RAYS = 1024

#: bits per axis for the packed storage, by total bits per vertex
PACKED_BITS = {8: (3, 3, 2), 16: (6, 5, 5), 32: (11, 11, 10)}

ALL_METHODS = ("psrao", "ssao", "hbao", "gtao", "vbao", "alchemy", "rtao")
SCENES = ("default", "thin", "open", "bunny")
MARCHES = ("linear", "hierarchical")

#: the method label's prefix per march (runs.csv ``method``): ``psrao/packed32`` stays the
#: thesis' linear march, ``psrao-h/packed32`` is the hierarchical one
MARCH_PREFIX = {"linear": "psrao", "hierarchical": "psrao-h"}
#: and the slice estimator (``--estimator slices``, the linear march): ``psrao-s/packed32``
SLICES_PREFIX = "psrao-s"
#: and with the back layer (``--layers 2``): ``psrao+back/packed32``, ``psrao-h+back/packed32``
BACK_SUFFIX = "+back"
#: and with the peel layer too (``--layers 3``): ``psrao+peel/packed32``, ``psrao-h+peel/...``
PEEL_SUFFIX = "+peel"
LAYER_SUFFIX = {1: "", 2: BACK_SUFFIX, 3: PEEL_SUFFIX}
#: and with the back layer on half the grid (``--back-resolution half``), after the
#: storage: ``psrao+back/packed32-half`` (one of the two-layer family's labels)
HALF_SUFFIX = "-half"


@dataclass(frozen=True)
class Grid:
    scenes: tuple[str, ...]
    resolutions: tuple[tuple[int, int], ...]
    methods: tuple[str, ...]
    samples: tuple[int, ...]
    steps: tuple[int, ...]  # linear march steps, and the peers' steps
    storages: tuple[str, ...]  # psrao storage keys: packed8/16/32, float, triangle-id
    triangle_counts: tuple[int, ...]
    marches: tuple[str, ...] = MARCHES  # psrao only
    caps: tuple[int, ...] = (16, 64, 256)  # hierarchical: iteration caps (its ``steps``)
    hierarchical_storages: tuple[str, ...] = ("packed32", "float", "triangle-id")
    # psrao with the back layer (--layers 2), both marches, over these storages
    back_storages: tuple[str, ...] = ("packed32", "float")
    # psrao with the peel layer too (--layers 3, both marches), over these storages
    peel_storages: tuple[str, ...] = ("packed32", "float")
    # psrao with two and three layers again with --adaptive (directions after the first
    # only in tiles that need them) over these storages, sample counts, steps and caps:
    # where a pixel marches more than one direction. Four steps and packed32 too: the
    # bunny's cheapest two-layer frames are 2x4 and 4x4 (192x144, in turn: float 4x4
    # AO 10.5 ms MAE 0.0099, 8x4 adaptive 10.5 ms 0.0089, packed32 4x4 adaptive 7.7 ms 0.0104)
    adaptive_storages: tuple[str, ...] = ("float", "packed32")
    # psrao with two layers again with the back layer on half the grid
    # (--back-resolution half), both marches and their --adaptive twins, over these
    # storages (labels ``psrao+back/packed32-half``, ``psrao-h+back/packed32-half``)
    half_storages: tuple[str, ...] = ("packed32",)
    # psrao's slice estimator (--estimator slices, linear march) with one and two
    # layers over these storages (labels ``psrao-s/packed32``, ``psrao-s+back/float``);
    # its two-layer runs also on the back layer's half grid (half_storages) and with
    # the AO on half the grid (half_ao), as the ray estimator's
    slice_storages: tuple[str, ...] = ()
    # the peers run again with the back layer (--layers 2) where they read it: vbao
    # takes its samples' thickness from it (label ``vbao+back``, vbao_pass.wgsl)
    layered_peers: tuple[str, ...] = ("vbao",)
    # these methods' configurations at these sample counts run again with the AO on
    # half the grid (--ao-resolution half; the same label, runs.csv ``ao_resolution``):
    # psrao's with two layers (either back grid, and their --adaptive twins) and every
    # one of the peers'. The cheap end is where a quarter of the AO's work can buy a
    # frame, and there the back layer's half grid saves psrao 2.6 ms at equal MAE
    # (default, 8x8 b3 ao-half, in turn: 25.8 -> 23.2 ms, 0.0139 -> 0.0141)
    half_ao_methods: tuple[str, ...] = ()
    half_ao_samples: tuple[int, ...] = ()
    adaptive_samples: tuple[int, ...] = (2, 4, 8, 16, 32, 64)
    adaptive_steps: tuple[int, ...] = (4, 16, 32)
    adaptive_caps: tuple[int, ...] = (64, 256)
    # the blur half-widths each configuration's AO is blurred with again, besides its
    # scene's own (no method's best is one half-width: docs/bench.md, "Known limits")
    blur_radii: tuple[int, ...] = ()
    # and the blur's other estimates (settings.BLUR_FITS) each is blurred with again,
    # at each of those half-widths and its own
    blur_fits: tuple[str, ...] = ()
    # and these (half-width, estimate) pairs besides: the parabola (--blur-fit quadratic)
    # has no curvature bias, so its best half-widths are wider than the mean's and the
    # line's (docs/frame.md, "The blur"); not a product with the others, whose
    # every pair would double the blurred runs
    blur_pairs: tuple[tuple[int, str], ...] = ()
    sweep_samples: int = 16
    sweep_steps: int = 16
    sweep_cap: int = HIERARCHICAL_CAP  # the hierarchical march's cap in the triangle sweep
    sweep_size: tuple[int, int] = (96, 72)
    # the density sweep: one hemisphere bowl at several tessellations (target triangle counts)
    density_counts: tuple[int, ...] = (100, 1_000, 3_000, 10_000, 30_000, 100_000)
    density_size: tuple[int, int] = (160, 120)
    density_samples: int = 16
    density_steps: tuple[int, ...] = (16, 64)  # linear march and peers
    density_caps: tuple[int, ...] = (64, 256)  # hierarchical march
    density_storages: tuple[str, ...] = ("float", "packed32")
    # the cost check: AO pass of the default scene, hierarchical at its cap over linear
    cost_size: tuple[int, int] | None = (640, 480)
    cost_samples: int = 16
    cost_steps: int = 16  # linear
    cost_cap: int = HIERARCHICAL_CAP  # hierarchical: the march's default cap
    frames: int = FRAMES  # timed frames per configuration and round, after a warm-up
    rounds: int = 1  # rounds over a scene's configurations (runner.retimed)
    reference_rays: int = REFERENCE_RAYS

    @property
    def sweep_frames(self) -> int:
        """Timed frames of a triangle- or density-sweep configuration (one round: those
        sweeps compare a method with itself across scenes): as many as a scene's
        configuration gets over all its rounds."""
        return self.frames * self.rounds


FULL = Grid(
    scenes=SCENES,
    resolutions=((96, 72), (192, 144)),
    methods=ALL_METHODS,
    # a power-of-two ladder: with (1, 4, 16, 64) a Pareto front jumped 4x in cost between
    # its points, and the checks at equal time judged the gaps, not the methods (docs/bench.md)
    samples=(1, 2, 4, 8, 16, 32, 64),
    # 8 steps for every method that steps: between 4 and 16 the default scene's cheap
    # two-layer frames lost their bias in one 4x jump (docs/bench.md, "Known limits")
    steps=(1, 4, 8, 16, 32),
    adaptive_steps=(4, 8, 16, 32),
    storages=("packed8", "packed16", "packed32", "float", "triangle-id"),
    triangle_counts=(1_000, 10_000, 100_000, 300_000, 1_000_000),
    # with the scene's own 4: 1, 2, 3, 4, 6, 8. Each method's best half-width for a
    # noisy frame fell between 2 and 4 or 4 and 8 (psrao two layers 1 x 8 on the default
    # scene: 0.0310 at 2, 0.0227 at 3, 0.0194 at 4, 0.0178 at 6; docs/march.md, "The
    # cheap end, a third look"), so the fronts judged the ladder's gaps
    blur_radii=(1, 2, 3, 6, 8),
    blur_fits=("mean",),
    blur_pairs=tuple((k, "quadratic") for k in (4, 8, 12, 16)),
    half_ao_methods=("psrao", "gtao", "vbao"),
    half_ao_samples=(1, 2, 4, 8, 16),
    slice_storages=("packed32", "float"),
    frames=ROUND_FRAMES,
    rounds=ROUNDS,
)
QUICK = Grid(
    scenes=SCENES,
    resolutions=((48, 36), (80, 60)),
    methods=ALL_METHODS,
    samples=(4, 16),
    steps=(4, 16),
    storages=("packed8", "packed16", "packed32", "float", "triangle-id"),
    triangle_counts=(1_000, 10_000, 100_000),
    caps=(16, 64),
    hierarchical_storages=("packed32", "float"),
    back_storages=("packed32",),
    peel_storages=("packed32",),
    adaptive_storages=("packed32",),
    adaptive_samples=(16,),
    adaptive_steps=(16,),
    adaptive_caps=(64,),
    blur_radii=(2,),
    blur_fits=("mean",),
    blur_pairs=((8, "quadratic"),),
    half_ao_methods=("psrao", "gtao", "vbao"),
    half_ao_samples=(4,),
    slice_storages=("packed32",),
    sweep_size=(80, 60),
    density_counts=(100, 1_000, 10_000, 100_000),
    density_size=(80, 60),
    density_steps=(16,),
    density_caps=(64,),
    cost_size=(320, 240),
    frames=2,
    rounds=2,
)
TINY = Grid(
    scenes=("thin",),
    resolutions=((24, 18), (32, 24)),
    methods=ALL_METHODS,
    samples=(4,),
    steps=(4,),
    storages=("packed32", "triangle-id"),
    triangle_counts=(1_000, 4_000),
    caps=(8,),
    hierarchical_storages=("packed32",),
    back_storages=("packed32",),
    peel_storages=("packed32",),
    adaptive_storages=("packed32",),
    adaptive_samples=(4,),
    adaptive_steps=(4,),
    adaptive_caps=(8,),
    blur_radii=(2,),
    blur_fits=("mean",),
    blur_pairs=((6, "quadratic"),),
    half_ao_methods=("psrao", "gtao"),
    half_ao_samples=(4,),
    slice_storages=("packed32",),
    sweep_samples=4,
    sweep_steps=4,
    sweep_cap=8,
    sweep_size=(32, 24),
    density_counts=(100, 2_000),
    density_size=(32, 24),
    density_samples=4,
    density_steps=(4,),
    density_caps=(8,),
    density_storages=("packed32",),
    cost_size=(64, 48),
    cost_samples=4,
    cost_steps=4,
    cost_cap=8,
    frames=2,
    rounds=2,
    reference_rays=64,
)
GRIDS = {"full": FULL, "quick": QUICK, "tiny": TINY}


@dataclass
class Config:
    method: str
    storage: str  # settings storage mode
    bits: tuple[int, int, int]
    samples: int
    steps: int
    march: str = "linear"  # psrao's march; the peers do not march
    layers: int = 1  # psrao's scene layers (2: the back layer, 3: and the peel layer)
    adaptive: bool = False  # psrao's --adaptive (part of the configuration, not the label)
    back_resolution: str = "full"  # psrao's back layer grid (--back-resolution)
    ao_resolution: str = "full"  # every method's AO grid (--ao-resolution)
    estimator: str = "rays"  # psrao's --estimator (slices: the label's SLICES_PREFIX)

    @property
    def label(self) -> str:
        if self.method != "psrao":
            return self.method + (BACK_SUFFIX if self.layers >= 2 else "")
        first = SLICES_PREFIX if self.estimator == "slices" else MARCH_PREFIX[self.march]
        prefix = first + LAYER_SUFFIX[self.layers]
        half = HALF_SUFFIX if self.back_resolution == "half" else ""
        if self.storage == "packed":
            return f"{prefix}/packed{sum(self.bits)}{half}"
        return f"{prefix}/{self.storage}{half}"

    @property
    def back_resolution_column(self) -> str:
        """runs.csv ``back_resolution``: the layered runs' back grid, else empty."""
        return self.back_resolution if self.layers >= 2 else ""

    @property
    def ao_resolution_column(self) -> str:
        """runs.csv ``ao_resolution``: "half" for the AO on half the grid, else empty."""
        return "half" if self.ao_resolution == "half" else ""

    @property
    def march_column(self) -> str:
        """runs.csv ``march``: psrao's march, empty for the peers."""
        return self.march if self.method == "psrao" else ""


def uses_steps(method: str) -> bool:
    from ..passes import AO_PASSES

    return getattr(AO_PASSES[method], "uses_steps", True)


def storage_of(key: str) -> tuple[str, tuple[int, int, int]]:
    """A storage key (packed8/16/32, float, triangle-id) as settings (storage, bits)."""
    if key.startswith("packed"):
        return "packed", PACKED_BITS[int(key.removeprefix("packed"))]
    return key, (11, 11, 10)


def interleaved(cfgs: list[Config]) -> list[Config]:
    """``cfgs`` in the order they are run: each method label's own configurations in
    their order (fewest samples and steps first), the labels' spread evenly over the
    run (by each configuration's place within its label). A CPU adapter's speed drifts
    by tens of percent over a long run; run method after method and one method's
    frames are timed in a slower minute than another's. Interleaved, the
    configurations that compete at one time budget are timed close together."""
    groups: dict[str, list[Config]] = {}
    for c in cfgs:
        groups.setdefault(c.label, []).append(c)
    keyed = [
        ((i + 0.5) / len(group), k, c)
        for k, group in enumerate(groups.values())
        for i, c in enumerate(group)
    ]
    return [c for _, _, c in sorted(keyed, key=lambda t: (t[0], t[1]))]


def half_ao(grid: Grid, cfg: Config) -> bool:
    """Whether ``cfg`` runs again with the AO on half the grid (Grid.half_ao_methods)."""
    if cfg.method not in grid.half_ao_methods or cfg.samples not in grid.half_ao_samples:
        return False
    return cfg.method != "psrao" or cfg.layers == 2


def configs(grid: Grid) -> list[Config]:
    """Every configuration of one scene and resolution (steps only where a method reads
    them), in the order they are run (interleaved).

    psrao runs once per march of ``grid.marches``: linear over ``grid.storages`` x
    ``grid.steps``, hierarchical over ``grid.hierarchical_storages`` x ``grid.caps``;
    and each march again with the back layer over ``grid.back_storages``, and with the
    peel layer too over ``grid.peel_storages``; the layered ones again with
    ``--adaptive`` over ``grid.adaptive_storages``, ``adaptive_samples`` and
    ``adaptive_steps`` or ``adaptive_caps`` (each after its twin: the same label);
    and some again with the AO on half the grid (half_ao); the slice estimator over
    ``grid.slice_storages`` x ``grid.steps`` with one and two layers.
    """
    out = []
    for method in grid.methods:
        if method == "psrao":
            plans = []
            if "linear" in grid.marches:
                plans.append(("linear", grid.storages, grid.steps, 1, "rays"))
            if "hierarchical" in grid.marches:
                plans.append(("hierarchical", grid.hierarchical_storages, grid.caps, 1, "rays"))
            if "linear" in grid.marches and grid.back_storages:
                plans.append(("linear", grid.back_storages, grid.steps, 2, "rays"))
            if "hierarchical" in grid.marches and grid.back_storages:
                plans.append(("hierarchical", grid.back_storages, grid.caps, 2, "rays"))
            if "linear" in grid.marches and grid.peel_storages:
                plans.append(("linear", grid.peel_storages, grid.steps, 3, "rays"))
            if "hierarchical" in grid.marches and grid.peel_storages:
                plans.append(("hierarchical", grid.peel_storages, grid.caps, 3, "rays"))
            if "linear" in grid.marches and grid.slice_storages:
                for layers in (1, 2):
                    plans.append(("linear", grid.slice_storages, grid.steps, layers, "slices"))
        else:
            # exact G-buffer at the cheapest storage
            steps = grid.steps if uses_steps(method) else (grid.steps[0],)
            plans = [("linear", ("triangle-id",), steps, 1, "rays")]
            if method in grid.layered_peers:
                plans.append(("linear", ("triangle-id",), steps, 2, "rays"))
        for march, storages, steps, layers, estimator in plans:
            adaptive_steps = grid.adaptive_caps if march == "hierarchical" else grid.adaptive_steps
            for key in storages:
                storage, bits = storage_of(key)
                # the back layer's half grid: psrao's over grid.half_storages, the
                # layered peers' (vbao+back: the same label, runs.csv back_resolution)
                half = key in grid.half_storages if method == "psrao" else True
                grids = ["full"] + ["half"] * (layers == 2 and half)
                # a label's configurations by samples, then steps (interleaved); its
                # back grids' twins together (vbao+back holds both under one label)
                for samples in grid.samples:
                    for st in steps:
                        for res in grids:
                            cfg = Config(method, storage, bits, samples, st, march, layers)
                            cfg = replace(cfg, back_resolution=res, estimator=estimator)
                            twins = [cfg]
                            if (
                                estimator == "rays"
                                and layers >= 2
                                and method == "psrao"
                                and key in grid.adaptive_storages
                                and samples in grid.adaptive_samples
                                and st in adaptive_steps
                            ):
                                twins.append(replace(cfg, adaptive=True))
                            for c in twins:
                                out.append(c)
                                if half_ao(grid, c):
                                    out.append(replace(c, ao_resolution="half"))
    return interleaved(out)

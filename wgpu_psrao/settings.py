"""Every render setting, described once.

Each field of :class:`Settings` carries its default, range, units, help text,
the pass that reads it and whether it changes shader code. The CLI builds its
flags from this, the GUI its widgets and tooltips, and :func:`Settings.validate`
checks values from every source (flags, settings TOML files, the Python API)
with messages that name the flag or key.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import culprit

STORAGE_MODES = ("packed", "float", "triangle-id")
PACKING_FRAMES = ("mesh", "scene")
FALLOFFS = ("none", "linear", "quadratic")
VIEWS = (
    "final",
    "ao",
    "normal",
    "depth",
    "ids",
    "vertex0",
    "vertex1",
    "vertex2",
    "iterations",
    "back_depth",
    "peel_depth",
)
METHODS = ("psrao", "ssao", "hbao", "gtao", "vbao", "alchemy", "rtao")
MARCHES = ("linear", "hierarchical")
ESTIMATORS = ("rays", "slices")
BACK_PASSES = ("auto", "raster", "compute", "fused")
BACK_RESOLUTIONS = ("full", "half")
AO_RESOLUTIONS = ("full", "half")
STORE_PASSES = ("resolve", "fragment")
NOISES = ("white", "interleaved")
DIRECTIONS = ("auto", "r2", "lattice")
#: --directions auto takes the lattice from this many samples on. Two points of a
#: lattice lie half a period apart on both axes, and the concentric disk maps such a
#: pair to two grazing directions more often than two independent points: in the
#: full run of 7283db2 two lattice directions had 1.05x-1.49x R2's MAE (psrao-h) and
#: 1.07x-1.61x (rtao) on every scene, four to 64 0.78x-0.99x (docs/march.md, "The
#: direction set"); three were not measured. One lattice point is R2's one point.
LATTICE_MIN_SAMPLES = 4
#: the methods whose AO reads a hemisphere direction sequence (lib_sequence.wgsl)
SEQUENCE_METHODS = ("psrao", "ssao", "rtao")
BLUR_FITS = ("mean", "linear", "quadratic")

#: what --steps 0 (auto) means: march steps of the linear march and the peers ...
DEFAULT_STEPS = 16
#: ... and the iteration cap of the hierarchical march. A traversal iteration
#: costs about two linear steps on lavapipe, but the march visits every texel
#: near a surface, so it needs more: at 640x480 on the default scene a cap of 64
#: cuts 0.3% of the directions short (docs/bench.md).
HIERARCHICAL_CAP = 64

# Stages in frame order; a setting invalidates its stage and every later one.
STAGES = ("triangle", "surface", "ao", "accumulate", "blur", "composite")


def setting(
    default: Any,
    *,
    help: str,
    stage: str,
    units: str = "",
    lo: float | None = None,
    hi: float | None = None,
    choices: tuple[str, ...] | None = None,
    shader: bool = False,
    flag: str | None = None,
) -> Any:
    """A dataclass field with the one description of a setting in its metadata."""
    assert stage in STAGES
    meta = dict(help=help, stage=stage, units=units, lo=lo, hi=hi, choices=choices, shader=shader)
    meta["flag"] = flag
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Settings:
    width: int = setting(640, lo=1, hi=16384, units="px", stage="triangle", help="image width")
    height: int = setting(480, lo=1, hi=16384, units="px", stage="triangle", help="image height")
    method: str = setting(
        "psrao", choices=METHODS, stage="ao", shader=True, help="ambient occlusion method"
    )
    storage: str = setting(
        "packed",
        choices=STORAGE_MODES,
        stage="triangle",
        shader=True,
        help="per-pixel triangle storage: packed k-bit vertices (thesis), float32 vertices, "
        "or a triangle id that fetches vertices from the mesh buffers",
    )
    bits: tuple[int, int, int] = setting(
        (11, 11, 10),
        lo=1,
        hi=32,
        units="bits per axis",
        stage="triangle",
        help="packed storage: bits for x, y, z of each vertex (each >= 1, sum <= 32)",
    )
    packing_frame: str = setting(
        "mesh",
        choices=PACKING_FRAMES,
        stage="triangle",
        help="packed storage: the box its vertices are quantized in: mesh (each mesh's own "
        "box, the 16th mesh on sharing one: fine steps for a small dense mesh in a large "
        "scene) or scene (one box around every vertex, the thesis' frame)",
    )
    samples: int = setting(
        16, lo=1, hi=1024, units="directions", stage="ao", help="hemisphere directions per pixel"
    )
    ao_resolution: str = setting(
        "full",
        choices=AO_RESOLUTIONS,
        stage="ao",
        shader=True,
        help="every method: the grid the AO is computed and blurred on: full (a value per "
        "pixel) or half (one per 2x2 block, marched from the block's first pixel over the "
        "full G-buffer, blurred there, then brought to every pixel by a joint-bilateral "
        "upsample with the blur's depth and normal weights): a quarter of the AO's and the "
        "blur's work; the blur's half-width counts half-grid texels (docs/frame.md)",
    )
    steps: int = setting(
        0,
        lo=0,
        hi=1024,
        units="steps",
        stage="ao",
        help="screen-space march steps per direction; for --march hierarchical the cap on "
        "traversal iterations per direction (the directions it cuts short are counted); "
        f"0 = auto: {HIERARCHICAL_CAP} for the hierarchical march, {DEFAULT_STEPS} otherwise",
    )
    march: str = setting(
        "linear",
        choices=MARCHES,
        stage="ao",
        shader=True,
        help="psrao's screen-space march: linear (the thesis: S fixed steps, the triangle stored "
        "at each) or hierarchical (every texel the ray crosses, tiles in front of the surface "
        "skipped through a depth pyramid, a closed per-texel surface); for hierarchical, "
        "--steps caps the traversal iterations per direction",
    )
    estimator: str = setting(
        "rays",
        choices=ESTIMATORS,
        stage="ao",
        shader=True,
        help="psrao: how its directions are tested: rays (the thesis: each direction "
        "marched on its own) or slices (the directions in one plane through the eye share "
        "one march along its screen line, and each fetched triangle is tested exactly "
        "against the plane's whole half-circle, 32 directions per slice; --samples counts "
        "slices, --steps the taps per side; with the linear march, falloff none and at "
        "most 2 layers; docs/march.md)",
    )
    adaptive: bool = setting(
        False,
        stage="ao",
        shader=True,
        help="psrao: march a pixel's directions after the first only where another pixel of "
        "its 16x16 tile found its first one occluded; an open tile's pixels keep the first "
        "alone (the count reads the other pixels' directions, not the pixel's own, so the "
        "estimate stays unbiased; docs/march.md)",
    )
    guard_band: int = setting(
        -1,
        lo=-1,
        hi=256,
        units="px",
        stage="triangle",
        help="the first passes render this many extra texels on every side with a widened "
        "projection, so the AO sees occluders just outside the image; the image, the "
        "exports and their pixel grid stay as without it. 0 = none; -1 = auto: the AO "
        "radius projected at the distance of the camera's target, at most 1/16 of the "
        "image's larger side",
    )
    layers: int = setting(
        1,
        lo=1,
        hi=3,
        units="layers",
        stage="triangle",
        shader=True,
        help="psrao's scene layers: 1 = the front surface (the thesis); 2 adds the nearest "
        "back face behind it where both belong to one closed mesh, so each texel holds the "
        "solid between them and a ray that enters it is occluded; 3 adds "
        "the nearest triangle of any mesh behind that solid, tested exactly where a ray "
        "passes behind it (docs/march.md); vbao with 2 or 3 reads the back layer: a "
        "sample's solid reaches its back face where that lies farther than the thickness",
    )
    back_pass: str = setting(
        "auto",
        choices=BACK_PASSES,
        stage="triangle",
        shader=True,
        help="--layers 2: how the back layer is found: raster (a second draw of the scene: "
        "it pays every triangle's setup, on the bunny as much as the first draw), compute "
        "(one invocation per triangle tests the pixel centres it covers, atomics keep the "
        "nearest: a triangle that covers none costs little, a large one costs per pixel), "
        "fused (the front pass's fragment stage keeps the nearest back face per pixel "
        "in a 64-bit atomic, the back pass only resolves it: no triangle walked twice; "
        "where meshes intersect it keeps the nearer exit, a thinner solid; needs 64-bit "
        "atomics, else compute) or auto: fused from one triangle per render pixel with "
        "64-bit atomics, else compute, and without them compute from one triangle per "
        "render pixel, else raster; "
        "the same layer but for ties at pixel centres on shared edges (docs/march.md)",
    )
    # half: at 192x144 on lavapipe, in turn, two layers, 4 x 8: the default scene's
    # compute back pass 5.3 -> 2.3 ms; MAE (1024 rays) default 0.0123 -> 0.0130, thin,
    # open and the bunny the same; but an object under two texels wide loses its solid
    # where its blocks' first texels miss it (thin at 96x72, hierarchical: bias -0.0001
    # -> +0.0032), so full stays the default (docs/march.md, "The back layer on half
    # the grid")
    back_resolution: str = setting(
        "full",
        choices=BACK_RESOLUTIONS,
        stage="triangle",
        shader=True,
        help="--layers 2 and 3: the back layer's grid: full (a back face per render pixel) "
        "or half (one per 2x2 block of pixels, found at the block's first pixel; a pixel "
        "takes its block's back plane where it belongs to the pixel's own closed mesh, "
        "else it has no interval, as with one layer): a quarter of the back layer's "
        "per-pixel work and memory for a solid's depth read from a plane up to a pixel "
        "away; with the raster back pass the compute one (docs/march.md)",
    )
    # resolve: on lavapipe at 192x144 the default scene's triangle + surface passes
    # 13.5 -> 10.5 ms (packed), 15.8 -> 12.0 ms (float); the bunny's about the same
    # (docs/frame.md, "Who writes the triangle storage"; benchmarks/store_pass.py)
    store_pass: str = setting(
        "resolve",
        choices=STORE_PASSES,
        stage="triangle",
        shader=True,
        help="which pass writes the triangle storage (packed, float): fragment (the thesis: "
        "the triangle pass's fragment stage fetches the three vertices of every fragment it "
        "shades and writes them) or resolve (the raster writes the triangle id alone, the "
        "surface pass fetches each pixel's triangle once and writes the same words); "
        "triangle-id storage is the same either way",
    )
    radius: float = setting(
        0.5, lo=1e-12, hi=1e12, units="world units", stage="ao", help="ambient occlusion radius"
    )
    falloff: str = setting(
        "none",
        choices=FALLOFFS,
        stage="ao",
        shader=True,
        help="weight of a hit by its distance t: none (exact A(x)), linear 1 - t/R, "
        "quadratic 1 - (t/R)^2",
    )
    # 0.15: the least mean MAE of vbao over the four bench scenes (metre-sized
    # solids, 6-7 cm poles) at 16 x 16, 96x72 (docs/bench.md, "The peers")
    thickness: float = setting(
        0.15,
        lo=0.0,
        hi=1e12,
        units="world units",
        stage="ao",
        help="vbao: constant thickness of every depth sample (a sample occludes the sectors "
        "between its front surface and that surface moved this far away from the eye); "
        "small: light passes behind thin occluders (no halo) but solids look hollow; "
        "large: GTAO",
    )
    seed: int = setting(0, lo=0, hi=2**32 - 1, stage="ao", help="seed of the per-pixel noise")
    noise: str = setting(
        "interleaved",
        choices=NOISES,
        stage="ao",
        help="how each pixel rotates its direction sequence: white (a hash per pixel: "
        "neighbours independent, the thesis' frame) or interleaved (one hash per 4x4 tile, "
        "its 16 pixels offset by a stratified lattice: each pixel alone is as random as "
        "with white, and the blur averages a stratified set 16 times denser)",
    )
    directions: str = setting(
        "auto",
        choices=DIRECTIONS,
        stage="ao",
        shader=True,
        help="the point set on the square that each pixel maps to its cosine-weighted "
        "directions (psrao, ssao, rtao): r2 (the R2 sequence, rotated per pixel) or lattice "
        "(a rank-1 lattice of --samples points, shifted per pixel within one cell: as "
        "unbiased, better stratified, and neighbouring pixels march similar directions "
        "together); auto: lattice from 4 samples on, but r2 for the thesis' march (psrao, "
        "linear, one layer: kept bit for bit)",
    )
    accumulate: int = setting(
        1,
        lo=1,
        hi=4096,
        units="frames",
        stage="accumulate",
        help="average the AO of N frames before the blur (psrao continues each pixel's "
        "rotated direction sequence, so N frames of S samples are N*S directions; the peers "
        "draw new noise per frame); render: N frames, the GUI: the cap of its running mean",
    )
    blur: bool = setting(True, stage="blur", help="depth- and normal-aware blur of the AO")
    blur_radius: int = setting(4, lo=1, hi=32, units="px", stage="blur", help="blur half-width")
    blur_fit: str = setting(
        "linear",
        choices=BLUR_FITS,
        stage="blur",
        shader=True,
        help="blur: the taps' weighted mean, or the value at the pixel of their weighted "
        "least-squares line (linear) or parabola (quadratic): where the taps lie on one "
        "side of it (a crease, a silhouette, the image edge) the mean is biased by the AO's "
        "slope, the line is not; where the AO bends (the occlusion radius's knee, a contact "
        "shadow) a wide mean or line darkens, the parabola does not; each costs more noise "
        'than the one before it (docs/frame.md, "The blur")',
    )
    blur_depth_sigma: float = setting(
        0.05,
        lo=1e-6,
        hi=10.0,
        units="relative depth",
        stage="blur",
        help="blur: relative depth difference at which a neighbour's weight falls to 1/e",
    )
    blur_normal_power: float = setting(
        16.0, lo=0.0, hi=256.0, stage="blur", help="blur: exponent on max(0, n . n')"
    )
    view: str = setting(
        "final", choices=VIEWS, stage="composite", shader=True, help="what the image shows"
    )
    ambient: float = setting(
        0.35,
        lo=0.0,
        hi=1.0,
        stage="composite",
        help="composite: share of the light that is ambient (the rest is diffuse)",
    )

    # ----------------------------------------------------------------- helpers
    @staticmethod
    def fields() -> tuple[dataclasses.Field, ...]:
        return dataclasses.fields(Settings)

    @staticmethod
    def spec(name: str) -> dict[str, Any]:
        for f in dataclasses.fields(Settings):
            if f.name == name:
                return {"default": f.default, "type": f.type, **f.metadata}
        raise KeyError(name)

    @staticmethod
    def flag_of(name: str) -> str:
        meta = Settings.spec(name)
        return meta["flag"] or "--" + name.replace("_", "-")

    def replace(self, _source: str = "setting", **changes: Any) -> Settings:
        """A copy with ``changes`` applied and validated; ``_source`` names them in errors."""
        merged = {**dataclasses.asdict(self)}
        for key, value in changes.items():
            if key not in merged:
                raise culprit(_where(_source, key), f"unknown setting (known: {', '.join(merged)})")
            merged[key] = value
        out = Settings(**{k: merged[k] for k in merged})
        return out.validate(_source, only=changes.keys())

    def validate(self, _source: str = "setting", only: Any = None) -> Settings:
        """Check (and coerce) every value; returns a Settings with canonical types."""
        values = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if only is None or f.name in only:
                value = _coerce(f, value, _where(_source, f.name))
            values[f.name] = value
        return Settings(**values)

    @property
    def effective_steps(self) -> int:
        """The steps (or, for the hierarchical march, the iteration cap) a render uses:
        ``steps``, or for 0 (auto) the march's default."""
        if self.steps:
            return self.steps
        hierarchical = self.method == "psrao" and self.march == "hierarchical"
        return HIERARCHICAL_CAP if hierarchical else DEFAULT_STEPS

    @property
    def effective_directions(self) -> str:
        """The direction set a render uses: ``directions``, or for auto the lattice but
        for the thesis' march (psrao, linear, one layer: its R2 sequence, bit for bit)
        and below LATTICE_MIN_SAMPLES directions. The layered linear march is not the
        thesis': the lattice is more accurate there too (docs/march.md, "The direction
        set")."""
        if self.directions != "auto":
            return self.directions
        thesis = self.method == "psrao" and self.march == "linear" and self.layers == 1
        return "r2" if thesis or self.samples < LATTICE_MIN_SAMPLES else "lattice"

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["bits"] = list(self.bits)
        return d

    def stage_key(self, stage: str) -> tuple:
        """Values of every setting read by ``stage`` (changes re-run it)."""
        return tuple(
            getattr(self, f.name) for f in dataclasses.fields(self) if f.metadata["stage"] == stage
        )

    @staticmethod
    def from_toml(path: str | Path, base: Settings | None = None) -> Settings:
        """Settings from a TOML file (as saved by the GUI): a table ``[settings]`` or top level."""
        p = Path(path)
        data = _read_toml(p)
        data = data.get("settings", data)
        if not isinstance(data, dict):
            raise culprit(str(p), "[settings] must be a table")
        return (base or Settings()).replace(_source=str(p), **data)

    def to_toml(self) -> str:
        lines = ["[settings]"]
        for key, value in self.as_dict().items():
            if isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, str):
                text = f'"{value}"'
            elif isinstance(value, list):
                text = "[" + ", ".join(str(v) for v in value) + "]"
            else:
                text = repr(value)
            lines.append(f"{key} = {text}")
        return "\n".join(lines) + "\n"


def _where(source: str, key: str) -> str:
    if source == "flags":
        return Settings.flag_of(key)
    return f"{source}: key '{key}'" if source != "setting" else f"setting '{key}'"


def _read_toml(path: Path) -> dict:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise culprit(str(path), "file not found") from None
    except IsADirectoryError:
        raise culprit(str(path), "is a directory, expected a TOML file") from None
    except OSError as e:
        raise culprit(str(path), f"cannot read ({e.strerror})") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise culprit(str(path), "not UTF-8 text (is it a TOML file?)") from None
    except tomllib.TOMLDecodeError as e:
        raise culprit(str(path), f"TOML syntax error: {e}") from None


def _coerce(f: dataclasses.Field, value: Any, where: str) -> Any:
    meta = f.metadata
    default = f.default
    lo, hi, choices = meta["lo"], meta["hi"], meta["choices"]
    if choices is not None:
        if not isinstance(value, str) or value not in choices:
            raise culprit(where, f"must be one of {', '.join(choices)} (got {value!r})")
        return value
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise culprit(where, f"must be true or false (got {value!r})")
        return value
    if isinstance(default, tuple):
        return _coerce_bits(value, where, int(lo), int(hi))
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
            raise culprit(where, f"must be an integer (got {value!r})")
        value = int(value)
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise culprit(where, f"must be a number (got {value!r})")
        value = float(value)
        if not math.isfinite(value):
            raise culprit(where, f"must be finite (got {value!r})")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        units = f" {meta['units']}" if meta["units"] else ""
        raise culprit(where, f"must be in [{_num(lo)}, {_num(hi)}]{units} (got {_num(value)})")
    return value


def _coerce_bits(value: Any, where: str, lo: int, hi: int) -> tuple[int, int, int]:
    if isinstance(value, str):
        parts = value.split(",")
        try:
            value = [int(p) for p in parts]
        except ValueError:
            msg = f"must be three integers X,Y,Z such as 11,11,10 (got {value!r})"
            raise culprit(where, msg) from None
    if (
        not isinstance(value, list | tuple)
        or len(value) != 3
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise culprit(where, f"must be three integers X,Y,Z such as 11,11,10 (got {value!r})")
    if any(v < lo for v in value) or sum(value) > hi:
        raise culprit(where, f"each must be >= {lo} and their sum <= {hi} (got {value!r})")
    return tuple(int(v) for v in value)


def _num(x: float | None) -> str:
    if x is None:
        return "inf"
    if isinstance(x, int) and not isinstance(x, bool):
        return str(x)  # "--width: ... (got 99999999)", not "1e+08"
    return f"{x:g}"

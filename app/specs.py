"""Tooltips from the one settings description (``Settings.spec``), plus the GUI's own knobs.

The GUI-only entries (resolution scale, reference rays, heatmap scale) are not
render settings: they use the same shape (help, lo, hi, units, default) so
their tooltips read like every other one.
"""

from __future__ import annotations

from typing import Any

from wgpu_psrao.settings import Settings

GUI_SPECS: dict[str, dict[str, Any]] = {
    "resolution_scale": dict(
        default=0.5,
        lo=0.125,
        hi=1.0,
        units="x view-area pixels",
        help="render size relative to the window's view area; the render is shown "
        "scaled up (nearest texel). Sets width and height",
        choices=None,
    ),
    "reference_rays": dict(
        default=64,
        lo=2,
        hi=4096,
        units="rays per pixel",
        help="Embree reference: cosine-weighted rays per pixel of the error heatmap",
        choices=None,
    ),
    "heatmap_scale": dict(
        default=0.25,
        lo=0.01,
        hi=1.0,
        units="accessibility",
        help="error heatmap: |A_gpu - A_ref| drawn at full colour",
        choices=None,
    ),
}

# Labels the panel shows (the thesis' words where it has them)
LABELS = {
    "samples": "kernel size",
    "steps": "march steps (0 = auto)",
    "guard_band": "guard band px (-1 = auto)",
    "bits": "bits x / y / z",
    "blur_radius": "blur radius",
    "blur_fit": "blur fit",
    "blur_depth_sigma": "blur depth sigma",
    "blur_normal_power": "blur normal power",
    "resolution_scale": "resolution scale",
}


def spec(name: str) -> dict[str, Any]:
    if name in GUI_SPECS:
        return GUI_SPECS[name]
    return Settings.spec(name)


def _fmt(v: Any) -> str:
    if isinstance(v, tuple | list):
        return ", ".join(_fmt(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, bool):
        return "on" if v else "off"
    return str(v)


def tooltip(name: str) -> str:
    """'<help>' / 'range: ...' / 'default: ...' (and the flag for render settings)."""
    s = spec(name)
    lines = [s["help"]]
    units = f" {s['units']}" if s.get("units") else ""
    if s.get("choices"):
        lines.append("choices: " + ", ".join(s["choices"]))
    elif isinstance(s["default"], bool):
        lines.append("range: on / off")
    elif name == "bits":
        lines.append(f"range: each >= {_fmt(s['lo'])}, sum <= {_fmt(s['hi'])}")
    elif s.get("lo") is not None:
        lines.append(f"range: {_fmt(s['lo'])} .. {_fmt(s['hi'])}{units}")
    lines.append(f"default: {_fmt(s['default'])}{units if name != 'bits' else ''}")
    if name not in GUI_SPECS:
        lines.append(f"flag: {Settings.flag_of(name)}")
        if s.get("shader"):
            lines.append("changes shader code (one pipeline per value, cached)")
    return "\n".join(lines)


def balance_bits(bits: tuple[int, int, int], changed: int, hi: int = 32, lo: int = 1) -> tuple:
    """Keep each >= lo and the sum <= hi after axis ``changed`` was set: take the
    excess from the other axes, the larger first."""
    b = [max(int(v), lo) for v in bits]
    b[changed] = min(b[changed], hi - 2 * lo)
    excess = sum(b) - hi
    while excess > 0:
        others = sorted((i for i in range(3) if i != changed), key=lambda i: -b[i])
        i = others[0]
        if b[i] <= lo:
            break
        b[i] -= 1
        excess -= 1
    return tuple(b)

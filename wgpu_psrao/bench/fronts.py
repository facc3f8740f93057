"""The rows as fronts: psrao's labels and families, the pooled first passes, the
Pareto front and the best run within a budget, and a configuration in words. What
the checks, the tables and the plots all read (docs/bench.md)."""

from __future__ import annotations

import math
import statistics
from collections import defaultdict

from ..settings import Settings
from .grid import BACK_SUFFIX, MARCH_PREFIX, PEEL_SUFFIX, SLICES_PREFIX

OURS = "psrao"  # every label of psrao starts with it, in either march
HIER = MARCH_PREFIX["hierarchical"] + "/"
LINEAR = MARCH_PREFIX["linear"] + "/"
HIER_BACK = MARCH_PREFIX["hierarchical"] + BACK_SUFFIX + "/"
LINEAR_BACK = MARCH_PREFIX["linear"] + BACK_SUFFIX + "/"
LINEAR_PEEL = MARCH_PREFIX["linear"] + PEEL_SUFFIX + "/"
HIER_PEEL = MARCH_PREFIX["hierarchical"] + PEEL_SUFFIX + "/"
SLICES = SLICES_PREFIX + "/"
SLICES_BACK = SLICES_PREFIX + BACK_SUFFIX + "/"
#: psrao's families in the tables: each march, with one layer and with two (and
#: three); the slice estimator with one and two
FAMILIES = (LINEAR, HIER, LINEAR_BACK, HIER_BACK, LINEAR_PEEL, HIER_PEEL, SLICES, SLICES_BACK)
#: psrao with two layers, in the checks of issue 11: both marches, both estimators
TWO_LAYERS = (LINEAR_BACK, HIER_BACK, SLICES_BACK)


def is_ours(method: str) -> bool:
    return method.startswith(OURS)


#: the peer that traces the whole scene (a BVH on the GPU): the others see only the screen
RAY_TRACER = "rtao"


def screen_space_peers(rows: list[dict]) -> list[dict]:
    return [r for r in rows if not is_ours(r["method"]) and r["method"] != RAY_TRACER]


def family(rows: list[dict], prefix: str) -> list[dict]:
    """The rows of every storage of one march (``psrao/`` or ``psrao-h/``)."""
    return [r for r in rows if r["method"].startswith(prefix)]


#: The passes whose work a configuration's samples, steps, blur and --adaptive leave
#: alone: a scene's configurations that share what does change it (pool_key) do the
#: same work there, so their times of it are measurements of one thing.
POOLED_PASSES = ("triangle_ms", "surface_ms", "back_ms", "hiz_ms")

#: what makes two runs.csv rows one configuration (its blur variants share its passes)
CONFIG_KEY = (
    "scene", "width", "height", "method", "storage", "bits", "march", "layers",
    "adaptive", "back_resolution", "ao_resolution", "samples", "steps",
)  # fmt: skip


def pool_key(row: dict, field: str) -> tuple:
    """What the work of pass ``field`` depends on in a runs.csv row: the scene, the
    render size and guard band; psrao's storage, its bits and the layer count (with
    the fused back pass the front pass keeps the back layer's candidates), or the peer
    itself; the pyramid also the march."""
    key = (row["scene"], row["width"], row["height"], row.get("guard_band", ""))
    if is_ours(row["method"]):
        # the back layer's grid (--back-resolution; "" in runs before it) changes it too
        key += ("psrao", row["storage"], row["bits"], row["layers"], row.get("back_resolution", ""))
    else:
        # a layered peer's back grid too (vbao+back on either)
        key += (row["method"], row.get("back_resolution", ""))
    return key + ((row["march"],) if field == "hiz_ms" else ())


def finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def pooled(rows: list[dict]) -> list[dict]:
    """``rows`` with each of POOLED_PASSES the median over the distinct configurations
    that share its pool_key, and the frame's sums (the sum of the passes, its rounds'
    min and max, the wall clock) moved by as much; ``sum_pass_pooled_ms`` the new sum.
    Why (docs/bench.md, "Pooled passes"): one configuration's median of three rounds
    still carries the machine's speed at its moments, and a front takes each method's
    cheapest frames, so a method with many cheap configurations is timed by its
    luckiest first pass. On the bunny (run of d1852a3) GTAO's cheapest frame had a
    triangle pass of 35.8 ms, its 40 configurations' median 44.4 ms."""
    first: dict = {}
    for r in rows:
        first.setdefault(tuple(r.get(k) for k in CONFIG_KEY), r)
    pools: dict = defaultdict(list)
    for r in first.values():
        for f in POOLED_PASSES:
            if finite(r.get(f)):
                pools[f, pool_key(r, f)].append(r[f])
    median = {k: statistics.median(v) for k, v in pools.items()}
    out = []
    for r in rows:
        new = dict(r)
        delta = 0.0
        for f in POOLED_PASSES:
            if finite(r.get(f)):
                new[f] = median[f, pool_key(r, f)]
                delta += new[f] - r[f]
        for f in ("sum_pass_ms", "sum_pass_min_ms", "sum_pass_max_ms", "frame_ms"):
            if finite(r.get(f)):
                new[f] = r[f] + delta
        new["sum_pass_pooled_ms"] = new["sum_pass_ms"]
        out.append(new)
    return out


def pareto(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Lower-left front of (time, error) points, by increasing time."""
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def cheapest(rows: list[dict], threshold: float) -> dict | None:
    ok = [r for r in rows if r["mae"] <= threshold]
    return min(ok, key=lambda r: r["sum_pass_ms"]) if ok else None


def best_within(rows: list[dict], budget_ms: float) -> dict | None:
    ok = [r for r in rows if r["sum_pass_ms"] <= budget_ms]
    return min(ok, key=lambda r: r["mae"]) if ok else None


# the blur half-width a configuration's description leaves unsaid (settings.py's default)
DEFAULT_BLUR_RADIUS = Settings().blur_radius
DEFAULT_BLUR_FIT = Settings().blur_fit


def describe(r: dict) -> str:
    """``4x16``: samples x steps; ``4x16 b2`` where the run's blur half-width is not
    the default (Grid.blur_radii), ``4x16 b2 mean`` where its estimate is not either
    (Grid.blur_fits); ``8x16 adaptive`` for psrao's --adaptive, ``4x8 ao-half`` for
    the AO on half the grid (--ao-resolution half), ``4x8 back-half`` for a layered
    peer's back layer on half the grid (--back-resolution half)."""
    steps = f"x{r['steps']}" if r["steps"] != "" else ""
    adaptive = " adaptive" if r.get("adaptive") in (1, True) else ""
    adaptive += " ao-half" if r.get("ao_resolution") == "half" else ""
    # psrao's label names its back grid (-half); a layered peer's configuration does
    if not is_ours(r["method"]) and r.get("back_resolution") == "half":
        adaptive += " back-half"
    blur = r.get("blur_radius", "")
    extra = f" b{blur}" if blur not in ("", None, DEFAULT_BLUR_RADIUS) else ""
    fit = r.get("blur_fit", "")
    extra += f" {fit}" if fit not in ("", None, DEFAULT_BLUR_FIT) else ""
    return f"{r['samples']}{steps}{adaptive}{extra}"


def describe_ours(r: dict) -> str:
    """``float, 1x16``: psrao's storage (from the label) and its configuration."""
    return f"{r['method'].split('/', 1)[1]}, {describe(r)}"


def budget_for(rows: list[dict]) -> float:
    """The time budget of the table: the median frame time over all runs (rounded)."""
    t = sorted(r["sum_pass_ms"] for r in rows)
    b = t[len(t) // 2]
    return float(f"{b:.2g}")


def largest_resolution(rows: list[dict]) -> tuple[int, int]:
    return max({(r["width"], r["height"]) for r in rows}, key=lambda x: x[0] * x[1])


def timed_as(rows: list[dict], key: str) -> list[dict]:
    """``rows`` with ``key`` as the time the checks read (their ``sum_pass_ms``)."""
    return [{**r, "sum_pass_ms": r[key]} for r in rows]

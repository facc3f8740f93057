"""Benchmark: whether the fronts a run found on its scenes hold on a scene nobody tuned on.

    python benchmarks/transfer.py RUNS_CSV [--from default,thin,open,bunny] [--to room]
                                  [--rounds 3] [--frames 1] [--rays 1024]

Every configuration on the Pareto front (MAE against the sum of the passes, pooled as
the report pools them, at the table's resolution) of each family the checks of
issues 10 and 11 compare, on each scene of ``--from``: psrao with two layers (both
marches, both back grids), psrao's hierarchical march (one or two layers), GTAO,
vbao and vbao+back. Those configurations, chosen by the run and not on ``--to``, are
rendered on the scene ``--to`` (wgpu_psrao/scenes/room.toml is held out for this:
never in the bench's grid) in turn (every round renders each once, ``--frames``
timed frames after a warm-up, so drift hits them alike), their first passes pooled,
and the checks read there as on the bench's scenes: two layers <= 0.5 x GTAO (issue
11's default-scene target), two layers <= GTAO, vbao and vbao+back (its open and
bunny targets), the hierarchical march <= 0.5 x the best screen-space peer (issue
10's thin target); and each family's best MAE within a few budgets. Not a test:
nothing is asserted; a bad flag or file exits 2 with one line.
"""

from __future__ import annotations

import argparse
import sys

from common import (
    exits_on_error,
    measured_in_turn,
    parse_list,
    positive_int,
    scenes_with_reference,
)
from decide_fronts import ROW_KEY, front_members, retimed_row, settings_of_row
from front_gaps import families, gap_line, table_rows

from wgpu_psrao.bench import checks, fronts
from wgpu_psrao.bench.scenes import scene_path
from wgpu_psrao.errors import culprit

#: the budgets (ms) at which each family's best MAE is printed
BUDGETS = (15.0, 20.0, 30.0, 45.0, 64.0, 100.0)


def picked(rows: list[dict], sources: list[str]) -> list[dict]:
    """The front members of every family on every source scene, each configuration once."""
    out: dict = {}
    for scene in sources:
        sel = [r for r in rows if r["scene"] == scene]
        if not sel:
            raise culprit("--from", f"the run has no rows of scene {scene!r}")
        for fam in families(sel).values():
            for r in front_members(fam, "sum_pass_ms"):
                # the same configuration on two scenes' fronts is rendered once
                out.setdefault(tuple(r.get(k) for k in ROW_KEY if k != "scene"), r)
    return list(out.values())


def read_checks(rows: list[dict]) -> list[str]:
    fam = families(rows)
    peers = fronts.screen_space_peers(rows)
    sides = [("two layers <= 0.5 x GTAO", fam["psrao two layers"], fam["gtao"], 0.5)]
    sides += [
        (f"two layers <= {p}", fam["psrao two layers"], fam[p], 1.0)
        for p in ("gtao", "vbao", "vbao+back")
    ]
    sides.append(("hierarchical <= 0.5 x the best peer", fam["psrao-h"], peers, 0.5))
    return [
        gap_line(name, checks.front_check(ours, peer, factor), factor)
        for name, ours, peer, factor in sides
        if ours and peer
    ]


def best_table(rows: list[dict]) -> list[str]:
    head = "| family | " + " | ".join(f"<= {t:g} ms" for t in BUDGETS) + " |"
    out = [head, "|---|" + "---:|" * len(BUDGETS)]
    for name, fam in families(rows).items():
        cells = []
        for t in BUDGETS:
            b = fronts.best_within(fam, t)
            cells.append(f"{b['mae']:.4f} ({b['method']} {fronts.describe(b)})" if b else "-")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return out


def run(path: str, sources: list[str], target: str, rounds: int, frames: int, rays: int) -> None:
    if not scene_path(target).exists():
        raise culprit("--to", f"no scene {target!r} in wgpu_psrao/scenes")
    rows, res = table_rows(path)
    members = picked(rows, sources)
    for _, base, renderer, ref, mask in scenes_with_reference([target], *res, rays):
        settings = [settings_of_row(base, r) for r in members]
        out = measured_in_turn(renderer, ref, mask, settings, rounds, frames)
        new = []
        for r, o, s in zip(members, out, settings, strict=True):
            e = o["err"]
            here = {"scene": target, "guard_band": renderer.guard_band(s)}  # what pools
            new.append({**retimed_row(r, o), **here, "mae": e["mae"], "bias": e["bias"]})
        new = fronts.pooled(new)
        print(
            f"{target} ({res[0]}x{res[1]}): the {len(members)} front configurations of "
            f"{', '.join(sources)} in {path}, {rounds} rounds of {frames} frames in turn, "
            f"Embree {rays} rays"
        )
        for line in read_checks(new):
            print(line)
        print()
        for line in best_table(new):
            print(line)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv", metavar="RUNS_CSV")
    ap.add_argument("--from", dest="sources", default="default,thin,open,bunny")
    ap.add_argument("--to", default="room")
    ap.add_argument("--rounds", default="3")
    ap.add_argument("--frames", default="1")
    ap.add_argument("--rays", default="1024")
    args = ap.parse_args()

    def body():
        rounds = positive_int(args.rounds, "--rounds")
        frames = positive_int(args.frames, "--frames")
        rays = positive_int(args.rays, "--rays")
        run(args.runs_csv, parse_list(args.sources, "--from", str), args.to, rounds, frames, rays)

    return exits_on_error("transfer.py", body)


if __name__ == "__main__":
    sys.exit(main())

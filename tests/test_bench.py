"""``psrao bench``: the tiny grid end to end, and the analysis helpers."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from wgpu_psrao import bench
from wgpu_psrao.cli import main


def test_pareto_and_selection():
    pts = [(3.0, 0.5), (1.0, 0.9), (2.0, 0.95), (4.0, 0.2), (5.0, 0.3)]
    assert bench.pareto(pts) == [(1.0, 0.9), (3.0, 0.5), (4.0, 0.2)]
    rows = [
        {"mae": 0.04, "sum_pass_ms": 10.0},
        {"mae": 0.01, "sum_pass_ms": 30.0},
        {"mae": 0.03, "sum_pass_ms": 5.0},
    ]
    assert bench.cheapest(rows, 0.05)["sum_pass_ms"] == 5.0
    assert bench.cheapest(rows, 0.02)["sum_pass_ms"] == 30.0
    assert bench.cheapest(rows, 0.001) is None
    assert bench.best_within(rows, 12.0)["mae"] == 0.03
    assert bench.best_within(rows, 1.0) is None


def test_configs_cover_the_grid():
    cfgs = bench.configs(bench.QUICK)
    labels = {c.label for c in cfgs}
    assert {"psrao/packed8", "psrao/packed32", "psrao/float", "psrao/triangle-id"} <= labels
    assert {"ssao", "hbao", "gtao", "vbao", "alchemy", "rtao"} <= labels
    # steps are swept only where the method reads them
    assert len({c.steps for c in cfgs if c.method == "ssao"}) == 1
    for method in ("gtao", "vbao"):
        assert len({c.steps for c in cfgs if c.method == method}) == len(bench.QUICK.steps)
    full = bench.FULL
    assert min(full.samples) == 1 and max(full.samples) == 64
    assert min(full.steps) == 1 and max(full.steps) == 32
    assert len(full.resolutions) >= 2 and len(full.scenes) >= 4
    assert min(full.triangle_counts) <= 1_000 and max(full.triangle_counts) >= 1_000_000


def test_adaptive_runs_are_the_layered_twins_of_the_adaptive_grid():
    """Every --adaptive configuration has its twin without it, and they are exactly the
    layered ones over the grid's adaptive storages, samples and steps (caps)."""
    full = bench.FULL
    cfgs = bench.configs(full)
    adaptive = [c for c in cfgs if c.adaptive and c.ao_resolution == "full"]
    plain = [c for c in cfgs if not c.adaptive]
    assert all(replace(c, adaptive=False) in plain for c in adaptive)
    assert all(c.method == "psrao" and c.layers >= 2 for c in adaptive)
    for march, steps in (("linear", full.adaptive_steps), ("hierarchical", full.adaptive_caps)):
        got = {
            (c.label.split("/")[-1], c.samples, c.steps, c.layers)
            for c in adaptive
            if c.march == march
        }
        want = {
            (key, n, st, layers)
            for key in full.adaptive_storages
            for n in full.adaptive_samples
            for st in steps
            for layers in (2, 3)
        }
        # and the two-layer ones on half the back grid (--back-resolution half)
        want |= {
            (key + bench.HALF_SUFFIX, n, st, 2)
            for key in full.adaptive_storages
            if key in full.half_storages
            for n in full.adaptive_samples
            for st in steps
        }
        assert got == want, march
    # the bunny's cheapest layered frames are 2 x 4: the grid reaches down to them
    assert min(full.adaptive_samples) == 2 and min(full.adaptive_steps) == 4


def test_half_back_grid_runs_are_the_two_layer_twins_of_its_storages():
    """--back-resolution half runs again every two-layer configuration of the grid's
    half storages, both marches (their --adaptive twins and AO grids with them), under
    a label of their own within the two-layer family; and every vbao+back
    configuration under its own label, which describe() marks."""
    full = bench.FULL
    cfgs = bench.configs(full)
    half = [c for c in cfgs if c.back_resolution == "half"]
    ours = [c for c in half if c.method == "psrao"]
    assert ours and all(c.layers == 2 and c.label.endswith(bench.HALF_SUFFIX) for c in ours)
    assert {c.march for c in ours} == set(full.marches)
    two = [c for c in cfgs if c.layers == 2 and c.back_resolution == "full"]
    twins = [c for c in two if c.method != "psrao" or c.label.split("/")[-1] in full.half_storages]
    assert sorted(map(repr, (replace(c, back_resolution="half") for c in twins))) == sorted(
        map(repr, half)
    )
    assert all(c.back_resolution_column == "half" for c in half)
    assert {c.back_resolution_column for c in cfgs if c.layers == 1} == {""}
    assert all(c.label.startswith(("psrao+back/", "psrao-h+back/", "psrao-s+back/")) for c in ours)
    assert {c.label for c in half if c.method != "psrao"} == {"vbao+back"}
    row = {"method": "vbao+back", "samples": 4, "steps": 8, "back_resolution": "half"}
    assert bench.fronts.describe(row) == "4x8 back-half"
    assert bench.fronts.describe({**row, "method": "psrao+back/packed32-half"}) == "4x8"


def test_half_ao_runs_are_twins_under_their_own_label():
    """--ao-resolution half runs again psrao's two-layer configurations (either back
    grid, with --adaptive or not) and the peers' of Grid.half_ao_methods at its sample
    counts, under the same labels: each method's front holds both grids."""
    full = bench.FULL
    cfgs = bench.configs(full)
    half = [c for c in cfgs if c.ao_resolution == "half"]
    assert {c.method for c in half} == set(full.half_ao_methods)
    assert {c.samples for c in half} == set(full.half_ao_samples)
    assert all(c.ao_resolution_column == "half" for c in half)
    assert {c.ao_resolution_column for c in cfgs if c.ao_resolution == "full"} == {""}
    ours = [c for c in half if c.method == "psrao"]
    assert ours and all(c.layers == 2 for c in ours)
    assert {c.back_resolution for c in ours} == {"full", "half"}
    assert any(c.adaptive for c in ours)
    twins = [c for c in cfgs if c.ao_resolution == "full" and bench.grid.half_ao(full, c)]
    assert sorted(map(repr, (replace(c, ao_resolution="half") for c in twins))) == sorted(
        map(repr, half)
    )
    assert {c.label for c in half} <= {c.label for c in twins}
    assert {c.label for c in half if c.method == "vbao"} == {"vbao", "vbao+back"}


def test_configs_run_interleaved_so_drift_falls_on_every_method():
    for cfgs in (bench.configs(bench.FULL), bench.density_configs(bench.FULL)):
        labels = list(dict.fromkeys(c.label for c in cfgs))
        assert len(labels) >= 7
        # each quarter of the run times configurations of every method label (the
        # density sweep, one or two per label, as a whole) ...
        n = len(cfgs)
        parts = 4 if len(cfgs) > 100 else 1
        for q in range(parts):
            assert {c.label for c in cfgs[q * n // parts : (q + 1) * n // parts]} == set(labels)
        # ... each label's own in their order: fewest samples, then steps, first
        for label in labels:
            own = [(c.samples, c.steps) for c in cfgs if c.label == label]
            assert own == sorted(own), label
    # the order of a method-major list is what interleaved() changes, not its contents
    a = bench.Config("gtao", "triangle-id", (11, 11, 10), 1, 4)
    b = bench.Config("gtao", "triangle-id", (11, 11, 10), 2, 4)
    c = bench.Config("ssao", "triangle-id", (11, 11, 10), 1, 4)
    assert bench.interleaved([a, b, c]) == [a, c, b]


@pytest.mark.parametrize("grid", ["full", "quick", "tiny"])
def test_march_is_a_grid_dimension(grid):
    g = bench.GRIDS[grid]
    assert set(g.marches) == set(bench.MARCHES)
    cfgs = bench.configs(g)
    for c in cfgs:
        # the label names the march: psrao/* is the thesis' linear march, psrao-h/* the new one
        back = {1: "", 2: "+back", 3: "+peel"}[c.layers]
        if c.method != "psrao":
            assert c.march == "linear" and c.march_column == "" and "/" not in c.label
            # the peers that read the back layer run again with it: vbao+back
            assert c.layers == 1 or (c.method in g.layered_peers and c.layers == 2)
            assert c.label == c.method + back
        elif c.estimator == "slices":
            # the slice estimator: its own label, the linear march, one or two layers
            assert c.march == "linear" and c.layers <= 2 and not c.adaptive
            assert c.label.startswith(f"psrao-s{back}/") and c.steps in g.steps
        elif c.march == "linear":
            assert c.label.startswith(f"psrao{back}/") and c.steps in g.steps
        else:
            assert c.label.startswith(f"psrao-h{back}/") and c.steps in g.caps
    # vbao+back: every configuration of vbao again, on either back grid
    vb = [c for c in cfgs if c.method == "vbao"]
    for res in ("full", "half"):
        assert {(c.samples, c.steps) for c in vb if c.layers == 2 and c.back_resolution == res} == {
            (c.samples, c.steps) for c in vb if c.layers == 1
        }
    assert {c.back_resolution_column for c in vb} == {"", "full", "half"}
    # the back layer: both marches again over the back storages
    two = [c for c in cfgs if c.layers == 2 and c.back_resolution == "full" and c.method == "psrao"]
    assert {c.march for c in two} == set(bench.MARCHES)
    assert {c.label.split("/")[1] for c in two} == set(g.back_storages)
    # and the peel layer: both marches over the peel storages
    three = [c for c in cfgs if c.layers == 3]
    assert {c.march for c in three} == set(bench.MARCHES)
    assert {c.label.split("/")[1] for c in three} == set(g.peel_storages)
    hier = [c for c in cfgs if c.march == "hierarchical" and c.layers == 1]
    assert {(c.samples, c.steps) for c in hier} == {(n, k) for n in g.samples for k in g.caps}
    assert {c.label.split("/")[1] for c in hier} == set(g.hierarchical_storages)
    # the triangle sweep times both marches of psrao
    tri = {(c.label, c.march_column) for c in bench.triangle_methods(g)}
    assert {("psrao/packed32", "linear"), ("psrao-h/packed32", "hierarchical")} <= tri
    # the density sweep: both marches, every peer, one sample count
    den = bench.density_configs(g)
    assert {c.march for c in den if c.method == "psrao"} == set(bench.MARCHES)
    assert {c.method for c in den} == set(g.methods)
    assert {c.samples for c in den} == {g.density_samples}
    # --marches linear drops the hierarchical runs everywhere
    lin = replace(g, marches=("linear",))
    assert not [c for c in bench.configs(lin) + bench.density_configs(lin) if c.march != "linear"]
    hier2 = [c for c in cfgs if c.layers == 2 and c.march == "hierarchical"]  # both grids
    hier3 = [c for c in three if c.march == "hierarchical"]
    assert len(bench.configs(lin)) == len(cfgs) - len(hier) - len(hier2) - len(hier3)


def test_density_sweep_spans_100_to_100k_triangles_of_one_bowl():
    counts = [bench.bowl_scene(n).triangle_count for n in bench.FULL.density_counts]
    assert len(counts) >= 4 and counts == sorted(counts)
    assert 80 <= counts[0] <= 150 and 80_000 <= counts[-1] <= 120_000
    cams = set()
    for n in (100, 3_000):
        scene = bench.bowl_scene(n)
        cams.add(scene.camera)
        tri = scene.triangles()
        # on the unit sphere's lower half
        assert np.allclose(np.linalg.norm(tri, axis=-1), 1.0)
        assert tri[..., 1].max() <= 1e-12
        # wound so the geometric normal faces the centre (seen from inside)
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        assert (np.einsum("ij,ij->i", nrm, -tri.mean(axis=1)) > 0).all()
        # closed but for the rim: every edge shared by two triangles, the rim's by one
        idx = scene.meshes[0].indices.astype(np.int64)
        edges = np.sort(np.concatenate([idx[:, [0, 1]], idx[:, [1, 2]], idx[:, [2, 0]]]), axis=1)
        _, uses = np.unique(edges, axis=0, return_counts=True)
        rim = 4 * bench.scenes.bowl_rings(n)
        assert set(uses.tolist()) == {1, 2} and (uses == 1).sum() == rim
        # the eye is above the rim's plane, within its circle: no bowl point hides another
        eye = np.asarray(scene.camera.eye)
        assert eye[1] > 0 and math.hypot(eye[0], eye[2]) < 1
        assert scene.settings["radius"] > 2.0  # longer than the bowl's diameter
    assert len(cams) == 1  # same camera at every tessellation


def test_settings_carry_the_march():
    from wgpu_psrao.bench.runner import settings_of
    from wgpu_psrao.settings import Settings

    for cfg in bench.configs(bench.TINY) + bench.density_configs(bench.TINY):
        s = settings_of(Settings(), cfg, 32, 24)
        assert (s.method, s.march, s.steps, s.samples) == (
            cfg.method,
            cfg.march,
            cfg.steps,
            cfg.samples,
        )
        assert (s.storage, s.bits, s.width, s.height) == (cfg.storage, cfg.bits, 32, 24)
        assert s.ao_resolution == cfg.ao_resolution
    assert any(c.ao_resolution == "half" for c in bench.configs(bench.TINY))


def _rows(ours: list[tuple[float, float]], peer: list[tuple[float, float]]):
    mk = lambda m, t, e: {"method": m, "sum_pass_ms": t, "mae": e}  # noqa: E731
    return [mk("psrao-h/float", t, e) for t, e in ours], [mk("gtao", t, e) for t, e in peer]


def test_front_check_finds_the_budgets_where_psrao_is_above():
    ours, peer = _rows([(2.0, 0.05), (5.0, 0.01)], [(2.0, 0.06), (4.0, 0.055), (9.0, 0.015)])
    c = bench.front_check(ours, peer)
    assert c["verdict"] == bench.checks.EVERY_BUDGET and c["budgets"] == 4 and not c["above"]
    # a peer run cheaper than all of ours: above at that budget
    ours, peer = _rows([(2.0, 0.05), (5.0, 0.01)], [(1.0, 0.2), (4.0, 0.06)])
    c = bench.front_check(ours, peer)
    assert [a["budget_ms"] for a in c["above"]] == [1.0] and c["above"][0]["ours"] is None
    assert (c["no_frame"], c["worse"]) == (1, 0)
    assert c["verdict"].endswith(": 1 below its cheapest frame (2.0 ms)")
    # worse at equal time: above from 4 ms until psrao's 5 ms run
    ours, peer = _rows([(2.0, 0.05), (5.0, 0.01)], [(2.0, 0.05), (4.0, 0.02)])
    c = bench.front_check(ours, peer)
    assert [a["budget_ms"] for a in c["above"]] == [4.0]
    assert c["verdict"].startswith("above at 1 of 3 budgets")
    assert (c["no_frame"], c["worse"]) == (0, 1)
    assert c["verdict"].endswith(": 1 where its best is worse (4.0 ms)")


def test_front_check_gives_the_first_passes_beside_the_peers_cheapest_frame():
    def mk(m, t, e, tri, surf, back=0.0, hiz=0.0):
        passes = {"triangle_ms": tri, "surface_ms": surf, "back_ms": back, "hiz_ms": hiz}
        return {"method": m, "sum_pass_ms": t, "mae": e, **passes}

    # ours' cheapest frame is 9 ms, its first passes 2 + 3 + 2.5 = 7.5 ms at the
    # cheapest (the 12 ms frame's are 8.5): more than the peer's whole 6 ms frame
    ours = [mk("psrao+back/packed32", 9.0, 0.05, 2.0, 3.0, 2.5), mk("x", 12.0, 0.01, 3.0, 3.0, 2.5)]
    peer = [mk("gtao", 6.0, 0.2, 2.0, 2.5), mk("gtao", 10.0, 0.03, 2.0, 2.5)]
    c = bench.front_check(ours, peer)
    assert c["no_frame"] == 1
    assert c["verdict"].endswith(
        ": 1 below its cheapest frame (9.0 ms; its first passes alone 7.5 ms, "
        "the peer's cheapest frame 6.0 ms), 1 where its best is worse (10.0 ms)"
    )
    # a pyramid counts: it runs before the first direction too
    ours[0]["hiz_ms"] = 1.5
    assert bench.checks.first_passes_ms(ours) == 8.5
    # rows without pass times (older unit rows) keep the short reading
    assert bench.checks.first_passes_ms([{"sum_pass_ms": 1.0}]) is None


def test_front_check_reads_its_budgets_against_the_rounds_spread():
    def mk(m, t, lo, hi, e):
        return {
            "method": m,
            "sum_pass_ms": t,
            "sum_pass_min_ms": lo,
            "sum_pass_max_ms": hi,
            "mae": e,
        }

    ours = [mk("psrao-h/float", 5.0, 4.0, 6.0, 0.01)]
    peer = [
        mk("gtao", *x)
        for x in (
            (2.0, 1.9, 2.1, 0.2),
            (3.0, 2.9, 3.1, 0.3),
            (4.5, 4.4, 4.6, 0.02),
            (8.0, 7.9, 8.1, 0.015),
        )
    ]
    c = bench.front_check(ours, peer)
    # as measured: no frame of ours up to its 5 ms median
    assert [a["budget_ms"] for a in c["above"]] == [2.0, 3.0, 4.5]
    s = c["spread"]
    # at 3 ms even its fastest round (4 ms) has no frame while the peer's slowest 2.1 ms
    # one does: decided; at 2 ms the peer's slowest has none, at 4.5 ms ours' fastest
    # beats the peer's slowest: within the spread
    assert s["above_budgets_ms"] == [3.0] and (s["above"], s["no_frame"], s["worse"]) == (1, 1, 0)
    # at or below even at its slowest (6 ms) against the peer's fastest: only at 8 ms
    assert s["below"] == 1 and s["within_spread"] == 3
    assert "with the rounds' spread" in c["verdict"] and "above at 1 (1 below" in c["verdict"]
    # a factor scales the peer as in the measured reading: at 0.5x the 8 ms budget fails
    c = bench.front_check(ours, peer, 0.5)
    assert c["spread"]["below"] == 0 and c["spread"]["above"] == 1
    # rows without the spread (older runs): the measured reading alone
    bare = [{k: r[k] for k in ("method", "sum_pass_ms", "mae")} for r in ours + peer]
    assert "spread" not in bench.front_check(bare[:1], bare[1:])


def test_pooled_passes_time_a_scenes_shared_work_by_its_configurations_median():
    def mk(method, samples, tri, ao, storage="triangle-id", layers="", march="", blur=1):
        return {
            "scene": "s", "width": 8, "height": 6, "guard_band": 0, "method": method,
            "storage": storage, "bits": "", "march": march, "layers": layers,
            "adaptive": "", "samples": samples, "steps": 4, "blur_radius": blur,
            "triangle_ms": tri, "surface_ms": 1.0, "ao_ms": ao, "blur_ms": 0.5,
            "back_ms": 0.0, "hiz_ms": 2.0 if march == "hierarchical" else 0.0,
            "sum_pass_ms": tri + 1.0 + ao + 0.5, "sum_pass_min_ms": tri + ao,
            "sum_pass_max_ms": tri + ao + 3.0, "frame_ms": tri + ao + 4.0,
        }  # fmt: skip

    rows = [
        mk("gtao", 1, 10.0, 1.0),
        mk("gtao", 1, 10.0, 1.0, blur=2),  # a blur variant: the same run's passes again
        mk("gtao", 2, 20.0, 2.0),
        mk("gtao", 4, 60.0, 4.0),
        mk("vbao", 1, 90.0, 1.0),  # another method: its own pool
        mk("psrao/float", 1, 30.0, 1.0, "float", 1, "linear"),
        mk("psrao-h/float", 1, 50.0, 1.0, "float", 1, "hierarchical"),
        mk("psrao+back/float", 1, 70.0, 1.0, "float", 2, "linear"),
    ]
    out = bench.pooled(rows)
    # GTAO's three configurations: the median of 10, 20, 60 (the variant counted once)
    assert [r["triangle_ms"] for r in out[:4]] == [20.0] * 4
    assert out[4]["triangle_ms"] == 90.0
    # both marches share psrao's front pass; another layer count does not
    assert out[5]["triangle_ms"] == out[6]["triangle_ms"] == 40.0
    assert out[7]["triangle_ms"] == 70.0
    for r, p in zip(rows, out, strict=True):
        delta = p["triangle_ms"] - r["triangle_ms"]
        for k in ("sum_pass_ms", "sum_pass_min_ms", "sum_pass_max_ms", "frame_ms"):
            assert p[k] == pytest.approx(r[k] + delta)
        assert p["ao_ms"] == r["ao_ms"] and p["sum_pass_pooled_ms"] == p["sum_pass_ms"]
    # pooled twice is pooled once
    assert bench.pooled(out) == out


def test_density_and_thin_checks():
    def row(method, tri, steps, mae, ms=1.0, scene="thin"):
        return {
            "method": method,
            "triangles": tri,
            "samples": 16,
            "steps": steps,
            "mae": mae,
            "bias": mae,
            "sum_pass_ms": ms,
            "scene": scene,
        }

    rows = [
        row("psrao-h/float", 100, 64, 0.02),
        row("psrao-h/float", 100, 256, 0.03),
        row("psrao-h/float", 1000, 64, 0.05),
        row("psrao-h/float", 1000, 256, 0.025),
        row("gtao", 100, 16, 0.01),
        row("gtao", 1000, 16, 0.04),
    ]
    d = bench.checks.density_check(rows)
    assert (d["coarsest_triangles"], d["finest_triangles"]) == (100, 1000)
    h = d["methods"]["psrao-h/float"]
    assert h["coarsest"]["mae"] == 0.02 and h["finest"]["mae"] == 0.025  # best over the steps
    assert h["within_0.01"] and h["configs"]["16x64"] == {"coarsest": 0.02, "finest": 0.05}
    assert not d["methods"]["gtao"]["within_0.01"]
    thin = [
        row("psrao-h/packed32", 0, 4, 0.012, 10.0),
        row("psrao-h/float", 0, 4, 0.004, 30.0),
        row("psrao-h+back/float", 0, 4, 0.003, 50.0),  # the march with two layers counts
        row("gtao", 0, 4, 0.03, 5.0),
        row("hbao", 0, 4, 0.02, 12.0),
        row("rtao", 0, 4, 0.001, 12.0),  # the ray tracer is beside the comparison, not in it
    ]
    t = bench.checks.thin_check(thin, 20.0)
    assert t["psrao-h"]["mae"] == 0.012 and t["best_peer"]["method"] == "hbao"
    assert not t["at_most_half"] and t["ratio"] == pytest.approx(0.6)
    # at every budget: none of ours at 5 ms, and at 12 ms hbao's 0.02 asks for 0.01
    assert t["fronts"]["budgets"] == 5 and t["fronts"]["no_frame"] == 1
    assert [a["budget_ms"] for a in t["fronts"]["above"]] == [5.0, 12.0]
    assert bench.checks.thin_check(thin, 40.0)["at_most_half"]
    assert bench.checks.thin_check(thin, 60.0)["psrao-h"]["method"] == "psrao-h+back/float"


def test_layer_checks_follow_issue_11s_targets():
    def row(scene, method, ms, mae, bias=0.0):
        return {
            "scene": scene,
            "method": method,
            "sum_pass_ms": ms,
            "mae": mae,
            "bias": bias,
            "samples": 4,
            "steps": 4,
        }

    rows = [
        row("default", "psrao+back/packed32", 10.0, 0.02),
        row("default", "psrao-h+back/float", 30.0, 0.009),
        row("default", "psrao/packed32", 5.0, 0.001),  # one layer: not in the check
        row("default", "gtao", 8.0, 0.05),
        row("default", "gtao", 20.0, 0.03),
        row("thin", "psrao/packed32", 5.0, 0.010, 0.004),
        row("thin", "psrao+back/packed32", 9.0, 0.013, -0.002),
        row("open", "psrao+back/packed32", 10.0, 0.01),
        row("open", "vbao", 12.0, 0.02),
    ]
    c = bench.checks.layer_checks(rows, 10.0)
    # 8 ms: no two-layer run yet; 20 ms: 0.02 > 0.5 x 0.03; 30 ms: 0.009 <= 0.015
    d = c["default_half_gtao"]
    assert [a["budget_ms"] for a in d["above"]] == [8.0, 20.0] and d["budgets"] == 4
    t = c["thin_no_halo"]
    assert t["configurations"] == 1 and not t["ok"]  # 0.003 worse: the halo is back
    assert (t["worst"]["one_layer"], t["worst"]["two_layers"]) == (0.010, 0.013)
    k = t["darkest"]  # and darker by 0.006 in the mean
    assert (k["one_layer_bias"], k["two_layers_bias"]) == (0.004, -0.002)
    assert c["fronts"]["open"]["vbao"]["verdict"] == bench.checks.EVERY_BUDGET
    assert "gtao" not in c["fronts"]["open"] and "bunny" not in c["fronts"]


def test_ssim_is_one_for_equal_images_and_lower_otherwise():
    rng = np.random.default_rng(0)
    a = rng.uniform(size=(20, 30))
    m = np.ones_like(a, dtype=bool)
    assert bench.ssim_masked(a, a, m) == pytest.approx(1.0)
    assert bench.ssim_masked(a, np.clip(a + rng.normal(0, 0.2, a.shape), 0, 1), m) < 0.9


def _num(r: dict) -> dict:
    """A CSV row with its numbers parsed (empty cells stay "")."""
    out = {}
    for k, v in r.items():
        try:
            out[k] = int(v)
        except ValueError:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


@pytest.mark.gpu
def test_tiny_bench_end_to_end(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--grid", "tiny", "--out", str(out)]) == 0
    files = {p.name for p in out.iterdir()}
    expected = {"runs.csv", "triangles.csv", "error_vs_time.png", "ao_time_vs_triangles.png"}
    expected |= {"density.csv", "error_vs_triangles.png", "readme.md"}
    assert expected | {"table.md", "summary.json"} <= files
    for png in ("error_vs_time.png", "ao_time_vs_triangles.png", "error_vs_triangles.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    grid = bench.TINY
    rows = list(csv.DictReader((out / "runs.csv").read_text().splitlines()))
    # every configuration, and each again at the grid's other blur half-widths and
    # estimates (each half-width with each estimate), and at its extra pairs
    runs = len(bench.configs(grid)) * len(grid.resolutions) * len(grid.scenes)
    per = (1 + len(grid.blur_radii)) * (1 + len(grid.blur_fits)) + len(grid.blur_pairs)
    assert len(rows) == runs * per
    # the AO on half the grid: its own rows, under the labels of the full grid's
    half = [r for r in rows if r["ao_resolution"] == "half"]
    assert half and {r["method"] for r in half} <= {
        r["method"] for r in rows if not r["ao_resolution"]
    }
    blurs = {(r["blur_radius"], r["blur_fit"]) for r in rows}
    fits = ("linear", *grid.blur_fits)
    pairs = {(str(k), f) for k, f in grid.blur_pairs}
    assert blurs == {(str(k), f) for k in (4, *grid.blur_radii) for f in fits} | pairs
    assert set(bench.CSV_FIELDS) <= set(rows[0])
    for r in rows:
        for k in ("ao_ms", "sum_pass_ms", "frame_ms", "mae", "rmse", "p95", "ssim"):
            assert math.isfinite(float(r[k])), (k, r)
        # the passes' sum is inside the wall clock of the render() call
        assert float(r["sum_pass_ms"]) <= float(r["frame_ms"]) + 1e-6
        assert float(r["mae"]) <= float(r["rmse"]) + 1e-9
        assert abs(float(r["bias"])) <= float(r["mae"]) + 1e-9
        assert 0 < int(r["pixels"]) <= int(r["width"]) * int(r["height"])
        assert (int(r["frames"]), int(r["rounds"])) == (grid.frames, grid.rounds)
        lo, ms, hi = (float(r[k]) for k in ("sum_pass_min_ms", "sum_pass_ms", "sum_pass_max_ms"))
        assert lo <= ms * (1 + 1e-5) and ms <= hi * (1 + 1e-5)  # the CSV's 6 digits
        # the march column agrees with the label
        head = r["method"].split("/")[0]
        family = (
            head.removesuffix("+back").removesuffix("+peel") + "/" if "/" in r["method"] else ""
        )
        want = {"psrao/": "linear", "psrao-h/": "hierarchical", "psrao-s/": "linear"}.get(
            family, ""
        )
        assert r["march"] == want, r
        # and the layers column the back layer's suffix
        layers = "3" if "+peel/" in r["method"] else "2" if "+back" in r["method"] else "1"
        # a peer's layer count only where it reads the back layer (vbao+back)
        assert r["layers"] == ("" if not want and layers == "1" else layers), r
        assert r["back_resolution"] == ("" if layers == "1" else r["back_resolution"] or "?"), r
    hier = [r for r in rows if r["march"] == "hierarchical"]
    assert hier and {int(r["steps"]) for r in hier} == set(grid.caps)

    tri = list(csv.DictReader((out / "triangles.csv").read_text().splitlines()))
    assert {int(r["triangles"]) for r in tri} == {968, 4050}
    assert set(bench.TRIANGLE_FIELDS) <= set(tri[0])
    for n in (968, 4050):  # both marches' AO time at every triangle count
        got = {(r["method"], r["march"]) for r in tri if int(r["triangles"]) == n}
        assert {("psrao/packed32", "linear"), ("psrao-h/packed32", "hierarchical")} <= got
        assert all(float(r["ao_ms"]) > 0 for r in tri)

    den = [_num(r) for r in csv.DictReader((out / "density.csv").read_text().splitlines())]
    assert list(den[0]) == bench.DENSITY_FIELDS
    assert len(den) == len(grid.density_counts) * len(bench.density_configs(grid))
    counts = sorted({r["triangles"] for r in den})
    assert counts == [bench.bowl_scene(n).triangle_count for n in grid.density_counts]
    assert {r["march"] for r in den} == {"linear", "hierarchical", ""}
    for r in den:
        assert math.isfinite(r["mae"]) and abs(r["bias"]) <= r["mae"] + 1e-9 and r["ms"] > 0
        assert r["pixels"] > 0.3 * r["width"] * r["height"]  # the bowl fills the frame

    summary = json.loads((out / "summary.json").read_text())
    table = (out / "table.md").read_text()
    assert summary["headline"] in table
    for method in {r["method"] for r in rows}:
        assert f"| {method} |" in table
    # the table's cells agree with the CSV
    big = max({(int(r["width"]), int(r["height"])) for r in rows}, key=lambda x: x[0] * x[1])
    for scene, cells in summary["cells"].items():
        for method, cell in cells.items():
            sel = [
                r
                for r in rows
                if r["scene"] == scene
                and r["method"] == method
                and (int(r["width"]), int(r["height"])) == big
            ]
            # the table times the pooled frame (report.pooled), which runs.csv adds
            ok = [float(r["sum_pass_pooled_ms"]) for r in sel if float(r["mae"]) <= 0.05]
            c = cell["cheapest_0.05"]
            assert (c is None) == (not ok)
            if c:
                assert c["ms"] == pytest.approx(min(ok), rel=1e-4)

    # the checks, recomputed from the CSV files (6-digit rounding of the CSV aside)
    checks = summary["checks"]
    every = bench.pooled([_num(r) for r in rows])
    for r, got in zip(every, rows, strict=True):
        assert float(got["sum_pass_pooled_ms"]) == pytest.approx(r["sum_pass_ms"], rel=1e-5)
    runs = [r for r in every if (r["width"], r["height"]) == big]
    march_seen = set()
    for scene, group in [("thin", runs)] + [
        (f"density {n}", [r for r in den if r["triangles"] == n]) for n in counts
    ]:
        if scene.startswith("density"):
            group = [{**r, "sum_pass_ms": r["ms"]} for r in group]
        for march, prefix in (("psrao-h", "psrao-h/"), ("psrao", "psrao/")):
            ours = [r for r in group if r["method"].startswith(prefix)]
            for peer in ("ssao", "hbao", "gtao", "vbao", "alchemy", "rtao"):
                want = bench.front_check(ours, [r for r in group if r["method"] == peer])
                got = checks["pareto"][scene][march][peer]
                assert got["budgets"] == want["budgets"]
                assert [a["budget_ms"] for a in got["above"]] == pytest.approx(
                    [a["budget_ms"] for a in want["above"]], rel=1e-4
                )
                assert got["verdict"].split(" (")[0] == want["verdict"].split(" (")[0]
                assert got["verdict"] in table
        # the march check: hierarchical against linear with the same layer count
        for layers, back in (("1", ""), ("2", "+back")):
            h = [r for r in group if r["method"].startswith(f"psrao-h{back}/")]
            li = [r for r in group if r["method"].startswith(f"psrao{back}/")]
            if h and li:
                got = checks["march"][scene][layers]
                want = bench.front_check(h, li)
                assert got["budgets"] == want["budgets"], (scene, layers)
                assert got["verdict"].split(" (")[0] == want["verdict"].split(" (")[0]
                assert f"| {scene} | {layers} | {got['verdict']} |" in table
                march_seen.add(layers)
    assert march_seen == {"1", "2"}
    d = checks["density"]
    assert (d["coarsest_triangles"], d["finest_triangles"]) == (counts[0], counts[-1])
    for method, c in d["methods"].items():
        for end, n in (("coarsest", counts[0]), ("finest", counts[-1])):
            best = min(r["mae"] for r in den if r["method"] == method and r["triangles"] == n)
            assert c[end]["mae"] == pytest.approx(best, rel=1e-4)
        assert c["within_0.01"] == (c["finest"]["mae"] - c["coarsest"]["mae"] <= 0.01)
        assert f"| {method} | {c['coarsest']['mae']:.4f}" in table
    t = checks["thin"]
    assert t["budget_ms"] == summary["budget_ms"]
    within = [r for r in runs if r["sum_pass_ms"] <= t["budget_ms"]]
    ours = [r["mae"] for r in within if r["method"].startswith(("psrao-h/", "psrao-h+back/"))]
    peers = [
        r["mae"] for r in within if not r["method"].startswith("psrao") and r["method"] != "rtao"
    ]
    assert (t["psrao-h"] is None) == (not ours) and (t["best_peer"] is None) == (not peers)
    if ours and peers:
        assert t["at_most_half"] == (min(ours) <= 0.5 * min(peers) + 1e-6)
    ratio = checks["triangles"]["hierarchical_over_linear"]["psrao-h/packed32"]
    assert set(map(int, ratio)) == {968, 4050} and all(x > 0 for x in ratio.values())

    # the cost check: the default scene's AO pass in both marches, same run
    c = checks["cost"]
    assert c["resolution"] == list(grid.cost_size) and c["samples"] == grid.cost_samples
    assert (c["linear"]["steps"], c["hierarchical"]["cap"]) == (grid.cost_steps, grid.cost_cap)
    assert c["ratio"] == pytest.approx(c["hierarchical"]["ao_ms"] / c["linear"]["ao_ms"])
    assert c["at_most_1.5"] == (c["ratio"] <= 1.5)
    assert c["rounds"] == grid.rounds  # in turn, round after round
    for march, key in (("linear", "linear"), ("hierarchical", "hierarchical")):
        lo, hi = c["ao_range_ms"][key]
        assert lo <= c[march]["ao_ms"] <= hi
    assert f"ratio {c['ratio']:.2f}" in table

    # readme.md: the README's section, generated from this run
    readme = (out / "readme.md").read_text()
    assert readme.startswith("## What accuracy costs in time")
    assert "**In one sentence:** within" in readme
    # the scene's 4 and TINY's 2 with each estimate, and TINY's parabola at 6
    blurs = "x blurs (estimate at half-widths: linear at 2, 4; mean at 2, 4; quadratic at 6) x"
    assert f"x samples x steps {blurs}" in readme
    for png in ("error_vs_time", "ao_time_vs_triangles", "error_vs_triangles"):
        assert f"docs/figures/bench_{png}.png" in readme
    for march, prefix in (("linear", "psrao/"), ("hierarchical", "psrao-h/")):
        line = next(
            x
            for x in readme.splitlines()
            if x.startswith(f"| thin (pole before a wall) | {march} |")
        )
        ours = [r for r in runs if r["method"].startswith(prefix)]
        best = bench.best_within(ours, summary["budget_ms"])
        peer_cell, rt_cell, cell = [c.strip() for c in line.strip(" |").split("|")][-3:]
        assert cell.strip("*") == (f"{best['mae']:.4f}" if best else "-"), line
        peers = [r for r in runs if not r["method"].startswith("psrao") and r["method"] != "rtao"]
        bp = bench.best_within(peers, summary["budget_ms"])
        name = bench.report.PEER_NAMES[bp["method"]] if bp else ""
        assert peer_cell == (f"{name} {bp['mae']:.4f}" if bp else "-")
        bt = bench.best_within([r for r in runs if r["method"] == "rtao"], summary["budget_ms"])
        assert rt_cell == (f"{bt['mae']:.4f}" if bt else "-")
        if best and bp:  # bold where psrao is at least as accurate as every screen-space peer
            # (compared unrounded, as the report does: within 5e-5 of the peer a rounded
            # cell would read as a tie either way)
            assert cell.startswith("**") == (best["mae"] <= bp["mae"]), line
    # what the guard band and the back layer cost, per scene
    hidden = summary["checks"]["hidden"]
    assert [h["variant"] for h in hidden] == [v[0] for v in bench.runner.HIDDEN_VARIANTS]
    assert hidden[0]["guard_band"] == 0 and hidden[1]["guard_band"] > 0
    assert hidden[0]["back_ms"] == 0 and hidden[0]["back_pass"] is None
    # the back layer's passes: a back pass, or (fused) the triangle and surface passes'
    two = hidden[2]
    assert two["back_pass"] in ("raster", "compute", "fused")
    assert (two["back_ms"] > 0) == (two["back_pass"] != "fused") and two["surface_ms"] > 0
    assert f"| two layers ({two['back_pass']} back pass) |" in table
    assert hidden[2]["gpu_memory_bytes"] > hidden[1]["gpu_memory_bytes"] > 0
    for h in hidden:  # the median of the rounds, inside their range
        lo, hi = h["ao_range_ms"]
        assert h["rounds"] == bench.runner.HIDDEN_ROUNDS and lo <= h["ao_ms"] <= hi
    assert "## What the guard band and the layers behind the front cost" in table
    # issue 11's check on thin: two layers no worse than one by more than 0.002
    halo = checks["layers"]["thin_no_halo"]

    # each run against its one-layer twin: the same configuration and blur half-width
    # (a run on half the back grid too)
    def twin_of(method):
        return method.replace("+back/", "/").removesuffix(bench.HALF_SUFFIX)

    # adaptive and the AO on half the grid: no one-layer twin in the grid
    runs = [r for r in runs if not r["ao_resolution"]]
    key = {(r["method"], r["samples"], r["steps"], r["blur_radius"]): r["mae"] for r in runs}
    diffs = [
        r["mae"] - key[(twin_of(r["method"]), r["samples"], r["steps"], r["blur_radius"])]
        for r in runs
        if "+back/" in r["method"] and not r["adaptive"]
    ]
    assert halo["configurations"] == len(diffs) > 0
    w = halo["worst"]
    assert w["two_layers"] - w["one_layer"] == pytest.approx(max(diffs))
    assert halo["ok"] == (max(diffs) <= 0.002)
    assert "## Checks against the targets of issue 11" in table
    assert "bench [" in capsys.readouterr().err  # the progress bar

    # --report-from rebuilds the same report from the run's files, measuring nothing
    again = tmp_path / "again"
    assert main(["bench", "--report-from", str(out), "--out", str(again)]) == 0
    for name in ("table.md", "readme.md", "runs.csv", "triangles.csv", "density.csv"):
        assert (again / name).read_text() == (out / name).read_text(), name
    assert json.loads((again / "summary.json").read_text()) == summary
    # a run from before the pooled column: the report pools its pass times the same way
    old = tmp_path / "old"
    old.mkdir()
    for p in out.iterdir():
        (old / p.name).write_bytes(p.read_bytes())
    table_rows = list(csv.DictReader((out / "runs.csv").read_text().splitlines()))
    fields = [f for f in table_rows[0] if f != "sum_pass_pooled_ms"]
    (old / "runs.csv").write_bytes(bench.report.csv_bytes(table_rows, fields))
    again_old = tmp_path / "again_old"
    assert main(["bench", "--report-from", str(old), "--out", str(again_old)]) == 0
    for name in ("table.md", "readme.md", "runs.csv"):
        assert (again_old / name).read_text() == (out / name).read_text(), name
    assert main(["bench", "--report-from", str(tmp_path / "none"), "--out", str(again)]) == 2
    assert main(["bench", "--report-from", str(out), "--scenes", "thin", "--out", str(again)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and err[-1].startswith("psrao: error: --scenes: --report-from")
    # a runs.csv with no runs, or without a column every report reads: one line each
    (old / "runs.csv").write_text(",".join(fields) + "\n")
    assert main(["bench", "--report-from", str(old), "--out", str(again)]) == 2
    no_mae = [f for f in fields if f != "mae"]
    (old / "runs.csv").write_bytes(bench.report.csv_bytes(table_rows, no_mae))
    assert main(["bench", "--report-from", str(old), "--out", str(again)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "runs.csv has no runs" in err[0] and "mae" in err[1], err


@pytest.mark.gpu
def test_bowl_is_seen_whole_from_inside():
    """Every occluder of the density scene is on screen and faces the eye."""
    from wgpu_psrao.renderer import Renderer

    for n in (100, 10_000):
        scene = bench.bowl_scene(n)
        s = scene.render_settings().replace(width=64, height=48, method="gtao")
        r = Renderer(scene, s)
        r.render(settings=s, outputs=("ao", "surface"))
        mask, pos, nrm = r.surface()
        assert mask.sum() > 0.4 * mask.size
        assert not (mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())
        to_eye = np.asarray(scene.camera.eye) - pos[mask]
        assert (np.einsum("ij,ij->i", nrm[mask], to_eye) > 0).all()


@pytest.mark.gpu
def test_bunny_missing_is_a_notice_not_a_failure(tmp_path, monkeypatch):
    monkeypatch.setattr(bench.cli, "BUNNY", tmp_path / "no-such-bunny.obj")
    grid = replace(bench.TINY, scenes=("bunny",), triangle_counts=(), density_counts=())
    out = tmp_path / "b"
    assert bench.run_bench(grid, out, "tiny", stream=io.StringIO()) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (
        "scene bunny skipped" in summary["notices"][0] and "glmark2-data" in summary["notices"][0]
    )
    assert "Notice: scene bunny skipped" in (out / "table.md").read_text()
    assert not (out / "runs.csv").exists()


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["bench", "--scenes", "nope", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--methods", "ssao,xyz", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--budget-ms", "0", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--marches", "linear,spiral", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--marches", "", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--blur-radii", "1,33", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--blur-radii", "", "--out", str(tmp_path / "o")]) == 2
    both = ["--blur-radii", "2", "--no-blur-sweep"]
    assert main(["bench", *both, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--scenes" in err and "--methods" in err
    assert "--marches: unknown spiral (known: linear, hierarchical)" in err
    assert "--marches: unknown (empty)" in err
    # the blur_radius setting's own check and message (settings.py)
    assert "--blur-radii: key 'blur_radius': must be in [1, 32] px (got 33)" in err
    assert "--blur-radii: no half-width given" in err
    assert "--blur-radii: give it or --no-blur-sweep, not both" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing was written


def test_blurred_again_is_the_run_at_that_blur_radius():
    # the grid's other blur half-widths: the configuration's AO blurred again is what a
    # run at that half-width gives, and the frame's time moves by the blur's alone
    from wgpu_psrao import Renderer, load_scene

    scene = load_scene(bench.scene_path("thin"))
    base = scene.render_settings()
    r = Renderer(scene, base.replace(width=32, height=24))
    ref, mask, _ = bench.reference(r, base, 32, 24, 64)
    cfg = bench.Config("psrao", "packed", (11, 11, 10), 4, 4)
    s = bench.settings_of(base, cfg, 32, 24)
    row = bench.measure(r, s, cfg, ref, mask, 2)
    again = bench.blurred_again(r, s, row, 2, ref, mask, 2)
    direct = bench.measure(r, s.replace(blur_radius=2), cfg, ref, mask, 2)
    assert row["blur_radius"] == s.blur_radius and again["blur_radius"] == 2
    assert again["mae"] == direct["mae"] and again["ssim"] == direct["ssim"]
    assert again["mae"] != row["mae"]  # the half-width is what changed
    assert again["mae_unblurred"] == row["mae_unblurred"]
    rest = row["sum_pass_ms"] - row["blur_ms"]
    assert again["sum_pass_ms"] - again["blur_ms"] == pytest.approx(rest)
    assert bench.fronts.describe(again) == "4x4 b2" and bench.fronts.describe(row) == "4x4"
    # and with the other estimate: the run with it, described by it
    mean = bench.blurred_again(r, s, row, 2, ref, mask, 2, fit="mean")
    direct = bench.measure(r, s.replace(blur_radius=2, blur_fit="mean"), cfg, ref, mask, 2)
    assert (mean["blur_fit"], again["blur_fit"], row["blur_fit"]) == ("mean", "linear", "linear")
    assert mean["mae"] == direct["mae"] and mean["mae"] != again["mae"]
    assert bench.fronts.describe(mean) == "4x4 b2 mean"


def test_rounds_time_each_configuration_at_several_moments():
    # each timed field the median over the rounds, the errors those of the first; the
    # blurred-again rows keep their own blur's time on the retimed rest of the frame
    from wgpu_psrao.bench.runner import TIMED_FIELDS, retimed, with_blur

    row = {"mae": 0.1, "frames": 1, "rounds": 1, "timing_gap_ms": 0.5}
    row |= {k: 1.0 for k in TIMED_FIELDS} | {"frame_ms": 1.5}
    later = [{k: v for k, v in row.items() if k in TIMED_FIELDS}]
    later += [{k: 7.0 for k in TIMED_FIELDS}, {k: 3.0 for k in TIMED_FIELDS}]
    later[2]["timestamp_ao_ms"] = math.nan  # a round without a timestamp
    out = retimed(row, later)
    assert out["rounds"] == 3 and out["mae"] == 0.1 and out["frames"] == 1
    assert out["sum_pass_ms"] == out["ao_ms"] == 3.0 and out["frame_ms"] == 3.0
    assert out["timestamp_ao_ms"] == 4.0  # the median of the finite ones (1 and 7)
    assert out["timing_gap_ms"] == 0.0
    assert (out["sum_pass_min_ms"], out["sum_pass_max_ms"]) == (1.0, 7.0)  # the spread
    again = with_blur(out, {"mae": 0.05, "blur_radius": 2, "blur_ms": 4.5})
    assert again["sum_pass_ms"] == 3.0 - 3.0 + 4.5 and again["mae"] == 0.05
    assert (again["sum_pass_min_ms"], again["sum_pass_max_ms"]) == (2.5, 8.5)
    assert again["rounds"] == 3 and again["ao_ms"] == 3.0
    # the full grid: rounds minutes apart, no more renders per configuration than one
    # round of FRAMES frames (each round renders a warm-up first)
    full = bench.FULL
    assert full.rounds >= 3 and (full.frames + 1) * full.rounds <= bench.FRAMES + 1
    assert bench.TINY.rounds >= 2  # the end-to-end test runs the rounds


def test_blur_radii_flags_set_the_grid(tmp_path, monkeypatch):
    # --blur-radii replaces the grid's extra half-widths, --no-blur-sweep drops them
    from wgpu_psrao.bench import cli

    seen = []
    monkeypatch.setattr(cli, "run_bench", lambda grid, *a, **k: seen.append(grid) or 0)
    out = str(tmp_path / "o")
    assert main(["bench", "--grid", "tiny", "--blur-radii", "8,1,8", "--out", out]) == 0
    assert main(["bench", "--grid", "tiny", "--no-blur-sweep", "--out", out]) == 0
    assert main(["bench", "--grid", "tiny", "--out", out]) == 0
    assert [g.blur_radii for g in seen] == [(8, 1), (), bench.TINY.blur_radii]
    assert [g.blur_fits for g in seen] == [bench.TINY.blur_fits, (), bench.TINY.blur_fits]
    assert [g.blur_pairs for g in seen] == [bench.TINY.blur_pairs, (), bench.TINY.blur_pairs]


def test_reference_noise_is_measured_from_a_second_set_of_directions():
    """The bench's noise column: the MAE between two references with independent
    directions over sqrt(2) is the MAE of one against the truth (here a reference
    with 16x the rays stands in for it); the standard-error formula overstates it
    for the reference's quasi-random directions."""
    from wgpu_psrao import Renderer, load_scene
    from wgpu_psrao.bench.runner import reference
    from wgpu_psrao.reference_cli import reference_for_renderer

    scene = load_scene(bench.scene_path("default"))
    base = scene.render_settings()
    r = Renderer(scene, base.replace(width=64, height=48))
    ref, mask, noise = reference(r, base, 64, 48, 64)
    fine, _ = reference_for_renderer(r, r.settings, rays=1024, seed=3)
    m = mask.astype(bool)
    truth_mae = float(np.abs(ref.ao[m].astype(np.float64) - fine.ao[m]).mean())
    # the fine reference's own error (about a quarter of the coarse one's) inflates
    # truth_mae a little; a second reference with the same directions would measure 0
    assert 0.75 * truth_mae < noise.measured < 1.1 * truth_mae, (noise, truth_mae)
    assert noise.measured < noise.estimated
    _, _, off = reference(r, base, 64, 48, 64, measure_noise=False)
    assert off.measured == 0.0 and off.estimated == noise.estimated

"""``psrao bench``: the tiny grid end to end, and the analysis helpers."""

from __future__ import annotations

import csv
import json
import math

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
    assert {"ssao", "hbao", "gtao", "alchemy", "rtao"} <= labels
    # steps are swept only where the method reads them
    assert len({c.steps for c in cfgs if c.method == "ssao"}) == 1
    assert len({c.steps for c in cfgs if c.method == "gtao"}) == len(bench.QUICK.steps)
    full = bench.FULL
    assert min(full.samples) == 1 and max(full.samples) == 64
    assert min(full.steps) == 1 and max(full.steps) == 32
    assert len(full.resolutions) >= 2 and len(full.scenes) >= 4
    assert min(full.triangle_counts) <= 1_000 and max(full.triangle_counts) >= 1_000_000


def test_ssim_is_one_for_equal_images_and_lower_otherwise():
    import numpy as np

    rng = np.random.default_rng(0)
    a = rng.uniform(size=(20, 30))
    m = np.ones_like(a, dtype=bool)
    assert bench.ssim_masked(a, a, m) == pytest.approx(1.0)
    assert bench.ssim_masked(a, np.clip(a + rng.normal(0, 0.2, a.shape), 0, 1), m) < 0.9


@pytest.mark.gpu
def test_tiny_bench_end_to_end(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--grid", "tiny", "--out", str(out)]) == 0
    files = {p.name for p in out.iterdir()}
    expected = {"runs.csv", "triangles.csv", "error_vs_time.png", "ao_time_vs_triangles.png"}
    assert expected | {"table.md", "summary.json"} <= files
    for png in ("error_vs_time.png", "ao_time_vs_triangles.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    grid = bench.TINY
    rows = list(csv.DictReader((out / "runs.csv").read_text().splitlines()))
    assert len(rows) == len(bench.configs(grid)) * len(grid.resolutions) * len(grid.scenes)
    assert set(bench.CSV_FIELDS) <= set(rows[0])
    for r in rows:
        for k in ("ao_ms", "sum_pass_ms", "frame_ms", "mae", "rmse", "p95", "ssim"):
            assert math.isfinite(float(r[k])), (k, r)
        # the passes' sum is inside the wall clock of the render() call
        assert float(r["sum_pass_ms"]) <= float(r["frame_ms"]) + 1e-6
        assert float(r["mae"]) <= float(r["rmse"]) + 1e-9
        assert abs(float(r["bias"])) <= float(r["mae"]) + 1e-9
        assert 0 < int(r["pixels"]) <= int(r["width"]) * int(r["height"])
        assert int(r["frames"]) >= 5

    tri = list(csv.DictReader((out / "triangles.csv").read_text().splitlines()))
    assert {int(r["triangles"]) for r in tri} == {968, 4050}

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
            ok = [float(r["sum_pass_ms"]) for r in sel if float(r["mae"]) <= 0.05]
            c = cell["cheapest_0.05"]
            assert (c is None) == (not ok)
            if c:
                assert c["ms"] == pytest.approx(min(ok), rel=1e-4)
    assert "bench [" in capsys.readouterr().err  # the progress bar


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["bench", "--scenes", "nope", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--methods", "ssao,xyz", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--budget-ms", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--scenes" in err and "--methods" in err

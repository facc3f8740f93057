"""The benchmark scripts' bad input: exit status 2 and one line naming the flag, before
any table or render (the standard every command line here keeps)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

CASES = [
    ("in_turn.py", ["method=psrao", "--size", "192"], "--size"),
    ("shader_variants.py", [str(BENCHMARKS), "--size", "axb"], "--size"),
    ("pass_floor.py", ["--sizes", "16x12"], "--sizes"),
    ("back_pass.py", ["--size", "0x72"], "--size"),
    ("store_pass.py", ["--size", "x"], "--size"),
    ("hidden_hits.py", ["--size", "96x"], "--size"),
    ("adaptive.py", ["--directions", "4,x"], "--directions"),
    ("blur.py", ["--radii", ""], "--radii"),
    ("noise.py", ["--samples", "1.5"], "--samples"),
    ("thickness.py", ["--thickness", "thin"], "--thickness"),
    ("front_gaps.py", ["no_such_runs.csv"], "no_such_runs.csv"),
    ("front_gaps.py", ["x.csv", "--without-blur-radii", "3,a"], "--without-blur-radii"),
    ("half_res.py", ["no_such_runs.csv"], "no_such_runs.csv"),
    ("compare_runs.py", ["no_such_old.csv", "x.csv"], "no_such_old.csv"),
]


@pytest.mark.parametrize(("script", "args", "flag"), CASES, ids=[c[0] for c in CASES])
def test_bad_flag_is_one_line_and_exit_2(script, args, flag):
    proc = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"{script}: error:"), proc.stderr
    assert flag in lines[0]
    assert proc.stdout == ""  # nothing measured, no table begun


def test_missing_bunny_is_said_not_dropped_silently(monkeypatch, capsys, tmp_path):
    # in_turn.py --scenes bunny printed an empty table where the mesh was missing
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import common

    monkeypatch.setattr(common, "BUNNY", tmp_path / "no_bunny.obj")
    assert common.scene_names("default,bunny") == ["default"]
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("scene bunny skipped:")
    assert "glmark2-data" in err[0]
    assert common.scene_names("default,thin") == ["default", "thin"]
    assert capsys.readouterr().err == ""


def test_in_turn_passes_lists_every_pass_after_the_table():
    proc = subprocess.run(
        [
            sys.executable,
            str(BENCHMARKS / "in_turn.py"),
            "method=gtao,storage=triangle-id,samples=1,steps=2",
            "--scenes",
            "open",
            "--size",
            "32x24",
            "--rounds",
            "1",
            "--frames",
            "1",
            "--rays",
            "16",
            "--passes",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    table, _, passes = proc.stdout.partition("\nPasses, ms")
    assert table.splitlines()[-1].startswith("| open | method=gtao")  # the table unbroken
    line = passes.strip().splitlines()[-1]
    assert line.startswith("- open, method=gtao")
    for name in ("triangle", "surface", "ao", "blur_x", "blur_y"):
        assert f"{name} " in line


def test_compare_runs_reads_a_run_against_itself(tmp_path):
    """Two copies of one run: every configuration pairs, every MAE ratio is 1."""
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).parent.parent
    rows = (here / "docs" / "figures" / "bench_runs_full.csv").read_text().splitlines()
    small = tmp_path / "run.csv"
    small.write_text("\n".join(rows[:400]) + "\n")
    proc = subprocess.run(
        [sys.executable, str(here / "benchmarks" / "compare_runs.py"), str(small), str(small)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].endswith("with the same MAE")
    n, same = lines[0].split()[0], lines[0].split()[-5]
    assert n == same and int(n) > 0
    assert all(": 1.000 (1.000-1.000)" in line for line in lines if line.startswith("- "))

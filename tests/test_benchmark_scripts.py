"""The benchmark scripts' bad input: exit status 2 and one line naming the flag, before
any table or render (the standard every command line here keeps)."""

from __future__ import annotations

import csv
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
    ("front_gaps.py", ["x.csv", "--drop", "ao_resolution"], "--drop"),
    ("half_res.py", ["no_such_runs.csv"], "no_such_runs.csv"),
    ("compare_runs.py", ["no_such_old.csv", "x.csv"], "no_such_old.csv"),
    ("decide_fronts.py", ["no_such_runs.csv"], "no_such_runs.csv"),
    ("decide_fronts.py", ["x.csv", "--rounds", "0"], "--rounds"),
    ("upsample_floor.py", ["--size", "1x"], "--size"),
    ("upsample_floor.py", ["--rays", "many"], "--rays"),
    ("transfer.py", ["x.csv", "--rounds", "0"], "--rounds"),
    ("transfer.py", ["no_such_runs.csv"], "no_such_runs.csv"),
    ("estimators.py", ["--from", "no_such_runs.csv"], "no_such_runs.csv"),
    ("estimators.py", ["--out", "x", "--size", "9"], "--size"),
    ("estimators.py", ["--out", "x", "--rounds", "0"], "--rounds"),
    ("estimators.py", [], "--out"),
    ("estimators.py", ["--out", "x", "--storages", "packed32,packed12"], "--storages"),
    ("estimators.py", ["--out", "x", "--storages", ""], "--storages"),
    ("slice_skip.py", ["--size", "0x48"], "--size"),
    ("slice_skip.py", ["--levels", "two"], "--levels"),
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


def _committed_rows(keep):
    """The committed run's rows at 192x144 that ``keep`` takes, pooled as the report pools."""
    from wgpu_psrao.bench import fronts, report

    path = Path(__file__).parent.parent / "docs" / "figures" / "bench_runs_full.csv"
    rows = [r for r in report.read_csv(path) if r["width"] == 192 and keep(r)]
    return fronts.pooled(rows)


def test_front_gaps_sides_are_the_reports_checks(monkeypatch):
    """front_gaps.check_sides (what front_gaps.py and decide_fronts.py read) gives the
    verdicts of the report's own checks (checks.layer_checks, checks.thin_check)."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from front_gaps import front_checks

    from wgpu_psrao.bench import checks

    rows = _committed_rows(lambda r: r["samples"] <= 2)
    ours = front_checks(rows)
    layers = checks.layer_checks(rows, budget=0.0)
    theirs = {"issue 11, default: two layers <= 0.5 x GTAO": layers["default_half_gtao"]}
    for scene, by_peer in layers["fronts"].items():
        for peer, c in by_peer.items():
            theirs[f"issue 11, {scene}: two layers <= {peer}"] = c
    theirs["issue 10, thin: hierarchical <= 0.5 x the best peer"] = checks.thin_check(rows, 0.0)[
        "fronts"
    ]
    assert set(theirs) <= set(ours)
    for name, c in theirs.items():
        assert ours[name][0]["above"] == c["above"], name
    assert any(c["above"] for c in theirs.values())  # the comparison is not of empty lists


def test_decide_fronts_settings_of_every_label(monkeypatch):
    """Every label of the committed run is rendered again as itself: its configuration
    and its blur (decide_fronts.settings_of_row raises where a label does not parse)."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from decide_fronts import settings_of_row

    from wgpu_psrao.settings import Settings

    seen = {}
    for r in _committed_rows(lambda r: True):
        seen.setdefault((r["method"], r["adaptive"], r["blur_radius"] == ""), r)
    assert len(seen) > 20
    for r in seen.values():
        s = settings_of_row(Settings(), r)
        assert (s.width, s.height, s.samples) == (r["width"], r["height"], r["samples"])
        assert s.adaptive == (r["adaptive"] in (1, True))
        assert s.blur == (r["blur_radius"] != "")
        if s.blur:
            assert (s.blur_radius, s.blur_fit) == (r["blur_radius"], r["blur_fit"])
        if r["steps"] != "":
            assert s.steps == r["steps"]


def test_decide_fronts_members_and_verdicts(monkeypatch):
    """The members of a span are the fronts' rows in it under each timing and the
    carry-in before it; a budget is decided only where the rounds' spread agrees."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from decide_fronts import members, verdicts

    def row(t, lo, hi, mae, name):
        return {
            "scene": "s", "method": name, "mae": mae,
            "sum_pass_min_ms": lo, "sum_pass_ms": t, "sum_pass_max_ms": hi,
        }  # fmt: skip

    side = [
        row(10, 9, 11, 0.05, "a"),  # before the span: the carry-in
        row(20, 15, 25, 0.03, "b"),  # on the front in the span
        row(22, 21, 23, 0.04, "c"),  # dominated by b at every timing but b's slowest
        row(40, 39, 41, 0.01, "d"),  # after the span
    ]
    got = {r["method"]: r["carry"] for r in members(side, 12, 30)}
    assert got == {"a": True, "b": False, "c": False}
    ours = [row(10, 9, 11, 0.02, "o")]
    peer = [row(10, 9, 11, 0.03, "p"), row(20, 19, 21, 0.01, "q")]
    # 10 ms: ours at its slowest has no frame there, the peer at its fastest has;
    # 21.5: the peer's 0.01 within it even at its slowest; 20: only at its fastest;
    # 11: ours 0.02 at or below the peer's 0.03 at every timing
    got = verdicts(ours, peer, 1.0, [10.0, 21.5, 20.0, 11.0])
    assert got == ["contested", "above", "contested", "below"]


def test_transfer_picks_each_familys_front_once(monkeypatch):
    """transfer.py renders the fronts' members of every family on every source scene,
    a configuration on two scenes' fronts once, and no dominated one."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from transfer import families, picked

    def row(scene, method, samples, t, mae, **extra):
        return {
            "scene": scene, "width": 192, "height": 144, "method": method, "storage": "",
            "bits": "", "march": extra.get("march", ""), "layers": extra.get("layers", ""),
            "adaptive": "", "back_resolution": "", "ao_resolution": "", "samples": samples,
            "steps": 8, "blur_radius": 4, "blur_fit": "line", "sum_pass_ms": t, "mae": mae,
        }  # fmt: skip

    two = dict(march="linear", layers=2)
    rows = [
        row("a", "psrao+back/float", 1, 10.0, 0.05, **two),
        row("a", "psrao+back/float", 2, 12.0, 0.06, **two),  # dominated on a
        row("a", "psrao+back/float", 4, 20.0, 0.02, **two),
        row("a", "gtao", 1, 5.0, 0.08),
        row("b", "gtao", 1, 6.0, 0.09),  # the same configuration on b's front
        row("b", "gtao", 2, 7.0, 0.10),  # dominated on b
        row("b", "vbao", 1, 6.0, 0.04),
    ]
    fam = families([r for r in rows if r["scene"] == "a"])
    assert len(fam["psrao two layers"]) == 3 and fam["vbao"] == [] and len(fam["gtao"]) == 1
    got = sorted((r["method"], r["samples"]) for r in picked(rows, ["a", "b"]))
    assert got == [("gtao", 1), ("psrao+back/float", 1), ("psrao+back/float", 4), ("vbao", 1)]
    with pytest.raises(Exception, match="--from"):
        picked(rows, ["c"])


def test_front_gaps_drops_rows_holding_every_value(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from front_gaps import dropped, parse_drop

    from wgpu_psrao.errors import PsraoError

    rows = [
        {"method": "gtao", "ao_resolution": "half", "back_resolution": ""},
        {"method": "vbao+back", "ao_resolution": "half", "back_resolution": "half"},
        {"method": "vbao+back", "ao_resolution": "", "back_resolution": "half"},
        {"method": "psrao+back/float", "ao_resolution": "", "back_resolution": "full"},
    ]
    both = parse_drop("ao_resolution=half,back_resolution=half")
    assert both == {"ao_resolution": "half", "back_resolution": "half"}
    assert [r["method"] for r in dropped(rows, [both])] == [
        "gtao", "vbao+back", "psrao+back/float",
    ]  # fmt: skip
    assert len(dropped(rows, [both, {"method": "gtao"}])) == 2
    assert dropped(rows, []) == rows
    with pytest.raises(PsraoError, match="no column"):
        dropped(rows, [{"no_such": "1"}])


def test_estimators_reads_the_committed_run(monkeypatch, capsys):
    """estimators.py --from on its committed run: every check of issue 11 for the rays,
    the slices and both; both (one front over the two) is never above at more budgets
    than the better of the two alone."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import estimators

    path = BENCHMARKS.parent / "docs" / "figures" / "estimators_runs.csv"
    estimators.read(path)
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("- ")]
    assert len(lines) == len(estimators.CHECKS)
    for line in lines:
        words = line.split()
        rays, slices, both = (
            int(words[words.index(k) - 1]) for k in ("(rays)", "(slices)", "(both)")
        )
        assert both <= min(rays, slices), line


def test_estimators_splits_the_checks_by_storage(monkeypatch, capsys, tmp_path):
    """With two storages, the checks for each alone and for all: a second storage whose
    runs are the first's, 1 s slower each, is dominated everywhere, so 'all' counts what
    the first alone counts and the second alone is never better."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import estimators

    path = BENCHMARKS.parent / "docs" / "figures" / "estimators_runs.csv"
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    slow = []
    for r in rows:
        if r["method"].startswith(("psrao+back/packed32", "psrao-s+back/packed32")):
            s = dict(r, method=r["method"].replace("packed32", "triangle-id"))
            s["storage"] = "triangle-id"
            for k in (
                "triangle_ms",
                "sum_pass_ms",
                "sum_pass_min_ms",
                "sum_pass_max_ms",
                "sum_pass_pooled_ms",
            ):
                s[k] = str(float(r[k]) + 1000.0)
            slow.append(s)
    assert slow
    out = tmp_path / "runs.csv"
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows + slow)
    estimators.read(out)
    text = capsys.readouterr().out
    assert "packed32 and triangle-id" in text.splitlines()[0]
    table = [x for x in text.splitlines() if x.startswith("| ") and " x " in x]
    assert len(table) == len(estimators.CHECKS)
    for line in table:
        cells = [c.strip() for c in line.strip("|").split("|")]
        first, second, both = ([int(v) for v in c.split(" / ")] for c in cells[2:5])
        assert both == first, line
        assert all(b >= a for a, b in zip(first, second, strict=True)), line

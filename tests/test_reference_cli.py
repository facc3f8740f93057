"""``psrao reference``: the render export plus the Embree ground truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wgpu_psrao.bench import scene_path
from wgpu_psrao.cli import main

pytestmark = pytest.mark.gpu


def test_reference_export(tmp_path, capsys):
    out = tmp_path / "ref"
    args = ["reference", str(scene_path("thin")), "--width", "32", "--height", "24"]
    rc = main([*args, "--rays", "64", "--method", "gtao", "--export", str(out)])
    assert rc == 0
    names = {p.name for p in out.iterdir()}
    expected = {"ao.npy", "mask.npy", "position.npy", "normal.npy", "meta.json"}
    assert expected | {"reference_ao.npy", "reference_stderr.npy"} <= names
    ref = np.load(out / "reference_ao.npy")
    se = np.load(out / "reference_stderr.npy")
    mask = np.load(out / "mask.npy")
    assert ref.shape == se.shape == mask.shape == (24, 32)
    assert ref.dtype == np.float32 and se.dtype == np.float32
    assert mask.any() and np.all(ref[~mask] == 1.0) and np.all(se[~mask] == 0.0)
    assert np.all((ref >= 0) & (ref <= 1))
    # binomial standard error of a mean of 64 rays
    np.testing.assert_allclose(se[mask], np.sqrt(ref[mask] * (1 - ref[mask]) / 63), atol=1e-5)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["settings"]["method"] == "gtao"
    r = meta["reference"]
    assert r["rays"] == 64 and r["pixels"] == int(mask.sum())
    # psrao's offset per pixel: its own packing box's (the largest is self_offset)
    box_offsets = [b["self_offset"] for b in meta["packing_boxes"]]
    assert r["offset_min"] >= min(box_offsets) > 0
    assert max(box_offsets) == pytest.approx(meta["self_offset"], rel=1e-6)
    assert 0 < r["stderr_mean"] <= r["stderr_max"] <= 0.5 / np.sqrt(63) + 1e-6
    assert r["render_error"]["mae"] >= 0
    text = capsys.readouterr().out
    assert "Monte Carlo error" in text and "MAE" in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--rays", "1"], "--rays"),
        (["--rays", "many"], "--rays"),
        (["--radius", "-1"], "--radius"),
    ],
)
def test_bad_input_exits_2(tmp_path, capsys, extra, message):
    rc = main(
        ["reference", "--width", "16", "--height", "12", *extra, "--export", str(tmp_path / "o")]
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_missing_export_and_file_as_dir(tmp_path, capsys):
    assert main(["reference", "--width", "16", "--height", "12"]) == 2
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reference", "--width", "16", "--height", "12", "--export", str(f)]) == 2
    assert "--export" in capsys.readouterr().err

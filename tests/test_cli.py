"""The command line: outputs, export layout, and bad input (exit 2, one line, nothing written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wgpu_psrao.cli import main

SMALL = ["--width", "64", "--height", "48", "--samples", "4", "--steps", "4"]


@pytest.mark.gpu
def test_render_writes_png_and_exact_export(tmp_path, capsys):
    out, exp = tmp_path / "a.png", tmp_path / "exp"
    assert main(["render", "-o", str(out), "--export", str(exp), *SMALL]) == 0
    text = capsys.readouterr().out
    assert str(out) in text and "ao" in text and " ms" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    names = sorted(p.name for p in exp.iterdir())
    assert names == sorted(
        [
            "ao.npy",
            "ao_blurred.npy",
            "mask.npy",
            "position.npy",
            "normal.npy",
            "shading_normal.npy",
            "meta.json",
        ]
    )
    ao, mask = np.load(exp / "ao.npy"), np.load(exp / "mask.npy")
    pos, nrm = np.load(exp / "position.npy"), np.load(exp / "normal.npy")
    assert ao.shape == (48, 64) and ao.dtype == np.float32
    assert mask.dtype == np.bool_ and pos.shape == (48, 64, 3) and pos.dtype == np.float32
    assert 0.0 <= ao.min() and ao.max() <= 1.0
    assert np.allclose(np.linalg.norm(nrm[mask], axis=-1), 1.0, atol=1e-5)
    meta = json.loads((exp / "meta.json").read_text())
    for key in (
        "width",
        "height",
        "camera",
        "view_matrix",
        "projection_matrix",
        "settings",
        "timings_ms",
    ):
        assert key in meta
    assert set(meta["timings_ms"]) == {"triangle", "surface", "ao", "blur_x", "blur_y", "composite"}
    assert meta["triangle_count"] > 1000 and meta["settings"]["samples"] == 4
    assert meta["adapter"]["backend_type"]
    assert sorted(meta["files"]) == names
    assert meta["accumulate"] == {"frames": 1, "directions_per_pixel": 4}
    # the shading normal: unit, on the camera's side like the geometric one, close to it
    sn = np.load(exp / "shading_normal.npy")
    assert sn.shape == (48, 64, 3) and sn.dtype == np.float32
    assert np.allclose(np.linalg.norm(sn[mask], axis=-1), 1.0, atol=1e-3)
    assert np.all(sn[~mask] == 0) and np.all(np.sum(sn[mask] * nrm[mask], axis=-1) > 0.5)
    # the camera in meta reproduces the exported positions: they face the camera
    eye = np.array(meta["camera"]["eye"])
    assert np.all(np.sum((pos[mask] - eye) * nrm[mask], axis=-1) < 0)


@pytest.mark.gpu
def test_export_without_blur_has_no_blurred_file(tmp_path):
    exp = tmp_path / "exp"
    assert main(["render", "--export", str(exp), "--no-blur", *SMALL]) == 0
    assert not (exp / "ao_blurred.npy").exists() and (exp / "ao.npy").exists()


@pytest.mark.gpu
def test_iterations_view_exports_the_marchs_iterations_per_direction(tmp_path):
    exp = tmp_path / "exp"
    args = ["render", "-o", str(tmp_path / "i.png"), "--march", "hierarchical", *SMALL]
    assert main([*args, "--steps", "64", "--view", "iterations", "--export", str(exp)]) == 0
    it, mask = np.load(exp / "iterations.npy"), np.load(exp / "mask.npy")
    meta = json.loads((exp / "meta.json").read_text())
    assert "iterations.npy" in meta["files"] and it.shape == mask.shape and it.dtype == np.float32
    assert np.all(it[~mask] == 0) and it[mask].min() >= 0 and it[mask].mean() > 1
    # each pixel's mean over its 4 directions: the largest sum is what the pass's atomic
    # maximum counted, and no direction's mean passes the cap
    march = meta["march"]
    assert round(float((it * 4).max())) == march["max_iterations_per_pixel"]
    assert it.max() <= march["cap"] == 64
    # the file follows the view, like every export
    again = tmp_path / "again"
    assert main([*args, "--export", str(again)]) == 0
    assert not (again / "iterations.npy").exists()


@pytest.mark.parametrize(
    "args, culprit",
    [
        (["--samples", "0"], "--samples"),
        (["--samples", "abc"], "--samples"),
        (["--bits", "20,10,10"], "--bits"),
        (["--bits", "0,16,16"], "--bits"),
        (["--bits", "11,11"], "--bits"),
        (["--radius", "-1"], "--radius"),
        (["--radius", "nan"], "--radius"),
        (["--storage", "half"], "--storage"),
        (["--falloff", "cubic"], "--falloff"),
        (["--view", "colour"], "--view"),
        (["--width", "0"], "--width"),
        (["--width", "99999999"], "(got 99999999)"),  # the integer as given, not 1e+08
        (["--frobnicate"], "frobnicate"),
        (["--estimator", "beams"], "--estimator"),
        (["--estimator", "slices", "--march", "hierarchical"], "--march"),
        (["--estimator", "slices", "--falloff", "linear"], "--falloff"),
        (["--estimator", "slices", "--layers", "3"], "--layers"),
        (["--estimator", "slices", "--adaptive"], "--adaptive"),
    ],
)
def test_bad_flags_exit_2_and_keep_existing_output(tmp_path, capsys, args, culprit):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    assert main(["render", "-o", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0], err
    assert out.read_bytes() == b"precious"


@pytest.mark.parametrize(
    "content, culprit",
    [
        ("[camera\n", "TOML syntax"),
        ("[camera]\neye=[0,0,0]\ntarget=[0,0,0]\n[[mesh]]\nprimitive='box'\n", "target"),
        ("[camera]\nfov_y = 200\n[[mesh]]\nprimitive='box'\n", "fov_y"),
        ("[camera]\nup=[0,0,-1]\neye=[0,0,3]\n[[mesh]]\nprimitive='box'\n", "up"),
        ("[camera]\n[[mesh]]\nprimitive='box'\ncolour=1\n", "colour"),
        ("[camera]\n[[mesh]]\nprimitive='blob'\n", "primitive"),
        ("[camera]\n[[mesh]]\npath='missing.obj'\n", "file not found"),
        ("[camera]\nbogus=1\n[[mesh]]\nprimitive='box'\n", "bogus"),
        ("[camera]\n", "mesh"),
        ("effects=['glow']\n[camera]\n[[mesh]]\nprimitive='box'\n", "glow"),
        ("[settings]\nsamples=-3\n[camera]\n[[mesh]]\nprimitive='box'\n", "samples"),
    ],
)
def test_bad_scene_exit_2(tmp_path, capsys, content, culprit):
    scene = tmp_path / "s.toml"
    scene.write_text(content)
    assert main(["render", str(scene), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0] and "s.toml" in err[0], err
    assert not (tmp_path / "x.png").exists()


def test_bad_output_paths(tmp_path, capsys):
    assert main(["render", "-o", str(tmp_path / "nodir" / "x.png")]) == 2
    assert main(["render", "-o", str(tmp_path / "x.jpg")]) == 2
    assert main(["render", "-o", str(tmp_path)]) == 2
    assert main(["render"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 4 and all(line.startswith("psrao: error:") for line in lines)


def test_outputs_are_written_all_or_nothing(tmp_path):
    """A run's outputs are staged together: where its export directory cannot be made
    (here its parent is a file, so the staging directory fails), the PNG beside it
    keeps its old bytes, the export is not there, and no temporary file is left."""
    from wgpu_psrao.errors import PsraoError
    from wgpu_psrao.export import write_outputs

    png = tmp_path / "keep.png"
    png.write_bytes(b"precious")
    blocker = tmp_path / "file"
    blocker.write_bytes(b"")
    bad = blocker / "exp"
    with pytest.raises(PsraoError, match="exp: cannot write"):
        write_outputs(files={png: b"new"}, directories={bad: {"ao.npy": b"x"}})
    assert png.read_bytes() == b"precious"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["file", "keep.png"]
    # and where both can be written, both are
    good = tmp_path / "exp"
    write_outputs(files={png: b"new"}, directories={good: {"ao.npy": b"x"}})
    assert png.read_bytes() == b"new" and (good / "ao.npy").read_bytes() == b"x"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["exp", "file", "keep.png"]


@pytest.mark.gpu
@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_render_whose_export_cannot_be_made_keeps_the_png(tmp_path, capsys):
    """An export directory that passes the checks before the render (as root, /proc
    reads as writable) but cannot be made: exit 2 with one line naming it, and the
    existing PNG is untouched (the run wrote the PNG first and then failed with a
    traceback before write_outputs)."""
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    code = main(["render", "-o", str(out), "--export", "/proc/psrao-export", *SMALL])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "/proc/psrao-export" in err[0], err
    assert out.read_bytes() == b"precious"


@pytest.mark.gpu
def test_module_entry_point(tmp_path):
    out = tmp_path / "m.png"
    proc = subprocess.run(
        [sys.executable, "-m", "wgpu_psrao", "render", "-o", str(out), *SMALL],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.exists() and "Traceback" not in proc.stderr


def test_written_files_get_the_mode_open_gives(tmp_path):
    """An atomic write (staged through mkstemp, which makes files 0600) leaves the
    output as readable as a plain open() would: 0666 less the umask."""
    import os

    from wgpu_psrao.export import atomic_write_bytes

    out = tmp_path / "a.png"
    atomic_write_bytes(out, b"x")
    plain = tmp_path / "b.png"
    plain.write_bytes(b"x")
    assert out.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777
    old = os.umask(0o027)
    try:
        atomic_write_bytes(out, b"y")
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o640 and out.read_bytes() == b"y"

"""The wheel ships every subpackage and every shader and scene file."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_is_listed():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    dirs = {cfg["package-dir"].get(p, p.replace(".", "/")) for p in listed}
    found = {
        "wgpu_psrao." + ".".join(p.parent.relative_to(ROOT / "wgpu_psrao").parts)
        for p in (ROOT / "wgpu_psrao").rglob("__init__.py")
        if p.parent != ROOT / "wgpu_psrao"
    }
    # and the shader folders by role, which hold no __init__.py
    shader_dirs = {p.parent.name for p in (ROOT / "wgsl").glob("*/*.wgsl")}
    found |= {"wgpu_psrao.wgsl." + d for d in shader_dirs}
    assert found <= listed, f"subpackages missing from pyproject: {sorted(found - listed)}"
    assert {"wgsl", "app"} <= dirs
    data = cfg["package-data"]
    assert data["wgpu_psrao.wgsl"] == ["*/*.wgsl"] and data["wgpu_psrao.scenes"] == ["*.toml"]
    # the pattern reaches every shader: all live one folder deep, none at the top
    assert not list((ROOT / "wgsl").glob("*.wgsl"))
    assert list((ROOT / "wgsl").rglob("*.wgsl")) == list((ROOT / "wgsl").glob("*/*.wgsl"))


def test_shader_names_are_unique_and_all_found():
    from wgpu_psrao.shaders import shader_files

    on_disk = sorted(p.name for p in (ROOT / "wgsl").rglob("*.wgsl"))
    assert sorted(shader_files()) == on_disk and len(set(on_disk)) == len(on_disk)

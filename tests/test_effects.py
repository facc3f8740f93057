"""Simulate only the effects a scene calls for: passes, pipelines and resources per frame."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from wgpu_psrao import Renderer, Settings, load_scene
from wgpu_psrao.scene import EFFECTS, parse_scene
from wgpu_psrao.shaders import preprocess

pytestmark = pytest.mark.gpu
SIZE = dict(width=48, height=36, samples=4, steps=4)
SUBSETS = [c for n in range(len(EFFECTS) + 1) for c in itertools.combinations(EFFECTS, n)]


def _scene(effects):
    scene = load_scene()
    scene.effects = tuple(effects)
    return scene


def _expected(effects, outputs=("image",)):
    ao = "ao" in effects
    passes = ["triangle", "surface"] + (["ao"] if ao else [])
    passes += ["blur_x", "blur_y"] if ao and "blur" in effects else []
    passes += ["composite"] if "image" in outputs else []
    # with AO the raster writes the ids and the surface pass the packed storage from
    # them (--store-pass resolve); without AO the ids are a visibility buffer
    storage = ["tri_packed", "tri_id"] if ao else ["tri_id"]
    textures = {"depth", *storage, "position", "normal"}
    textures |= {"ao"} if ao else set()
    textures |= {"ao_tmp", "ao_blurred"} if ao and "blur" in effects else set()
    textures |= {"color"} if "image" in outputs else set()
    # smooth shading: the triangle pass's shading-normal target from the corner normals
    textures |= {"shading_normal", "corner_normals"} if "shading" in effects else set()
    return passes, textures


@pytest.mark.parametrize("effects", SUBSETS, ids=lambda e: "+".join(e) or "none")
def test_each_subset_runs_and_holds_exactly_what_it_needs(effects):
    r = Renderer(_scene(effects), Settings(**SIZE))
    frame = r.render()
    passes, textures = _expected(effects)
    assert frame.passes == passes
    held = {
        n for n in r.res.items if n not in ("frame", "sync", "positions", "indices", "timestamps")
    }
    assert held == textures
    assert set(frame.timings_ms) == set(passes)
    assert {k[0] for k in r._pipelines} == set(passes)  # one pipeline per pass, no others
    assert frame.gpu_memory_bytes == r.res.bytes() and sum(frame.gpu_memory_bytes.values()) > 0
    composite = next(k for k in r._pipelines if k[0] == "composite")
    assert dict(composite[2])["SHADING"] == int("shading" in effects)
    assert dict(composite[2])["READS_AO"] == int("ao" in effects)


def test_ao_only_export_runs_no_composite_and_matches_the_full_frame():
    full = Renderer(_scene(EFFECTS), Settings(**SIZE))
    full.render(outputs=("image", "ao", "surface"))
    only = Renderer(_scene(("ao",)), Settings(**SIZE))
    frame = only.render(outputs=("ao", "surface"))
    assert frame.passes == ["triangle", "surface", "ao"]
    assert "color" not in only.res and "ao_blurred" not in only.res
    assert np.array_equal(only.ao(), full.ao())  # bit-identical


def test_shading_only_creates_no_ao_resources():
    r = Renderer(_scene(("shading",)), Settings(**SIZE))
    r.render(outputs=("image", "surface"))
    for name in ("ao", "ao_tmp", "ao_blurred", "tri_packed", "tri_v0", "tri_v1", "tri_v2"):
        assert name not in r.res
    assert not any(k[0] == "ao" for k in r._pipelines)
    # its image is shaded geometry: not flat
    img = r.image()[..., :3].astype(float)
    assert img.std() > 5


def test_debug_view_adds_only_what_it_reads():
    r = Renderer(_scene(EFFECTS), Settings(**SIZE, view="normal"))
    assert r.render().passes == ["triangle", "surface", "composite"]
    assert "ao" not in r.res
    r.render(settings=r.settings.replace(view="final"))
    assert "ao" in r.res  # now the view reads it
    r.render(settings=r.settings.replace(view="ids"))
    assert "ao" not in r.res  # released again: the frame holds what it needs


def test_scene_effects_key_is_validated():
    base = {"camera": {}, "mesh": [{"primitive": "box"}]}
    assert parse_scene({**base, "effects": ["ao"]}, "s.toml", None).effects == ("ao",)
    assert parse_scene(base, "s.toml", None).effects == EFFECTS
    with pytest.raises(Exception, match="effects"):
        parse_scene({**base, "effects": ["ao", "ao"]}, "s.toml", None)


def test_unused_code_is_not_in_the_pipeline():
    plain = preprocess("composite_pass.wgsl", {"READS_NORMAL": 1, "VIEW_FINAL": 1, "SHADING": 0})
    assert "lambert" not in plain.code and "in_ao" not in plain.code
    shaded = preprocess(
        "composite_pass.wgsl", {"READS_NORMAL": 1, "READS_AO": 1, "VIEW_FINAL": 1, "SHADING": 1}
    )
    assert "lambert" in shaded.code and "in_ao" in shaded.code
    ao = preprocess("ao_pass.wgsl", {"STORAGE": "triangle_id"}).code
    assert "ps_tri_packed" not in ao and "ps_unpack_vertex" not in ao

"""Which pass writes the triangle storage (``--store-pass``): the triangle pass's fragment
stage (the thesis) or the surface pass from the raster's triangle ids (resolve). The
two must store the same words, so every later pass sees the same frame."""

from __future__ import annotations

import numpy as np
import pytest
from robust_common import gpu

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.frame import BACK, make_plan, pass_writes
from wgpu_psrao.passes.triangle import TARGETS
from wgpu_psrao.settings import Settings

pytestmark = gpu


def stored_frame(r: Renderer, s: Settings) -> dict[str, np.ndarray]:
    """Every texture the storage, the surface and the back layer leave, and the AO."""
    f = r.render(settings=s, outputs=("ao",))
    names = [n for n, _ in TARGETS[s.storage]] + ["position", "normal"]
    if s.layers == 2:
        names += [BACK + n for n, _ in TARGETS[s.storage]] + ["back_position", "back_normal"]
    out = {n: r.read_texture(n) for n in names}
    out["ao"] = r.ao()
    out["passes"] = np.array(sorted(f.passes))
    return out


@pytest.mark.parametrize("storage", ["packed", "float"])
@pytest.mark.parametrize("back_pass", ["raster", "compute", "fused"])
def test_resolve_stores_what_the_fragment_stage_stores(storage, back_pass):
    # word for word the same storage, planes and AO, front and back layer, whichever
    # back pass (the compute one always resolves; the raster one follows the setting)
    s = Settings(width=80, height=60, samples=4, storage=storage, layers=2, back_pass=back_pass)
    r = Renderer(load_scene(), s)
    frag = stored_frame(r, s.replace(store_pass="fragment"))
    res = stored_frame(r, s.replace(store_pass="resolve"))
    assert frag.keys() == res.keys()
    for name in frag:
        assert np.array_equal(frag[name], res[name]), name
    ids = frag["tri_packed"][..., 3] if storage == "packed" else frag["tri_id"]
    assert (ids > 0).mean() > 0.9 and (frag["ao"] < 0.9).mean() > 0.05  # a frame to compare
    # and back again: switching the setting re-runs what writes the storage
    again = stored_frame(r, s.replace(store_pass="fragment"))
    for name in frag:
        assert np.array_equal(frag[name], again[name]), name


def test_resolve_keeps_the_single_layer_frame_and_the_hierarchical_march():
    s = Settings(width=64, height=48, samples=4, storage="packed", march="hierarchical")
    r = Renderer(load_scene(), s)
    frag = stored_frame(r, s.replace(store_pass="fragment"))
    res = stored_frame(r, s.replace(store_pass="resolve"))
    for name in frag:
        assert np.array_equal(frag[name], res[name]), name


def test_the_raster_writes_the_ids_alone_when_the_surface_pass_resolves():
    base = Settings(width=64, height=48, layers=2, back_pass="raster")
    for storage in ("packed", "float"):
        s = base.replace(storage=storage)
        frag = make_plan(s.replace(store_pass="fragment"), ("ao",), ("ao",), True)
        res = make_plan(s.replace(store_pass="resolve"), ("ao",), ("ao",), True)
        stored = tuple(n for n, _ in TARGETS[storage])
        assert pass_writes("triangle", frag) == ("depth", *stored)
        assert pass_writes("triangle", res) == ("depth", "tri_id")
        assert set(stored) <= set(pass_writes("surface", res))
        assert not set(stored) & set(pass_writes("surface", frag))
        assert pass_writes("back", res) == ("back_depth", "back_tri_id")
        assert {BACK + n for n in stored} <= set(pass_writes("back_surface", res))
        # packed storage gains the id texture the raster writes (4 bytes per pixel)
        assert ("tri_id" in res.textures()) and ("back_tri_id" in res.textures())
        assert ("tri_id" in frag.textures()) == (storage == "float")
        assert res.raster_storage == "triangle-id" and frag.raster_storage == storage
    # the triangle-id storage is its ids either way: nothing to resolve
    s = base.replace(storage="triangle-id")
    assert not make_plan(s, ("ao",), ("ao",), True).resolve
    assert Settings().store_pass == "resolve"


def test_a_bad_store_pass_is_refused_with_one_line():
    from wgpu_psrao.errors import InputError

    with pytest.raises(InputError) as info:
        Settings().replace(store_pass="vertex")
    assert "store_pass" in str(info.value) and "\n" not in str(info.value)

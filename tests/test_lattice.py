"""The rank-1 lattices of ``--directions lattice`` (wgpu_psrao/lattice.py,
wgsl/lib/lib_sequence.wgsl): the lattice, its cell, and the shader against numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robust_common import requires_gpu

from wgpu_psrao.lattice import lattice, points, reduced_basis, sequence


def torus_min_distance(p: np.ndarray) -> float:
    d = p[:, None, :] - p[None, :, :]
    d -= np.round(d)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    return float(r.min())


@pytest.mark.parametrize("n", [*range(1, 70), 100, 127, 256, 1000, 1024])
def test_the_basis_is_a_reduced_basis_of_the_lattice(n):
    lat = lattice(n)
    b1, b2 = lat.b1, lat.b2
    # both vectors are lattice points ((x, y) with y = g x mod n), their cell has area n
    for x, y in (b1, b2):
        assert (y - lat.g * x) % n == 0
    assert abs(b1[0] * b2[1] - b1[1] * b2[0]) == n
    # Lagrange-Gauss reduced: |b1| <= |b2| and |2 b1 . b2| <= |b1|^2
    dot = b1[0] * b2[0] + b1[1] * b2[1]
    assert b1[0] ** 2 + b1[1] ** 2 <= b2[0] ** 2 + b2[1] ** 2
    assert abs(2 * dot) <= b1[0] ** 2 + b1[1] ** 2
    # and b1 is a shortest vector: the points' minimum distance on the torus
    if n > 1:
        assert math.isclose(torus_min_distance(points(lat)), math.hypot(*b1) / n)


@pytest.mark.parametrize("n", [2, 5, 8, 13, 16, 24, 32, 40])
def test_the_generator_has_the_largest_minimum_distance(n):
    # catches: a generator picked by another rule, or a reduction that stops early
    def min_distance(g):
        b1, _ = reduced_basis(n, g)
        return math.hypot(*b1)

    best = max(min_distance(g) for g in range(1, n) if math.gcd(g, n) == 1)
    assert math.isclose(min_distance(lattice(n).g), best)
    lat = lattice(n)
    # one point per column and per row: x = i / n, y = i g / n with g prime to n
    p = points(lat)
    assert np.unique(np.round(p[:, 0] * n)).size == n
    assert np.unique(np.round(p[:, 1] * n)).size == n


@pytest.mark.parametrize("n", [1, 2, 3, 8, 16, 21, 64])
def test_a_shift_within_one_cell_covers_the_square_uniformly(n):
    # The unbiasedness of --directions lattice: point i + a b1 + b b2 over i and
    # (a, b) uniform on [0, 1)^2 is uniform on the square when the parallelogram is a
    # fundamental cell. catches: a basis vector that is not a lattice point (a cell
    # that overlaps its translates and misses parts of the square)
    lat = lattice(n)
    rng = np.random.default_rng(n)
    m = 100_000
    p = sequence(lat, rng.integers(0, n, m), rng.integers(0, 2**32, (2, m), dtype=np.uint64))
    hist, _, _ = np.histogram2d(p[:, 0], p[:, 1], bins=10, range=[[0, 1], [0, 1]])
    expected = len(p) / 100
    chi2 = float(((hist - expected) ** 2 / expected).sum())
    assert chi2 < 160.0, chi2  # 99 degrees of freedom: p ~ 1e-4


def same_set(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether two point sets on the torus are equal (to 1e-6: the shift words keep 24
    bits, and the cell point is rounded apart from the shift), in any order."""
    d = p[:, None, :] - q[None, :, :]
    d -= np.round(d)
    close = np.abs(d).max(-1) < 1e-6
    return bool(close.any(1).all() and close.any(0).all())


@pytest.mark.parametrize("n", [1, 2, 3, 4, 8, 16, 64])
def test_a_pixels_set_is_the_lattice_shifted_by_its_cell_point(n):
    # The shift's two words are the cell coordinates (a, b): the set is the lattice
    # moved by a b1 + b b2, in lattice order. (Read as a shift of the square instead,
    # the interleaved tile's 16 shifts would collide with lattice points: at n = 8
    # the offset (1/2, 1/2) is in both, and a tile's sets overlapped; measured on the
    # default scene, two layers, 8 x 8: 0.0126 against 0.0107.)
    lat = lattice(n)
    rng = np.random.default_rng(n)
    lattice_points = points(lat)
    for _ in range(20):
        shift = rng.integers(0, 2**32, 2, dtype=np.uint64)
        a, b = ((shift >> np.uint64(8)).astype(np.float64) / 2**24).tolist()
        cell = (a * np.array(lat.b1) + b * np.array(lat.b2)) / n
        got = sequence(lat, np.arange(n), shift)
        assert same_set(got, (lattice_points + cell) % 1.0)
        d = got - lattice_points
        d -= d[0]
        assert np.abs(d - np.round(d)).max() < 1e-9


def test_sequence_frames_and_start():
    lat = lattice(16)
    shift = (np.uint64(123456789), np.uint64(987654321))
    first = sequence(lat, np.arange(16), shift)
    # start rotates the order, not the set
    rot = sequence(lat, np.arange(16), shift, start=5)
    np.testing.assert_allclose(rot, np.roll(first, -5, axis=0), atol=1e-12)
    # the next frame is the same lattice at another cell point: every point moved alike
    second = sequence(lat, np.arange(16, 32), shift)
    assert torus_min_distance(np.concatenate([first, second])) > 0.01
    d = (second - first) - np.round(second - first)
    assert np.allclose(d, d[0], atol=1e-9) and np.abs(d[0]).max() > 1e-3


K_LATTICE = """
fn h_kernel(i: u32) {
    let basis = vec4i(bitcast<i32>(h_u(i, 5u)), bitcast<i32>(h_u(i, 6u)),
                      bitcast<i32>(h_u(i, 7u)), bitcast<i32>(h_u(i, 8u)));
    let p = ps_lattice(h_u(i, 0u), vec2u(h_u(i, 1u), h_u(i, 2u)), h_u(i, 3u), h_u(i, 4u),
                       h_u(i, 9u), basis);
    h_put_f(i, 0u, p.x);
    h_put_f(i, 1u, p.y);
}
"""


@pytest.mark.parametrize("n", [1, 2, 3, 4, 8, 16, 64, 1000])
@pytest.mark.gpu
@requires_gpu
def test_the_shader_lattice_matches_numpy(n):
    import gpu_harness as H

    lat = lattice(n)
    rng = np.random.default_rng(n)
    m = 4096
    j = rng.integers(0, 64 * n, m).astype(np.uint32)
    shift = rng.integers(0, 2**32, (2, m), dtype=np.uint64).astype(np.uint32)
    start = rng.integers(0, n, m).astype(np.uint32)
    cols = [j, shift[0], shift[1], start, np.full(m, n, np.uint32)]
    cols += [np.full(m, v, np.int32).view(np.uint32) for v in (*lat.b1, *lat.b2)]
    cols.append(np.full(m, lat.g, np.uint32))
    out = H.f32(H.run_lib("lib_sequence.wgsl", K_LATTICE, np.stack(cols, 1), 2))
    want = np.stack([sequence(lat, j[q], shift[:, q], start[q]) for q in range(m)])
    d = out.astype(np.float64) - want
    d -= np.round(d)  # on the torus: 1 - 1e-8 and 0 are neighbours
    assert np.abs(d).max() < 4e-6
    assert np.all(out >= 0.0) and np.all(out < 1.0)


SMALL = dict(width=64, height=48, samples=8, storage="float", blur=False, guard_band=0)


@pytest.mark.gpu
@requires_gpu
def test_auto_directions_keep_r2_for_the_thesis_march_only(tmp_path, capsys):
    import json

    from wgpu_psrao import Renderer, load_scene
    from wgpu_psrao.cli import main
    from wgpu_psrao.settings import Settings

    assert Settings().directions == "auto" and Settings().effective_directions == "r2"
    assert Settings(march="hierarchical").effective_directions == "lattice"
    assert Settings(method="rtao").effective_directions == "lattice"
    assert Settings(directions="r2", march="hierarchical").effective_directions == "r2"
    # the layered linear march is not the thesis' march
    assert Settings(layers=2).effective_directions == "lattice"
    assert Settings(layers=3, samples=2).effective_directions == "r2"
    # below four directions auto keeps R2 (two lattice points pair badly); asked for,
    # the lattice is the lattice
    assert Settings(march="hierarchical", samples=2).effective_directions == "r2"
    assert Settings(march="hierarchical", samples=4).effective_directions == "lattice"
    assert Settings(directions="lattice", samples=2).effective_directions == "lattice"

    def ao(**kw):
        s = Settings(**SMALL, **kw)
        r = Renderer(load_scene(), s)
        r.render(settings=s, outputs=("ao",))
        assert r.plan(outputs=("ao",)).directions == s.effective_directions
        return r.ao().copy()

    # the thesis' march: auto is R2 bit for bit; the lattice is another set
    linear = ao()
    assert np.array_equal(linear, ao(directions="r2"))
    assert not np.array_equal(linear, ao(directions="lattice"))
    hier = ao(march="hierarchical")
    assert np.array_equal(hier, ao(march="hierarchical", directions="lattice"))
    assert not np.array_equal(hier, ao(march="hierarchical", directions="r2"))
    back = ao(layers=2)
    assert np.array_equal(back, ao(layers=2, directions="lattice"))
    assert not np.array_equal(back, ao(layers=2, directions="r2"))
    # the slice methods read no direction set
    assert np.array_equal(ao(method="gtao"), ao(method="gtao", directions="r2"))

    out = tmp_path / "x"
    args = ["render", "-o", str(tmp_path / "a.png"), "--width", "48", "--height", "36"]
    assert main([*args, "--directions", "lattice", "--export", str(out)]) == 0
    meta = json.loads((out / "meta.json").read_text())
    lat = lattice(Settings().samples)
    assert meta["settings"]["directions"] == "lattice"
    assert meta["directions"] == {
        "set": "lattice",
        "points": lat.n,
        "g": lat.g,
        "b1": list(lat.b1),
        "b2": list(lat.b2),
    }
    capsys.readouterr()
    assert main([*args, "--directions", "sobol"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--directions" in err[0]

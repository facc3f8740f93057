"""ps_onb (the revised Duff et al. 2017 frame) at the poles and the known bad vectors."""

from __future__ import annotations

import gpu_harness as H
import numerics_ref as ref
import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from robust_common import FAST, gpu, unit_vectors

pytestmark = gpu

# Orthonormality of a float32 frame: a few roundings of unit-size terms.
TOL = 16 * ref.EPS32

KNOWN = np.array(
    [
        [0, 0, 1],
        [0, 0, -1],
        [0.00038527316, 0.00038460016, -0.99999988079],  # Frisvad's bad case (robustness.md)
        [1, 0, 0],
        [-1, 0, 0],
        [0, 1, 0],
        [0, -1, 0],
        [0.6, 0.8, 0],  # n.z = 0: sign(0) = 0 would give -1/0
        [1e-20, 0, -1],
        [-1e-20, 1e-20, -1],
        [0, 1e-7, -1],
    ],
    np.float64,
)


def frame_error(n, swap=None):
    n32 = (n / np.linalg.norm(n, axis=1, keepdims=True)).astype(np.float32)
    m = H.onb(n32, swap=swap).astype(np.float64)
    err = ref.frame_errors(m, n32.astype(np.float64))
    # tangent frame error relative to the input's own deviation from unit length
    dev = np.abs(np.linalg.norm(n32.astype(np.float64), axis=1) - 1)
    return np.where(np.isfinite(err), err, np.inf) - 4 * dev


def test_frame_at_poles_and_known_bad_vectors():
    # catches: Frisvad 2012 (8.5e-2 at the known vector) and Duff with sign() (inf at z = 0)
    err = frame_error(KNOWN)
    assert np.all(err <= TOL), dict(zip(map(tuple, KNOWN), err, strict=True))


@FAST
@given(eps_exp=st.floats(-8, 0), seed=st.integers(0, 2**31), south=st.booleans())
def test_frame_near_poles(eps_exp, seed, south):
    # catches: Frisvad 2012 near n = -z
    err = near_pole_errors(eps_exp, seed, south)
    assert np.all(err <= TOL), float(err.max())


def near_pole_errors(eps_exp, seed, south, swap=None):
    """Frame errors at 2048 normals within 10^eps_exp of a pole and 2048 random ones."""
    rng = np.random.default_rng(seed)
    n = unit_vectors(rng, 4096)
    n[:, :2] *= 10.0**eps_exp
    n[:, 2] = np.where(south, -1.0, 1.0) * np.abs(n[:, 2])
    n[:2048] = unit_vectors(rng, 2048)
    return frame_error(n, swap=swap)

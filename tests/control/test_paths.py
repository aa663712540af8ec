"""The 2D laws evaluate one formula two ways: a dense matrix for small teams, O(N) passes above.

Both must give the law's definition (docs/design.md section 2, the paper's eqs. 20, 24, 28 and the
strategies of Sec. V-B), written here once more from the fit of eq. 3.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from deformbench import control, shape
from deformbench.control import deformation
from tests.support import random_team

LAWS = {
    "rotation_preserving": dict(w=[1.5, 0.5, 1.0, 2.0, 0.7]),
    "scale_preserving": dict(z=[0.3, -0.2, 0.0, 1.0, -1.5]),
    "track": dict(H1=shape.similarity(1.3, 0.4), robot=2),
    "fix_size": dict(size=0.8, robot=1),
    "rotate": dict(angle=2.5, k_r=-1.7, robot=3),
    "spin": dict(rate=0.9),
}


def expected(name, kw, c, q, k):
    """The law written out from the fit: u = k (H c_io - q_io) with each law's change."""
    f = shape.fit(q, c)
    hc, q_io = f.c_io @ f.H.T, f.q_io
    turn = shape.perp(hc)
    if name == "rotation_preserving":
        return k * (np.array(kw["w"])[:, None] * hc - q_io)
    if name == "scale_preserving":
        return k * (hc - q_io - np.array(kw["z"])[:, None] * turn)
    u = k * (hc - q_io)
    if name == "spin":
        return u + kw["rate"] * turn
    r = kw["robot"]
    if name == "track":
        u[r] = k[r] * (kw["H1"] @ f.c_io[r] - q_io[r])
    elif name == "fix_size":
        u[r] = k[r] * (kw["size"] / math.sqrt(f.c_s / len(c)) / f.s_h * hc[r] - q_io[r])
    else:
        error = control.wrap(kw["angle"] - f.alpha_h)
        u[r] -= k[r] * kw["k_r"] * error * turn[r]
    return u


@pytest.mark.parametrize("name", sorted(LAWS))
@pytest.mark.parametrize("dense", [True, False])
@given(seed=st.integers(0, 2**32 - 1))
def test_planar_laws_match_their_definition_on_both_paths(name, dense, seed):
    rng = np.random.default_rng(seed)
    c, q = random_team(rng, 5), random_team(rng, 5, spread=rng.uniform(0.2, 3.0))
    k = rng.uniform(0.2, 3.0, size=5)
    original = deformation.DENSE_MAX_N
    deformation.DENSE_MAX_N = 5 if dense else 4  # the path is chosen at construction
    try:
        law = control.make(name, shape.Shape(c), gain=k, **LAWS[name])
    finally:
        deformation.DENSE_MAX_N = original
    assert (law._matrix is not None) == dense
    u = law(q, 0.0)
    assert u.shape == (5, 2)
    np.testing.assert_allclose(u, expected(name, LAWS[name], c, q, k[:, None]), rtol=1e-10, atol=1e-10)


def test_fix_size_at_zero_scale_uses_the_identity_rotation():
    c = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    q = np.zeros((4, 2))  # every robot at one point: s_h = 0
    law = control.make("fix_size", shape.Shape(c), size=0.5, gain=2.0)
    u = law(q, 0.0)
    s_1 = 0.5 / math.sqrt(shape.Shape(c).c_s / 4)
    np.testing.assert_allclose(u[0], 2.0 * s_1 * (c[0] - c.mean(axis=0)), atol=1e-15)
    np.testing.assert_allclose(u[1:], 0.0, atol=1e-15)

"""Eq. 31 on a closed chain (a ring or sheet held around its boundary): its Python-float kernels."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from deformbench.control.orientation import OrientationLaw, chain_directions, loop_directions, turn_rates, wrap
from tests.support import random_team


@given(st.integers(0, 2**32 - 1), st.integers(2, 12))
def test_loop_directions_are_the_chain_directions_of_the_chain_closed_around_its_ends_bit_for_bit(seed, n):
    xy = random_team(np.random.default_rng(seed), n).tolist()
    assert loop_directions(xy) == chain_directions([xy[-1], *xy, xy[0]])[1:-1]


@given(st.integers(0, 2**32 - 1), st.integers(2, 12))
def test_the_closed_law_turns_each_gripper_toward_its_loop_direction_plus_its_start_offset_bit_for_bit(seed, n):
    rng = np.random.default_rng(seed)
    q0, q = random_team(rng, n), random_team(rng, n)
    theta0, theta = rng.uniform(-4.0, 4.0, n), rng.uniform(-4.0, 4.0, n)
    law = OrientationLaw(2.5, closed=True)
    law.reset(q0, theta0)
    offset = [wrap(t - d) for t, d in zip(theta0.tolist(), loop_directions(q0.tolist()))]
    targets = [d + o for d, o in zip(loop_directions(q.tolist()), offset)]
    assert law(q, theta) == turn_rates(targets, theta.tolist(), 2.5)

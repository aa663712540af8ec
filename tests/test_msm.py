"""deformbench.msm: Meshless Shape Matching (Mueller et al. 2005) as the journal simulated its
sheet and bar, checked against the paper's formulas and the claims its method makes."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import msm
from deformbench.config import topology
from deformbench.config.objects import ObjectSpec

RNG = np.random.default_rng(7)


def _random_body(mode: str, d: int = 2, V: int = 12, beta: float = 0.6, damping: float = 0.0) -> msm.Body:
    body = msm.Body(RNG.normal(size=(V, d)), RNG.uniform(0.5, 2.0, V), alpha=RNG.uniform(0.2, 1.0),
                    beta=beta, mode=mode, damping=damping)
    body.x = body.rest + 0.3 * RNG.normal(size=(V, d))
    body.v = RNG.normal(size=(V, d))
    return body


def _paper_goals(body: msm.Body) -> np.ndarray:
    """The goals by the paper's formulas, written out particle by particle."""
    m, x0, x = body.masses, body.rest, body.x
    d = x.shape[1]
    q = x0 - sum(mi * xi for mi, xi in zip(m, x0)) / m.sum()
    cm = sum(mi * xi for mi, xi in zip(m, x)) / m.sum()
    p = x - cm
    Apq = sum(mi * np.outer(pi, qi) for mi, pi, qi in zip(m, p, q))
    U, _, Vt = np.linalg.svd(Apq)  # R of A_pq = R S: U diag(1, .., det) Vt
    R = U @ np.diag([1.0] * (d - 1) + [np.sign(np.linalg.det(U @ Vt))]) @ Vt
    if body.mode == "rigid":
        return np.array([R @ qi + cm for qi in q])
    tq = q if body.mode == "linear" else msm.quadratic_terms(q)
    Aqq = np.linalg.inv(sum(mi * np.outer(t, t) for mi, t in zip(m, tq)))
    A = sum(mi * np.outer(pi, t) for mi, pi, t in zip(m, p, tq)) @ Aqq
    if body.mode == "linear":
        A = A / abs(np.linalg.det(A)) ** (1.0 / d)
        return np.array([(body.beta * A + (1 - body.beta) * R) @ qi + cm for qi in q])
    Rt = np.zeros_like(A)
    Rt[:, :d] = R
    return np.array([(body.beta * A + (1 - body.beta) * Rt) @ t + cm for t in tq])


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("mode", msm.MODES)
def test_step_is_the_papers_update_on_random_configurations(mode, d):
    for _ in range(5):
        body = _random_body(mode, d, damping=0.7)
        h = 0.01
        x, v, g = body.x.copy(), body.v.copy(), _paper_goals(body)
        body.step(h)
        v_new = (1 - 0.7 * h) * v + body.alpha * (g - x) / h
        np.testing.assert_allclose(body.v, v_new, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(body.x, x + h * v_new, rtol=1e-9, atol=1e-9)


def _rigidly_moved(rest: np.ndarray, angle: float, shift) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return rest @ np.array([[c, -s], [s, c]]).T + shift


def test_a_rigidly_moved_configuration_is_its_own_goal_in_every_mode():
    for mode in msm.MODES:
        body = _random_body(mode, V=15)
        body.x = _rigidly_moved(body.rest, 2.1, [0.4, -3.0])
        np.testing.assert_allclose(body.goals(), body.x, atol=1e-12)


def test_alpha_1_rigid_mode_restores_the_rest_shape_in_one_step_from_rest():
    body = _random_body("rigid", V=15)
    body.alpha, body.v = 1.0, np.zeros_like(body.v)
    body.step(0.02)
    # the new positions are the rest shape rigidly moved: pairwise distances are the rest ones
    def gaps(a):
        return np.linalg.norm(a[:, None] - a[None], axis=-1)
    np.testing.assert_allclose(gaps(body.x), gaps(body.rest), atol=1e-12)


@pytest.mark.parametrize("mode", msm.MODES)
def test_shape_matching_conserves_linear_momentum(mode):
    # sum m_i (g_i - x_i) = M x_cm + T sum m q_i - M x_cm = 0 for the linear and rigid fits; the
    # quadratic terms of q~ do not sum to 0, so the statement is the paper's for rigid and linear
    body = _random_body(mode)
    before = body.masses @ body.v
    body.step(0.01)
    if mode == "quadratic":
        assert not np.allclose(body.masses @ body.v, before)
    else:
        np.testing.assert_allclose(body.masses @ body.v, before, atol=1e-10)


def _angular_momentum(body: msm.Body) -> float:
    x, v = body.x, body.v
    return float(body.masses @ (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))


def test_rigid_shape_matching_conserves_angular_momentum():
    # the pull alpha/h (R q_i - p_i) exerts no torque about x_cm: sum m p x R q is the
    # antisymmetric part of A_pq R^T = R S R^T, symmetric; and the drift x += h v keeps x x v
    for _ in range(5):
        body = _random_body("rigid")
        before = _angular_momentum(body)
        body.step(0.01)
        assert _angular_momentum(body) == pytest.approx(before, rel=1e-10, abs=1e-10)


def test_held_particles_take_the_given_positions_and_velocities_exactly():
    body = _random_body("linear")
    held = np.array([0, 5])
    positions, velocities = RNG.normal(size=(2, 2)), RNG.normal(size=(2, 2))
    body.step(0.01, held, positions, velocities)
    assert np.array_equal(body.x[held], positions) and np.array_equal(body.v[held], velocities)


@pytest.mark.parametrize("mode", msm.MODES)
def test_an_object_at_rest_in_its_rest_shape_stays_there(mode):
    body = msm.Body(msm.sheet(0.4, 5), np.full(25, 0.01), alpha=0.5, beta=0.5, mode=mode, damping=2.0)
    for _ in range(20):
        body.step(0.001)
    np.testing.assert_allclose(body.x, body.rest, atol=1e-14)
    np.testing.assert_allclose(body.v, 0.0, atol=1e-11)


def test_collinear_particles_are_refused_in_linear_mode():
    with pytest.raises(ValueError, match="collinear"):
        msm.Body(msm.bar(1.0, 0.1, 10, 1), np.ones(10), alpha=0.5, mode="linear")


def test_layouts_have_the_asked_particles():
    assert msm.sheet(1.0, 4).shape == (16, 2)
    assert msm.bar(1.0, 0.1, 10, 3).shape == (30, 2)
    ring = msm.ring(2 * np.pi, 8, 2, 0.25)
    np.testing.assert_allclose(np.linalg.norm(ring, axis=1), [1.0] * 8 + [0.75] * 8)
    triangle = msm.sheet(1.0, 11, np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    assert len(triangle) == 66  # the grid points on or under x + y = 1, spacing 0.1


@pytest.mark.parametrize("kw, loop", [
    (dict(kind="sheet", vertices=4), [0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4]),
    (dict(kind="bar", vertices=5, rows=2, width=0.1), [0, 1, 2, 3, 4, 9, 8, 7, 6, 5]),
    (dict(kind="ring", vertices=6, rows=2, width=0.05), [0, 1, 2, 3, 4, 5]),
])
def test_the_boundary_is_the_outer_border_counter_clockwise(kw, loop):
    indices, closed = topology.boundary(ObjectSpec(model="msm", **kw))
    assert indices.tolist() == loop and closed


def test_the_boundary_of_a_clipped_sheet_follows_its_notch():
    """A square with a V notch cut from its top edge, on a 5 x 5 grid of 0.25 m: the traced border
    runs along the bottom, up the right side, down into the notch to its tip and back up."""
    notch = np.array([[0, 0], [1, 0], [1, 1], [0.5, 0.5], [0, 1]])
    obj = ObjectSpec(model="msm", kind="sheet", length=1.0, vertices=5, polygon=notch.tolist())
    indices, closed = topology.boundary(obj)
    assert obj.particles()[indices].tolist() == [
        [0, 0], [0.25, 0], [0.5, 0], [0.75, 0], [1, 0], [1, 0.25], [1, 0.5], [1, 0.75], [1, 1],
        [0.75, 0.75], [0.5, 0.5], [0.25, 0.75], [0, 1], [0, 0.75], [0, 0.5], [0, 0.25]]
    assert closed

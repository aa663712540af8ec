"""Herguedas et al.'s law for double integrators (deformbench.control.herguedas): the Hurwitz check
of eqs. 11-15 against numpy's eigenvalues, the closed loop of each term at random states, and the
second-order protocol (a = law(q, t, v))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import control, laws
from deformbench.control import Herguedas, Phased, SecondOrder, SecondOrderPhased
from deformbench.control.herguedas import closed_loop, eigenvalues, unstable
from deformbench.shape import Shape

CASES = 200


def _fit(shape: Shape, x: np.ndarray) -> complex:
    """h1 + i h2 of eq. 7 (tr(X C_b^T) / c_s, tr(X (S C_b)^T) / c_s) of rows x, (N, 2)."""
    c = shape.c_io
    return complex(np.sum(c * x), np.sum(c[:, 0] * x[:, 1] - c[:, 1] * x[:, 0])) / shape.c_s


def _state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random desired shape, positions and velocities, (n, 2) each."""
    return rng.normal(size=(n, 2)), rng.normal(size=(n, 2)) * 2.0 + rng.normal(size=2), rng.normal(size=(n, 2))


def _paper_matrices(C: np.ndarray, alpha_h, alpha_g, k_h, k_g) -> np.ndarray:
    """(N, 2, 2) eqs. 11-13 from the paper's 2 x N matrices: P_db^+ P_db by numpy's pinv."""
    P_db = (C - C.mean(axis=0)).T
    m = np.diag(np.linalg.pinv(P_db) @ P_db)
    return np.array([[[0.0, 1.0], [-alpha_h * k_h[0] + alpha_g * k_g[0] * (mi - 1),
                                   -alpha_h * k_h[1] + alpha_g * k_g[1] * (mi - 1)]] for mi in m])


def test_the_hurwitz_check_accepts_exactly_the_gains_whose_eigenvalues_have_negative_real_parts():
    rng = np.random.default_rng(23)
    verdicts = []
    for _ in range(CASES):
        n = int(rng.integers(3, 9))
        C = rng.normal(size=(n, 2))
        alpha_h, alpha_g = rng.uniform(0, 3, size=2)
        k_h, k_g = tuple(rng.uniform(-2, 5, size=2)), tuple(rng.uniform(-2, 5, size=2))
        A = _paper_matrices(C, alpha_h, alpha_g, k_h, k_g)
        np.testing.assert_allclose(closed_loop(Shape(C), alpha_h, alpha_g, k_h, k_g), A, rtol=1e-12, atol=1e-12)
        reference = np.array([np.linalg.eigvals(a) for a in A])
        ours = eigenvalues(A)
        # each robot's pair equals numpy's, in one order or the other
        error = np.minimum(np.abs(ours - reference).max(axis=1), np.abs(ours - reference[:, ::-1]).max(axis=1))
        assert error.max() < 1e-9 * max(1.0, np.abs(reference).max())
        stable = bool(np.all(reference.real < 0))
        assert (unstable(Shape(C), alpha_h, alpha_g, k_h, k_g) is None) == stable
        if stable:
            assert Herguedas(C, alpha_h=alpha_h, alpha_g=alpha_g, k_h=k_h, k_g=k_g).k_h == k_h
        else:
            with pytest.raises(ValueError, match=r"is not stable with .* has the eigenvalue"):
                Herguedas(C, alpha_h=alpha_h, alpha_g=alpha_g, k_h=k_h, k_g=k_g)
        verdicts.append(stable)
    assert 0.2 < np.mean(verdicts) < 0.8  # both verdicts are exercised


def test_an_unstable_gain_is_refused_with_the_robot_and_its_eigenvalue():
    square = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
    # a21 = -4, a22 = 0: the eigenvalues +-2i sit on the imaginary axis
    assert unstable(Shape(square), 1.0, 0.0, (4.0, 0.0), (4.0, 2.0)) == (
        "U_gamma = alpha_h U_H + alpha_g U_G (Herguedas et al. 2022, eqs. 8-10) is not stable with alpha_h = 1, "
        "alpha_g = 0, k_h = [4, 0], k_g = [4, 2]: robot 0's closed loop [[0, 1], [a21, a22]] = [[0, 1], [-4, 0]] "
        "(eqs. 11-13) has the eigenvalue 0+2i (eq. 15), whose real part is not < 0; it is Hurwitz exactly when "
        "a21 < 0 (raise the proportional gains k_h[0], k_g[0]) and a22 < 0 (raise the damping gains k_h[1], k_g[1])")
    # a21 = 1 > 0: the real eigenvalue -1 + sqrt(2)
    assert "has the eigenvalue 0.414214+0i" in unstable(Shape(square), 1.0, 0.0, (-1.0, 2.0), (4.0, 2.0))


def test_the_paper_gains_are_hurwitz_on_its_square():
    square = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
    assert unstable(Shape(square), 1.0, 10.0, (4.0, 2.0), (4.0, 2.0)) is None
    A = closed_loop(Shape(square), 1.0, 10.0, (4.0, 2.0), (4.0, 2.0))
    # m_i = 1/2 for every robot of a square: a21 = -4 - 20, a22 = -2 - 10
    np.testing.assert_allclose(A[:, 1], np.tile([-24.0, -12.0], (4, 1)), rtol=1e-14)


def test_u_gamma_changes_the_shape_only():
    rng = np.random.default_rng(1)
    for _ in range(CASES):
        C, q, v = _state(rng, int(rng.integers(3, 9)))
        law = Herguedas(C, alpha_h=rng.uniform(0, 3), alpha_g=rng.uniform(0, 3))
        u = law(q, 0.0, v)
        scale = np.abs(u).max()
        # eq. 21: the centroid is not accelerated; eq. 16: neither is H (d^2 h / dt^2 = 0)
        np.testing.assert_allclose(u.mean(axis=0), 0.0, atol=1e-12 * scale)
        assert abs(_fit(law.shape, u)) < 1e-10 * scale  # (rounding of an O(scale) sum over the robots)


def test_the_centroid_error_obeys_its_second_order_ode():
    rng = np.random.default_rng(2)
    for _ in range(CASES):
        C, q, v = _state(rng, int(rng.integers(3, 9)))
        k_0, target = tuple(rng.uniform(0.1, 4, size=2)), rng.normal(size=2)
        law = Herguedas(C, k_0=k_0, centroid=target, size=1.0, angle=0.5)
        # d^2 e_g / dt^2 = -k1g e_g - k2g de_g/dt (eq. 19): every other term averages to zero
        expected = -k_0[0] * (q.mean(axis=0) - target) - k_0[1] * v.mean(axis=0)
        np.testing.assert_allclose(law(q, 0.0, v).mean(axis=0), expected, rtol=1e-12, atol=1e-12)


def _rates(shape: Shape, q, v, u) -> tuple[float, float, float, float, float, float]:
    """(s, ds/dt, d^2 s/dt^2, theta, dtheta/dt, d^2 theta/dt^2) of the fit h(q) at velocities v and
    accelerations u (h is linear in q, so dh/dt = h(v) and d^2 h/dt^2 = h(u))."""
    h, hd, hdd = _fit(shape, q), _fit(shape, v), _fit(shape, u)
    s = abs(h)
    s_dot, theta_dot = (h.conjugate() * hd).real / s, (h.conjugate() * hd).imag / s**2
    s_ddot = ((h.conjugate() * hdd).real + abs(hd) ** 2 - s_dot**2) / s
    theta_ddot = (h.conjugate() * hdd).imag / s**2 - 2 * s_dot * theta_dot / s
    return s, s_dot, s_ddot, math.atan2(h.imag, h.real), theta_dot, theta_ddot


def _errors_case(rng):
    C, q, v = _state(rng, int(rng.integers(3, 9)))
    k_s, k_theta, k_0 = (tuple(rng.uniform(0.1, 4, size=2)) for _ in range(3))
    law = Herguedas(C, alpha_g=rng.uniform(0, 3), k_s=k_s, k_theta=k_theta, k_0=k_0, centroid=rng.normal(size=2),
                    size=rng.uniform(0.5, 3), angle=rng.uniform(-3, 3))
    return law, q, v, k_s, k_theta, k_s[1] + k_theta[1] + k_0[1]  # D: every damping term damps h


def test_the_scale_error_obeys_its_second_order_ode_where_the_angle_is_at_rest():
    rng = np.random.default_rng(3)
    for _ in range(CASES):
        law, q, v, k_s, _, D = _errors_case(rng)
        c, h = law.shape.c_io, _fit(law.shape, q)
        turn = np.column_stack([-c[:, 1], c[:, 0]])  # rows i c_io: their fit is i
        v = v - (h.conjugate() * _fit(law.shape, v)).imag / h.real * turn  # dtheta/dt = 0
        s, s_dot, s_ddot, _, theta_dot, _ = _rates(law.shape, q, v, law(q, 0.0, v))
        assert abs(theta_dot) < 1e-12
        e_s = s - law.s_d
        assert s_ddot == pytest.approx(-k_s[0] * e_s - D * s_dot, rel=1e-9, abs=1e-10)


def test_the_angle_error_obeys_its_second_order_ode_where_the_scale_is_at_rest():
    rng = np.random.default_rng(4)
    for _ in range(CASES):
        law, q, v, _, k_theta, D = _errors_case(rng)
        h = _fit(law.shape, q)
        v = v - (h.conjugate() * _fit(law.shape, v)).real / h.real * law.shape.c_io  # rows c_io: fit = 1; ds/dt = 0
        s, s_dot, _, theta, theta_dot, theta_ddot = _rates(law.shape, q, v, law(q, 0.0, v))
        assert abs(s_dot) < 1e-12
        e_theta = control.wrap(theta - law.angle)
        assert theta_ddot == pytest.approx(-k_theta[0] * e_theta - D * theta_dot, rel=1e-9, abs=1e-10)


def test_scale_and_angle_follow_the_coupled_closed_loop_at_any_state():
    rng = np.random.default_rng(5)
    for _ in range(CASES):
        law, q, v, k_s, k_theta, D = _errors_case(rng)
        s, s_dot, s_ddot, theta, theta_dot, theta_ddot = _rates(law.shape, q, v, law(q, 0.0, v))
        e_s, e_theta = s - law.s_d, control.wrap(theta - law.angle)
        assert s_ddot == pytest.approx(-k_s[0] * e_s - D * s_dot + s * theta_dot**2, rel=1e-9, abs=1e-9)
        assert theta_ddot == pytest.approx(-k_theta[0] * e_theta - D * theta_dot - 2 * s_dot * theta_dot / s,
                                           rel=1e-9, abs=1e-9)


def test_dh_dt_is_the_fit_of_the_velocities():
    # U_H alone (no U_G, no targets): u = k1H (H C_b - P_b) + k2H (dH/dt C_b - V_b) with dH/dt = H(v), eq. 8
    rng = np.random.default_rng(6)
    C, q, v = _state(rng, 5)
    law = Herguedas(C, alpha_g=0.0, k_h=(0.5, 1.5))
    w = law.shape.c_io.view(np.complex128).ravel()

    def image(h: complex) -> np.ndarray:  # H C_b as (N, 2) rows
        return (h * w).view(np.float64).reshape(5, 2)

    expected = 0.5 * (image(_fit(law.shape, q)) - (q - q.mean(axis=0))) \
        + 1.5 * (image(_fit(law.shape, v)) - (v - v.mean(axis=0)))
    np.testing.assert_allclose(law(q, 0.0, v), expected, rtol=1e-12, atol=1e-13)


def test_the_law_outputs_accelerations_from_positions_and_velocities():
    law = control.make("herguedas", Shape([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]))
    assert isinstance(law, SecondOrder) and law.output == "acceleration" and control.Standard.output == "velocity"
    assert laws.get("herguedas").output == "acceleration" and laws.get("decoupled").output == "velocity"
    with pytest.raises(ValueError, match=r"velocities v must have shape \(3, 2\), got none"):
        law(np.zeros((3, 2)), 0.0)
    with pytest.raises(TypeError, match="outputs accelerations: call it as law"):
        law.velocity(np.zeros((3, 2)), 0.0)
    phased = SecondOrderPhased([(1.0, law)])
    q, v = np.eye(3)[:, :2] * 2.0, np.ones((3, 2))
    assert phased.output == "acceleration" and np.array_equal(phased(q, 0.5, v), law(q, 0.5, v))
    with pytest.raises(ValueError, match="SecondOrderPhased takes laws that output accelerations, got velocity laws"):
        SecondOrderPhased([(1.0, control.make("standard", law.shape))])


def test_phases_of_velocity_and_acceleration_laws_are_refused():
    shape = Shape([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    with pytest.raises(ValueError, match=r"output the same quantity, got \['acceleration', 'velocity'\]"):
        Phased([(1.0, control.make("standard", shape)), (2.0, control.make("herguedas", shape))])


@pytest.mark.parametrize("key, value", [("gain", 2.0), ("centroid_velocity", [1.0, 0.0]), ("max_speed", 1.0)])
def test_the_velocity_options_are_refused(key, value):
    with pytest.raises(ValueError, match=f"the herguedas law outputs accelerations and sets its gains per term: {key}"):
        control.make("herguedas", Shape([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), **{key: value})


@pytest.mark.parametrize("key, value, message", [
    ("k_s", (1.0, 0.0), r"k_s must be two positive numbers \[k1, k2\] \(proportional, damping\), got \(1.0, 0.0\)"),
    ("k_h", (1.0,), r"k_h must be two finite numbers \[k1, k2\] \(proportional, damping\), got \(1.0,\)"),
    ("alpha_g", -1.0, r"alpha_g must be a number >= 0"),
])
def test_bad_gains_are_refused_with_their_name(key, value, message):
    with pytest.raises(ValueError, match=message):
        control.make("herguedas", Shape([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), **{key: value})

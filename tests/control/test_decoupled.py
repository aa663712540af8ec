"""The journal's decoupled full controller (deformbench.control.decoupled; Aranda, Sanchez,
Corrales Ramon, Mezouar, IEEE Systems Journal 2022): its statements checked on many random
teams, each test named after the statement (docs/journal.md lists them).

The references here are the journal's own matrix formulas (2 x N matrices Q_b, C_b; eq. 7 for
H), written out independently of the law's complex-number code. In 2D h = (h1, h2) is linear in
the positions, so its time derivative along a command U is h of U exactly (eqs. 30-31): the
instantaneous statements are checked with that, to rounding, with no finite step.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import dm_env
import numpy as np
import pytest

from deformbench import config, control, kinematic, runner
from deformbench.config import ConfigError
from deformbench.control import Decoupled, Decoupled3
from deformbench.control.force import ForceFeedback
from deformbench.shape import Shape, distances, rotation, umeyama
from tests.support import random_rotation, write

DOC = Path(__file__).resolve().parents[2] / "docs" / "journal.md"
S = np.array([[0.0, -1.0], [1.0, 0.0]])  # the journal's quarter turn
TRIALS = 40


def wrapped(a: float) -> float:
    return math.remainder(a, 2 * math.pi)


class Journal:
    """The journal's quantities for a desired shape c and positions q, both (N, 2): Q_b, C_b
    (2, N), c_s, H (eqs. 6-7), s_h, theta_h, q_0, gamma (eq. 5), G (eq. 10)."""

    def __init__(self, c, q):
        self.C_b = (c - c.mean(axis=0)).T
        self.Q_b = (q - q.mean(axis=0)).T
        self.c_s = float(np.sum(self.C_b**2))
        self.q_0 = q.mean(axis=0)
        h1, h2 = self.rates(q)
        self.H = np.array([[h1, -h2], [h2, h1]])
        self.s_h, self.theta_h = math.hypot(h1, h2), math.atan2(h2, h1)
        self.gamma = 0.5 * float(np.sum((self.Q_b - self.H @ self.C_b) ** 2))
        self.G = self.Q_b @ np.linalg.pinv(self.C_b)

    def rates(self, U):
        """(h1, h2) of a command U, (N, 2): dh/dt along U (eqs. 30-31), or h of positions."""
        U_b = (U - U.mean(axis=0)).T
        return (float(np.trace(U_b @ self.C_b.T)) / self.c_s, float(np.trace(U_b @ (S @ self.C_b).T)) / self.c_s)

    def derivatives(self, U) -> dict:
        """d/dt of gamma, q_0, theta_h, s_h along the command U, (N, 2) (proof of Prop. 2)."""
        (h1, h2), (dh1, dh2) = (self.H[0, 0], self.H[1, 0]), self.rates(U)
        return {"gamma": float(np.sum((self.Q_b - self.H @ self.C_b) * U.T)), "q_0": U.mean(axis=0),
                "theta_h": (h1 * dh2 - dh1 * h2) / self.s_h**2, "s_h": (h1 * dh1 + h2 * dh2) / self.s_h}


def draw(rng, n=None, dim=2):
    """A random desired shape c and start q, (N, dim), N in 3..12."""
    n = int(rng.integers(3, 13)) if n is None else n
    return rng.normal(size=(n, dim)), rng.normal(size=(n, dim)) * rng.uniform(0.3, 3) + rng.uniform(-3, 3, dim)


def targets(rng, c):
    """Random targets: centroid (2,), angle (rad), size (m)."""
    return {"centroid": rng.uniform(-3, 3, 2), "angle": rng.uniform(-math.pi, math.pi),
            "size": rng.uniform(0.2, 3.0)}


def only(**alphas) -> dict:
    """Weights with every term off but the ones given."""
    return {"alpha_h": 0.0, "alpha_g": 0.0, "alpha_0": 0.0, "alpha_theta": 0.0, "alpha_s": 0.0} | alphas


def test_the_law_is_the_journals_equations_as_written(rng):
    """u = eq. 18 (eqs. 9-17) plus eqs. 19-21 as matrices, for small teams (the dense path),
    larger ones (complex arithmetic), above the BLAS block (blocked dot products) and in 3D."""
    for n in (4, 7, 60, 9000):
        c, q = draw(rng, n)
        j, tg = Journal(c, q), targets(rng, c)
        a = dict(zip(("alpha_h", "alpha_g", "alpha_0", "alpha_theta", "alpha_s", "alpha_hd"), rng.uniform(0.1, 3, 6)))
        s_d = tg["size"] / math.sqrt(j.c_s / n)
        cos, sin = math.cos(tg["angle"]), math.sin(tg["angle"])
        R_d = np.array([[cos, -sin], [sin, cos]])
        e_0, e_theta, e_s = j.q_0 - tg["centroid"], wrapped(j.theta_h - tg["angle"]), j.s_h - s_d
        common = (a["alpha_h"] * (j.H @ j.C_b - j.Q_b) + a["alpha_g"] * (j.G @ j.C_b - j.Q_b)
                  - a["alpha_0"] * e_0[:, None] + a["alpha_hd"] * (s_d * R_d @ j.C_b - j.Q_b))
        for rotation_term, scale_term in (("h", "h"), ("q", "q"), ("h", "q")):
            law = Decoupled(c, **a, **tg, rotation_term=rotation_term, scale_term=scale_term)
            turned = S @ (j.H @ j.C_b if rotation_term == "h" else j.Q_b)  # eq. 16 or 19
            scaled = j.H @ j.C_b / j.s_h if scale_term == "h" else j.Q_b  # eq. 17 or 20
            U = common - a["alpha_theta"] * e_theta * turned - a["alpha_s"] * e_s * scaled
            np.testing.assert_allclose(law(q.copy()), U.T, rtol=0, atol=1e-11 * np.abs(U).max())
    c, q = draw(rng, 8, dim=3)
    C_b, Q_b = (c - c.mean(axis=0)).T, (q - q.mean(axis=0)).T
    H = umeyama(Q_b.T, C_b.T, float(np.sum(C_b**2)))
    s_h, s_d, R_d = float(np.sqrt(np.sum(H[:, 0] ** 2))), 1.3 / Shape(c).unit_size, rotation([1, -2, 0.5], 0.8)
    for scale_term, scaled in (("h", H @ C_b / s_h), ("q", Q_b)):
        law = Decoupled3(c, alpha_h=0.7, alpha_g=2.0, alpha_0=1.1, alpha_s=1.7, alpha_hd=0.4, centroid=[1, 2, 3],
                         size=1.3, target=R_d, scale_term=scale_term)
        U = (0.7 * (H @ C_b - Q_b) + 2.0 * (Q_b @ np.linalg.pinv(C_b) @ C_b - Q_b)
             - 1.1 * (q.mean(axis=0) - [1, 2, 3])[:, None] - 1.7 * (s_h - s_d) * scaled + 0.4 * (s_d * R_d @ C_b - Q_b))
        np.testing.assert_allclose(law(q.copy()), U.T, rtol=0, atol=1e-12 * np.abs(U).max())


def test_lemma2_identity(rng):
    """Lemma 2: |A - H B|^2 = |A - M B|^2 + |M B - H B|^2 with M = A B^+, for any A, full-rank B
    and similarity H = s R (to rounding; the proof holds in any dimension)."""
    for _ in range(TRIALS):
        d = int(rng.integers(2, 4))
        n = int(rng.integers(d + 1, 15))
        A, B = rng.normal(size=(d, n)) * 3, rng.normal(size=(d, n))
        H = rng.uniform(0, 5) * random_rotation(rng, d)
        M = A @ np.linalg.pinv(B)
        left = np.sum((A - H @ B) ** 2)
        right = np.sum((A - M @ B) ** 2) + np.sum((M @ B - H @ B) ** 2)
        assert right == pytest.approx(left, rel=1e-12)


def test_affine_term_never_increases_gamma(rng):
    """d gamma/dt along U_G is <grad gamma, U_G> = -|U_G|^2 <= 0 (proof of Theorem 1), 2D and 3D."""
    for trial in range(TRIALS):
        dim = 2 + trial % 2
        c, q = draw(rng, int(rng.integers(dim + 2, 13)), dim=dim)  # N = d + 1: G C_b = Q_b, U_G = 0
        law = (Decoupled if dim == 2 else Decoupled3)(c, alpha_h=0.0, alpha_g=1.0)
        U_G = law(q.copy())
        f = Shape(c).fit(q)
        rate = float(np.sum(-f.d * U_G))  # grad gamma = Q_b - H C_b = -d
        assert rate < 0.0
        assert rate == pytest.approx(-float(np.sum(U_G**2)), rel=1e-9, abs=1e-12)


def test_prop1_shape_controller_keeps_scale_rotation_and_centroid(rng):
    """Prop. 1: under U_gamma = alpha_h U_H + alpha_g U_G, dh/dt = 0 (so s_h and theta_h are
    constant) and dq_0/dt = 0. In 3D (Kabsch), the cross-covariance Sigma = Q_b C_b^T = R_h P
    (P symmetric, s_h = tr P / c_s) moves by R_h times a symmetric matrix of zero trace, which
    keeps R_h and s_h to first order."""
    for _ in range(TRIALS):
        c, q = draw(rng)
        j = Journal(c, q)
        U = Decoupled(c, alpha_h=rng.uniform(0.1, 5), alpha_g=rng.uniform(0, 20))(q.copy())
        scale = np.abs(U).max()
        np.testing.assert_allclose(j.rates(U), 0.0, atol=1e-12 * scale)
        np.testing.assert_allclose(U.mean(axis=0), 0.0, atol=1e-12 * scale)
        c3, q3 = draw(rng, int(rng.integers(4, 13)), dim=3)
        U3 = Decoupled3(c3, alpha_h=rng.uniform(0.1, 5), alpha_g=rng.uniform(0, 20))(q3.copy())
        c_io = c3 - c3.mean(axis=0)
        R = umeyama(q3 - q3.mean(axis=0), c_io, float(np.sum(c_io**2)))
        R /= np.linalg.norm(R[:, 0])
        change = R.T @ (U3.T @ c_io)  # R_h^T dSigma/dt
        tol = 1e-12 * np.abs(U3).max() * np.abs(c_io).max() * len(c3)
        np.testing.assert_allclose(change, change.T, atol=tol)
        assert abs(np.trace(change)) <= tol
        np.testing.assert_allclose(U3.mean(axis=0), 0.0, atol=1e-12 * np.abs(U3).max())


def _check_only(rng, term: str, changed: str, **alphas):
    for _ in range(TRIALS):
        c, q = draw(rng)
        j, tg = Journal(c, q), targets(rng, c)
        U = Decoupled(c, **only(**alphas), **tg)(q.copy())
        rates = j.derivatives(U)
        scale = np.abs(U).max() * max(1.0, j.s_h) * len(c)
        for name, rate in rates.items():
            if name != changed:
                atol = 1e-11 * scale / min(1.0, j.s_h**2)
                np.testing.assert_allclose(rate, 0.0, atol=atol, err_msg=f"{term}: {name}")
        assert np.any(np.abs(rates[changed]) > 1e-9), term


def test_prop2_centroid_term_changes_only_the_centroid(rng):
    """Prop. 2: U_0 (eq. 15) leaves gamma, theta_h and s_h unchanged."""
    _check_only(rng, "U_0", "q_0", alpha_0=1.3)


def test_prop2_rotation_term_changes_only_the_angle(rng):
    """Prop. 2: U_theta (eq. 16) leaves gamma, q_0 and s_h unchanged."""
    _check_only(rng, "U_theta", "theta_h", alpha_theta=0.8)


def test_prop2_size_term_changes_only_the_size(rng):
    """Prop. 2: U_s (eq. 17) leaves gamma, q_0 and theta_h unchanged."""
    _check_only(rng, "U_s", "s_h", alpha_s=2.1)


def test_theorem1_errors_decay_at_their_own_rates(rng):
    """Theorem 1 (instantaneous): under the full U_f, de_0/dt = -alpha_0 e_0, de_theta/dt =
    -alpha_theta e_theta, de_s/dt = -alpha_s e_s, each independently of the others' weights; with
    alpha_g = 0 also d gamma/dt = -2 alpha_h gamma."""
    for trial in range(TRIALS):
        c, q = draw(rng)
        j, tg = Journal(c, q), targets(rng, c)
        a = dict(zip(("alpha_h", "alpha_0", "alpha_theta", "alpha_s"), rng.uniform(0.1, 5, 4)))
        a["alpha_g"] = 0.0 if trial % 2 else rng.uniform(0, 20)
        rates = j.derivatives(Decoupled(c, **a, **tg)(q.copy()))
        e_0, e_theta = j.q_0 - tg["centroid"], wrapped(j.theta_h - tg["angle"])
        e_s = j.s_h - tg["size"] / math.sqrt(j.c_s / len(c))
        np.testing.assert_allclose(rates["q_0"], -a["alpha_0"] * e_0, rtol=1e-10, atol=1e-12)
        assert rates["theta_h"] == pytest.approx(-a["alpha_theta"] * e_theta, rel=1e-8, abs=1e-10)
        assert rates["s_h"] == pytest.approx(-a["alpha_s"] * e_s, rel=1e-8, abs=1e-10)
        if a["alpha_g"] == 0.0:
            assert rates["gamma"] == pytest.approx(-2 * a["alpha_h"] * j.gamma, rel=1e-8, abs=1e-12)
        else:
            assert rates["gamma"] <= -2 * a["alpha_h"] * j.gamma + 1e-9  # U_G only adds -alpha_g |U_G|^2


def test_theorem1_exact_euler_identities(rng):
    """Theorem 1 under explicit Euler, q(k+1) = q(k) + dt U_f(q(k)), exactly (to rounding):
    e_0(k+1) = (1 - alpha_0 dt) e_0(k); h(k+1) = h(k) (1 - dt (alpha_s e_s / s_h + i alpha_theta
    e_theta)) as complex numbers, so e_s(k+1) = (1 - alpha_s dt) e_s(k) when U_theta is off
    (alpha_theta e_theta = 0) and theta_h is then kept; with alpha_g = 0, gamma(k+1) = (1 -
    alpha_h dt)^2 gamma(k). e_theta has no such linear identity: the step along S H C_b is tangent
    to the circle |h| = s_h, turning theta_h by atan(alpha_theta e_theta dt) and growing s_h."""
    dt = 0.01
    for trial in range(TRIALS):
        c, q = draw(rng)
        tg = targets(rng, c)
        a = dict(zip(("alpha_h", "alpha_0", "alpha_theta", "alpha_s"), rng.uniform(0.1, 5, 4)))
        if trial % 2:
            a["alpha_theta"] = 0.0
        law = Decoupled(c, **a, **tg)
        before = Journal(c, q)
        q1 = q + dt * law(q.copy())
        after = Journal(c, q1)
        e_0 = before.q_0 - tg["centroid"]
        np.testing.assert_allclose(after.q_0 - tg["centroid"], (1 - a["alpha_0"] * dt) * e_0, rtol=0,
                                   atol=1e-13 * max(1.0, np.abs(q).max()))
        s_d = tg["size"] / math.sqrt(before.c_s / len(c))
        h0, h1 = complex(before.H[0, 0], before.H[1, 0]), complex(after.H[0, 0], after.H[1, 0])
        e_s, e_theta = before.s_h - s_d, wrapped(before.theta_h - tg["angle"])
        expected = h0 * (1 - dt * (a["alpha_s"] * e_s / before.s_h + 1j * a["alpha_theta"] * e_theta))
        assert abs(h1 - expected) <= 1e-12 * max(1.0, abs(h0))
        assert after.gamma == pytest.approx((1 - a["alpha_h"] * dt) ** 2 * before.gamma, rel=1e-9, abs=1e-14)
        if a["alpha_theta"] == 0.0:
            assert after.s_h - s_d == pytest.approx((1 - a["alpha_s"] * dt) * e_s, rel=1e-10, abs=1e-13)
            assert wrapped(after.theta_h - before.theta_h) == pytest.approx(0.0, abs=1e-12)


def _prop3_holds(rng, seeds, duration):
    for seed in seeds:
        c, q0 = draw(rng)
        tg = targets(rng, c)
        a = dict(zip(("alpha_h", "alpha_g", "alpha_0", "alpha_theta", "alpha_s"), rng.uniform(0.2, 3, 5)))
        a["alpha_g"] *= seed % 2 * 5  # alternately off and up to 15
        law = Decoupled(c, **a, **tg)
        run = kinematic.simulate(law, q0, dt=0.005, duration=duration, seed=seed)
        j = Journal(c, q0)
        e = 2 * math.sqrt(len(c) * j.gamma)
        s_d = tg["size"] / math.sqrt(j.c_s / len(c))
        c_ij = distances(c)
        d = distances(run.q)
        assert np.all(d >= min(j.s_h, s_d) * c_ij - e - 1e-9), seed
        assert np.all(d <= max(j.s_h, s_d) * c_ij + e + 1e-9), seed


def test_prop3_distance_bounds_hold_along_whole_runs(rng):
    """Prop. 3: on every sample of whole kinematic runs under U_f, min(s_h(0), s_d) |c_ij| - e <=
    d_ij <= max(s_h(0), s_d) |c_ij| + e with e = 2 sqrt(N gamma(0))."""
    _prop3_holds(rng, range(6), 3.0)


@pytest.mark.slow
def test_prop3_distance_bounds_hold_along_long_runs(rng):
    """Prop. 3 on 30 runs of 15 s (every sample), the errors decayed to rounding."""
    _prop3_holds(rng, range(30), 15.0)


def test_3d_form_reaches_the_target_similarity_and_centroid(rng):
    """Sec. V-D: U_gamma + U_0 + U_Hd with R_h by Kabsch brings a 3D team to H = s_d R_d at the
    target centroid."""
    c, q = draw(rng, 6, dim=3)
    R_d = rotation([0.3, 1.0, -0.2], 2.0)
    law = Decoupled3(c, alpha_g=2.0, alpha_s=0.0, alpha_hd=1.0, centroid=[1.0, -1.0, 0.5], size=0.7, target=R_d)
    for _ in range(1000):
        q = q + 0.03 * law(q)
    f = Shape(c).fit(q)
    np.testing.assert_allclose(f.H, 0.7 / Shape(c).unit_size * R_d, atol=1e-9)
    np.testing.assert_allclose(f.q_o, [1.0, -1.0, 0.5], atol=1e-9)


YAML = re.search(r"```yaml\n(.*?)```", DOC.read_text(), re.S).group(1)


def test_the_documented_example_runs(tmp_path):
    """docs/journal.md's YAML snippet loads and runs 1 s kinematically, and its errors shrink."""
    result = runner.execute(config.load(write(tmp_path, YAML)))
    assert result.status == "completed"
    d = result.data
    assert d["t"][-1] == pytest.approx(1.0)
    assert d["gamma"][-1] < 0.5 * d["gamma"][0]
    assert np.linalg.norm(d["centroid"][-1] - [1.0, 0.5]) < 0.5 * np.linalg.norm(d["centroid"][0] - [1.0, 0.5])


@pytest.mark.parametrize("sets, fragment", [
    (["team.shape={points: [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0]]}"],
     "phases[0].alpha_g: alpha_g > 0 needs a desired shape that spans the plane, but its points are collinear "
     "(C_b has rank 1 < 2"),
    (["phases[0].alpha_hd=1.0", "phases[0].angle_deg=null"], "phases[0].alpha_hd: alpha_hd > 0 steers H to the "
                                                             "similarity H_d = s_d R_d (eq. 21): give its angle_deg"),
    (["phases[0].centroid_velocity=[0.1, 0]"], "phases[0].centroid_velocity: U_0 holds the centroid"),
    (["phases[0].centroid=[1, 2, 3]"], "phases[0].centroid: centroid has 3 coordinates but the team is a planar team"),
    (["controller.law=deformation"], "phases[0].strategy: strategy 'decoupled' is not available with controller.law "
                                     "'deformation' (laws that have it: decoupled)"),
])
def test_the_config_refuses_what_the_law_cannot_run(tmp_path, sets, fragment):
    with pytest.raises(ConfigError) as info:
        config.load(write(tmp_path, YAML), sets)
    assert fragment in str(info.value), str(info.value)


THREE_D = ("duration: 1.0\ndt: 0.01\nteam:\n  shape: {points: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n"
           "  initial: {random: {spread: 2.0}}\ncontroller: {law: decoupled}\nphases:\n"
           "  - {strategy: decoupled, alpha_hd: 1.0, alpha_s: 0.0, size: 0.5, angle_deg: 40, axis: [0, 0, 1]}\n")


def test_3d_refuses_the_planar_rotation_terms(tmp_path):
    """U_theta and U_theta_q (eqs. 16, 19) have no 3D form (Sec. V-D); a coplanar 3D shape has no U_G."""
    path = write(tmp_path, THREE_D)
    assert config.load(path).phases[0].target is not None
    for sets, fragment in [
        (["phases[0].alpha_theta=1.0"], "phases[0].alpha_theta: U_theta (eqs. 16, 19) turns the team by the planar "
                                        "quarter turn S"),
        (["phases[0].rotation_term=q"], "phases[0].rotation_term: rotation_term: q is U_theta_q (eq. 19)"),
        (["phases[0].alpha_g=1.0", "team.shape={points: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]}"],
         "phases[0].alpha_g: alpha_g > 0 needs a desired shape that spans space, but its points are coplanar"),
    ]:
        with pytest.raises(ConfigError) as info:
            config.load(path, sets)
        assert fragment in str(info.value), str(info.value)


def test_a_decoupled_run_obeys_max_speed(tmp_path):
    result = runner.execute(config.load(write(tmp_path, YAML), ["team.max_speed=0.3"]))
    speed = np.linalg.norm(result.data["u"], axis=-1)
    assert speed.max() == pytest.approx(0.3, rel=1e-12)  # the start is far: it saturates


def test_a_decoupled_run_sees_measurement_noise(tmp_path):
    """The law acts on the noisy positions: the run departs from the noiseless one."""
    clean = runner.execute(config.load(write(tmp_path, YAML))).data
    noisy = runner.execute(config.load(write(tmp_path, YAML), ["noise={measurement_std: 0.01}"])).data
    np.testing.assert_array_equal(noisy["q"][0], clean["q"][0])
    assert 1e-4 < np.abs(noisy["u"][0] - clean["u"][0]).max() < 1.0


def test_a_decoupled_run_goes_through_the_safety_filter(tmp_path):
    """safety.min_distance holds on every sample (a start drawn closer is pushed apart first)."""
    result = runner.execute(config.load(write(tmp_path, YAML), ["safety={min_distance: 0.3}"]))
    d = distances(result.data["q"])
    closest = d[:, *np.triu_indices(6, 1)].min(axis=1)  # (T,)
    safe = closest >= 0.3 - 1e-9
    assert safe[-1] and np.all(safe[int(np.argmax(safe)):])  # once apart, never closer again
    assert result.data["safety_change"].max() > 1e-3  # it did act


def test_a_decoupled_law_refuses_a_sensing_graph(tmp_path):
    """Like the deformation law, the journal's fit uses every robot: controller.edges is refused."""
    with pytest.raises(ConfigError, match=r"controller\.edges: the decoupled law fits every robot at once"):
        config.load(write(tmp_path, YAML), ["controller.edges=[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]]"])


def test_force_feedback_runs_a_decoupled_law_in_the_scaled_world(rng):
    """control/force.py's eq. 1 with U_f as the law: u = sigma U_f(q_o + q_io / sigma)."""
    c, q = draw(rng, 5)
    law = Decoupled(c, alpha_g=3.0, **targets(rng, c))
    ff = ForceFeedback(law, limit=1.0, gain=2.0, recover=0.0, period=0.01)
    ff.reset = lambda: None  # keep the scale set below across the first step
    ff.scale = 0.5
    u = ff(dm_env.restart({"q": q, "t": np.float64(0.0), "grasp_force": np.zeros((5, 2))}))
    q_o = q.mean(axis=0)
    np.testing.assert_allclose(u, 0.5 * law(q_o + (q - q_o) / 0.5), atol=1e-13)


def test_the_compare_phases_run_under_the_decoupled_law(tmp_path, rng):
    """standard is U_H alone (eq. 9 = the standard law) and fix_size is U_H + U_s to the size."""
    phases = "phases:\n  - {until: 0.5, strategy: standard}\n  - {strategy: fix_size, size: 0.8}\n"
    text = YAML[:YAML.index("phases:")] + phases
    cfg = config.load(write(tmp_path, text))
    standard, fix = runner.build_controller(cfg).controllers
    c, q = cfg.team.shape.c, rng.normal(size=(cfg.N, 2))
    np.testing.assert_allclose(standard(q.copy()), control.Standard(c)(q.copy()), atol=1e-14)
    np.testing.assert_allclose(fix(q.copy()), Decoupled(c, **only(alpha_h=1.0, alpha_s=1.0), size=0.8)(q.copy()),
                               atol=1e-14)


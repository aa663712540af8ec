"""Force feedback on the team's scale (deformbench.control.force): eq. 2's rate, the law in the
scaled world (eq. 1), the grasp forces held near the limit in physics, bad input."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest

from deformbench import config, control, runner
from deformbench.config import ConfigError
from deformbench.control.force import ForceFeedback
from tests.support import shortened, team_file, write


def feedback(controller, **kw):
    options = {"limit": 1.0, "gain": 2.0, "recover": 0.5, "period": 0.01} | kw
    return ForceFeedback(controller, **options)


def test_the_scale_yields_to_tension_and_compression_and_recovers():
    """Eq. 2: above the limit the scale falls when the grippers pull outward and rises when they
    push inward, at g w (F - F_max) / F_max (w the outward share of the forces); below it, it
    returns to 1 at rate k."""
    q = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    ff = feedback(control.Standard(q))
    outward = 1.5 * q  # |f| = 1.5 N on every gripper, along q_io
    assert ff.rate(q, outward) == pytest.approx(-2.0 * 0.5)  # every force outward: w = 1
    assert ff.rate(q, -outward) == pytest.approx(2.0 * 0.5)
    mixed = outward * np.array([[1.0], [-1.0], [1.0], [-1.0]])  # two pull, two push: no net pull
    assert ff.rate(q, mixed) == 0.0
    half = outward * np.array([[1.0], [1.0], [1.0], [-1.0]])  # w = (3 - 1) / 4
    assert ff.rate(q, half) == pytest.approx(-2.0 * 0.5 * 0.5)
    ff.scale = 0.8
    assert ff.rate(q, 0.5 * outward) == pytest.approx(0.5 * 0.2)


def test_a_gripper_above_the_limit_yields_along_its_own_force():
    """Eq. 3: beyond the scale's term, a gripper whose force passes F_max moves against it by
    c (|f_i| - F_max); the others do not."""
    q = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    f = np.zeros((4, 2))
    f[1] = [0.0, 3.0]  # robot 1 pulls outward with 3 N; w = 3 / 3 = 1
    law = control.Standard(q)  # at the shape: the law commands nothing
    ff = feedback(law, compliance=0.4, recover=0.0)
    u = ff(dm_env.restart({"q": q, "t": np.float64(0.0), "grasp_force": f}))
    rate = -2.0 * 1.0 * (3.0 - 1.0) / 1.0  # eq. 2
    scale = 1.0 + 0.01 * rate
    expected = (rate / scale) * q  # the team shrinks with sigma ...
    expected[1] -= 0.4 * (3.0 - 1.0) * np.array([0.0, 1.0])  # ... and robot 1 yields (eq. 3)
    np.testing.assert_allclose(u, expected, atol=1e-12)


def test_the_law_runs_in_the_scaled_world():
    """Eq. 1: u = sigma C(q_o + q_io / sigma) + (dsigma/dt / sigma) q_io, so S1 brings the team
    to sigma times its target size."""
    rng = np.random.default_rng(3)
    c = rng.normal(size=(5, 2))
    law = control.FixSize(c, size=0.7)
    ff = feedback(law, recover=0.0)
    q = rng.normal(size=(5, 2))
    ff.scale = 0.5  # no force, no recovery: sigma stays 0.5, its rate 0
    step = dm_env.restart({"q": q, "t": np.float64(0.0), "grasp_force": np.zeros((5, 2))})
    ff.reset = lambda: None  # keep the scale set above across the FIRST step
    u = ff(step)
    q_o = q.mean(axis=0)
    np.testing.assert_allclose(u, 0.5 * law(q_o + (q - q_o) / 0.5), atol=1e-14)
    from deformbench.shape import Shape
    x = q.copy()
    for _ in range(4000):  # the team's size goes to 0.5 x 0.7 m
        x = x + 0.01 * ff(dm_env.transition(0.0, {"q": x, "t": np.float64(0.0), "grasp_force": np.zeros((5, 2))}))
    assert Shape(c).fit(x).s_d == pytest.approx(0.35, rel=1e-6)


@pytest.mark.parametrize("factor", [0.05, pytest.param(0.2, marks=pytest.mark.slow)])  # fast: [0.05]
def test_a_limit_never_reached_changes_nothing(factor):
    base = shortened("compare_rod", factor)
    held = shortened("compare_rod", factor, ["force_feedback={limit: 1000.0}"])
    a, b = runner.execute(base).data, runner.execute(held).data
    np.testing.assert_array_equal(a["q"], b["q"])
    assert np.all(b["feedback_scale"] == 1.0)


#: Each case runs two physics runs of 0.3 x the experiment: the slow step (fast: the feedback's
#: mechanism, test_a_limit_never_reached_changes_nothing and test_the_law_runs_in_the_scaled_world).
SLOW = pytest.mark.slow


@pytest.mark.parametrize("name, law, limit", [
    pytest.param("compare_ring", "deformation", 1.0, marks=SLOW),
    pytest.param("compare_rod", "deformation", 0.5, marks=SLOW),
    pytest.param("compare_rod", "anchored", 0.5, marks=SLOW),
    # a stretch in one direction: the grippers' own yielding (eq. 3)
    pytest.param("compare_rod", "affine", 0.5, marks=SLOW),
])
def test_grasp_forces_stay_near_the_limit_after_the_first_second(name, law, limit):
    """Without feedback the law's peak force is well above the limit; with it, no grasp force
    passes the limit by more than 20 % after t = 1 s."""
    sets = [f"controller.law={law}"]
    free = runner.execute(shortened(name, 0.3, sets)).data
    held = runner.execute(shortened(name, 0.3, [*sets, f"force_feedback={{limit: {limit}}}"])).data
    peak = [np.linalg.norm(d["grasp_force"], axis=-1).max(axis=1) for d in (free, held)]
    late = held["t"] >= 1.0
    assert peak[0].max() > 1.5 * limit
    assert peak[1][late].max() <= 1.2 * limit


@pytest.mark.parametrize("text, sets, fragment", [
    (team_file(), ["force_feedback={limit: 1.0}"],
     "force_feedback: force feedback reads the grasp forces, and point robots hold no flex object"),
    (None, ["force_feedback={limit: 1.0}", "grippers.orientation=policy"],
     "force_feedback: force feedback is a policy of its own and turns the grippers by the law"),
    (None, ["force_feedback={limit: -1.0}"], "force_feedback.limit"),
])
def test_bad_force_feedback_input_is_one_line(tmp_path, text, sets, fragment):
    with pytest.raises(ConfigError) as info:
        if text is None:
            shortened("compare_rod", 0.2, sets)
        else:
            config.load(write(tmp_path, text), sets)
    assert fragment in str(info.value) and "\n" not in str(info.value)

"""The safety filter (deformbench.control.safety): its guarantees in kinematic runs of every
law, its least change of the command, what it reports when the bounds cannot hold, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, runner
from deformbench.config import ConfigError
from deformbench.control.safety import SafetyFilter
from deformbench.shape import distances
from tests.support import shortened, write

LAWS = ["deformation", "displacement", "distance", "coordinate_free", "affine", "anchored"]


def start(rng, n: int, dim: int, low: float, high: float, spread: float) -> np.ndarray:
    """Random positions in a cube of side ``spread`` whose pairwise distances lie in [low, high]."""
    while True:
        q = rng.uniform(-spread / 2, spread / 2, size=(n, dim))
        d = distances(q)[np.triu_indices(n, 1)]
        if d.min() > low and d.max() < high:
            return q


def experiment(q0: np.ndarray, law: str, safety: str, shape: str, phase: str = "{strategy: standard}",
               duration: float = 3.0) -> str:
    return (f"duration: {duration}\ndt: 0.01\nteam:\n  shape: {shape}\n  initial: {{points: {q0.tolist()}}}\n"
            f"controller: {{law: {law}, gain: 2.0}}\nphases: [{phase}]\nsafety: {safety}\n")


def run(tmp_path, text):
    return runner.execute(config.load(write(tmp_path, text)))


def check_bounds(data, low=None, high=None):
    d = data["distance"][:, *np.triu_indices(data["q"].shape[1], 1)]
    if low is not None:
        assert d.min() >= low * (1 - 1e-12)
    if high is not None:
        assert d.max() <= high * (1 + 1e-12)


# fast: the deformation law (the filter does not know the law: the others' nominal commands
# differ, not what the filter does with them); the slow step runs all six
@pytest.mark.parametrize("law", [law if law == "deformation" else
                                 pytest.param(law, marks=pytest.mark.slow) for law in LAWS])
def test_no_law_brings_two_robots_closer_than_the_minimum(tmp_path, law):
    """Six robots from random starts outside each other's 0.35 m, a desired hexagon much smaller
    than that (every law drives them together); the filter keeps every pair apart at every step
    and every recorded sample, to rounding, and needs no slack."""
    rng = np.random.default_rng(LAWS.index(law))
    for _ in range(2):
        q0 = start(rng, 6, 2, 0.35, 10.0, 3.0)
        text = experiment(q0, law, "{min_distance: 0.35, max_speed: 2.0}", "{polygon: {sides: 6, radius: 1.0}}",
                          "{strategy: fix_size, size: 0.5}")
        data = run(tmp_path, text).data
        check_bounds(data, low=0.35)
        assert np.all(data["safety_slack"] == 0.0)
        assert np.max(np.linalg.norm(data["u"], axis=-1)) <= 2.0 * (1 + 1e-12)
        assert np.any(data["safety_change"] > 1e-3)  # it did act


def test_the_maximum_distance_holds_in_3d_and_the_minimum_too(tmp_path):
    """A 3D team held within [0.3, 1.6] m while the distance law (a random start) and the paper's
    S1 take the shape: every pair stays in the band."""
    rng = np.random.default_rng(11)
    shape = "{points: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]]}"
    phase = "{strategy: fix_size, size: 0.6}"
    for law in ("distance", "deformation"):
        q0 = start(rng, 5, 3, 0.3, 1.6, 1.4)
        data = run(tmp_path, experiment(q0, law, "{min_distance: 0.3, max_distance: 1.6}", shape, phase)).data
        check_bounds(data, low=0.3, high=1.6)


def test_a_safe_command_passes_unchanged(tmp_path):
    """Bounds that never bind leave the run bit for bit what it is without the filter."""
    q0 = np.array([[0.0, 0.0], [1.0, 0.1], [1.1, 1.0], [0.0, 1.2]])
    text = experiment(q0, "deformation", "{min_distance: 0.01, max_distance: 100.0}", "{polygon: {sides: 4}}")
    with_filter = run(tmp_path, text).data
    without = run(tmp_path, text.replace("safety: {min_distance: 0.01, max_distance: 100.0}", "")).data
    np.testing.assert_array_equal(with_filter["q"], without["q"])
    assert np.all(with_filter["safety_change"] == 0.0)


def test_the_change_is_the_least_squares_projection():
    """Two robots head-on: one active constraint a . u <= b, so the safe command is u_nom minus
    its violation along a / |a|^2 (the projection), and the pair then closes exactly at the
    barrier's rate."""
    T, low, rate = 0.01, 0.5, 0.5
    f = SafetyFilter(2, 2, period=T, min_distance=low, rate=rate)
    q = np.array([[-0.3, 0.05], [0.3, -0.05]])
    u_nom = np.array([[6.0, 0.5], [-5.0, 0.2]])
    u = f(q, u_nom)
    qij = q[0] - q[1]
    a = np.concatenate([-2 * qij, 2 * qij])
    b = rate / T * (qij @ qij - low**2)
    x = u_nom.reshape(-1)
    expected = x - (a @ x - b) / (a @ a) * a
    np.testing.assert_allclose(u.reshape(-1), expected, atol=1e-8)
    assert a @ x > b and a @ u.reshape(-1) <= b  # it was active, and now holds
    assert f.last.change == pytest.approx(np.max(np.linalg.norm(u - u_nom, axis=1)))


def test_bounds_that_cannot_hold_are_reported_not_ignored(tmp_path):
    """Two robots start 0.1 m apart under a 0.5 m minimum with a 0.05 m/s speed limit: no
    command restores the bound within a period, so the filter allows the least violation (slack
    > 0, the samples counted in summary.json), keeps the speed limit, and the robots separate."""
    q0 = np.array([[0.0, 0.0], [0.1, 0.0], [2.0, 0.0], [2.0, 2.0]])
    text = experiment(q0, "displacement", "{min_distance: 0.5, max_speed: 0.05}", "{polygon: {sides: 4, radius: 1.5}}",
                      duration=1.0)
    result = run(tmp_path, text)
    data = result.data
    assert data["safety_slack"][0] > 0 and result.summary["safety_infeasible"] > 0
    assert np.max(np.linalg.norm(data["u"], axis=-1)) <= 0.05 * (1 + 1e-9)
    assert data["distance"][-1, 0, 1] > data["distance"][0, 0, 1]


@pytest.mark.parametrize("safety, fragment", [
    ("{}", "safety: the safety section bounds nothing: give min_distance, max_distance, max_speed or clearance"),
    ("{min_distance: 1.0, max_distance: 0.5}", "safety.min_distance: min_distance 1 m is not below max_distance 0.5 m"),
    ("{min_distance: 0.5, max_distance: 0.6}", "safety: the desired shape's distances span a ratio of 1.41"),
    ("{max_distance: object}", "safety.max_distance: point robots hold no object: give max_distance in metres"),
    ("{max_distance: far}", "safety.max_distance: expected a number of metres or 'object', got 'far'"),
    ("{min_distance: 0.9}", "safety.min_distance: at the target size 0.5 m of phases[0] the desired shape puts "
                            "robots 0 and 1 0.707 m apart, below safety.min_distance 0.9 m"),
    ("{max_distance: 0.9}", "safety.max_distance: at the target size 0.5 m of phases[0] the desired shape puts "
                            "robots 0 and 2 1 m apart, above their safety.max_distance 0.9 m"),
    ("{min_distance: 0.1, rate: 1.5}", "safety.rate"),
])
def test_bad_safety_input_is_one_located_line(tmp_path, safety, fragment):
    q0 = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    text = experiment(q0, "deformation", safety, "{polygon: {sides: 4}}", "{strategy: fix_size, size: 0.5}")
    with pytest.raises(ConfigError) as info:
        config.load(write(tmp_path, text))
    assert fragment in str(info.value) and "\n" not in str(info.value)


# the first second (measured: strain 0.79 torn, 0.0084 held) in the fast suite, 6 s in the slow step
@pytest.mark.parametrize("factor", [0.1, pytest.param(0.6, marks=pytest.mark.slow)])  # fast: [0.1]
def test_object_bounds_keep_the_rod_from_being_torn(tmp_path, factor):
    """compare_rod under the affine law tears the rod (strain above 100 % by 6 s, above 50 % by
    1 s) unless the filter bounds each pair of grippers by the rod's free length between their
    grasps: then the strain stays below the over-stretch limit of 1 % at every sample."""
    from deformbench import physics
    from deformbench.config.topology import grasp_rest_distances

    sets = ["controller.law=affine", "noise.measurement_std=0", "noise.actuation_std=0"]
    torn = runner.execute(shortened("compare_rod", factor, sets))
    held = runner.execute(shortened("compare_rod", factor, [*sets, "safety={max_distance: object}"]))
    assert torn.summary["peak_strain"] > 0.5
    assert held.summary["peak_strain"] < physics.STRAIN_LIMIT["rod"] and held.summary["overstretched_samples"] == 0
    D = grasp_rest_distances(held.config.scene_spec())
    l0 = 1.0 / 39
    np.testing.assert_allclose(D[0, 1] / l0, 12.0)  # 13 edges, one of them clamped by gripper 0
    np.testing.assert_allclose(D[2, 3] / l0, 11.0)  # 13 edges, both ends' clamped edges on it
    np.testing.assert_allclose(D[0, 3] / l0, 37.0)


@pytest.mark.slow
@pytest.mark.parametrize("dim", [2, 3])
def test_the_minimum_holds_from_many_random_starts(tmp_path, dim):
    """Twenty random starts inside the bounds for every law, planar and 3D teams: no pair ever
    comes closer than the minimum nor farther than the maximum, and no slack is needed."""
    rng = np.random.default_rng(100 + dim)
    shape = ("{polygon: {sides: 6, radius: 1.0}}" if dim == 2 else
             "{points: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]}")
    for law in LAWS:
        for _ in range(20):
            q0 = start(rng, 6, dim, 0.3, 2.5, 2.0)
            data = run(tmp_path, experiment(q0, law, "{min_distance: 0.3, max_distance: 2.5, max_speed: 1.5}",
                                            shape, "{strategy: fix_size, size: 0.5}", duration=2.0)).data
            check_bounds(data, low=0.3, high=2.5)
            assert np.all(data["safety_slack"] == 0.0)


def test_a_team_too_large_for_the_filter_is_refused(tmp_path):
    text = "duration: 1.0\ndt: 0.01\nteam:\n  shape: {polygon: {sides: 101}}\n  initial: {random: {spread: 50.0}}\n"
    with pytest.raises(ConfigError, match="it takes at most 100 robots"):
        config.load(write(tmp_path, text + "safety: {min_distance: 0.01}\n"))

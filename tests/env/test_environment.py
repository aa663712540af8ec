"""deformbench.env: the dm_env environment of an experiment, against ``deformbench run`` and its
own contract (specs, episodes, reward, divergence, actions, the orientation law, simulate)."""

from __future__ import annotations

import math
import re

import dm_env
import numpy as np
import pytest
from dm_env import specs
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from deformbench import catalog, config, control, runner, shape
from deformbench import env as dm
from deformbench.env import OBSERVATIONS, PHYSICS_OBSERVATIONS, POSITION_BOUND
from deformbench.errors import Diverged, Status
from deformbench.kinematic import KinematicPlant, simulate
from deformbench.noise import Noise

#: Fig. 3 in 1 s: measurement and actuation noise and a velocity bias, a fixed start.
PENTAGON = ("paper_fig3_pentagon", ("duration=1",))
#: The same without noise: every episode is the same.
NOISELESS = ("paper_fig3_pentagon_noiseless", ("duration=1",))
#: Prop. 6 in 1 s with noise: random starts and two phases (the switch at 0.5 s).
TRACK = ("kinematic_track", ("duration=1", "noise.measurement_std=0.01", "noise.actuation_std=0.02",
                             "phases=[{until: 0.5, strategy: track, size: 0.8, angle_deg: 45}, "
                             "{strategy: track, size: 0.4, angle_deg: -30}]"))
#: Fig. 2's rod for 1 s, one phase, no video: 500 physics steps, 100 controller periods.
ROD = ("paper_fig2_rod", ("duration=1", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.18}]"))


def load(experiment, sets=()):
    name, base = experiment
    return config.load(catalog.resolve(name), [*base, *sets])


def make(experiment, sets=(), **kwargs):
    name, base = experiment
    return dm.make(name, [*base, *sets], **kwargs)


def copied(observation):
    return {k: np.array(v, copy=True) for k, v in observation.items()}


def episode(env, policy=None):
    """One episode under ``policy`` (default: the env's own) as a list of (step type, reward,
    discount, observation copy, true positions) per timestep."""
    policy = env.default_policy() if policy is None else policy
    if hasattr(policy, "reset"):
        policy.reset()
    ts = env.reset()
    out = [(ts.step_type, ts.reward, ts.discount, copied(ts.observation), env.plant.positions().copy())]
    while not ts.last():
        ts = env.step(policy(ts))
        out.append((ts.step_type, ts.reward, ts.discount, copied(ts.observation), env.plant.positions().copy()))
    return out


def same_episode(a, b) -> bool:
    """Whether two :func:`episode` results are identical, bit for bit."""
    if len(a) != len(b):
        return False
    for (ta, ra, da, oa, qa), (tb, rb, db, ob, qb) in zip(a, b):
        if (ta, ra, da) != (tb, rb, db) or oa.keys() != ob.keys() or not np.array_equal(qa, qb):
            return False
        if not all(np.array_equal(oa[k], ob[k]) for k in oa):
            return False
    return True


# ----------------------------------------------------------------- 1. as deformbench run
@pytest.mark.parametrize("experiment", [PENTAGON, TRACK, ROD], ids=["pentagon", "track", "rod"])
def test_a_hand_loop_matches_deformbench_run_bit_for_bit(experiment, tmp_path):
    """A plain user loop over ``make(...)`` with the default policy moves the team exactly as
    ``runner.execute`` and ``runner.run`` record it, though the user's env computes every
    observation and the reward and the runner's only q and t (they must not perturb the run)."""
    cfg = load(experiment)
    env = make(experiment)
    policy = env.default_policy()
    policy.reset()
    ts = env.reset()
    rows = [env.plant.positions().copy()]
    while not ts.last():
        ts = env.step(policy(ts))
        if env.k % cfg.record_every == 0:
            rows.append(env.plant.positions().copy())
    result = runner.execute(cfg)
    assert result.status == Status.COMPLETED
    q = result.data["q"]
    assert len(rows) == len(q) == cfg.samples
    assert all(np.array_equal(mine, theirs) for mine, theirs in zip(rows, q))
    runner.run(cfg, tmp_path / "run", figure=False)
    with np.load(tmp_path / "run" / "timeseries.npz") as saved:
        assert np.array_equal(saved["q"], q)


# ----------------------------------------------------------------- 2. specs
@pytest.mark.parametrize(("experiment", "sets", "N", "bound"), [
    (NOISELESS, (), 5, None),
    (NOISELESS, ("team.max_speed=0.3",), 5, 0.3),
    (ROD, (), 4, 0.2),
], ids=["no-max-speed", "max-speed", "rod"])
def test_action_spec_is_the_velocities_bounded_by_max_speed(experiment, sets, N, bound):
    spec = make(experiment, sets).action_spec()
    if bound is None:
        assert type(spec) is specs.Array
    else:
        assert type(spec) is specs.BoundedArray
        assert np.array_equal(np.broadcast_to(spec.minimum, (N, 2)), np.full((N, 2), -bound))
        assert np.array_equal(np.broadcast_to(spec.maximum, (N, 2)), np.full((N, 2), bound))
        spec.validate(np.full((N, 2), bound))
        with pytest.raises(ValueError):
            spec.validate(np.full((N, 2), 1.001 * bound))
    assert (spec.shape, spec.dtype, spec.name) == ((N, 2), np.float64, "velocity")


def test_action_spec_with_policy_orientation_adds_the_turn_rates():
    spec = make(ROD, ("grippers.orientation=policy",)).action_spec()
    assert isinstance(spec, dict) and list(spec) == ["velocity", "turn_rate"]
    velocity, turn = spec["velocity"], spec["turn_rate"]
    assert type(velocity) is specs.BoundedArray and type(turn) is specs.Array
    assert (velocity.shape, velocity.dtype, float(velocity.minimum.min()), float(velocity.maximum.max())) == \
           ((4, 2), np.float64, -0.2, 0.2)
    assert (turn.shape, turn.dtype) == ((4,), np.float64)


@pytest.mark.parametrize(("experiment", "keys", "shapes"), [
    (PENTAGON, OBSERVATIONS, {"q": (5, 2), "t": (), "c": (5, 2), "gamma": (), "s_d": (), "alpha_h": ()}),
    (ROD, OBSERVATIONS + PHYSICS_OBSERVATIONS,
     {"q": (4, 2), "t": (), "c": (4, 2), "gamma": (), "s_d": (), "alpha_h": (), "theta": (4,),
      "object": (40, 3), "grasp_force": (4, 2), "grasp_moment": (4,), "strain": (39,)}),
], ids=["kinematic", "rod"])
def test_every_observation_matches_its_spec(experiment, keys, shapes):
    env = make(experiment)
    spec = env.observation_spec()
    assert tuple(spec) == keys and env.observations == keys
    assert {k: s.shape for k, s in spec.items()} == shapes
    assert all(s.dtype == np.float64 and s.name == k for k, s in spec.items())
    steps = episode(env)
    assert steps[0][0] == dm_env.StepType.FIRST and steps[0][1] is None and steps[0][2] is None
    for step_type, reward, discount, observation, _ in steps:
        assert tuple(observation) == keys
        for k, value in observation.items():
            spec[k].validate(value)  # shape and dtype
        if step_type != dm_env.StepType.FIRST:
            env.reward_spec().validate(reward)
            env.discount_spec().validate(discount)


def test_a_live_observation_has_the_types_of_its_spec():
    """Arrays are float64 ndarrays, the scalars (t, gamma, s_d, alpha_h) numpy float64s (checked
    on the raw objects, not through validate(), which converts)."""
    env = make(ROD)
    spec = env.observation_spec()
    for ts in (env.reset(), env.step(np.zeros((4, 2)))):
        for k, v in ts.observation.items():
            assert type(v) is (np.float64 if spec[k].shape == () else np.ndarray), k
            assert v.dtype == np.float64, k


@pytest.mark.parametrize("experiment", [PENTAGON, ROD], ids=["kinematic", "rod"])
def test_selected_observations_are_the_only_ones(experiment):
    env = make(experiment, observations=("q", "t"))
    assert tuple(env.observation_spec()) == ("q", "t")
    first = env.reset()
    assert tuple(first.observation) == ("q", "t")
    assert tuple(env.step(env.default_policy()(first)).observation) == ("q", "t")


def test_an_unknown_observation_names_the_available_ones():
    with pytest.raises(ValueError) as kinematic:
        make(PENTAGON, observations=("q", "theta"))
    assert str(kinematic.value) == "unknown observation 'theta'; this plant has: q, t, c, gamma, s_d, alpha_h"
    with pytest.raises(ValueError) as rod:
        make(ROD, observations=("q", "stress"))
    assert str(rod.value) == ("unknown observation 'stress'; this plant has: q, t, c, gamma, s_d, alpha_h, "
                              "theta, object, grasp_force, grasp_moment, strain")


def test_an_observation_is_not_changed_by_later_steps():
    """An observation is the agent's to keep (a replay buffer stores it): a later step must not
    change it, and writing into it must not move the robots. Task.observe documents "new
    arrays"; on the kinematic plant without measurement noise ``q`` is the plant's own array."""
    env = make(NOISELESS)
    first = env.reset().observation
    q0 = env.plant.positions().copy()
    assert np.array_equal(first["q"], q0)
    second = env.step(np.ones((5, 2))).observation
    assert np.array_equal(first["q"], q0)  # the FIRST observation is still the start
    moved = env.plant.positions().copy()
    second["q"][:] = 0.0  # the agent scribbles on its copy
    assert np.array_equal(env.plant.positions(), moved)


# ----------------------------------------------------------------- 3. episodes
@pytest.mark.parametrize(("experiment", "sets"), [
    (NOISELESS, ()),
    (NOISELESS, ("control_dt=0.03", "record.every=0.03")),  # 100 steps in periods of 3: 34 steps
    (ROD, ()),
], ids=["every-step", "ragged-last-period", "rod"])
def test_an_episode_ends_at_the_duration_with_a_time_limit(experiment, sets):
    """ceil(steps / control_every) steps, the last (possibly shorter) period ending exactly at
    the duration with discount 1 (a time limit, not a terminal state)."""
    cfg = load(experiment, sets)
    env = make(experiment, sets)
    steps = episode(env)
    assert len(steps) - 1 == math.ceil(cfg.steps / cfg.control_every)
    assert [s[0] for s in steps] == ([dm_env.StepType.FIRST] + [dm_env.StepType.MID] * (len(steps) - 2)
                                     + [dm_env.StepType.LAST])
    assert all(s[2] == 1.0 for s in steps[1:])
    assert (env.k, env.t, env.diverged) == (cfg.steps, cfg.duration, None)
    assert steps[-1][3]["t"] == cfg.duration
    again = env.step(np.zeros((cfg.N, 2)))  # after LAST: a new episode
    assert again.first() and (again.reward, again.discount) == (None, None)
    assert (env.k, env.t) == (0, 0.0)
    assert all(np.array_equal(again.observation[k], steps[0][3][k]) for k in steps[0][3])


def test_the_last_period_may_be_shorter():
    """7 steps in periods of 3: steps of 3, 3 and 1 physics steps."""
    q0 = np.array([[0.0, 0.0], [1.0, 0.0]])
    env = dm.Environment(KinematicPlant(q0, 0.5), dm.Task(None), control_every=3, steps=7)
    ts = env.reset()
    ks, types = [], []
    while not ts.last():
        ts = env.step(np.ones((2, 2)))
        ks.append(env.k), types.append(ts.step_type)
    assert ks == [3, 6, 7] and types == [dm_env.StepType.MID, dm_env.StepType.MID, dm_env.StepType.LAST]
    assert np.array_equal(env.plant.positions(), q0 + 3.5)


@pytest.mark.parametrize("experiment", [NOISELESS, ROD], ids=["kinematic", "rod"])
def test_reset_twice_gives_the_same_first_observation(experiment):
    """Without noise or random starts every reset is the same state (the physics plant too:
    object, forces and strain after a partial episode)."""
    env = make(experiment)
    policy = env.default_policy()
    first = copied(env.reset().observation)
    ts = env.reset()
    for _ in range(10):
        ts = env.step(policy(ts))
    again = env.reset()
    assert again.first() and env.k == 0
    assert again.observation.keys() == first.keys()
    assert all(np.array_equal(again.observation[k], first[k]) for k in first)


@pytest.mark.parametrize("experiment", [PENTAGON, TRACK], ids=["noise", "random-start"])
def test_each_episode_draws_anew_and_the_seed_repeats_them(experiment):
    """Episode 2 of an env differs from episode 1 (new noise, new start), while a new env of the
    same seed repeats episode 1, and then episode 2, bit for bit."""
    env = make(experiment)
    one, two = episode(env), episode(env)
    assert not np.array_equal(one[0][3]["q"], two[0][3]["q"])  # the first observations already
    assert not same_episode(one, two)
    fresh = make(experiment)
    assert same_episode(episode(fresh), one)
    assert same_episode(episode(fresh), two)


def test_random_starts_differ_in_the_true_positions():
    env = make(TRACK)
    env.reset()
    a = env.plant.positions().copy()
    env.reset()
    assert not np.array_equal(a, env.plant.positions())


def test_seeding_an_env_equals_making_it_with_that_seed():
    env = make(TRACK)
    assert load(TRACK).seed != 7
    file_seed = episode(env)
    env.seed(7)
    seeded = episode(env)
    made = episode(make(TRACK, seed=7))
    assert same_episode(seeded, made)
    assert not same_episode(seeded, file_seed)


# ----------------------------------------------------------------- 4. reward
@pytest.mark.parametrize("experiment", [PENTAGON, ROD], ids=["noisy-kinematic", "rod"])
def test_the_default_reward_is_minus_gamma_of_the_true_positions(experiment):
    """Of the true positions, not the measured ones: on the noisy pentagon they differ."""
    cfg = load(experiment)
    env = make(experiment)
    policy = env.default_policy()
    policy.reset()
    ts = env.reset()
    measured_differ = False
    while not ts.last():
        ts = env.step(policy(ts))
        assert ts.reward == -shape.fit(env.plant.positions(), cfg.team.shape.c).gamma
        measured_differ |= ts.reward != -ts.observation["gamma"]
    assert measured_differ == (cfg.noise.measurement_std > 0)


def test_the_reward_weights_strain_and_grasp_force():
    env = make(ROD, ("reward.strain=2", "reward.force=3"))
    c = load(ROD).team.shape.c
    policy = env.default_policy()
    policy.reset()
    ts = env.reset()
    while not ts.last():
        ts = env.step(policy(ts))
        p = env.plant
        strain = float(np.max(np.abs(p.strain())))
        force = float(np.max(np.linalg.norm(p.grasp_force(), axis=1)))
        assert strain > 0 and force > 0
        assert ts.reward == -(shape.fit(p.positions(), c).gamma + 2 * strain + 3 * force)


@pytest.mark.parametrize("experiment", [PENTAGON, ROD], ids=["kinematic", "rod"])
def test_no_reward_is_zero(experiment):
    env = make(experiment, reward=False)
    rewards = [s[1] for s in episode(env)]
    assert rewards[0] is None and rewards[1:] == [0.0] * (len(rewards) - 1)
    env.reset()
    assert env.step(np.full((env.N, 2), np.nan)).reward == 0.0  # diverging pays nothing either


# ----------------------------------------------------------------- 5. divergence
def diverged_observation_is_nan(env, observation) -> None:
    assert tuple(observation) == env.observations
    for k, v in observation.items():
        env.observation_spec()[k].validate(v)
        if k == "t":
            assert v == env.t
        else:
            assert np.isnan(v).all(), k


def test_a_huge_velocity_diverges_with_the_penalty():
    """1e9 m/s for one step of 0.01 s: positions near 1e7 m, past POSITION_BOUND: the next
    step is LAST with discount 0 and reward.diverged."""
    env = make(NOISELESS)
    assert env.max_speed is None
    env.reset()
    assert env.step(np.zeros((5, 2))).mid()
    ts = env.step(np.full((5, 2), 1e9))
    assert ts.last() and (ts.discount, ts.reward) == (0.0, -1000.0)
    assert isinstance(env.diverged, Diverged)
    assert (env.diverged.step, env.diverged.t) == (2, 0.02)
    assert str(env.diverged) == (f"robot positions left the bound: mean |coordinate| 1e+07 m > "
                                 f"{POSITION_BOUND:g} m at step 2 (t = 0.02 s)")
    diverged_observation_is_nan(env, ts.observation)
    again = env.step(np.zeros((5, 2)))  # the next episode
    assert again.first() and env.diverged is None and env.k == 0


def test_the_divergence_penalty_is_the_experiments():
    env = make(NOISELESS, ("reward.diverged=-5",))
    env.reset()
    assert env.step(np.full((5, 2), -1e9)).reward == -5.0


def test_a_nan_velocity_diverges_as_non_finite():
    """A NaN command ends the episode where it is given, before the plant runs (it used to run
    the plant and find non-finite positions one step later)."""
    env = make(NOISELESS)
    env.reset()
    env.step(np.zeros((5, 2)))
    velocity = np.zeros((5, 2))
    velocity[3, 1] = np.nan
    ts = env.step(velocity)
    assert ts.last() and (ts.discount, ts.reward) == (0.0, -1000.0)
    assert str(env.diverged) == "the action held non-finite velocities at step 1 (t = 0.01 s)"
    assert env.diverged.reason == "the action held non-finite velocities"
    assert env.k == 1
    diverged_observation_is_nan(env, ts.observation)


def test_the_rod_diverges_on_mujocos_warning_in_every_episode():
    """MuJoCo's bad-physics warning ends the episode, and must do so in a later episode of the
    same env too. MuJoCo's mj_checkAcc resets the MjData (warning counters included) before it
    counts the warning, so the BADQACC counter reads 1 after every such event; the plant
    (physics/plant.py, _check_warnings and restore) compares the counters' sum with the sum
    at the last reset, 1 once one episode has diverged, and sees no new warning. (1e10 m/s
    without a speed limit: a NaN command no longer reaches MuJoCo.)"""
    env = make(ROD, ("team.max_speed=null",))
    for _ in range(2):
        env.reset()
        ts = env.step(np.full((4, 2), 1e10))
        assert ts.last() and (ts.discount, ts.reward) == (0.0, -1000.0)
        assert isinstance(env.diverged, Diverged)
        assert str(env.diverged).startswith("MuJoCo found the simulation unstable (warning BADQACC")
        assert env.diverged.step == 5
        diverged_observation_is_nan(env, ts.observation)


# ----------------------------------------------------------------- 6. actions
def test_a_wrong_action_shape_names_the_expected_one():
    env = make(NOISELESS)
    env.reset()
    for bad, shape_ in ((np.zeros((4, 2)), "(4, 2)"), (np.zeros(10), "(10,)"), (0.0, "()")):
        with pytest.raises(ValueError, match=re.escape(f"the action must be (N, d) = (5, 2) velocities, m/s; "
                                                       f"got shape {shape_}")):
            env.step(bad)
    assert env.k == 0  # nothing ran


def test_a_fast_command_is_executed_at_max_speed_and_slow_ones_untouched():
    """max_speed 0.2 m/s, a controller period of 5 steps (0.05 s)."""
    env = make(NOISELESS, ("team.max_speed=0.2", "control_dt=0.05"))
    assert env.control_dt == 0.05
    action = np.array([[1.0, 0.0], [0.6, -0.8], [0.1, -0.1], [0.0, 0.2], [-0.05, 0.0]])
    command = env.command(action)
    assert command.turn_rate is None
    assert np.array_equal(command.velocity[0], [0.2, 0.0])
    assert np.array_equal(command.velocity[1], np.array([0.6, -0.8]) * 0.2)  # direction kept
    assert np.array_equal(command.velocity[2:], action[2:])  # at or below 0.2 m/s: untouched
    q0 = env.reset().observation["q"].copy()
    env.step(action)
    moved = env.plant.positions() - q0
    np.testing.assert_allclose(moved[0], [0.2 * 0.05, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(moved[1], [0.12 * 0.05, -0.16 * 0.05], rtol=0, atol=1e-15)
    np.testing.assert_allclose(moved[2:], action[2:] * 0.05, rtol=0, atol=1e-15)


@given(hnp.arrays(np.float64, (5, 2), elements=st.floats(-1e6, 1e6)))
def test_saturation_bounds_every_speed_and_keeps_directions(action):
    env = make(NOISELESS, ("team.max_speed=0.2",))
    v = env.command(action).velocity
    speed, asked = np.linalg.norm(v, axis=1), np.linalg.norm(action, axis=1)
    slow = np.einsum("ij,ij->i", action, action) <= 0.2 * 0.2
    assert np.array_equal(v[slow], action[slow])
    assert np.all(np.abs(speed[~slow] - 0.2) <= 1e-15)
    # parallel and same sense: v = action * (0.2 / |action|)
    np.testing.assert_allclose(v[~slow], action[~slow] * (0.2 / asked[~slow])[:, None], rtol=1e-15,
                               atol=1e-300)  # (subnormal products)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the point of the test
def test_saturation_keeps_the_direction_of_a_huge_finite_velocity():
    """1e200 m/s is finite: it is scaled down to max_speed like any fast command ("keeping its
    direction"), not to zero. Environment.command squares the speeds (x @ x, einsum), which
    overflow to inf past ~1.3e154 m/s, and 0.2 / inf = 0 stops the robot."""
    env = make(NOISELESS, ("team.max_speed=0.2",))
    action = np.zeros((5, 2))
    action[0] = (1e200, 0.0)
    assert np.array_equal(env.command(action).velocity[0], [0.2, 0.0])


def test_policy_orientation_takes_the_turn_rates_from_the_action():
    """A turn rate of 0.5 rad/s for 1 s turns each mocap gripper by 0.5 rad; no velocity keeps
    them in place exactly."""
    env = make(ROD, ("grippers.orientation=policy",))
    assert env.task.turn_by_policy and env.task.orientation is None
    env.reset()
    message = ('this experiment hands the gripper orientation to the policy: the action must be '
               '{"velocity": (4, 2), "turn_rate": (4,)} (velocities, m/s; turn rates, rad/s); got GOT. Expected '
               'real numbers: a float or integer dtype, not bool, complex, object or text; a robot faster than '
               'max_speed = 0.2 m/s is slowed to it')
    for bad, got in ((np.zeros((4, 2)), "ndarray"), ({"velocity": np.zeros((4, 2))}, "keys ['velocity']"),
                     ({"velocity": np.zeros((4, 2)), "turn_rate": np.zeros(4), "grip": 1.0},
                      "keys ['grip', 'turn_rate', 'velocity']")):
        with pytest.raises(ValueError) as info:
            env.step(bad)
        assert str(info.value) == message.replace("GOT", got)
    with pytest.raises(ValueError, match=re.escape('the action\'s "turn_rate" must be (4,) turn rates, rad/s; '
                                                   'got shape (3,)')):
        env.step({"velocity": np.zeros((4, 2)), "turn_rate": np.zeros(3)})
    with pytest.raises(ValueError, match=re.escape("(N, d) = (4, 2)")):
        env.step({"velocity": np.zeros(8), "turn_rate": np.zeros(4)})
    assert env.k == 0
    action = {"velocity": np.zeros((4, 2)), "turn_rate": np.full(4, 0.5)}
    ts = env.reset()
    theta0, q0 = env.plant.angles(wrapped=False).copy(), env.plant.positions()
    while not ts.last():
        ts = env.step(action)
    assert env.t == 1.0
    np.testing.assert_allclose(env.plant.angles(wrapped=False) - theta0, 0.5, rtol=0, atol=1e-9)
    assert np.array_equal(env.plant.positions(), q0)
    assert np.array_equal(ts.observation["theta"], env.plant.angles())


def test_the_default_policy_turns_the_grippers_when_the_policy_holds_the_orientation():
    env = make(ROD, ("grippers.orientation=policy",))
    theta0 = env.reset().observation["theta"].copy()
    steps = episode(env)
    assert steps[-1][0] == dm_env.StepType.LAST and env.diverged is None
    assert np.max(np.abs(steps[-1][3]["theta"] - theta0)) > 1e-3


# ----------------------------------------------------------------- 7. orientation law
def test_the_orientation_law_is_a_replaceable_part_of_the_task():
    """Eq. 31 (the default) turns the grippers; a law of zeros holds them exactly; any callable
    is called once per step with the true positions and unwrapped angles, and its rates are
    executed."""
    env = make(ROD)
    assert isinstance(env.task.orientation, control.orientation.OrientationLaw)
    env.reset()
    theta0 = env.plant.angles(wrapped=False).copy()
    episode(env)
    assert np.max(np.abs(env.plant.angles(wrapped=False) - theta0)) > 1e-3

    env.task.orientation = lambda q, theta: np.zeros(4)
    policy = env.default_policy()
    policy.reset()
    ts = env.reset()
    q0 = env.plant.positions()
    while not ts.last():
        ts = env.step(policy(ts))
        assert np.array_equal(env.plant.angles(wrapped=False), theta0)
    assert np.max(np.abs(env.plant.positions() - q0)) > 1e-3  # while the grippers moved

    calls, states = [], []

    def constant(q, theta):
        calls.append((q.copy(), theta.copy()))
        return [0.3] * 4

    env.task.orientation = constant
    policy.reset()
    ts = env.reset()
    while not ts.last():
        states.append((env.plant.positions().copy(), env.plant.angles(wrapped=False).copy()))
        ts = env.step(policy(ts))
    assert len(calls) == len(states) == 100
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(calls, states))
    np.testing.assert_allclose(env.plant.angles(wrapped=False) - theta0, 0.3, rtol=0, atol=1e-9)


# ----------------------------------------------------------------- 8. simulate
@pytest.mark.parametrize("noise", [None, Noise(measurement_std=0.02, actuation_std=0.05, bias_robot=2,
                                                bias_velocity=(0.05, 0.0))], ids=["exact", "noisy"])
def test_simulate_is_a_rollout_through_the_environment(noise):
    """simulate(record_every=5) is the hand loop over Environment(KinematicPlant, Task(None))
    with ControllerPolicy, sampled at every 5th step (the seed: one Generator for every draw)."""
    q0 = np.array([[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0], [0.8, 1.6]])
    c = load(PENTAGON).team.shape.c
    traj = simulate(control.FixSize(c, size=1.0), q0, dt=0.01, duration=1.0, noise=noise, seed=3,
                    record_every=5)
    assert traj.status == "completed"
    env = dm.Environment(KinematicPlant(q0, 0.01), dm.Task(None), control_every=1, steps=100, noise=noise,
                         seed=np.random.default_rng(3))
    policy = dm.ControllerPolicy(control.FixSize(c, size=1.0))
    policy.reset()
    ts = env.reset()
    t, q, u = [], [], []
    while True:
        action = policy(ts)
        if env.k % 5 == 0:
            t.append(env.t), q.append(env.plant.positions().copy()), u.append(np.array(action))
        if ts.last():
            break
        ts = env.step(action)
    assert len(t) == 21
    assert np.array_equal(traj.t, t) and np.array_equal(traj.q, q) and np.array_equal(traj.u, u)


def test_an_action_that_is_not_numbers_is_a_value_error_naming_the_shape():
    env = dm.make("paper_fig3_pentagon")
    env.reset()
    for bad in ("abc", {"velocity": 1}, [[1, "x"]]):
        with pytest.raises(ValueError, match=r"^the action must be \(N, d\) = \(5, 2\) velocities, m/s"):
            env.step(bad)

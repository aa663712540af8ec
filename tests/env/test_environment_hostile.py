"""The environment under hostile use: one action path (ActionError, divergence, saturation and
the safety filter for every form), observations the policy may change, pickling and deep
copies mid-episode, async vector envs, NumPy seeds, string overrides and gymnasium's checker."""

from __future__ import annotations

import copy
import pickle
import re
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deformbench.gym
from deformbench import catalog, cli, config, runner
from deformbench import env as dm
from deformbench.errors import ActionError, ConfigError, Status

#: Fig. 3 for 0.5 s: measurement and actuation noise, a fixed start, no speed limit.
PENTAGON = ("paper_fig3_pentagon", ["duration=0.5"])
#: The same without noise, max_speed 1 m/s.
LIMITED = ("paper_fig3_pentagon_noiseless", ["duration=0.5", "team.max_speed=1.0"])
#: Noisy measurements read by a safety filter (minimum distance, 0.1 m/s).
FILTERED = ("paper_fig3_pentagon", ["duration=0.5", "team.max_speed=1.0", "safety={min_distance: 0.3, max_speed: 0.1}"])
#: Random starts, no noise.
RANDOM = ("compare_kinematic", ["duration=0.5"])
KINEMATIC_3D = ("kinematic_3d", ["duration=0.5", "phases=[{strategy: fix_size, size: 1.0}]"])
ROD = ("paper_fig2_rod", ["duration=0.2", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.18}]"])
ROD_POLICY_TURNS = ("paper_fig2_rod", [*ROD[1], "grippers.orientation=policy"])
SERVO_ROD = ("compare_rod", ["duration=0.2", "grippers.actuation=position"])
RING = ("ring_pentagon", ["duration=0.2", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.17}]"])
CLOTH = ("cloth_lift", ["duration=0.2", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.32}]"])
CABLE_FILTERED = ("cable_arc", ["duration=0.2", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.30}]",
                                "safety={max_speed: 0.1}"])

EXPECTED = ("Expected real numbers: a float or integer dtype, not bool, complex, object or text; "
            "speeds are not limited")
#: What check_env warns of unbounded Boxes (the observations have no bounds, by design).
UNBOUNDED = {f"A Box {space} space {side} value is {sign}infinity. This is probably too {word}."
             for space in ("observation", "action")
             for side, sign, word in (("minimum", "-", "low"), ("maximum", "", "high"))}


def make(experiment, **kwargs) -> dm.Environment:
    name, overrides = experiment
    return dm.make(name, overrides, **kwargs)


def gym_make(experiment):
    name, overrides = experiment
    return gymnasium.make(f"deformbench/{name}-v0", overrides=overrides)


def same_step(a, b) -> bool:
    """Whether two dm_env TimeSteps are identical, bit for bit."""
    return ((a.step_type, a.reward, a.discount) == (b.step_type, b.reward, b.discount)
            and a.observation.keys() == b.observation.keys()
            and all(np.array_equal(a.observation[k], b.observation[k]) for k in a.observation))


# ----------------------------------------------------------------- malformed actions
def test_a_complex_action_raises_an_action_error_naming_the_spec():
    env = make(PENTAGON)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step(np.zeros((5, 2)) + 1j)
    assert str(info.value) == ("the action must be (N, d) = (5, 2) velocities, m/s; got complex numbers "
                               f"(complex128). {EXPECTED}")
    assert env.k == 0  # nothing ran


def test_an_object_array_action_raises_an_action_error():
    env = make(PENTAGON)
    env.reset()
    with pytest.raises(ActionError, match=re.escape("got ndarray that is not an array of numbers. " + EXPECTED)):
        env.step(np.zeros((5, 2), dtype=object))
    assert env.k == 0


@pytest.mark.parametrize(("action", "got"), [
    (np.zeros((5, 2), dtype=bool), "bool values"),
    ([["0.1", "0.2"]] * 5, "text"),
    ([[0.1, 0.2], [0.3]], "a ragged list"),
    (None, "NoneType that is not an array of numbers"),
], ids=["bool", "text", "ragged", "none"])
def test_an_action_that_is_not_real_numbers_raises_an_action_error(action, got):
    env = make(PENTAGON)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step(action)
    assert str(info.value) == f"the action must be (N, d) = (5, 2) velocities, m/s; got {got}. {EXPECTED}"


def test_a_wrong_shape_raises_an_action_error_naming_the_speed_limit():
    env = make(LIMITED)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step(np.zeros((2, 5)))
    assert str(info.value) == ("the action must be (N, d) = (5, 2) velocities, m/s; got shape (2, 5). Expected real "
                               "numbers: a float or integer dtype, not bool, complex, object or text; a robot faster "
                               "than max_speed = 1 m/s is slowed to it")
    assert isinstance(info.value, ValueError) and env.k == 0


def test_integer_and_float32_actions_are_taken_as_float64():
    env = make(LIMITED)
    env.reset()
    for action in (np.ones((5, 2), dtype=np.int8), np.ones((5, 2), dtype=np.uint64), [[0, 1]] * 5,
                   np.full((5, 2), 0.5, dtype=np.float32)):
        command = env.command(action)
        assert command.velocity.dtype == np.float64
        assert np.array_equal(command.velocity, env.command(np.asarray(action, dtype=np.float64)).velocity)


def test_a_dict_action_with_the_wrong_keys_names_the_keys():
    env = make(ROD_POLICY_TURNS)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step({"velocity": np.zeros((4, 2)), "turn": np.zeros(4)})
    assert str(info.value) == ('this experiment hands the gripper orientation to the policy: the action must be '
                               '{"velocity": (4, 2), "turn_rate": (4,)} (velocities, m/s; turn rates, rad/s); got '
                               "keys ['turn', 'velocity']. Expected real numbers: a float or integer dtype, not bool, "
                               "complex, object or text; a robot faster than max_speed = 0.2 m/s is slowed to it")
    with pytest.raises(ActionError, match=re.escape('the action\'s "turn_rate" must be (4,) turn rates, rad/s; '
                                                    "got complex numbers (complex128)")):
        env.step({"velocity": np.zeros((4, 2)), "turn_rate": np.zeros(4) * 1j})
    assert env.k == 0


def test_a_command_with_turn_rates_on_an_experiment_that_turns_the_grippers_itself_is_refused():
    env = make(ROD)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step(dm.Command(np.zeros((4, 2)), np.zeros(4)))
    assert str(info.value) == ("this experiment turns the grippers itself (its orientation law, or it holds them): "
                               "a Command's turn_rate must be None, got ndarray")


# ----------------------------------------------------------------- non-finite actions
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_a_non_finite_action_ends_the_episode_as_diverged_before_the_plant_runs(value):
    env = make(LIMITED)
    env.reset()
    env.step(np.zeros((5, 2)))
    q = env.plant.positions().copy()
    action = np.zeros((5, 2))
    action[4, 1] = value
    ts = env.step(action)
    assert ts.last() and (ts.discount, ts.reward) == (0.0, -1000.0)
    assert str(env.diverged) == "the action held non-finite velocities at step 1 (t = 0.01 s)"
    assert np.array_equal(env.plant.positions(), q) and env.k == 1
    assert np.isnan(ts.observation["q"]).all() and ts.observation["t"] == 0.01


def test_non_finite_turn_rates_end_the_episode_as_diverged():
    env = make(ROD_POLICY_TURNS)
    env.reset()
    ts = env.step({"velocity": np.zeros((4, 2)), "turn_rate": [0.0, np.nan, 0.0, 0.0]})
    assert ts.last() and ts.discount == 0.0
    assert str(env.diverged) == "the action held non-finite turn rates at step 0 (t = 0 s)"


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # squared speeds overflow, by design
def test_a_huge_finite_action_sums_past_overflow_and_is_not_taken_as_non_finite():
    """sum |v| overflows to inf at 1e308 m/s per robot: the exact check then decides."""
    env = make(LIMITED)
    env.reset()
    ts = env.step(np.full((5, 2), 1e308))
    assert ts.mid() and env.diverged is None
    np.testing.assert_allclose(np.linalg.norm(env.command(np.full((5, 2), 1e308)).velocity, axis=1), 1.0,
                               rtol=1e-15)


def test_a_policy_that_overflows_ends_the_run_diverged_naming_the_command():
    cfg = config.load(catalog.resolve(PENTAGON[0]), PENTAGON[1])
    result = runner.execute(cfg, policy=lambda timestep: np.full((5, 2), np.inf))
    assert result.status == Status.DIVERGED
    assert result.message == "diverged: the action held non-finite velocities at step 0 (t = 0 s)"
    assert np.isinf(result.data["u"]).all() and np.isfinite(result.data["q"]).all()


# ----------------------------------------------------------------- Commands
def test_a_command_with_a_too_fast_velocity_is_saturated():
    """70.7 m/s per robot under a 1 m/s limit: executed at 1 m/s, as the same array would be."""
    env = make(LIMITED)
    env.reset()
    other = copy.deepcopy(env)
    forged = dm.Command(np.full((5, 2), 50.0))
    command = env.command(forged)
    np.testing.assert_allclose(np.linalg.norm(command.velocity, axis=1), 1.0, rtol=1e-15)
    q0 = env.plant.positions().copy()
    assert same_step(env.step(forged), other.step(np.full((5, 2), 50.0)))
    np.testing.assert_allclose(np.linalg.norm(env.plant.positions() - q0, axis=1), 0.01, rtol=1e-12)


def test_a_command_goes_through_the_safety_filter_and_its_safety_is_recomputed():
    env = make(FILTERED)
    env.reset()
    other = copy.deepcopy(env)
    forged = dm.Command(np.full((5, 2), 50.0), None, safety="trust me")
    command = env.command(forged)
    assert command.safety is not None and command.safety is env.safety.last
    assert abs(command.safety.change - 0.9) < 1e-6  # saturated to 1 m/s, filtered to 0.1 m/s
    assert np.linalg.norm(command.velocity, axis=1).max() <= 0.1
    assert same_step(env.step(forged), other.step(np.full((5, 2), 50.0)))


def test_the_environments_own_command_is_read_only_and_executed_as_it_is():
    env = make(FILTERED)
    env.reset()
    other = copy.deepcopy(env)
    command = env.command(np.full((5, 2), 50.0))
    assert not command.velocity.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        command.velocity[0, 0] = 100.0
    assert same_step(env.step(command), other.step(np.full((5, 2), 50.0)))


def test_a_command_kept_from_an_earlier_state_is_filtered_again():
    env = make(FILTERED)
    env.reset()
    command = env.command(np.full((5, 2), 50.0))
    env.step(command)
    again = env.command(command)
    assert again is not command and again.safety is env.safety.last
    assert np.linalg.norm(again.velocity, axis=1).max() <= 0.1


# ----------------------------------------------------------------- observations
@pytest.mark.parametrize("experiment", [FILTERED, LIMITED, ROD, CLOTH],
                         ids=["kinematic-noisy-filtered", "kinematic-noiseless", "rod", "cloth"])
def test_mutating_every_array_of_an_observation_changes_nothing_of_the_next_step(experiment):
    env = make(experiment)
    ts = env.reset()
    twin, twin_ts = copy.deepcopy(env), ts
    policy = twin.default_policy()
    for _ in range(4):
        action = policy(twin_ts)
        for value in ts.observation.values():
            if isinstance(value, np.ndarray):
                value[...] = 1e6
        ts, twin_ts = env.step(action), twin.step(action)
        assert same_step(ts, twin_ts)
    assert np.array_equal(env._measured, twin._measured)


# ----------------------------------------------------------------- pickling
#: Every experiment pickled and deep-copied mid-episode; the slow step alone copies the cloth
#: (fast: test_mutating_every_array_of_an_observation_changes_nothing_of_the_next_step[cloth]
#: deep-copies a cloth and steps it on bit for bit) and deep-copies the servo rod and the
#: filtered cable (fast: their pickle-* cases; deepcopy-planar-mocap deep-copies a physics env).
COPIES = [pytest.param(experiment, clone, id=f"{how}-{name}",
                       marks=pytest.mark.slow if name == "cloth" or (how == "deepcopy" and name in (
                           "planar-servo", "cable-filtered")) else ())
          for how, clone in (("pickle", lambda e: pickle.loads(pickle.dumps(e))), ("deepcopy", copy.deepcopy))
          for name, experiment in (("kinematic-noisy", PENTAGON), ("kinematic-filtered", FILTERED),
                                   ("kinematic-random", RANDOM), ("kinematic-3d", KINEMATIC_3D),
                                   ("planar-mocap", ROD), ("planar-servo", SERVO_ROD), ("cloth", CLOTH),
                                   ("cable-filtered", CABLE_FILTERED))]


@pytest.mark.parametrize("experiment, clone", COPIES)
def test_a_copy_made_mid_episode_steps_on_bit_for_bit(experiment, clone):
    env = make(experiment)
    policy = env.default_policy()
    ts = env.reset()
    for _ in range(3):
        ts = env.step(policy(ts))
    twin = clone(env)
    assert twin is not env and twin.plant is not env.plant and (twin.safety is None) == (env.safety is None)
    twin_ts = ts
    while not ts.last():
        action = policy(ts)
        ts, twin_ts = env.step(action), twin.step(action)
        assert same_step(ts, twin_ts)
        assert np.array_equal(env.plant.positions(), twin.plant.positions())
    assert same_step(env.reset(), twin.reset())  # the next episode's draws too


def test_the_gymnasium_env_pickles_and_deep_copies_mid_episode():
    env = gym_make(PENTAGON)
    obs, _ = env.reset(seed=4)
    for _ in range(3):
        obs, *_ = env.step(np.full((5, 2), 0.1))
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    for k in range(5):
        action = np.full((5, 2), 0.05 * k)
        out = env.step(action)
        for twin in twins:
            got = twin.step(action)
            assert got[1:] == out[1:] and all(np.array_equal(got[0][key], out[0][key]) for key in out[0])


# ----------------------------------------------------------------- vector envs
def run_async(experiment, steps: int):
    """``steps`` zero actions through make_vec(..., "async") of 4 envs: the (t, reward,
    truncated) of each step, and the first observation."""
    name, overrides = experiment
    envs = gymnasium.make_vec(f"deformbench/{name}-v0", num_envs=4, vectorization_mode="async",
                              overrides=overrides)
    try:
        first, _ = envs.reset(seed=0)
        out = []
        for _ in range(steps):
            obs, reward, terminated, truncated, _ = envs.step(np.zeros(envs.action_space.shape))
            assert not terminated.any()
            out.append((obs["t"].tolist(), reward, truncated.tolist()))
    finally:
        envs.close()
    return first, out


def test_async_vector_envs_run_kinematic_episodes_through_autoresets():
    first, out = run_async(("compare_kinematic", ["duration=0.03", "record.every=0.01"]), 8)
    assert not np.array_equal(first["q"][0], first["q"][1])  # seeds 0..3: other random starts
    ts = [0.01, 0.02, 0.03, 0.0, 0.01, 0.02, 0.03, 0.0]
    assert [t for t, _, _ in out] == [[t] * 4 for t in ts]
    assert [trunc for _, _, trunc in out] == [[t == 0.03] * 4 for t in ts]
    assert all((reward == 0).all() == (t == 0.0) for (_, reward, _), t in zip(out, ts))  # autoreset steps pay 0


# fast: test_async_vector_envs_run_kinematic_episodes_through_autoresets (worker processes, autoresets);
# a physics env in a process: test_a_copy_made_mid_episode_steps_on_bit_for_bit[pickle-planar-mocap]
@pytest.mark.slow
def test_async_vector_envs_run_physics_episodes_through_autoresets():
    _, out = run_async(("paper_fig2_rod", ["duration=0.02", *ROD[1][1:]]), 6)
    ts = [0.01, 0.02, 0.0, 0.01, 0.02, 0.0]
    assert [t for t, _, _ in out] == [[t] * 4 for t in ts]
    assert [trunc for _, _, trunc in out] == [[t == 0.02] * 4 for t in ts]
    np.testing.assert_array_equal(out[0][1], out[3][1])  # each episode repeats the first


# ----------------------------------------------------------------- seeds
def test_env_make_takes_a_numpy_integer_seed():
    q = make(RANDOM, seed=np.int64(3)).reset().observation["q"]
    assert np.array_equal(q, make(RANDOM, seed=3).reset().observation["q"])
    assert not np.array_equal(q, make(RANDOM, seed=4).reset().observation["q"])


@pytest.mark.parametrize(("seed", "message"), [
    (-1, "seed: must be >= 0, got -1"),
    (2**32, "seed: must be <= 4.29497e+09, got 4294967296"),
    (np.float64(3.0), "seed: expected an integer"),
    (True, "seed: expected an integer, got true"),
], ids=["negative", "too-large", "float", "bool"])
def test_env_make_refuses_a_seed_that_is_not_a_32_bit_natural(seed, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        make(RANDOM, seed=seed)


def test_environment_seed_takes_numpy_integers_and_refuses_the_rest():
    env = make(RANDOM)
    env.seed(np.uint32(3))
    assert np.array_equal(env.reset().observation["q"], make(RANDOM, seed=3).reset().observation["q"])
    for bad, message in ((-1, "seed: expected an integer from 0 to 4294967295, got -1"),
                         (2**32, "seed: expected an integer from 0 to 4294967295, got 4294967296"),
                         (3.0, "seed: expected an integer from 0 to 4294967295, got float 3.0"),
                         (np.bool_(True), "seed: expected an integer from 0 to 4294967295, got bool np.True_"),
                         ("3", "seed: expected an integer from 0 to 4294967295, got str '3'")):
        with pytest.raises(ConfigError) as info:
            env.seed(bad)
        assert str(info.value) == message


def test_gymnasium_reset_takes_a_numpy_integer_seed():
    env = gym_make(RANDOM)
    first, _ = env.reset(seed=np.int64(3))
    again, _ = env.reset(seed=3)
    assert all(np.array_equal(first[k], again[k]) for k in first)
    with pytest.raises(ConfigError, match=re.escape("seed: expected an integer from 0 to 4294967295, got -2")):
        env.reset(seed=np.int16(-2))


def test_config_load_takes_a_numpy_integer_seed():
    cfg = config.load(catalog.resolve("compare_kinematic"), seed=np.int64(7))
    assert cfg.seed == 7 and type(cfg.seed) is int


def test_a_numpy_integer_seed_in_a_mapping_validates():
    raw = {**config.read(catalog.resolve("compare_kinematic")), "seed": np.uint8(9)}
    cfg = config.validate(raw)
    assert cfg.seed == 9 and type(cfg.seed) is int
    with pytest.raises(ConfigError, match=re.escape("seed: must be >= 0, got -1")):
        config.validate({**raw, "seed": np.int64(-1)})


def test_the_seed_flag_takes_integers_only(capsys):
    assert cli.main(["validate", "compare_kinematic", "--seed", "5"]) == 0
    assert cli.main(["validate", "compare_kinematic", "--seed", "-1"]) == 2
    assert "seed: must be >= 0, got -1 (set by --seed -1)" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        cli.main(["validate", "compare_kinematic", "--seed", "3.5"])
    assert info.value.code == 2 and "argument --seed: invalid int value: '3.5'" in capsys.readouterr().err


# ----------------------------------------------------------------- overrides
def test_a_single_string_of_overrides_is_one_override():
    assert make(("paper_fig3_pentagon", "duration=0.25")).steps == 25
    assert config.load(catalog.resolve("paper_fig3_pentagon"), "seed=3").seed == 3
    assert deformbench.gym.DeformbenchEnv("paper_fig3_pentagon", "duration=0.25").env.steps == 25


@pytest.mark.parametrize(("overrides", "got"), [
    (3, "int 3"),
    ({"seed": 3}, "a dict"),
    (b"seed=3", "a bytes"),
    (None, "NoneType null"),
], ids=["int", "mapping", "bytes", "none"])
def test_overrides_that_are_not_text_raise_a_config_error(overrides, got):
    with pytest.raises(ConfigError) as info:
        config.load(catalog.resolve("paper_fig3_pentagon"), overrides)
    assert str(info.value) == ("overrides: expected a KEY=VALUE str or a list of them, as --set takes "
                               f"(e.g. ['seed=3', 'duration=5']), got {got}")


def test_an_override_in_a_list_that_is_not_text_raises_a_config_error():
    with pytest.raises(ConfigError) as info:
        make(("paper_fig3_pentagon", ["duration=1", 3]))
    assert str(info.value) == ("overrides: each override must be a KEY=VALUE str, as --set takes (e.g. "
                               "'duration=5'), got int 3")


# ----------------------------------------------------------------- gymnasium's checker
@pytest.mark.parametrize("experiment", [KINEMATIC_3D, CABLE_FILTERED, RING], ids=["kinematic-3d", "cable", "ring"])
def test_check_env_passes_warning_only_of_unbounded_boxes(experiment):
    env = gym_make(experiment)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    messages = {re.sub(r"\x1b\[[0-9;]*m", "", str(w.message)).removeprefix("WARN: ") for w in caught}
    bounded = env.unwrapped.env.max_speed is not None
    assert messages == {m for m in UNBOUNDED if not (bounded and "action" in m)}
    env.close()

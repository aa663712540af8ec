"""deformbench.gym: the shipped experiments as gymnasium environments."""

from __future__ import annotations

import importlib
import math
import re
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deformbench.gym
from deformbench import catalog
from deformbench import env as dm

PENTAGON = "deformbench/paper_fig3_pentagon-v0"
SHORT = ["duration=0.5"]
# Fig. 2 rod for 0.2 s: one phase that fits in it, no video.
ROD = ["duration=0.2", "render.enabled=false", "phases=[{strategy: fix_size, size: 0.18}]"]
#: What check_env warns of unbounded Boxes: the observations have no bounds, by design, and the
#: action none when the experiment sets no max_speed.
UNBOUNDED_OBSERVATION = {"A Box observation space minimum value is -infinity. This is probably too low.",
                         "A Box observation space maximum value is infinity. This is probably too high."}
UNBOUNDED_ACTION = {"A Box action space minimum value is -infinity. This is probably too low.",
                    "A Box action space maximum value is infinity. This is probably too high."}


def registered() -> set[str]:
    return {spec.name for spec in gymnasium.registry.values() if spec.namespace == "deformbench"}


def test_every_shipped_experiment_is_registered_once():
    assert registered() == set(catalog.shipped())
    assert all(gymnasium.spec(f"deformbench/{name}-v0").kwargs == {"experiment": name}
               for name in catalog.shipped())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        deformbench.gym.register()
        importlib.reload(deformbench.gym)
    assert registered() == set(catalog.shipped())


def test_import_without_gymnasium_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    monkeypatch.delitem(sys.modules, "deformbench.gym")
    with pytest.raises(ImportError) as info:
        importlib.import_module("deformbench.gym")
    assert str(info.value) == "deformbench.gym needs gymnasium: pip install 'deformbench[gym]'"


@pytest.mark.parametrize(("env_id", "overrides", "action"), [
    (PENTAGON, SHORT, (-math.inf, math.inf)),          # no max_speed: an unbounded action
    ("deformbench/paper_fig2_rod-v0", ROD, (-0.2, 0.2)),
])
def test_check_env_passes_and_warns_only_of_unbounded_boxes(env_id, overrides, action):
    env = gymnasium.make(env_id, overrides=overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    messages = {re.sub(r"\x1b\[[0-9;]*m", "", str(w.message)).removeprefix("WARN: ") for w in caught}
    assert messages == UNBOUNDED_OBSERVATION | (set() if math.isfinite(action[1]) else UNBOUNDED_ACTION)
    space = env.action_space
    assert (space.shape, space.dtype) == (env.unwrapped.env.action_spec().shape, np.float64)
    assert (space.low.min(), space.low.max(), space.high.min(), space.high.max()) == (action[0], action[0],
                                                                                      action[1], action[1])
    obs, info = env.reset()
    assert obs.keys() == env.observation_space.keys()
    for key, box in env.observation_space.items():
        assert (type(obs[key]), obs[key].dtype, obs[key].shape) == (np.ndarray, np.float64, box.shape)
    assert (obs["t"].shape, obs["q"].shape, info) == ((), space.shape, {"t": 0.0})
    env.close()
    env.close()


def test_reset_seed_repeats_and_different_seeds_differ():
    env = gymnasium.make("deformbench/compare_kinematic-v0", overrides=SHORT)  # random starts
    first, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    other, _ = env.reset(seed=4)
    assert all(np.array_equal(first[k], again[k]) for k in first)
    assert not np.array_equal(first["q"], other["q"])
    # reset(seed=s) starts the episode that `deformbench run --seed s` runs
    np.testing.assert_array_equal(first["q"], dm.make("compare_kinematic", SHORT, seed=3).reset().observation["q"])


@pytest.mark.parametrize(("env_id", "overrides", "duration", "expected_steps"), [
    (PENTAGON, SHORT, 0.5, 50),                          # control_dt = dt = 0.01 s
    ("deformbench/paper_fig2_rod-v0", ROD, 0.2, 20),     # control_dt = 5 dt = 0.01 s
])
def test_default_policy_runs_to_the_time_limit(env_id, overrides, duration, expected_steps):
    env = gymnasium.make(env_id, overrides=overrides)
    policy = env.unwrapped.default_policy()
    obs, _ = env.reset(seed=0)
    gamma0, steps, done = obs["gamma"], 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        steps, done = steps + 1, terminated or truncated
        assert type(reward) is float
    assert (terminated, truncated, "diverged" in info) == (False, True, False)
    assert steps == round(duration / env.unwrapped.control_dt) == expected_steps
    assert math.isclose(info["t"], duration)
    assert obs["gamma"] < gamma0
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.unwrapped.step(policy(obs))


def test_policy_orientation_is_a_dict_action():
    env = gymnasium.make("deformbench/compare_rod-v0", overrides=["duration=0.1", "grippers.orientation=policy"])
    assert set(env.action_space.keys()) == {"velocity", "turn_rate"}
    assert (env.action_space["velocity"].shape, env.action_space["turn_rate"].shape) == ((4, 2), (4,))
    policy = env.unwrapped.default_policy()
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        obs, _, terminated, truncated, _ = env.step(policy(obs))
    assert (terminated, truncated) == (False, True)


def test_vector_env_batches_observations():
    envs = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(PENTAGON, overrides=SHORT)] * 3)
    obs, _ = envs.reset(seed=[0, 1, 2])
    for _ in range(5):
        obs, rewards, terminated, truncated, _ = envs.step(np.zeros(envs.action_space.shape))
    assert {k: v.shape for k, v in obs.items()} == {"q": (3, 5, 2), "t": (3,), "c": (3, 5, 2), "gamma": (3,),
                                                    "s_d": (3,), "alpha_h": (3,)}
    assert (rewards.shape, terminated.tolist(), truncated.tolist()) == ((3,), [False] * 3, [False] * 3)
    np.testing.assert_allclose(obs["t"], [0.05] * 3)
    envs.close()


def test_divergence_terminates_with_the_reason():
    env = gymnasium.make(PENTAGON, overrides=[*SHORT, "controller.gain=1000"])
    policy = env.unwrapped.default_policy()
    obs, _ = env.reset(seed=0)
    steps, done = 0, False
    while not done:
        last = obs
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        steps, done = steps + 1, terminated or truncated
    assert (terminated, truncated, reward) == (True, False, -1000.0)  # reward.diverged
    assert steps == 7  # of 50: gain 1000 makes the 0.01 s Euler step unstable
    assert info["diverged"] == str(env.unwrapped.env.diverged)
    assert info["diverged"].startswith("robot positions left the bound")
    assert all(np.array_equal(obs[k], last[k]) for k in obs)  # the last finite observation


def test_render_modes_other_than_none_are_refused():
    with pytest.raises(ValueError, match="deformbench render"):
        deformbench.gym.DeformbenchEnv("paper_fig3_pentagon", SHORT, render_mode="rgb_array")

"""The environment with one speed limit per robot (team.max_speed a list): its action spec,
its saturation, the gym Box and the limits it states when it refuses an action."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from dm_env import specs

import deformbench.gym  # noqa: F401 (registers the environments)
from deformbench import env as dm
from deformbench.errors import ActionError

#: Fig. 3's pentagon without noise for 0.5 s, robot i limited to LIMITS[i].
LIMITS = [0.1, 0.2, 0.3, 0.4, 0.5]
PER_ROBOT = ["duration=0.5", f"team.max_speed={LIMITS}"]
NAME = "paper_fig3_pentagon_noiseless"


def test_the_action_spec_bounds_each_robots_row_by_its_own_limit():
    spec = dm.make(NAME, PER_ROBOT).action_spec()
    bound = np.repeat(np.array(LIMITS)[:, None], 2, axis=1)
    assert type(spec) is specs.BoundedArray
    assert (spec.shape, spec.dtype, spec.name) == ((5, 2), np.float64, "velocity")
    assert np.array_equal(spec.minimum, -bound) and np.array_equal(spec.maximum, bound)
    spec.validate(bound)
    with pytest.raises(ValueError):
        spec.validate(np.where(np.arange(5)[:, None] == 1, 0.3, 0.0))  # robot 1's 0.3 > its 0.2


def test_the_gym_box_bounds_each_robots_row_by_its_own_limit():
    env = gymnasium.make(f"deformbench/{NAME}-v0", overrides=PER_ROBOT)
    bound = np.repeat(np.array(LIMITS)[:, None], 2, axis=1)
    assert np.array_equal(env.action_space.low, -bound) and np.array_equal(env.action_space.high, bound)
    env.close()


def test_each_fast_robot_is_executed_at_its_own_limit_and_slow_ones_untouched():
    env = dm.make(NAME, PER_ROBOT)
    action = np.array([[1.0, 0.0], [0.0, -0.15], [0.6, 0.8], [0.3, 0.0], [-3.0, 4.0]])
    v = env.command(action).velocity
    assert np.array_equal(v[0], [0.1, 0.0])
    assert np.array_equal(v[1], action[1])  # 0.15 m/s, below robot 1's 0.2
    assert np.array_equal(v[2], np.array([0.6, 0.8]) * 0.3)  # direction kept
    assert np.array_equal(v[3], action[3])  # 0.3 m/s, below robot 3's 0.4
    assert np.array_equal(v[4], np.array([-3.0, 4.0]) * 0.1)


def test_one_limit_and_n_equal_limits_give_the_same_episode_bit_for_bit():
    runs, fastest = [], 0.0
    for limit in ("0.2", "[0.2, 0.2, 0.2, 0.2, 0.2]"):
        env = dm.make(NAME, ["duration=0.5", f"team.max_speed={limit}"])
        policy, step = env.default_policy(), env.reset()
        q = [step.observation["q"]]
        while not step.last():
            command = env.command(policy(step))
            fastest = max(fastest, float(np.max(np.linalg.norm(command.velocity, axis=1))))
            step = env.step(command)
            q.append(step.observation["q"])
        runs.append(np.array(q))
    assert runs[0].shape == (51, 5, 2)
    assert np.array_equal(runs[0], runs[1])
    assert abs(fastest - 0.2) <= 4 * np.spacing(0.2)  # the limit was active


def test_a_refused_action_states_each_robots_limit():
    env = dm.make(NAME, PER_ROBOT)
    env.reset()
    with pytest.raises(ActionError) as info:
        env.step(np.zeros((5, 3)))
    assert str(info.value) == ("the action must be (N, d) = (5, 2) velocities, m/s; got shape (5, 3). Expected real "
                               "numbers: a float or integer dtype, not bool, complex, object or text; a robot faster "
                               "than its own max_speed (robots 0..4: 0.1, 0.2, 0.3, 0.4, 0.5 m/s) is slowed to it")

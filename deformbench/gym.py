"""Gymnasium environments of the experiments: ``import deformbench.gym`` registers them. ::

    import gymnasium
    import deformbench.gym  # noqa: F401  (registers deformbench/<experiment>-v0)

    env = gymnasium.make("deformbench/paper_fig3_pentagon-v0", overrides=["duration=5"])
    obs, info = env.reset(seed=0)

Each shipped experiment (``deformbench list``) is ``deformbench/<name>-v0``; any experiment
file is ``DeformbenchEnv(path)``. The environment is :func:`deformbench.env.make`'s dm_env
environment behind gymnasium's API: see :mod:`deformbench.env` for the observations, the
reward and the episode ends.
"""

from __future__ import annotations

from collections.abc import Sequence

import dm_env
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ModuleNotFoundError as exc:
    raise ImportError("deformbench.gym needs gymnasium: pip install 'deformbench[gym]'") from exc

from deformbench import catalog, seeds
from deformbench import env as dm

__all__ = ["DeformbenchEnv", "register"]


def _box(spec) -> spaces.Box:
    """The Box of a dm_env spec, float64, with its bounds (-inf, inf when it has none)."""
    low, high = (np.full(spec.shape, getattr(spec, bound, default), dtype=np.float64)
                 for bound, default in (("minimum", -np.inf), ("maximum", np.inf)))
    return spaces.Box(low, high, spec.shape, np.float64)


class DeformbenchEnv(gymnasium.Env):
    """One experiment as a ``gymnasium.Env`` (N robots, times in s, lengths in m).

    Args:
        experiment: a YAML path or a shipped experiment's name.
        overrides: ``KEY=VALUE`` expressions, as ``deformbench run --set`` takes (a single str
            is one expression).
        seed: replaces the experiment's seed until ``reset(seed=...)`` gives another (a Python
            or NumPy integer).
        observations: the observation keys (default: all the simulator has).
        render_mode: None only; videos come from ``deformbench run`` or ``deformbench render``.

    Spaces: the observation is a dict of float64 arrays, one per key (q (N, d), t (), gamma (),
    ... as :mod:`deformbench.env.task` lists them), each an unbounded Box. The action is the
    (N, d) velocity command (d = 2 or 3), m/s, a Box within +-max_speed when the experiment
    sets one (row i within robot i's own limit when it sets one per robot), or a Dict adding
    ``turn_rate`` ((N,) in the plane, (N, 3) in 3D), rad/s, when it sets
    ``grippers.orientation: policy``. A team of double integrators under a law that outputs
    accelerations (herguedas) takes the (N, d) acceleration, m/s^2, a Box within +-max_accel
    when the experiment sets one.

    Episodes: a step runs one controller period (:attr:`control_dt`). ``truncated`` at the
    experiment's duration; ``terminated`` when the simulation diverges, with the reason in
    ``info["diverged"]``, the last finite observation (that of the step before) and the reward
    ``reward.diverged`` of the experiment (default -1000).
    ``info["t"]`` is the time, s. The reward is the experiment's, r = -gamma by default.
    """

    metadata = {"render_modes": []}

    def __init__(self, experiment: str, overrides: str | Sequence[str] = (), seed: int | None = None,
                 observations: Sequence[str] | None = None, render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode must be None, got {render_mode!r}: videos come from "
                             "`deformbench run` or `deformbench render`")
        self.render_mode = None
        self.env = dm.make(experiment, overrides, seed, observations=observations)
        self.control_dt = self.env.control_dt
        self.observation_space = spaces.Dict({k: _box(s) for k, s in self.env.observation_spec().items()})
        action = self.env.action_spec()
        self.action_space = (spaces.Dict({k: _box(s) for k, s in action.items()}) if isinstance(action, dict)
                             else _box(action))
        self._obs = None

    def _observation(self, timestep: dm_env.TimeStep) -> dict[str, np.ndarray]:
        """New float64 arrays of the observation (the last finite one after a divergence)."""
        if self.env.diverged is None:
            self._obs = {k: np.array(v, dtype=np.float64) for k, v in timestep.observation.items()}
        return {k: v.copy() for k, v in self._obs.items()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: (observation, {"t": 0.0}); ``seed`` (a Python or NumPy integer from
        0 to 2**32 - 1; ConfigError otherwise) re-seeds this and later episodes."""
        if seed is not None:
            seed = seeds.check(seed)  # gymnasium itself takes Python ints only
        super().reset(seed=seed)
        if seed is not None:
            self.env.seed(seed)
        return self._observation(self.env.reset()), {"t": self.env.t}

    def step(self, action):
        """One controller period: (observation, reward, terminated, truncated, info)."""
        if self._obs is None:
            raise gymnasium.error.ResetNeeded("call reset() before step(), and after an episode ends")
        timestep = self.env.step(action)
        info = {"t": self.env.t}
        terminated = self.env.diverged is not None
        if terminated:
            info["diverged"] = str(self.env.diverged)
        obs = self._observation(timestep)
        if timestep.last():
            self._obs = None
        return obs, float(timestep.reward), terminated, timestep.last() and not terminated, info

    def default_policy(self):
        """The experiment's own law and phases as a policy of this environment's observations,
        observation -> action (it reads q and t; theta too when the policy turns the grippers, and
        velocity under a law that outputs accelerations)."""
        policy = self.env.default_policy()

        def act(obs):
            first = obs["t"] == 0.0
            if first and hasattr(policy, "reset"):
                policy.reset()
            step_type = dm_env.StepType.FIRST if first else dm_env.StepType.MID
            return policy(dm_env.TimeStep(step_type, None, None, {**obs, "t": float(obs["t"])}))

        return act

    def close(self) -> None:
        """Release the simulation; calling it again does nothing."""
        self.env.close()


def register() -> None:
    """Register ``deformbench/<name>-v0`` for every shipped experiment not registered yet."""
    for name in catalog.shipped():
        env_id = f"deformbench/{name}-v0"
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=f"{__name__}:DeformbenchEnv", kwargs={"experiment": name})


register()

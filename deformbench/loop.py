"""The one loop: a policy rolled out through an environment, with observers attached.

Every run goes through :func:`rollout`: ``deformbench run`` (recording as an observer),
:func:`deformbench.kinematic.simulate`, the sweeps and the benchmarks. Its phases, once per
controller period::

    timestep = env.reset()                     # initialize: the task places the plant
    loop:
        stop?            -> interrupted        # a signal arrived (checked once per period)
        diverged?        -> diverged           # the last step ended the episode, discount 0
        command = env.command(policy(timestep))  # sense (the observation) and control
        observer(timestep, command)            # record
        last?            -> completed          # the duration is reached
        timestep = env.step(command)           # actuate and step the physics

The policy is asked for a command at the final state too (recorded, never executed), so
every recorded row holds the command for its state.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from deformbench.errors import Diverged, Status

__all__ = ["Diverged", "Observer", "rollout"]

#: Called with each timestep and the command the policy chose for it (as the environment
#: accepted it: a :class:`deformbench.env.Command`).
Observer = Callable[[object, object], None]


def rollout(env, policy, *, observers: Sequence[Observer] = (),
            stop: Callable[[], str | None] | None = None) -> tuple[Status, str]:
    """Run one episode of ``env`` under ``policy``: (status, a one-line message).

    Args:
        env: a :class:`deformbench.env.Environment` (any dm_env environment with ``steps``,
            ``k``, ``t`` and ``diverged``).
        policy: timestep -> action; its ``reset()`` is called first if it has one.
        observers: see :data:`Observer`, called in order.
        stop: returns a reason (e.g. "interrupted by SIGINT") to end the episode early.
    """
    if hasattr(policy, "reset"):
        policy.reset()
    timestep = env.reset()
    while True:
        reason = stop() if stop is not None else None
        if reason is not None:
            return Status.INTERRUPTED, f"{reason} at step {env.k} (t = {env.t:.6g} s)"
        if env.diverged is not None:
            return Status.DIVERGED, f"diverged: {env.diverged}"
        command = env.command(policy(timestep))
        for observe in observers:
            observe(timestep, command)
        if timestep.last():
            return Status.COMPLETED, f"completed {env.t:g} s in {env.k} steps"
        timestep = env.step(command)

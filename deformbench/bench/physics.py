"""Physics-loop overhead: a whole deformbench run against bare ``mujoco.mj_step``.

The run is a shipped experiment without video; its wall time per step (what summary.json
reports: the loop and the records derived from it after the loop) is divided by the time per
step of ``mj_step`` alone, replaying the same inputs (mocap poses step by step, or the actuator
controls of a controller period in one ``mj_step(model, data, n)`` call: what
:meth:`~deformbench.physics.MujocoPlant.advance` writes into MjData) on the same
compiled model from the same start state, so both integrate the same trajectory. A ratio of 1
means the testbed costs nothing beyond physics.

The same replay plus the least a Python controller can do at each step (read the gripper
positions, one (2N + 2, 2N) matrix product) is the floor of any per-step controller written in
Python, against which the run's ratio is to be read; it and the bare replay take turns every
:data:`CHUNK_STEPS` steps from the same state (:meth:`Replay.least`).

A run and its replay are measured together (:meth:`Replay.interleaved`): the replay steps
between the run's controller periods, :data:`CHUNK_STEPS` physics steps at a time (tens of
milliseconds), so both halves of a pair see the machine in the same state. Measured one after
the other, a second apart, the two halves of a pair drifted apart by up to a quarter.
"""

from __future__ import annotations

import time

import numpy as np

from deformbench import runner
from deformbench.config import Config
from deformbench.env import environment

__all__ = ["CASES", "CHUNK_STEPS", "SHIPPED_RATES", "Replay", "run_step"]

#: (label, experiment, --set overrides) of the cases measured.
CASES = (
    ("rod, mocap", "paper_fig2_rod", ()),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",)),
    ("ring, mocap", "ring_pentagon", ()),
    ("sheet, mocap", "sheet_square", ()),
)
#: The cases measured at the experiments' own controller and physics rates (100 Hz and 500 Hz),
#: with their targets: the actuated bases' (MuJoCo steps them in C between controller calls)
#: beside the mocap ring's.
SHIPPED_RATES = (
    ("rod, mocap", "paper_fig2_rod", (), "<= 1.08"),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",), "<= 1.08"),
    ("ring, mocap", "ring_pentagon", (), "<= 1.08"),
    ("ring, actuated bases", "actuated_ring", (), "<= 1.05"),
)


#: Physics steps the run takes before the replay takes the same steps (about 20-60 ms each).
CHUNK_STEPS = 250


def run_step(cfg: Config) -> float:
    """Wall seconds per physics step of one full run of ``cfg`` in memory
    (:func:`deformbench.runner.execute`: the loop and the records derived from it)."""
    return runner.execute(cfg).summary["wall_time"] / cfg.steps


class Replay:
    """The inputs a run of ``cfg`` gives its model, recorded once, replayed on demand.

    :meth:`bare` replays them with ``mj_step`` alone; :meth:`least` with the least a Python
    controller does before each step (read the gripper positions, multiply them by a
    (2N + 2, 2N) matrix; the result is not used, so the trajectory is the same replay) and
    bare, in turns. Both give seconds per step and check that the replay ended where the run
    did.
    """

    def __init__(self, cfg: Config):
        env = environment(cfg, observations=("q", "t"), reward=False)
        plant, policy = env.plant, env.default_policy()
        d = plant.data
        self.periods = []  # per controller period: its steps, the controls, what advance() wrote each step
        schedule = plant.schedule

        def spy(n):
            writes = schedule(n)
            self.periods.append((n, d.ctrl.copy(), [(target, values.copy()) for target, values in writes]))
            return writes

        policy.reset()
        timestep = env.reset()
        self.start = plant.save()
        plant.schedule = spy
        while not timestep.last():
            timestep = env.step(policy(timestep))
        del plant.schedule
        self.plant, self.end = plant, d.qpos.copy()
        self.matrix = np.ones((2 * plant.N + 2, 2 * plant.N))
        self.steps = sum(n for n, _, _ in self.periods)

    def bare(self) -> float:
        """Seconds per step of the replay with ``mj_step`` alone."""
        self.plant.restore(self.start)
        elapsed = self._segment(0, len(self.periods), False)
        self._check()
        return elapsed / self.steps

    def least(self) -> tuple[float, float]:
        """(least, bare) seconds per step: the replay with the least Python controller before
        each step and the bare replay, taking turns every :data:`CHUNK_STEPS` steps: each turn
        replays its steps with the controller, restores the state it started from, and replays
        them bare."""
        plant = self.plant
        plant.restore(self.start)
        least = bare = 0.0
        for first, end in self._chunks():
            state = plant.save()
            least += self._segment(first, end, True)
            plant.restore(state)
            bare += self._segment(first, end, False)
        self._check()
        return least / self.steps, bare / self.steps

    def interleaved(self, cfg: Config) -> tuple[float, float]:
        """(run, replay) seconds per step: one run of ``cfg`` (as :func:`run_step` times it) with
        the bare replay taking the same steps in its chunks (:meth:`_chunks`), each as soon as
        the run has taken its periods, the last after the run; the replay's share is taken out
        of the run's wall time."""
        self.plant.restore(self.start)
        *inside, last = self._chunks()
        pending = iter(inside)
        chunk, periods, replayed = next(pending, None), 0, 0.0  # the next chunk, periods the run has taken

        def between() -> None:  # the loop's stop check, once per controller period: never stops
            nonlocal chunk, periods, replayed
            if chunk is not None and periods == chunk[1]:
                replayed += self._segment(*chunk, False)
                chunk = next(pending, None)
            periods += 1

        wall = runner.execute(cfg, stop=between).summary["wall_time"]
        rest = self._segment(*last, False)
        self._check()
        return (wall - replayed) / self.steps, (replayed + rest) / self.steps

    def _chunks(self):
        """(first, end) period ranges of at least :data:`CHUNK_STEPS` steps each (the last may
        be shorter), in order."""
        first, steps = 0, 0
        for i, (n, _, _) in enumerate(self.periods):
            steps += n
            if steps >= CHUNK_STEPS or i == len(self.periods) - 1:
                yield first, i + 1
                first, steps = i + 1, 0

    def _segment(self, first: int, end: int, controller: bool) -> float:
        """Seconds to replay periods ``first`` .. ``end`` - 1 from where the replay stands."""
        import mujoco

        plant, matrix = self.plant, self.matrix
        m, d = plant.model, plant.data
        t0 = time.perf_counter()
        for n, ctrl, writes in self.periods[first:end]:
            d.ctrl[:] = ctrl
            if not (writes or controller):  # servos and bases: the period's n steps in one call, in C
                mujoco.mj_step(m, d, n)
                continue
            for j in range(n):
                if controller:
                    matrix @ plant.positions().reshape(-1)
                for target, values in writes:
                    target[:] = values[j]
                mujoco.mj_step(m, d)
        return time.perf_counter() - t0

    def _check(self) -> None:
        if not np.array_equal(self.plant.data.qpos, self.end):
            raise RuntimeError("the replay did not end where the run did: its inputs are not the run's")

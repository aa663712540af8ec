"""Your own controller on the MuJoCo rod: the experiment's law plus grasp-force feedback.

The paper's Fig. 2 rod (``paper_fig2_rod``): four grippers shape an elastic rod into a square
with the deformation law. Here a policy of our own adds a proportional correction on the
force each gripper exerts on the rod, so the rod is shaped while being held more gently:

    u_i = u_law,i - k f_i        (then each robot's speed saturated at the team's max_speed)

``grasp_force`` is the force a gripper exerts *on* the rod, so a gripper relieves it by moving
against it, the way the rod pulls the gripper (moving along it, k < 0, pulls harder).

    python examples/force_feedback.py                 # the plan in 15 s, with video
    python examples/force_feedback.py --duration 30   # the experiment's own 30 s
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import deformbench.env
from deformbench import catalog, config, runner

EXPERIMENT = "paper_fig2_rod"
GAIN = 0.15  # k, (m/s)/N; from about 0.25 on, the 100 Hz loop chatters on the stiff rod


class ForceFeedback:
    """The experiment's own law, plus a velocity of ``gain`` (m/s)/N against each grasp force."""

    # The observation keys this policy reads: the environment computes only these.
    observations = ("q", "t", "grasp_force")

    def __init__(self, law, gain: float, max_speed: float):
        self.law, self.gain, self.max_speed = law, gain, max_speed

    def reset(self) -> None:  # called before each episode
        self.law.reset()

    def phase(self, t: float) -> int:  # the active phase, recorded in timeseries.npz
        return self.law.phase(t)

    def __call__(self, timestep) -> np.ndarray:
        u = self.law(timestep) - self.gain * timestep.observation["grasp_force"]
        # Saturate each robot's speed at max_speed, keeping its direction.
        speed = np.linalg.norm(u, axis=1, keepdims=True)
        return u * np.minimum(1.0, self.max_speed / np.maximum(speed, 1e-12))


def experiment(duration: float, video: bool) -> config.Config:
    """The rod's config with its plan (duration and phase ends) scaled to ``duration`` seconds."""
    path = catalog.resolve(EXPERIMENT)
    full = config.load(path)  # the shipped plan: 30 s, phases ending at 10, 20 and 30 s
    scale = duration / full.duration
    overrides = [f"duration={duration}"]
    overrides += [f"phases[{i}].until={p.until * scale}" for i, p in enumerate(full.phases)]
    if not video:
        overrides.append("render.enabled=false")
    return config.load(path, overrides)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/force_feedback", help="the run folder")
    parser.add_argument("--duration", type=float, default=15.0,
                        help="simulated seconds; the 30 s plan is scaled to it (default 15)")
    parser.add_argument("--no-video", action="store_true", help="write no video.mp4")
    args = parser.parse_args(argv)
    cfg = experiment(args.duration, video=not args.no_video)

    # The experiment's own law and phases, as its environment hands them out (runner.run
    # builds its own environment to run in; we only borrow this one's default policy).
    law = deformbench.env.environment(cfg).default_policy()
    policy = ForceFeedback(law, GAIN, cfg.team.max_speed)

    # Our policy into a run folder: config.yaml, timeseries.npz, summary.json, figure.png, video.
    ours = runner.run(cfg, args.out, force=True, policy=policy)
    # The experiment's own law, same config and seed, in memory only (nothing written).
    plain = runner.execute(cfg)

    print(f"run folder: {args.out} ({ours.status})")
    video = Path(args.out) / "video.mp4"  # summary "video" says how it went (absent: --no-video)
    print(f"video:      {video if video.exists() else 'none'} ({ours.summary.get('video', '--no-video')})")
    print(f"data:       {args.out}/timeseries.npz (grasp_force, gamma, q, ...), {args.out}/summary.json")
    print(f"{'':24}{'peak grasp force, N':>22}{'final gamma, m^2':>20}")
    for name, r in (("experiment's law", plain), ("law + force feedback", ours)):
        print(f"{name:24}{r.summary['peak_grasp_force']:22.4f}{r.summary['gamma_final']:20.3g}")
    return {"folder": args.out, "policy": ours.summary, "plain": plain.summary}


if __name__ == "__main__":
    main()

"""`make demo` until the experiment runner lands: the paper's quantities for a pentagon team."""

import numpy as np

from deformbench import Noise, control, shape, simulate


def main() -> None:
    angles = 2 * np.pi * np.arange(5) / 5
    c = np.column_stack([np.cos(angles), np.sin(angles)])  # desired regular pentagon
    q0 = np.random.default_rng(0).normal(size=(5, 2))  # robots scattered at random
    law = control.FixSize(c, size=1.0)  # strategy S1: team size s_d -> 1 m
    noise = Noise(measurement_std=0.01, actuation_std=0.01, bias_robot=1, bias_velocity=(0.05, 0.0))
    traj = simulate(law, q0, dt=0.01, duration=30.0, noise=noise, seed=0)
    print(f"{'t [s]':>6} {'gamma':>10} {'s_q [m]':>8} {'s_d [m]':>8} {'alpha_h [deg]':>14}")
    for k in range(0, len(traj.t), 300):
        f = shape.fit(traj.q[k], c)
        print(f"{traj.t[k]:6.1f} {f.gamma:10.3e} {f.s_q:8.4f} {f.s_d:8.4f} {np.degrees(f.alpha_h):14.3f}")


if __name__ == "__main__":
    main()

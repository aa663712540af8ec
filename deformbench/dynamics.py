"""Robot dynamics beyond the paper's single integrator (docs/dynamics.md): the exact discrete
update of each model and the conversion of a law's velocity command into its input.

Two models, each over a step dt with its input held (exact for piecewise-constant inputs):

- **Double integrator** (dq/dt = v, dv/dt = a): :func:`double_integrator_step`, with the
  acceleration of velocity tracking, a = k_v (u - v) clipped to a largest norm per robot
  (:func:`track`), or a law's own acceleration clipped the same way (:func:`clip_norm`).
- **Unicycle** (dx/dt = v cos th, dy/dt = v sin th, dth/dt = w): :func:`unicycle_step`, the exact
  arc, with (v, w) from the Robotarium's offset-point diffeomorphism (:func:`offset_command`)
  and then the turn-rate and wheel-speed limits (:func:`limit_unicycle`).

Every function takes and returns arrays of all N robots at once; nothing here knows a config.
"""

from __future__ import annotations

import numpy as np

__all__ = ["clip_norm", "double_integrator_step", "limit_unicycle", "offset_command", "offset_point", "offset_velocity",
           "track", "unicycle_step"]


def double_integrator_step(q: np.ndarray, v: np.ndarray, a: np.ndarray, dt: float) -> None:
    """q <- q + dt v + dt^2/2 a, v <- v + dt a in place: the exact update of N double
    integrators over dt under the held accelerations a.

    Args:
        q: (N, d) positions, m (updated in place).
        v: (N, d) velocities, m/s (updated in place).
        a: (N, d) accelerations, m/s^2.
        dt: the step, s.
    """
    q += dt * v + (0.5 * dt * dt) * a
    v += dt * a


def track(u: np.ndarray, v: np.ndarray, gain: float, max_accel: float | None) -> tuple[np.ndarray, bool]:
    """The velocity-tracking acceleration a = k_v (u - v), each robot's scaled down to norm
    ``max_accel`` where it is longer (its direction kept, :func:`clip_norm`).

    Args:
        u: (N, d) commanded velocities, m/s.
        v: (N, d) velocities, m/s.
        gain: k_v, 1/s.
        max_accel: the largest norm of a robot's acceleration, m/s^2 (None: none).

    Returns:
        (a (N, d) in m/s^2, whether some robot's acceleration was clipped).
    """
    a = gain * (u - v)
    if max_accel is None:
        return a, False
    return clip_norm(a, max_accel)


def clip_norm(a: np.ndarray, largest: float) -> tuple[np.ndarray, bool]:
    """Each row of a, (N, d), longer than ``largest`` scaled down to it, its direction kept.

    Returns:
        (a itself when no row is longer, else a new (N, d) array; whether some row was clipped).
    """
    norm = np.sqrt(np.einsum("ij,ij->i", a, a))
    over = norm > largest
    if not over.any():
        return a, False
    a = a.copy()
    a[over] *= (largest / norm[over])[:, None]
    return a, True


def offset_point(x: np.ndarray, heading: np.ndarray, offset: float) -> np.ndarray:
    """(N, 2) the offset points p = x + l (cos th, sin th) of unicycles at x (N, 2), m, with
    headings th (N,), rad, for the offset l, m."""
    return x + offset * np.column_stack([np.cos(heading), np.sin(heading)])


def offset_command(u: np.ndarray, heading: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The unicycle inputs that move each offset point at the commanded velocity (the
    Robotarium's near-identity diffeomorphism): v = cos th ux + sin th uy,
    w = (-sin th ux + cos th uy) / l.

    Args:
        u: (N, 2) commanded velocities of the offset points, m/s.
        heading: (N,) headings th, rad.
        offset: l, m (> 0).

    Returns:
        (v (N,) forward speeds in m/s, w (N,) turn rates in rad/s).
    """
    c, s = np.cos(heading), np.sin(heading)
    ux, uy = u[:, 0], u[:, 1]
    return c * ux + s * uy, (c * uy - s * ux) / offset


def offset_velocity(v: np.ndarray, w: np.ndarray, heading: np.ndarray, offset: float) -> np.ndarray:
    """(N, 2) the velocity of each offset point, m/s, v (cos th, sin th) + l w (-sin th, cos th),
    for forward speeds v (N,), turn rates w (N,) and headings th (N,): the inverse of
    :func:`offset_command`."""
    c, s = np.cos(heading), np.sin(heading)
    return np.column_stack([v * c - offset * w * s, v * s + offset * w * c])


def limit_unicycle(v: np.ndarray, w: np.ndarray, max_turn_rate: float | None, max_wheel_speed: float | None,
                   wheel_base: float | None) -> tuple[np.ndarray, np.ndarray, bool]:
    """The unicycle inputs within the limits: each |w| clipped to ``max_turn_rate``, then each
    robot's (v, w) scaled down together until both wheel speeds v +- w b / 2 are within
    ``max_wheel_speed`` (the path's curvature kept).

    Args:
        v: (N,) forward speeds, m/s. w: (N,) turn rates, rad/s.
        max_turn_rate: the largest |w|, rad/s (None: none).
        max_wheel_speed: the largest wheel speed, m/s (None: none; then ``wheel_base`` is unused).
        wheel_base: b, the distance between the wheels, m.

    Returns:
        (v (N,), w (N,), whether some robot's input was clipped): new arrays.
    """
    clipped = False
    if max_turn_rate is not None and np.any(np.abs(w) > max_turn_rate):
        w, clipped = np.clip(w, -max_turn_rate, max_turn_rate), True
    if max_wheel_speed is not None:
        wheel = np.abs(v) + 0.5 * wheel_base * np.abs(w)  # the faster wheel's speed
        over = wheel > max_wheel_speed
        if over.any():
            scale = np.where(over, max_wheel_speed / np.where(over, wheel, 1.0), 1.0)
            v, w, clipped = v * scale, w * scale, True
    return v, w, clipped


def unicycle_step(x: np.ndarray, heading: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> None:
    """The exact arc of N unicycles over dt under held (v, w), in place:
    x += v/w (sin(th + w dt) - sin th), y -= v/w (cos(th + w dt) - cos th), th += w dt.

    Written as x += v dt sinc(w dt / 2) (cos, sin)(th + w dt / 2), with sinc(z) = sin(z) / z,
    the same arc with no cancellation as w dt -> 0, where it is the straight line v dt
    (cos th, sin th).

    Args:
        x: (N, 2) positions, m (updated in place).
        heading: (N,) headings th, rad (updated in place).
        v: (N,) forward speeds, m/s. w: (N,) turn rates, rad/s.
        dt: the step, s.
    """
    half = 0.5 * dt * w
    chord = dt * v * np.sinc(half / np.pi)  # np.sinc(z) = sin(pi z) / (pi z)
    mid = heading + half
    x[:, 0] += chord * np.cos(mid)
    x[:, 1] += chord * np.sin(mid)
    heading += dt * w

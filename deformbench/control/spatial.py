"""The deformation-based strategies in 3D: S1, S2 and gyration for a team in R^3.

In 3D the optimal similarity is H = s_h R_h with R_h a proper rotation (Umeyama's fit of
:func:`deformbench.shape.umeyama`): with Sigma = sum_i q_io c_io^T = R_h S its polar
decomposition (S symmetric) and C = sum_i c_io c_io^T, s_h = tr(S) / c_s. Two facts carry the
2D strategies over (derivations in docs/spatial.md):

- a motion whose effect on Sigma is R_h times a symmetric matrix leaves R_h unchanged, exactly:
  the standard law gives dSigma/dt = k R_h (s_h C - S), and adding w H c_0o to the special robot
  adds w s_h R_h c_0o c_0o^T. So S1 (eq. 20 with w_0 = s_1 / s_h) keeps the rotation in 3D as in
  2D, and ds_h/dt = k |c_0o|^2 / c_s (s_1 - s_h).
- a rigid turn of the fitted shape, u_i += omega x H c_io for every robot, changes
  tr(R_h^T Sigma) by tr(R_h^T [omega]x R_h s_h C) = 0 (a skew matrix against a symmetric one):
  the scale is kept to first order, and gamma still decays at 2 k (the fitted rotation is
  torque-free, sum_i H c_io x q_io = 0). At the shape (gamma = 0) R_h turns at exactly omega.
  In 2D this is eq. 24 with z_i = -omega / k_i for every robot; in 3D one special robot cannot
  turn the team about its own direction, so every robot takes part.

- one special robot steers H only through H c_0o: in 3D that leaves the turn about c_0o free
  (every H = H_1 R(c_0o, phi) is an equilibrium of eq. 28). The 3D form of Prop. 6 therefore
  sets the scale with the special robot (S1) and the rotation with the team (S2).

=========  ===================================================================  ==============
name       law (d_i = H c_io - q_io)                                            2D counterpart
=========  ===================================================================  ==============
fix_size3  u_i = k d_i, u_0 += k (s_1 / s_h - 1) H c_0o                         fix_size (S1)
spin3      u_i = k d_i + omega x H c_io, omega = rate * axis                    spin
rotate3    spin3 with omega = -k_r log(R_1 R_h^T), k_r < 0: R_h to R_1          rotate (S2)
track3     fix_size3 to s_1 and rotate3 to R_1 at once: H to H_1 = s_1 R_1     track (eq. 28)
=========  ===================================================================  ==============
"""

from __future__ import annotations

import math

import numpy as np

from deformbench.control.base import Controller, register
from deformbench.shape import Fit, direction, rotation_vector

__all__ = ["FixSize3", "Rotate3", "Spin3", "Track3"]


class _Spatial(Controller):
    """A 3D law: the standard law u_i = k_i d_i (eq. 11, Umeyama's H) plus :meth:`_add`."""

    dims = (3,)

    def velocity(self, q, t):
        f = self.shape.fit(q)
        u = self.k * f.d  # d is read-only: this is a new array
        self._add(u, f, t)
        return u

    def _add(self, u: np.ndarray, fit: Fit, t: float) -> None:
        """Adjust u, (N, 3), in place."""


@register("fix_size3")
class FixSize3(_Spatial):
    """S1 in 3D: the team size to a target without rotating (R_h constant, exactly).

    Args:
        size: the target team size s_d, m (> 0); s_1 = size / sqrt(c_s / N) (eq. 7).
        robot: index of the special robot (default 0).
    """

    def __init__(self, shape, *, size: float, robot: int = 0, **kwargs):
        super().__init__(shape, **kwargs)
        self.robot = self.special_robot(robot)
        self._aim_at_size(size)

    def _add(self, u, fit, t):
        _grow(u, fit, self.gain_of(self.robot), self.s_1, self.shape.c_io, self.robot)


@register("spin3")
class Spin3(_Spatial):
    """Gyration in 3D: the fitted shape turns about ``axis`` at ``rate`` rad/s, scale kept.

    Args:
        rate: omega, rad/s (right-handed about the axis).
        axis: the (3,) axis, any nonzero length.
    """

    def __init__(self, shape, *, rate: float, axis, **kwargs):
        super().__init__(shape, **kwargs)
        if not np.isfinite(rate):
            raise ValueError(f"spin rate must be a finite number of rad/s, got {rate!r}")
        self.rate, self.axis = float(rate), direction(axis)
        self.omega = self.rate * self.axis
        self._turn = _cross_matrix(self.omega).T

    def _add(self, u, fit, t):
        u += (fit.q_io + fit.d) @ self._turn  # omega x H c_io, every row


@register("rotate3")
class Rotate3(_Spatial):
    """S2 in 3D: R_h to a target rotation R_1 without rescaling.

    omega = -k_r log(R_1 R_h^T) (a rotation vector) turns the fitted shape as :class:`Spin3`
    does; at the shape the rotation error then decays as exp(k_r t) about a fixed axis.

    Args:
        target: the (3, 3) rotation R_1 (see :func:`rotation`).
        k_r: the (negative) rotation gain, default -1.
    """

    def __init__(self, shape, *, target, k_r: float = -1.0, **kwargs):
        super().__init__(shape, **kwargs)
        R = np.array(target, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9) \
                or np.linalg.det(R) < 0:
            raise ValueError("target must be a (3, 3) proper rotation; build one with "
                             "deformbench.shape.rotation(axis, angle)")
        self.target, self.k_r = R, _rotation_gain(k_r)

    def _add(self, u, fit, t):
        _turn(u, fit, self.k_r, self.target)


@register("track3")
class Track3(_Spatial):
    """Prop. 6 in 3D: the team enforces a target similarity H_1 = s_1 R_1.

    The special robot drives the scale to s_1 as in :class:`FixSize3` (which keeps R_h) and the
    team turns R_h to R_1 as in :class:`Rotate3` (which keeps s_h to first order): in 3D one
    special robot cannot set the rotation (see the module docstring).

    Args:
        H1: the (3, 3) target s_1 R_1 (R_1 a proper rotation, s_1 > 0), or a callable t -> H1.
        k_r: the (negative) rotation gain, default -1.
        robot: index of the special robot (default 0).
    """

    def __init__(self, shape, *, H1, k_r: float = -1.0, robot: int = 0, **kwargs):
        super().__init__(shape, **kwargs)
        self.robot = self.special_robot(robot)
        self.H1 = H1 if callable(H1) else _similarity3(H1)
        self.k_r = _rotation_gain(k_r)

    def _add(self, u, fit, t):
        H1 = _similarity3(self.H1(t)) if callable(self.H1) else self.H1
        s_1 = math.sqrt(float(np.trace(H1 @ H1.T)) / 3.0)
        _grow(u, fit, self.gain_of(self.robot), s_1, self.shape.c_io, self.robot)
        _turn(u, fit, self.k_r, H1 / s_1)


def _grow(u: np.ndarray, fit: Fit, k: float, s_1: float, c_io: np.ndarray, robot: int) -> None:
    """S1's term on the special robot: u_0 += k (s_1 / s_h - 1) H c_0o (R_h kept exactly)."""
    if fit.s_h > 0.0:
        u[robot] += k * (s_1 / fit.s_h - 1.0) * (fit.H @ c_io[robot])
    else:  # no rotation to keep: grow along c_0o (R_h = I)
        u[robot] += k * s_1 * c_io[robot]


def _turn(u: np.ndarray, fit: Fit, k_r: float, target: np.ndarray) -> None:
    """S2's term on every robot: u_i += omega x H c_io, omega = -k_r log(R_1 R_h^T)."""
    if fit.s_h > 0.0:
        omega = -k_r * rotation_vector(target @ (fit.H / fit.s_h).T)
        u += (fit.q_io + fit.d) @ _cross_matrix(omega).T


def _cross_matrix(w: np.ndarray) -> np.ndarray:
    """(3, 3) [w]x, with [w]x x = w x x (rows x of an (N, 3) array: x @ [w]x^T)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rotation_gain(k_r: float) -> float:
    if not (np.isfinite(k_r) and k_r < 0):
        raise ValueError(f"k_r must be a negative number (S2 needs k_r < 0), got {k_r!r}")
    return float(k_r)


def _similarity3(H1) -> np.ndarray:
    """Check a (3, 3) similarity s R (s > 0, R proper) and return it as a float array."""
    H = np.array(H1, dtype=float)
    if H.shape != (3, 3) or not np.all(np.isfinite(H)):
        raise ValueError(f"H1 must be a (3, 3) array of finite numbers, got {H1!r}")
    s2 = float(np.trace(H @ H.T)) / 3.0
    if not (s2 > 0 and np.allclose(H @ H.T, s2 * np.eye(3), atol=1e-9 * s2) and np.linalg.det(H) > 0):
        raise ValueError("H1 must be a similarity s R with s > 0 and R a proper rotation: build it as "
                         "s * deformbench.shape.rotation(axis, angle)")
    return H

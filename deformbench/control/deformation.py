"""The paper's deformation-based control laws (Section III-A and Section V).

Notation (0-based robots; robot 0 is the paper's special robot 1): H c_io is the desired point
of robot i in the best-fitting similarity, d_i = H c_io - q_io the motion vector (eq. 10),
a^perp the counter-clockwise quarter turn. All commands are (N, d) arrays.

=====================  =========================================================  ============
name                   law                                                        paper
=====================  =========================================================  ============
standard               u_i = k_i d_i                                              eq. 11
rotation_preserving    u_i = k_c (w_i H c_io - q_io), w_i > 0                     eq. 20
scale_preserving       u_i = k_c (d_i - z_i (H c_io)^perp)                        eq. 24
track                  u_0 = k_c (H_1 c_0o - q_0o), the others standard           eq. 28
fix_size  (S1)         eq. 20 with w_0 = s_1 / s_h, w_i = 1 otherwise             Sec. V-B
rotate    (S2)         eq. 24 with z_0 = k_r (alpha_1 - alpha_h), k_r < 0         Sec. V-B
spin                   eq. 24 with z_i = -omega / k_i: gyration at rate omega     Prop. 5
=====================  =========================================================  ============

The guarantees (H and the centroid constant, Props. 4-6) hold for a common gain k_c; the laws
accept individual gains all the same, as eq. 11 does. Only ``standard`` works in 3D here; the
3D forms of S1, S2 and gyration are in :mod:`deformbench.control.spatial`.
"""

from __future__ import annotations

import math

import numpy as np

from deformbench import blas
from deformbench.control.base import Controller, per_robot, register
from deformbench.control.orientation import wrap
from deformbench.shape import perp

__all__ = [
    "FixSize",
    "Rotate",
    "RotationPreserving",
    "ScalePreserving",
    "Spin",
    "Standard",
    "Track",
]

#: Largest 2D team for which the standard law runs as one precomputed dense (2N, 2N) matrix.
DENSE_MAX_N = 48


def linear_matrix(shape, a, b, k) -> np.ndarray:
    """(2N, 2N) M with u = M q (flattened) for u_i = a_i H c_io + b_i (H c_io)^perp - k_i q_io.

    H c_io = P q with P = B B^T / c_s (B = ``shape.h_image``), and q_io = (I - T) q with T the
    centroid average; a, b, k are numbers or (N, 1) per-robot columns.
    """
    n = shape.N

    def rows(x):  # a per-robot coefficient as a (2N, 1) column (both coordinates)
        return np.repeat(np.broadcast_to(x, (n, 1)), 2, axis=0)

    P = shape.h_image @ shape.h_basis  # (2N, 2N): H c_io = P q
    turn = np.kron(np.eye(n), np.array([[0.0, -1.0], [1.0, 0.0]]))  # a -> a^perp
    centre = np.eye(2 * n) - np.kron(np.full((n, n), 1.0 / n), np.eye(2))  # q -> q_io
    return rows(a) * P + rows(b) * (turn @ P) - rows(k) * centre


class _Planar(Controller):
    """A 2D law u_i = a_i H c_io + b_i (H c_io)^perp - k_i q_io, plus a correction of the special
    robot's command that depends on (h1, h2) of eq. 3 (:meth:`_correct`).

    All but the correction is linear in q, as H c_io = P q with P the projector of
    :class:`Standard`. For N <= DENSE_MAX_N one precomputed (2N + 2, 2N) matrix gives that
    linear part and (h1, h2) in a single product; above, a few O(N) passes do. Subclasses call
    :meth:`_linear` with their (a, b) at the end of ``__init__``.
    """

    dims = (2,)

    def _linear(self, a=None, b=0.0) -> None:
        """Set the per-robot coefficients a (default: the gain k) and b, numbers or (N, 1)."""
        s = self.shape
        self._a = self.k if a is None else a
        self._b = b
        self._matrix = (np.vstack([linear_matrix(s, self._a, self._b, self.k), s.h_basis])
                        if s.N <= DENSE_MAX_N else None)

    def _image(self, h1: float, h2: float) -> tuple[float, float]:
        """H c_io of the special robot, as two floats."""
        cx, cy = self._c_special
        return h1 * cx - h2 * cy, h2 * cx + h1 * cy

    def _special(self, robot: int) -> int:
        """:meth:`special_robot`, remembering its c_0o as two floats and its gain k_0."""
        robot = self.special_robot(robot)
        self._c_special = tuple(float(x) for x in self.shape.c_io[robot])
        self._k_special = self.gain_of(robot)
        return robot

    def velocity(self, q, t):
        s = self.shape
        if self._matrix is not None:  # np.dot, not @: on arrays this small a call costs more than its sums
            out = np.dot(self._matrix, q.reshape(-1))
            u = out[:-2].reshape(s.N, 2)
            h1, h2 = out[-2:].tolist()
        else:
            h = s.h_basis @ q.reshape(-1)
            h1, h2 = h.tolist()
            hc = (s.h_image @ h).reshape(s.N, 2)
            u = self._a * hc - self.k * (q - s.mean_weights @ q)
            if not (isinstance(self._b, float) and self._b == 0.0):
                u += self._b * perp(hc)
        self._correct(u, h1, h2, t)
        return u

    def _correct(self, u: np.ndarray, h1: float, h2: float, t: float) -> None:
        """Adjust u, (N, 2), in place for the law's nonlinear part (none by default)."""


@register("standard")
class Standard(Controller):
    """Standard law u_i = k_i d_i (eq. 11): gradient descent of gamma, in 2D or 3D.

    In 2D it is linear in q: d = (P + T - I) q, flattened, with P = B B^T / c_s the projector on
    the similarity images of c (B = [c_io, c_io^perp] = ``shape.h_image``, (2N, 2)) and T the
    centroid average. For N <= DENSE_MAX_N one step is one precomputed (2N, 2N) matrix product
    (:func:`linear_matrix`); above that it is four passes over N-vectors in complex arithmetic
    (H acts on x + i y as multiplication by h1 + i h2), never an (N, N) array.
    """

    def __init__(self, shape, **kwargs):
        super().__init__(shape, **kwargs)
        s = self.shape
        self._dense = None
        if s.dim == 2 and s.N <= DENSE_MAX_N:
            self._dense = linear_matrix(s, self.k, 0.0, self.k)
        elif s.dim == 2:
            self._dotc, self._axpy = blas.routine("zdotc"), blas.routine("zaxpy")
            self._w = s.c_io.view(np.complex128).ravel()  # c_io as complex numbers x + i y, (N,)
            self._blocks = blas.blocks(s.N)  # calls on this thread (deformbench.blas)

    def velocity(self, q, t):
        s = self.shape
        if self._dense is not None:
            return (self._dense @ q.reshape(-1)).reshape(s.N, 2)
        if s.dim == 2:
            # in complex numbers z = x + i y: h = h1 + i h2 = sum conj(c_io) z_i / c_s (eq. 3)
            # and H c_io = h c_io, so d = (q_o - z) + h c_io (eq. 10) in four passes: the
            # centroid (first, while the loop's finiteness check has left z in cache), BLAS
            # zdotc for h, the subtraction into a new array and an in-place BLAS zaxpy
            z = np.ascontiguousarray(q, dtype=np.float64).view(np.complex128).ravel()
            w, dotc, axpy = self._w, self._dotc, self._axpy
            q_o = z.sum() / s.N
            h = 0j
            for i, m in self._blocks:  # (offset, length): BLAS reads m entries from offset i
                h += dotc(w, z, m, i, 1, i, 1)
            h /= s.c_s
            d = np.subtract(q_o, z)
            for i, m in self._blocks:
                axpy(w, d, m, h, i, 1, i, 1)  # d[i:i+m] += h w[i:i+m], in place
            u = d.view(np.float64).reshape(s.N, 2)
        else:
            q_io = q - q.mean(axis=0)
            u = s.c_io @ s.H_of(q_io).T  # Umeyama's H; the identity for a single robot
            u -= q_io
        if not (isinstance(self.k, float) and self.k == 1.0):
            u *= self.k
        return u


@register("rotation_preserving")
class RotationPreserving(_Planar):
    """Rotation-preserving law u_i = k_c (w_i H c_io - q_io), w_i > 0 (eq. 20): the angle
    alpha_h of H stays constant for any weights (Prop. 4), and the weights w set how fast each
    robot pulls toward its place in H C (w = 1 everywhere is the standard law). Pass ``w``, one
    positive weight or N of them.
    """

    def __init__(self, shape, *, w=1.0, **kwargs):
        super().__init__(shape, **kwargs)
        self.w = per_robot(w, self.shape.N, "w")
        self._linear(a=self.k * self.w)


@register("scale_preserving")
class ScalePreserving(_Planar):
    """Scale-preserving law u_i = k_c (d_i - z_i (H c_io)^perp), z_i real (eq. 24, Prop. 5).

    Args:
        z: one real number or N of them (default 0: the standard law).
    """

    def __init__(self, shape, *, z=0.0, **kwargs):
        super().__init__(shape, **kwargs)
        self.z = per_robot(z, self.shape.N, "z", positive=False)
        self._linear(b=-self.k * self.z)


@register("track")
class Track(_Planar):
    """The special robot enforces a similarity H_1 (eq. 28); the others run eq. 11 (Prop. 6).

    With a common gain k_c, dH/dt = -k_f1 (H - H_1), k_f1 = k_c |c_0o|^2 / c_s (eq. 30).

    Args:
        H1: the (2, 2) target similarity [[a, -b], [b, a]] (see :func:`deformbench.shape.similarity`),
            or a callable t -> H1 for a time-varying target.
        robot: index of the special robot (default 0).
    """

    def __init__(self, shape, *, H1, robot: int = 0, **kwargs):
        super().__init__(shape, **kwargs)
        self.robot = self._special(robot)
        self.H1 = H1 if callable(H1) else _check_similarity(H1)
        self._linear()

    @property
    def k_f1(self) -> float:
        """The tracking rate k_c |c_0o|^2 / c_s of Prop. 6 (with the special robot's gain)."""
        return self.gain_of(self.robot) * float(np.sum(self.shape.c_io[self.robot] ** 2)) / self.shape.c_s

    def _correct(self, u, h1, h2, t):
        # u_0 = k (H_1 c_0o - q_0o): replace H c_0o by H_1 c_0o
        H1 = self.H1(t) if callable(self.H1) else self.H1
        k = self._k_special
        x, y = self._image(h1, h2)
        (h11, h12), (h21, h22) = H1.tolist()
        cx, cy = self._c_special
        r = self.robot
        u[r, 0] += k * (h11 * cx + h12 * cy - x)
        u[r, 1] += k * (h21 * cx + h22 * cy - y)


@register("fix_size")
class FixSize(_Planar):
    """Strategy S1: drive the team size to a target without rotating (Sec. V-B).

    Eq. 20 with w_0 = s_1 / s_h and w_i = 1 for the others, i.e. the special robot tracks
    H_1 = s_1 R_h. At s_h = 0 (where R_h is undefined) R_h = I is used, as eq. 6 defines.

    Args:
        size: the target team size s_d in metres (> 0); s_1 = size / sqrt(c_s / N) (eq. 7).
        robot: index of the special robot (default 0).
    """

    def __init__(self, shape, *, size: float, robot: int = 0, **kwargs):
        super().__init__(shape, **kwargs)
        self.robot = self._special(robot)
        self._aim_at_size(size)
        self._linear()

    def _correct(self, u, h1, h2, t):
        # w_0 H c_0o - H c_0o = (s_1 / s_h - 1) H c_0o, or s_1 c_0o at s_h = 0 (where H c_0o = 0)
        r, k = self.robot, self._k_special
        s_h = math.hypot(h1, h2)
        x, y = self._image(h1, h2) if s_h > 0.0 else self._c_special
        f = k * (self.s_1 / s_h - 1.0) if s_h > 0.0 else k * self.s_1
        u[r, 0] += f * x
        u[r, 1] += f * y


@register("rotate")
class Rotate(_Planar):
    """Strategy S2: rotate the team to a target angle without rescaling (Sec. V-B).

    Eq. 24 with z_0 = k_r wrap(alpha_1 - alpha_h), k_r < 0, z_i = 0 otherwise; then
    d(alpha_h)/dt = -k_c k_r |c_0o|^2 / c_s wrap(alpha_1 - alpha_h).

    Args:
        angle: the target alpha_1, radians.
        k_r: the (negative) rotation gain, default -1.
        robot: index of the special robot (default 0).
    """

    def __init__(self, shape, *, angle: float, k_r: float = -1.0, robot: int = 0, **kwargs):
        super().__init__(shape, **kwargs)
        self.robot = self._special(robot)
        if not (np.isfinite(angle)):
            raise ValueError(f"target angle must be a finite number of radians, got {angle!r}")
        if not (np.isfinite(k_r) and k_r < 0):
            raise ValueError(f"k_r must be a negative number (S2 needs k_r < 0), got {k_r!r}")
        self.angle, self.k_r = float(angle), float(k_r)
        self._linear()

    def _correct(self, u, h1, h2, t):
        # -k_0 z_0 (H c_0o)^perp with z_0 = k_r wrap(alpha_1 - alpha_h)
        alpha_h = math.atan2(h2, h1) if (h1 or h2) else 0.0
        r = self.robot
        f = self._k_special * self.k_r * wrap(self.angle - alpha_h)
        x, y = self._image(h1, h2)
        u[r, 0] += f * y
        u[r, 1] -= f * x


@register("spin")
class Spin(_Planar):
    """Scale-preserving gyration: u_i = k_i d_i + omega (H c_io)^perp (eq. 24, z_i = -omega / k_i).

    s_h stays constant (Prop. 5) and, with a common gain, alpha_h turns at exactly omega.

    Args:
        rate: the angular rate omega, rad/s (counter-clockwise positive).
    """

    def __init__(self, shape, *, rate: float, **kwargs):
        super().__init__(shape, **kwargs)
        if not np.isfinite(rate):
            raise ValueError(f"spin rate must be a finite number of rad/s, got {rate!r}")
        self.rate = float(rate)
        self._linear(b=self.rate)


def _check_similarity(H1) -> np.ndarray:
    """Validate a (2, 2) similarity [[a, -b], [b, a]]."""
    H1 = np.array(H1, dtype=float)
    if H1.shape != (2, 2) or not np.all(np.isfinite(H1)):
        raise ValueError(f"H1 must be a finite (2, 2) matrix, got shape {H1.shape}")
    if not (np.isclose(H1[0, 0], H1[1, 1]) and np.isclose(H1[0, 1], -H1[1, 0])):
        raise ValueError(
            "H1 must be a similarity [[a, -b], [b, a]] (rotation and uniform scale); "
            "build one with deformbench.shape.similarity(scale, angle)"
        )
    return H1


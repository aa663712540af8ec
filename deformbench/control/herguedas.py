"""Herguedas et al.'s formation controller for double integrators (Herguedas, Aranda,
Lopez-Nicolas, Sagues, Mezouar, "Multirobot control with double-integrator dynamics and control
barrier functions for deformable object transport", ICRA 2022; "eq." below is that paper's).

The robots are double integrators, dP/dt = V, dV/dt = U (eq. 1), and the law outputs the
accelerations U, (N, 2), from the positions P and velocities V (V_b = V - dg/dt 1^T centred).
Its notation is the journal's (:mod:`deformbench.control.decoupled`) in 2 x N matrices: P_b
the centred positions, P_db = C_b the centred desired shape, H = [[h1, -h2], [h2, h1]] the
optimal similarity (eqs. 6-7), s = |h|, theta = atan2(h2, h1), S the quarter turn;
here they are (N, 2) rows (H C_b is ``c_io @ H.T``).

=============================================================  ========  ===============================
term                                                           paper     option (parameters, target)
=============================================================  ========  ===============================
U_H = k1H (H C_b - P_b) + k2H (dH/dt C_b - V_b)                eq. 8     k_h = (k1H, k2H)
U_G = k1G (P_b C_b^+ C_b - P_b) + k2G (V_b C_b^+ C_b - V_b)     eq. 9     k_g = (k1G, k2G)
U_gamma = alpha_H U_H + alpha_G U_G                            eq. 10    alpha_h, alpha_g
U_s = -k1s e_s (1/s) H C_b - k2s V_b, e_s = s - s_d            eq. 17    k_s = (k1s, k2s), size
U_g = -k1g e_g 1^T - k2g V, e_g = g - g_d                      eq. 19    k_0 = (k1g, k2g), centroid
U_theta = -k1t e_theta S H C_b - k2t V_b                       eq. 20    k_theta = (k1t, k2t), angle
=============================================================  ========  ===============================

The command is U_f = U_gamma + U_s + U_g + U_theta (eqs. 18, 22). A target left out (None)
switches its term off, damping included: that variable is left free. e_theta is wrapped to
(-pi, pi]; at s = 0, where (1/s) H is undefined, R_h = I is used (as the decoupled law does).
The centroid's term is named ``k_0`` (the journal's U_0), since ``k_g`` is the affine term's.

**dH/dt C_b from the velocities** (eq. 8): eq. 7 is h1 = tr(P_b C_b^T) / c_s, h2 =
tr(P_b (S C_b)^T) / c_s with C_b constant, so dh1/dt = tr(V_b C_b^T) / c_s and dh2/dt =
tr(V_b (S C_b)^T) / c_s: the fit of eq. 7 applied to the velocities. Since C_b 1 = 0, V itself
may replace V_b = V - dg/dt 1^T. Likewise d(P_b C_b^+)/dt = V_b C_b^+ (eq. 9), and V C_b^+ equals
it because C_b^+ sums to zero over the robots.

**The closed loop** (exact, at every state, with the targets given). In complex numbers (h =
h1 + i h2, H C_b = h c_io), the terms of U_gamma leave the acceleration of h and of g at 0
(eqs. 16, 21), so

- d^2 e_g / dt^2 = -k1g e_g - k2g de_g/dt (eq. 19 averaged over the robots);
- d^2 h / dt^2 = -(k1s e_s / s + i k1t e_theta) h - D dh/dt, D = k2s + k2t + k2g, which in
  h = s e^{i theta} is
  d^2 s/dt^2 = -k1s e_s - D ds/dt + s (dtheta/dt)^2 and
  d^2 theta/dt^2 = -k1t e_theta - D dtheta/dt - 2 (ds/dt)(dtheta/dt) / s:
  each error a damped linear oscillator where the other angle or scale is at rest (from rest,
  as the paper starts, with ds/dt dtheta/dt = 0). Every damping term -k2 V_b (and U_g's -k2g V)
  damps h, so the rate of h is the sum D.

**The Hurwitz condition** (eqs. 11-15): robot i's centred state under U_gamma alone follows
x' = A_i x + B with A_i = [[0, 1], [a21, a22]],
a21 = -alpha_H k1H + alpha_G k1G (m_i - 1), a22 = -alpha_H k2H + alpha_G k2G (m_i - 1), where
m_i = (C_b^+ C_b)_ii is the diagonal of the projection onto the rows of C_b (eqs. 12-13; 0 <= m_i
< 1). Its eigenvalues (eq. 15) are (a22 +- sqrt(a22^2 + 4 a21)) / 2; A_i is Hurwitz exactly when
a21 < 0 and a22 < 0. :func:`unstable` finds the robot whose eigenvalue has the largest real part
and says so when it is >= 0; the law refuses such gains (and so does the config, at the phase's
``k_h``).
"""

from __future__ import annotations

import math

import numpy as np

from deformbench.control.base import SecondOrder, register, weight
from deformbench.control.decoupled import affine_basis
from deformbench.control.orientation import wrap
from deformbench.shape import Shape

__all__ = ["Herguedas", "closed_loop", "eigenvalues", "unstable"]


def _pair(value, name: str, *, positive: bool) -> tuple[float, float]:
    """(k1, k2) from two finite numbers (both > 0 with ``positive``); ValueError naming ``name``."""
    kind = "positive" if positive else "finite"
    try:
        k = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        k = ()
    if len(k) != 2 or not all(math.isfinite(x) and (x > 0 or not positive) for x in k):
        raise ValueError(f"{name} must be two {kind} numbers [k1, k2] (proportional, damping), got {value!r}")
    return k


def closed_loop(shape: Shape, alpha_h: float, alpha_g: float, k_h, k_g) -> np.ndarray:
    """(N, 2, 2) each robot's system matrix A_i = [[0, 1], [a21, a22]] under U_gamma (eqs. 11-13)
    for the desired ``shape``, the weights alpha_H, alpha_G and the gains k_h = (k1H, k2H),
    k_g = (k1G, k2G). m_i = (C_b^+ C_b)_ii needs C_b of full rank when alpha_G > 0 (ValueError
    from :func:`~deformbench.control.decoupled.affine_basis` otherwise)."""
    n = shape.N
    m = np.einsum("ij,ij->i", affine_basis(shape), shape.c_io) if alpha_g > 0 else np.zeros(n)
    A = np.zeros((n, 2, 2))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -alpha_h * k_h[0] + alpha_g * k_g[0] * (m - 1.0)
    A[:, 1, 1] = -alpha_h * k_h[1] + alpha_g * k_g[1] * (m - 1.0)
    return A


def eigenvalues(A: np.ndarray) -> np.ndarray:
    """(N, 2) complex: the roots of eq. 15, (a22 + sqrt(a22^2 + 4 a21)) / 2 then with -sqrt, of
    each matrix A_i = [[0, 1], [a21, a22]] of A, (N, 2, 2)."""
    a21, a22 = A[:, 1, 0], A[:, 1, 1]
    root = np.sqrt((a22 * a22 + 4.0 * a21).astype(complex))
    return np.column_stack([(a22 + root) / 2.0, (a22 - root) / 2.0])


def unstable(shape: Shape, alpha_h: float, alpha_g: float, k_h, k_g) -> str | None:
    """Why U_gamma is not asymptotically stable with these weights and gains (eqs. 11-15): the
    robot whose eigenvalue has the largest real part, when that part is >= 0, and how to fix it;
    None when every A_i is Hurwitz. Arguments as :func:`closed_loop`."""
    A = closed_loop(shape, alpha_h, alpha_g, k_h, k_g)
    lam = eigenvalues(A)[:, 0]  # the + root: the larger real part
    i = int(np.argmax(lam.real))
    if lam[i].real < 0.0:
        return None
    a21, a22, lam = A[i, 1, 0] + 0.0, A[i, 1, 1] + 0.0, lam[i] + 0.0  # (+ 0.0: no "-0")
    return (f"U_gamma = alpha_h U_H + alpha_g U_G (Herguedas et al. 2022, eqs. 8-10) is not stable with "
            f"alpha_h = {alpha_h:g}, alpha_g = {alpha_g:g}, k_h = [{k_h[0]:g}, {k_h[1]:g}], k_g = "
            f"[{k_g[0]:g}, {k_g[1]:g}]: robot {i}'s closed loop [[0, 1], [a21, a22]] = [[0, 1], "
            f"[{a21:.6g}, {a22:.6g}]] (eqs. 11-13) has the eigenvalue {lam.real:.6g}{lam.imag:+.6g}i "
            f"(eq. 15), whose real part is not < 0; it is Hurwitz exactly when a21 < 0 (raise the proportional "
            f"gains k_h[0], k_g[0]) and a22 < 0 (raise the damping gains k_h[1], k_g[1])")


@register("herguedas")
class Herguedas(SecondOrder):
    """Herguedas et al.'s U_f (eqs. 8-10, 17, 19, 20; the module docstring has each term, its
    option and the closed loop): accelerations, (N, 2), for positions q and velocities v, (N, 2).

    Args:
        shape: the desired geometry C, (N, 2).
        alpha_h, alpha_g: the weights of U_H and U_G (eq. 10), >= 0; alpha_g > 0 needs C_b of
            full rank.
        k_h, k_g: (k1, k2) of U_H (eq. 8) and U_G (eq. 9), finite; with the weights they must make
            every A_i Hurwitz (:func:`unstable`, else ValueError).
        k_0, k_s, k_theta: (k1, k2) of U_g (eq. 19), U_s (eq. 17) and U_theta (eq. 20), > 0.
        centroid: target g_d, (2,) m, or None (centroid free).
        size: target team size, m (s_d = size / sqrt(c_s / N), eq. 7 of the seed paper), or None.
        angle: target theta_d, rad, or None (rotation free).
        gain, centroid_velocity, max_speed: refused unless left at their defaults
            (:class:`~deformbench.control.base.SecondOrder`).

    The defaults are the paper's Sec. V gains (k_h = k_g = (4, 2), alpha_h = 1, alpha_g = 10,
    k_s = k_theta = (3, 1), k_0 = (0.2, 1)).
    """

    dims = (2,)

    def __init__(self, shape, *, alpha_h=1.0, alpha_g=10.0, k_h=(4.0, 2.0), k_g=(4.0, 2.0), k_0=(0.2, 1.0),
                 k_s=(3.0, 1.0), k_theta=(3.0, 1.0), centroid=None, size=None, angle=None, **kwargs):
        super().__init__(shape, **kwargs)
        s = self.shape
        self.alpha_h, self.alpha_g = weight(alpha_h, "alpha_h"), weight(alpha_g, "alpha_g")
        self.k_h, self.k_g = _pair(k_h, "k_h", positive=False), _pair(k_g, "k_g", positive=False)
        self.k_0, self.k_s = _pair(k_0, "k_0", positive=True), _pair(k_s, "k_s", positive=True)
        self.k_theta = _pair(k_theta, "k_theta", positive=True)
        self._affine = affine_basis(s) if self.alpha_g > 0 else None
        problem = unstable(s, self.alpha_h, self.alpha_g, self.k_h, self.k_g)
        if problem is not None:
            raise ValueError(problem)
        self.centroid = None if centroid is None else np.array(centroid, dtype=float)
        if self.centroid is not None and (self.centroid.shape != (2,) or not np.all(np.isfinite(self.centroid))):
            raise ValueError(f"centroid must be 2 finite numbers, got {centroid!r}")
        if angle is not None and not math.isfinite(angle):
            raise ValueError(f"target angle must be a finite number of radians, got {angle!r}")
        self.size, self.angle = None if size is None else float(size), None if angle is None else float(angle)
        #: the target scale s_d (a scale of C_b, not metres), or None
        self.s_d = None if size is None else s.scale_of(size)
        # the coefficients of -P_b and -V_b over every term with a target
        self._pull = self.alpha_h * self.k_h[0] + self.alpha_g * self.k_g[0]
        self._damp = self.alpha_h * self.k_h[1] + self.alpha_g * self.k_g[1] \
            + (self.k_s[1] if size is not None else 0.0) + (self.k_theta[1] if angle is not None else 0.0)

    def _fit(self, x: np.ndarray) -> tuple[float, float]:
        """(h1, h2) of eq. 7 for rows x, (N, 2), centred or not (C_b sums to zero)."""
        c = self.shape.c_io
        return (float(np.einsum("ij,ij->", c, x)) / self.shape.c_s,
                float(c[:, 0] @ x[:, 1] - c[:, 1] @ x[:, 0]) / self.shape.c_s)

    def _image(self, h: tuple[float, float]) -> np.ndarray:
        """(N, 2) H C_b as rows, c_io @ H.T, for H = [[h1, -h2], [h2, h1]]."""
        h1, h2 = h
        return self.shape.c_io @ np.array([[h1, h2], [-h2, h1]])

    def acceleration(self, q, v, t):
        c = self.shape.c_io
        q_0, v_0 = q.mean(axis=0), v.mean(axis=0)
        h, h_dot = self._fit(q), self._fit(v)
        Hc = self._image(h)
        u = (self.alpha_h * self.k_h[0]) * Hc + (self.alpha_h * self.k_h[1]) * self._image(h_dot)
        u -= self._pull * (q - q_0) + self._damp * (v - v_0)
        if self._affine is not None:  # G C_b = c_io G^T with G = q^T A (eq. 9)
            G = self._affine.T @ (self.k_g[0] * q + self.k_g[1] * v)  # (k1G G + k2G dG/dt)^T
            u += self.alpha_g * (c @ G)
        if self.centroid is not None:  # eq. 19
            u -= self.k_0[0] * (q_0 - self.centroid) + self.k_0[1] * v
        s_h = math.hypot(*h)
        if self.s_d is not None:  # eq. 17: (1/s) H C_b = R_h C_b, R_h = I at s = 0
            u -= (self.k_s[0] * (s_h - self.s_d)) * (Hc / s_h if s_h > 0.0 else c)
        if self.angle is not None:  # eq. 20: S H C_b turns every row by a quarter turn
            e_theta = wrap((math.atan2(h[1], h[0]) if s_h > 0.0 else 0.0) - self.angle)
            u -= (self.k_theta[0] * e_theta) * np.column_stack([-Hc[:, 1], Hc[:, 0]])
        return u

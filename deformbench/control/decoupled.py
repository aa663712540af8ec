"""The journal's decoupled full team controller: shape, centroid, rotation and size, each by its
own term (Aranda, Sanchez, Corrales Ramon, Mezouar, "Robotic motion coordination based on a
geometric deformation measure", IEEE Systems Journal 2022; "eq." below is that paper's).

The journal writes point sets as 2 x N matrices: Q_b = Q - q_0 1^T the centred positions,
C_b the centred desired shape, H = s_h R_h the optimal similarity (eqs. 6-7, the seed paper's
eq. 3; in 3D Umeyama's / Kabsch's fit), gamma = 1/2 |Q_b - H C_b|_F^2 (eq. 5). Here, as in the
rest of the package, they are (N, d) arrays of rows: Q_b is ``q_io``, H C_b is ``c_io @ H.T``.
Its s_d is a *scale* (the target s_h); a config's ``size`` is the team size in metres, s_d =
size / sqrt(c_s / N) (:meth:`deformbench.shape.Shape.scale_of`, the seed paper's eq. 7).

==================================================  =========  ===================================
term                                                journal    option (parameter, target)
==================================================  =========  ===================================
U_H = H C_b - Q_b (= -grad gamma)                   eq. 9      alpha_h
U_G = G C_b - Q_b, G = Q_b C_b^+                    eqs. 10-11 alpha_g (C_b of full rank)
U_0 = -alpha_0 e_0 1^T, e_0 = q_0 - q_0d            eq. 15     alpha_0, centroid
U_theta = -alpha_theta e_theta S H C_b              eq. 16     alpha_theta, angle; rotation_term h
U_theta_q = -alpha_theta e_theta S Q_b              eq. 19     rotation_term q (2D only)
U_s = -alpha_s e_s (1 / s_h) H C_b, e_s = s_h - s_d eq. 17     alpha_s, size; scale_term h
U_s_q = -alpha_s e_s Q_b                            eq. 20     scale_term q
U_Hd = alpha_hd (H_d C_b - Q_b), H_d = s_d R_d      eq. 21     alpha_hd, size and angle / target
==================================================  =========  ===================================

The command is U_f = alpha_h U_H + alpha_g U_G + U_0 + U_theta + U_s + U_Hd (eq. 18 with eq. 12;
U_Hd added when alpha_hd > 0), times the gain k_i of each robot. A weight of 0 switches its term
off, and so does a target left out (None): that variable is left free. e_theta = theta_h -
theta_d is wrapped to (-pi, pi]. At s_h = 0, where R_h is undefined, R_h = I is used (as the seed
paper's eq. 6 defines theta_h = 0 there), so U_s grows the team along C_b.

With a common gain k and no saturation, in 2D (Props. 1-2, Theorem 1; tests/control/
test_decoupled.py checks each): U_H and U_G leave H and q_0 unchanged, U_G never increases gamma,
U_0, U_theta and U_s each change only their own variable, and e_0, e_theta, e_s decay at k alpha_0,
k alpha_theta, k alpha_s. The alternatives (19)-(21) are not decoupled from gamma.

In 3D (Sec. V-D) R_h is the proper rotation of Kabsch (:func:`deformbench.shape.
proper_rotation`), s_h = tr(Q_b^T R_h C_b) / c_s, and the terms of eqs. 9-11, 15, 17, 20 and 21
carry over unchanged; U_theta and U_theta_q (eqs. 16, 19) turn by the planar quarter turn S and
have no 3D form: steer a 3D team's rotation with U_Hd to R_d (``target``).

Cost: one fit and a handful of passes over the N rows a step, no Python loop over robots; in
2D the arithmetic is complex (x + i y: H acts as h1 + i h2, S as i), as the standard law's.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from deformbench import blas
from deformbench.control.base import Controller, register, weight
from deformbench.control.deformation import DENSE_MAX_N, linear_matrix
from deformbench.control.orientation import wrap
from deformbench.shape import Shape, proper_rotation

__all__ = ["Decoupled", "Decoupled3", "affine_basis"]

TERMS = ("h", "q")


def affine_basis(shape: Shape) -> np.ndarray:
    """(N, d) A = C_b^+ as rows, A = c_io (c_io^T c_io)^-1, so that G = Q_b C_b^+ = q^T A for
    positions q, (N, d), centred or not (eq. 10; A sums to zero over the robots).

    Raises ValueError when C_b is not of full rank d (a collinear desired shape in 2D, a
    coplanar one in 3D): the least-squares affine map is then not unique.
    """
    d = shape.dim
    singular = np.linalg.svd(shape.c_io, compute_uv=False)
    rank = int(np.sum(singular > 1e-9 * singular[0]))
    if rank < d:
        spread = "collinear" if d == 2 else "coplanar"
        raise ValueError(
            f"alpha_g > 0 needs a desired shape that spans {'the plane' if d == 2 else 'space'}, but its "
            f"points are {spread} (C_b has rank {rank} < {d}, so the affine map G = Q_b C_b^+ of Aranda et "
            f"al. 2022, eq. 10, does not exist): set alpha_g: 0 or use a non-{spread} shape"
        )
    return shape.c_io @ np.linalg.inv(shape.c_io.T @ shape.c_io)


def _term(value, name: str) -> str:
    if value not in TERMS:
        raise ValueError(f"{name} must be 'h' (act on H C_b) or 'q' (act on the current shape Q_b), got {value!r}")
    return value


class _Decoupled(Controller):
    """What the 2D and 3D forms share: the weights, the centroid and size targets and U_G's basis.

    Args:
        shape: the desired geometry C, (N, d).
        alpha_h: weight of U_H (eq. 9), >= 0 (Theorem 1's gamma -> 0 needs > 0).
        alpha_g: weight of U_G (eq. 11), >= 0; > 0 needs C_b of full rank.
        alpha_0: rate of U_0 (eq. 15), >= 0.
        alpha_s: rate of U_s (eq. 17) or U_s_q (eq. 20), >= 0.
        alpha_hd: weight of U_Hd (eq. 21), >= 0; > 0 needs ``size`` and the target rotation.
        centroid: target q_0d, (d,) m, or None (centroid free).
        size: target team size, m (s_d = size / sqrt(c_s / N)), or None (size free).
        scale_term: 'h' for U_s (eq. 17), 'q' for U_s_q (eq. 20).
        gain, centroid_velocity, max_speed: as every :class:`Controller`.
    """

    def __init__(self, shape, *, alpha_h=1.0, alpha_g=0.0, alpha_0=1.0, alpha_s=1.0, alpha_hd=0.0,
                 centroid=None, size=None, scale_term="h", **kwargs):
        super().__init__(shape, **kwargs)
        s = self.shape
        self.alpha_h, self.alpha_g = weight(alpha_h, "alpha_h"), weight(alpha_g, "alpha_g")
        self.alpha_0, self.alpha_s = weight(alpha_0, "alpha_0"), weight(alpha_s, "alpha_s")
        self.alpha_hd = weight(alpha_hd, "alpha_hd")
        self.scale_term = _term(scale_term, "scale_term")
        if centroid is None:
            self.centroid = None
        else:
            self.centroid = np.array(centroid, dtype=float)
            if self.centroid.shape != (s.dim,) or not np.all(np.isfinite(self.centroid)):
                raise ValueError(f"centroid must be {s.dim} finite numbers, got {centroid!r}")
        self.size = None if size is None else float(size)
        #: the journal's target scale s_d (a scale of C_b, not metres), or None
        self.s_d = None if size is None else s.scale_of(size)
        if self.alpha_hd > 0 and self.s_d is None:
            raise ValueError("alpha_hd > 0 steers H to H_d = s_d R_d (Aranda et al. 2022, eq. 21): give "
                             "the target size, or set alpha_hd: 0")
        self._affine = affine_basis(s) if self.alpha_g > 0 else None
        # the weights of terms whose target is given; 0 switches a term off
        self._rate_0 = self.alpha_0 if self.centroid is not None else 0.0
        self._rate_s = self.alpha_s if self.s_d is not None else 0.0
        #: coefficient of Q_b in every linear term: -(alpha_h + alpha_g + alpha_hd)
        self._pull = self.alpha_h + self.alpha_g + self.alpha_hd

    def _scaled(self, u: np.ndarray) -> np.ndarray:
        """u, (N, d), times the robots' gains k_i (in place)."""
        if not (isinstance(self.k, float) and self.k == 1.0):
            u *= self.k
        return u


@register("decoupled")
class Decoupled(_Decoupled):
    """The journal's full controller U_f in 2D (Aranda et al. 2022, eqs. 12, 15-21; see the module
    docstring for each term and option): u, (N, 2), for positions q, (N, 2).

    In complex numbers z_i = x_i + i y_i, w_i = c_io: h = h1 + i h2 = sum conj(w_i) z_i / c_s
    (eq. 7), H c_io = h w_i, S a = i a, G c_io = a_G w_i + b_G conj(w_i) with G = q^T c_io
    (c_io^T c_io)^-1 (eq. 10; q^T c_io from sum conj(w_i) z_i and sum w_i z_i), so the command is
    u = c_0 + c_1 w + b_G conj(w) + c_2 z for complex numbers computed from h, q_0 and G.
    Level-1 BLAS on this thread, no temporaries: the sums for q_0, h (and G), then u filled
    with c_0 and one axpy per term (four passes and a fill, six with U_G). Below
    :data:`~deformbench.control.deformation.DENSE_MAX_N` robots with the eq. 16-17 terms, two
    products instead: h from ``shape.h_basis``, then u from one precomputed dense matrix (the
    linear terms and d_1 together). No (N, N) array.

    Args (beyond :class:`_Decoupled`'s):
        alpha_theta: rate of U_theta (eq. 16) or U_theta_q (eq. 19), >= 0.
        angle: target theta_d, rad, or None (rotation free).
        rotation_term: 'h' for U_theta (eq. 16), 'q' for U_theta_q (eq. 19).
    """

    dims = (2,)

    def __init__(self, shape, *, alpha_theta=1.0, angle=None, rotation_term="h", **kwargs):
        super().__init__(shape, **kwargs)
        self.alpha_theta = weight(alpha_theta, "alpha_theta")
        self.rotation_term = _term(rotation_term, "rotation_term")
        if angle is not None and not math.isfinite(angle):
            raise ValueError(f"target angle must be a finite number of radians, got {angle!r}")
        self.angle = None if angle is None else float(angle)
        if self.alpha_hd > 0 and self.angle is None:
            raise ValueError("alpha_hd > 0 steers H to H_d = s_d R(theta_d) (Aranda et al. 2022, eq. 21): "
                             "give the target angle, or set alpha_hd: 0")
        self._rate_theta = self.alpha_theta if self.angle is not None else 0.0
        self._w = self.shape.c_io.view(np.complex128).ravel()  # c_io as x + i y, (N,)
        self._w_conj = np.conj(self._w)
        n = self.shape.N
        if self._affine is not None:  # (c_io^T c_io)^-1 as four floats: G = (q^T c_io) times it (eq. 10)
            self._gram_inv = tuple(np.linalg.inv(self.shape.c_io.T @ self.shape.c_io).ravel().tolist())
        self._blocks = blas.blocks(n)  # BLAS calls on this thread (deformbench.blas)
        self._dotu, self._zaxpy = blas.routine("zdotu"), blas.routine("zaxpy")
        # alpha_hd h_d, h_d = s_d e^{i theta_d}: the constant part of U_Hd's c_1
        self._hd = self.alpha_hd * cmath.rect(self.s_d, self.angle) if self.alpha_hd > 0 else 0j
        self._q_0d = 0j if self.centroid is None else complex(*self.centroid)
        self._dense = None
        if n <= DENSE_MAX_N and self.rotation_term == self.scale_term == "h":
            self._matrices()

    def _matrices(self) -> None:
        """For a small team with the eq. 16-17 terms: ``_dense``, (2N, 2N + 3), maps x = (q flattened,
        Re d_1, Im d_1, 1) to u: its first 2N columns the linear part of u (every term but U_theta
        and U_s), its last three d_1 H C_b (eqs. 16-17) plus U_Hd's and U_0's constant parts, all
        times the gains; ``_x``, (2N + 3,), holds x between calls (its last entry 1)."""
        s, n = self.shape, self.shape.N
        rows = np.repeat(np.broadcast_to(self.k, (n, 1)), 2, axis=0)  # the gains, (2N, 1)
        centre = np.kron(np.full((n, n), 1.0 / n), np.eye(2))  # q -> q_0 on every robot
        linear = linear_matrix(s, self.alpha_h, 0.0, self._pull) - self._rate_0 * centre
        if self._affine is not None:
            linear += self.alpha_g * np.kron(s.c_io @ self._affine.T, np.eye(2))  # G c_io (eq. 10)
        constant = (self._hd * self._w + self._rate_0 * self._q_0d).view(np.float64)
        self._dense = rows * np.column_stack([linear, s.h_image, constant])
        self._x = np.zeros(2 * n + 3)
        self._x[-1] = 1.0

    def velocity(self, q, t):
        s = self.shape
        if self._dense is not None:  # np.dot, not @: on arrays this small a call costs more than its sums
            x, flat = self._x, q.ravel()
            x[:-3] = flat
            h1, h2 = np.dot(s.h_basis, flat).tolist()  # eq. 7
            d_1 = self._steer(complex(h1, h2))[0]
            x[-3], x[-2] = d_1.real, d_1.imag
            return np.dot(self._dense, x).reshape(s.N, 2)
        z = np.ascontiguousarray(q, dtype=np.float64).view(np.complex128).ravel()
        q_0 = complex(z.sum()) / s.N
        p = self._dot(self._w_conj, z)  # sum conj(w_i) z_i; sum_i c_io = 0: z need not be centred
        h = p / s.c_s  # h1 + i h2 (eq. 7)
        d_1, d_2 = self._steer(h)
        c_1 = self.alpha_h * h + self._hd + d_1  # times w = c_io: the H C_b and H_d C_b terms
        c_2 = d_2 - self._pull  # times q_io
        c_0 = -c_2 * q_0 - self._rate_0 * (q_0 - self._q_0d)  # c_2 (z - q_0) and eq. 15
        u = np.full(s.N, c_0)
        if self._affine is not None:
            a_g, b_g = self._affine_terms(p, self._dot(self._w, z))
            c_1 += self.alpha_g * a_g
            self._add(self.alpha_g * b_g, self._w_conj, u)
        self._add(c_1, self._w, u)
        self._add(c_2, z, u)
        return self._scaled(u.view(np.float64).reshape(s.N, 2))

    def _affine_terms(self, p: complex, r: complex) -> tuple[complex, complex]:
        """(a_G, b_G) with G c_io = a_G w + b_G conj(w) (eq. 10) from p = sum conj(w_i) z_i and
        r = sum w_i z_i, which hold F = q^T c_io: G = F (c_io^T c_io)^-1, a 2 x 2 in scalars."""
        f00, f11 = (p.real + r.real) / 2, (p.real - r.real) / 2
        f10, f01 = (p.imag + r.imag) / 2, (r.imag - p.imag) / 2
        k00, k01, k10, k11 = self._gram_inv
        g00, g01 = f00 * k00 + f01 * k10, f00 * k01 + f01 * k11
        g10, g11 = f10 * k00 + f11 * k10, f10 * k01 + f11 * k11
        return complex(g00 + g11, g10 - g01) / 2, complex(g00 - g11, g10 + g01) / 2

    def _dot(self, a: np.ndarray, z: np.ndarray) -> complex:
        """sum_i a_i z_i of two complex (N,) vectors (BLAS zdotu in blocks on this thread, see
        :mod:`deformbench.blas`)."""
        dotu = self._dotu
        return complex(sum(dotu(a, z, m, i, 1, i, 1) for i, m in self._blocks))

    def _add(self, c: complex, x: np.ndarray, u: np.ndarray) -> None:
        """u += c x in place for complex (N,) vectors (BLAS zaxpy in blocks on this thread)."""
        axpy = self._zaxpy
        for i, m in self._blocks:
            axpy(x, u, m, c, i, 1, i, 1)

    def _steer(self, h: complex) -> tuple[complex, complex]:
        """(d_1, d_2) with U_theta + U_s = d_1 w + d_2 q_io (w = c_io) at the fit h = h1 + i h2.

        eq. 16 adds -alpha_theta e_theta i h to d_1, eq. 19 -alpha_theta e_theta i to d_2; eq. 17
        adds -alpha_s e_s h / s_h (R_h = I at s_h = 0) to d_1, eq. 20 -alpha_s e_s to d_2.
        """
        d_1 = d_2 = 0j
        s_h = abs(h)
        if self._rate_theta:
            e_theta = wrap((math.atan2(h.imag, h.real) if s_h > 0.0 else 0.0) - self.angle)
            if self.rotation_term == "h":
                d_1 -= self._rate_theta * e_theta * 1j * h
            else:
                d_2 -= self._rate_theta * e_theta * 1j
        if self._rate_s:
            e_s = s_h - self.s_d
            if self.scale_term == "h":
                d_1 -= self._rate_s * e_s * (h / s_h if s_h > 0.0 else 1.0)
            else:
                d_2 -= self._rate_s * e_s
        return d_1, d_2


@register("decoupled3")
class Decoupled3(_Decoupled):
    """The journal's full controller in 3D (Aranda et al. 2022, Sec. V-D): u, (N, 3), for
    positions q, (N, 3), with R_h from Kabsch and the terms of eqs. 9-11, 15, 17, 20 and 21.

    Every term but U_0 is a linear map of C_b or Q_b: u = c_io M^T + c_2 q_io - alpha_0 e_0 with
    M = alpha_h H + alpha_g G + alpha_hd H_d - alpha_s e_s R_h, one (N, 3) x (3, 3) product.

    Args (beyond :class:`_Decoupled`'s):
        target: the target rotation R_d, (3, 3) proper, for U_Hd (see
            :func:`deformbench.shape.rotation`), or None.
    """

    dims = (3,)

    def __init__(self, shape, *, target=None, **kwargs):
        super().__init__(shape, **kwargs)
        if target is not None:
            R = np.array(target, dtype=float)
            if R.shape != (3, 3) or not np.all(np.isfinite(R)) \
                    or not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
                raise ValueError("target must be a (3, 3) proper rotation; build one with "
                                 "deformbench.shape.rotation(axis, angle)")
            target = R
        self.target = target
        if self.alpha_hd > 0 and target is None:
            raise ValueError("alpha_hd > 0 steers H to H_d = s_d R_d (Aranda et al. 2022, eq. 21): give "
                             "the target rotation, or set alpha_hd: 0")
        self._hd = self.alpha_hd * self.s_d * target if self.alpha_hd > 0 else None

    def velocity(self, q, t):
        s = self.shape
        q_0 = q.mean(axis=0)
        q_io = q - q_0
        R, trace = proper_rotation(q_io.T @ s.c_io)  # Kabsch: R_h, and s_h c_s
        s_h = trace / s.c_s
        M = (self.alpha_h * s_h) * R
        c_2 = -self._pull
        if self._hd is not None:
            M += self._hd
        if self._rate_s:
            e_s = s_h - self.s_d
            if self.scale_term == "h":
                M -= (self._rate_s * e_s) * (R if s_h > 0.0 else np.eye(3))  # eq. 17: R_h C_b
            else:
                c_2 -= self._rate_s * e_s  # eq. 20
        if self._affine is not None:
            M += self.alpha_g * (q.T @ self._affine)  # G of eq. 10
        u = s.c_io @ M.T
        u += c_2 * q_io
        if self._rate_0:
            u -= self._rate_0 * (q_0 - self.centroid)
        return self._scaled(u)

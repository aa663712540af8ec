"""Procrustes shape fitting: the optimal similarity H and the deformation gamma.

Everything here follows Aranda, Corrales, Mezouar, "Deformation-based shape control with a
multirobot system"; equation numbers refer to that paper (docs/design.md lists them). Robots are
0-based (the paper's robot 1 is index 0). Arrays are (N, d) point sets with d = 2 or 3.

- :class:`Shape` holds a desired geometry {c_i} with what can be precomputed from it once
  (centroid, c_io, c_s, the quarter-turned c_io^perp).
- :meth:`Shape.fit` fits it to robot positions {q_i} and returns a frozen :class:`Fit` with the
  paper's quantities. :func:`fit` is the one-call form.
- :func:`distances` and :func:`distance_bounds` give |q_ij| and the Prop. 3 bounds.

A single robot (N = 1, a single gripper) is a shape too: one point is similar to any one point,
so its deformation is gamma = 0 for every position. Every similarity fits it; the fit takes the
identity, H = I (s_h = 1, alpha_h = 0, no rotation), and the sizes s_d = s_q = 0, c_s = 0,
c_io = d = 0, the distances (N, N) = (1, 1) of zeros with bounds 0 (docs/physics.md, "A single
gripper").

2D uses the closed form of eq. 3. 3D uses Umeyama's optimal similarity (IEEE TPAMI 13(4),
1991) with a proper rotation (det R = +1); there ``d`` is still minus the gradient of gamma by the
envelope theorem wherever the optimal rotation is unique.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Fit",
    "Shape",
    "as_points",
    "direction",
    "distance_bounds",
    "distances",
    "fit",
    "perp",
    "proper_rotation",
    "rotation",
    "rotation_of",
    "rotation_vector",
    "similarity",
    "umeyama",
]


def perp(a: np.ndarray) -> np.ndarray:
    """The counter-clockwise quarter turn a^perp = (-a_y, a_x) of (..., 2) vectors (eq. 3)."""
    a = np.asarray(a, dtype=float)
    out = np.empty_like(a)
    out[..., 0] = -a[..., 1]
    out[..., 1] = a[..., 0]
    return out


def similarity(scale: float, angle: float) -> np.ndarray:
    """The 2D similarity s R(alpha) as a (2, 2) matrix [[h1, -h2], [h2, h1]] (eqs. 3, 5, 6)."""
    c, s = scale * math.cos(angle), scale * math.sin(angle)
    return np.array([[c, -s], [s, c]])


def direction(axis, what: str = "axis") -> np.ndarray:
    """The unit vector (3,) along ``axis`` (three finite numbers, nonzero length), else a
    ValueError naming ``what``."""
    a = np.array(axis, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be three finite numbers, got {axis!r}")
    n = float(np.linalg.norm(a))
    if n <= 1e-12:
        raise ValueError(f"{what} has zero length: give a direction such as [0, 0, 1]")
    return a / n


def rotation(axis, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` (rad, right-handed) about ``axis`` (any nonzero length),
    Rodrigues' formula R = I + sin(a) K + (1 - cos(a)) K^2, K = [axis]x."""
    k = direction(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def rotation_of(w) -> np.ndarray:
    """(3, 3) the rotation of a rotation vector w (3,) (the exp map, inverse of
    :func:`rotation_vector`); the identity below 1e-12 rad."""
    angle = float(np.linalg.norm(w))
    return rotation(w, angle) if angle > 1e-12 else np.eye(3)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) of a (3, 3) rotation R: axis times angle, angle in [0, pi] (the
    log map, inverse of :func:`rotation`)."""
    c = max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-8:
        return 0.5 * w  # R ~ I + [w]x
    if math.pi - angle < 1e-6:  # near a half turn: the axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        k = B[:, int(np.argmax(np.diag(B)))]
        k = k / np.linalg.norm(k)
        return angle * (k if k @ w >= 0.0 else -k)
    return angle / (2.0 * math.sin(angle)) * w


def as_points(x, name: str, *, n: int | None = None, dim: int | None = None) -> np.ndarray:
    """Validate an (N, d) point set: a float array, d in {2, 3}, N >= 1, all values finite.

    ``n`` and ``dim``, when given, are the required N and d. Raises ValueError naming ``name``.
    """
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an (N, d) array of numbers: {exc}") from None
    if a.ndim != 2:
        raise ValueError(f"{name} must be an (N, d) array, got shape {a.shape}")
    if a.shape[1] not in (2, 3):
        raise ValueError(f"{name} must hold 2D or 3D points (d = 2 or 3), got d = {a.shape[1]}")
    if a.shape[0] < 1:
        raise ValueError(f"{name} needs at least N = 1 point, got N = {a.shape[0]}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} points, expected N = {n} (one per robot)")
    if dim is not None and a.shape[1] != dim:
        raise ValueError(f"{name} has dimension d = {a.shape[1]}, expected d = {dim}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name} must be finite; {name}[{bad[0]}, {bad[1]}] = {a[tuple(bad)]}")
    return a


@dataclass(frozen=True, eq=False)
class Fit:
    """The optimal similarity fit of a desired geometry {c_i} onto positions {q_i}.

    Attributes (N robots, d = 2 or 3):
        H: (d, d) optimal similarity s_h R_h (eq. 3 in 2D, Umeyama in 3D).
        s_h: its scale (eq. 5).
        alpha_h: its angle atan2(h2, h1) in radians (eq. 6); 0 when s_h = 0; None in 3D.
        rotation: in 3D, the (3,) rotation vector of R_h (:func:`rotation_vector`; zero when
            s_h = 0), the 3D counterpart of alpha_h; None in 2D.
        gamma: the deformation 1/2 sum_i |q_io - H c_io|^2 (eq. 4).
        s_d: size of the destination configuration s_h sqrt(c_s / N) (eq. 7).
        s_q: size of the current configuration sqrt(sum_i |q_io|^2 / N) (eq. 8).
        c_s: sum_i |c_io|^2 (eq. 3).
        q_o: (d,) centroid of the positions.
        c_o: (d,) centroid of the desired geometry.
        q_io: (N, d) positions relative to their centroid.
        c_io: (N, d) desired geometry relative to its centroid.
        d: (N, d) motion vectors d_i = H c_io - q_io = -grad_{q_i} gamma (eqs. 9-10).
    """

    H: np.ndarray
    s_h: float
    alpha_h: float | None
    rotation: np.ndarray | None
    gamma: float
    s_d: float
    s_q: float
    c_s: float
    q_o: np.ndarray
    c_o: np.ndarray
    q_io: np.ndarray
    c_io: np.ndarray
    d: np.ndarray

    @property
    def N(self) -> int:
        """The number of robots."""
        return self.d.shape[-2]

    @property
    def destination(self) -> np.ndarray:
        """(..., N, d) the closest configuration of the desired shape, H c_io + q_o (Fig. 1)."""
        return self.q_io + self.d + self.q_o[..., None, :]


class Shape:
    """A desired geometry {c_i}, shape (N, d), with its precomputed constants.

    Raises ValueError for a malformed array (see :func:`as_points`) or N >= 2 points that all
    coincide (c_s = 0, no shape to fit). A single point (N = 1) has c_s = 0 and fits by the
    identity (the module docstring).
    """

    def __init__(self, c):
        c = as_points(c, "desired shape c")
        self.c = c
        self.N, self.dim = c.shape
        self.c_o = c.mean(axis=0)
        self.c_io = c - self.c_o
        self.c_s = float(np.sum(self.c_io**2))
        scale = max(1.0, float(np.max(np.abs(c))))
        if self.N > 1 and self.c_s <= (1e-12 * scale) ** 2 * self.N:
            raise ValueError(
                "desired shape c has all its points at one place (c_s = 0): "
                "give at least two distinct points"
            )
        #: sqrt(c_s / N), m: the team size s_d of the desired shape at scale s_h = 1 (eq. 7).
        self.unit_size = math.sqrt(self.c_s / self.N)
        self.c_io_perp = perp(self.c_io) if self.dim == 2 else None
        # (2, 2N) in 2D: (h1, h2) = h_basis @ q.ravel(), as sum_i c_io = 0 (eq. 3); zeros for a
        # single point, whose c_io = 0 (its H is the identity: :meth:`h`)
        self.h_basis = (
            np.vstack([self.c_io.reshape(-1), self.c_io_perp.reshape(-1)]) / (self.c_s if self.N > 1 else 1.0)
            if self.dim == 2
            else None
        )
        # (2N, 2) in 2D: H c_io, flattened, = h_image @ (h1, h2)
        self.h_image = (
            np.column_stack([self.c_io.reshape(-1), self.c_io_perp.reshape(-1)]) if self.dim == 2 else None
        )
        self.mean_weights = np.full(self.N, 1.0 / self.N)  # q_o = mean_weights @ q, (N,)
        for a in (self.c, self.c_o, self.c_io, self.c_io_perp, self.h_basis, self.h_image,
                  self.mean_weights):
            if a is not None:
                a.flags.writeable = False

    def __repr__(self) -> str:
        return f"Shape(N={self.N}, d={self.dim}, c_s={self.c_s:.6g})"

    @property
    def line(self) -> np.ndarray | None:
        """The unit direction a, (d,), of the line every desired point lies on (a collinear
        shape: the rotation of H about a is unobservable in 3D), or None when the points span a
        plane or more."""
        singular, axes = np.linalg.svd(self.c_io, full_matrices=False)[1:]
        return axes[0] if singular[1] <= 1e-9 * singular[0] else None

    def scale_of(self, size: float) -> float:
        """The scale s_1 = size / sqrt(c_s / N) (eq. 7) at which the team has size ``size``, m
        (S1's target); a ValueError unless ``size`` is a positive number of metres, or for a single
        point (size 0 at every scale)."""
        if not (np.isfinite(size) and size > 0):
            raise ValueError(f"target size must be a positive number of metres, got {size!r}")
        if self.N == 1:
            raise ValueError("a single robot has team size 0 at every scale: it has no target size")
        return float(size) / self.unit_size

    def check(self, q) -> np.ndarray:
        """Validate positions q against this shape: (N, d), finite. Returns a float array."""
        return as_points(q, "positions q", n=self.N, dim=self.dim)

    def h(self, q: np.ndarray) -> tuple[float, float]:
        """(h1, h2) of eq. 3 for 2D positions q, (N, 2), centred or not; (1, 0), the identity,
        for a single point."""
        if self.N == 1:
            return 1.0, 0.0
        h1, h2 = self.h_basis @ q.reshape(-1)
        return float(h1), float(h2)

    def H_of(self, q_io: np.ndarray) -> np.ndarray:
        """(d, d) optimal similarity for centred positions q_io, shape (N, d); the identity for a
        single point."""
        if self.N == 1:
            return np.eye(self.dim)
        if self.dim == 2:
            h1, h2 = self.h(q_io)
            return np.array([[h1, -h2], [h2, h1]])
        return umeyama(q_io, self.c_io, self.c_s)

    def _h_rows(self, q_io: np.ndarray) -> np.ndarray:
        """(T, 2) (h1, h2) of eq. 3 for T centred 2D position sets q_io, (T, N, 2) (:meth:`h` of
        each row)."""
        if self.N == 1:
            return np.broadcast_to(np.array([1.0, 0.0]), (len(q_io), 2))
        return q_io.reshape(len(q_io), 2 * self.N) @ self.h_basis.T

    def destination(self, q: np.ndarray) -> np.ndarray:
        """(N, d) H c_io + q_o for positions q, (N, d): :attr:`Fit.destination` alone (unchecked)."""
        if self.dim == 2:
            return (self.h_image @ (self.h_basis @ q.reshape(-1))).reshape(self.N, 2) + self.mean_weights @ q
        return self.fit(q).destination

    def fit_rows(self, q: np.ndarray) -> Fit:
        """The fits of T position sets q, (T, N, d), at once: a :class:`Fit` whose arrays carry a
        leading T axis (H (T, d, d); s_h, alpha_h, gamma, s_d, s_q (T,); q_o (T, d); q_io, d
        (T, N, d)). Unchecked: for recorded, finite positions. 2D is vectorised (eq. 3 on every
        row); 3D fits row by row."""
        q = np.asarray(q, dtype=float)
        if self.dim == 3:
            fits = [self.fit(row) for row in q]
            return Fit(H=np.array([f.H for f in fits]).reshape(-1, 3, 3), s_h=np.array([f.s_h for f in fits]),
                       alpha_h=None, rotation=np.array([f.rotation for f in fits]).reshape(-1, 3),
                       gamma=np.array([f.gamma for f in fits]),
                       s_d=np.array([f.s_d for f in fits]), s_q=np.array([f.s_q for f in fits]),
                       c_s=self.c_s, q_o=q.mean(axis=1), c_o=self.c_o, q_io=q - q.mean(axis=1)[:, None],
                       c_io=self.c_io, d=np.array([f.d for f in fits]).reshape(q.shape))
        q_o = q.mean(axis=1)
        q_io = q - q_o[:, None]
        h = self._h_rows(q_io)  # (T, 2): h1, h2 of eq. 3
        h1, h2 = h[:, 0], h[:, 1]
        H = np.stack([h1, -h2, h2, h1], axis=-1).reshape(-1, 2, 2)
        d = (h @ self.h_image.T).reshape(q.shape) - q_io
        s_h = np.sqrt(h1 * h1 + h2 * h2)
        return Fit(H=H, s_h=s_h, alpha_h=np.where(s_h > 0.0, np.arctan2(h2, h1), 0.0), rotation=None,
                   gamma=0.5 * np.einsum("tij,tij->t", d, d), s_d=s_h * self.unit_size,
                   s_q=np.sqrt(np.einsum("tij,tij->t", q_io, q_io) / self.N), c_s=self.c_s, q_o=q_o,
                   c_o=self.c_o, q_io=q_io, c_io=self.c_io, d=d)

    def fit(self, q) -> Fit:
        """Fit this geometry onto positions q, shape (N, d), and return the :class:`Fit`."""
        q = self.check(q)
        q_o = q.mean(axis=0)
        q_io = q - q_o
        H = self.H_of(q_io)
        d = self.c_io @ H.T - q_io
        s_h = _similarity_scale(H)
        if self.dim == 2:
            alpha_h, rotation = (math.atan2(H[1, 0], H[0, 0]) if s_h > 0.0 else 0.0), None
        else:
            alpha_h = None
            rotation = rotation_vector(H / s_h) if s_h > 0.0 else np.zeros(3)
        for a in (H, q_o, q_io, d) + ((rotation,) if rotation is not None else ()):
            a.flags.writeable = False
        return Fit(
            H=H,
            s_h=s_h,
            alpha_h=alpha_h,
            rotation=rotation,
            gamma=0.5 * float(np.sum(d * d)),
            s_d=s_h * self.unit_size,
            s_q=math.sqrt(float(np.sum(q_io * q_io)) / self.N),
            c_s=self.c_s,
            q_o=q_o,
            c_o=self.c_o,
            q_io=q_io,
            c_io=self.c_io,
            d=d,
        )


def fit(q, c) -> Fit:
    """Fit the desired geometry c onto positions q, both (N, d) with d = 2 or 3.

    Example::

        >>> import numpy as np
        >>> from deformbench import shape
        >>> c = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
        >>> f = shape.fit(2 * c + 3, c)
        >>> round(f.s_h, 12), round(f.gamma, 12)
        (2.0, 0.0)
    """
    shape = c if isinstance(c, Shape) else Shape(c)
    return shape.fit(q)


def _similarity_scale(H: np.ndarray) -> float:
    """s of a similarity H = s R (the scale of any row)."""
    return float(np.sqrt(np.sum(H[:, 0] ** 2)))


def umeyama(q_io: np.ndarray, c_io: np.ndarray, c_s: float) -> np.ndarray:
    """Optimal similarity s R (R in SO(d)) minimising sum_i |q_io - s R c_io|^2 (Umeyama 1991).

    q_io, c_io: (N, d) centred point sets; c_s = sum_i |c_io|^2. Returns the (d, d) matrix s R.
    """
    R, trace = proper_rotation(q_io.T @ c_io)  # of the cross-covariance sum_i q_io c_io^T
    return (trace / c_s) * R  # the trace is >= 0: the scale is


def proper_rotation(sigma: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotation R in SO(d) nearest a (d, d) matrix ``sigma`` (maximising trace(R^T sigma)),
    by its SVD with the reflection correction (Umeyama 1991, Kabsch), and that trace.

    Returns (R (d, d), trace(R^T sigma) >= 0). For a ``sigma`` that is a rotation to rounding,
    R is its polar factor; for a cross-covariance sum_i a_i b_i^T, R turns the b_i onto the a_i
    best in least squares.
    """
    U, D, Vt = np.linalg.svd(sigma)
    S = np.ones(len(D))
    if _det(U) * _det(Vt) < 0.0:
        S[-1] = -1.0  # D sorted descending: flip the weakest axis, a proper rotation
    return (U * S) @ Vt, float(np.dot(D, S))


def _det(M: np.ndarray) -> float:
    """det M of a (2, 2) or (3, 3) matrix by cofactors (np.linalg.det costs 10 us a call)."""
    if len(M) == 2:
        (a, b), (c, d) = M.tolist()
        return a * d - b * c
    (a, b, c), (d, e, f), (g, h, i) = M.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def distances(q) -> np.ndarray:
    """(..., N, N) pairwise distances |q_ij| = |q_i - q_j| of (..., N, d) point sets."""
    q = np.asarray(q, dtype=float)
    diff = q[..., :, None, :] - q[..., None, :, :]
    return np.sqrt(np.sum(diff * diff, axis=-1))


def distance_bounds(f: Fit) -> tuple[np.ndarray, np.ndarray]:
    """Prop. 3 bounds on every pairwise distance, from a :class:`Fit`.

    With e = 2 sqrt(N) sqrt(gamma): s_h |c_ij| - e <= |q_ij| <= s_h |c_ij| + e (eq. 19).
    Returns (lower, upper), each (N, N), or (T, N, N) for the fits of :meth:`Shape.fit_rows`.
    The lower bound is not clipped at zero.
    """
    e = (2.0 * math.sqrt(f.N)) * np.sqrt(f.gamma)[..., None, None]
    nominal = np.multiply.outer(f.s_h, distances(f.c_io))
    return nominal - e, nominal + e

"""The controller interface and the registry of control laws.

A controller maps measured positions q, shape (N, d), and the time t to velocity commands u,
shape (N, d). Every law is one small subclass of :class:`Controller` registered by name with
:func:`register`; :func:`make` builds one from its name. Two options are shared by all laws and
applied after the law, in this order:

- ``centroid_velocity`` v, (d,): added to every u_i. It moves the team's centroid without
  changing H or gamma (the decoupling noted after eq. 17 of the paper): the transport primitive.
- ``max_speed``: a speed limit, one for every robot or one per robot; a command faster than
  its robot's limit is scaled down to it, keeping its direction.

A law declares what it outputs in :attr:`Controller.output`: "velocity" (every law of the seed
paper and the journal, ``u = controller(q, t)``), or "acceleration" for a second-order law
(:class:`SecondOrder`, ``a = controller(q, t, v)`` with the robots' velocities v, (N, d)),
which drives double integrators directly (docs/dynamics.md).
"""

from __future__ import annotations

import abc
import math
from typing import ClassVar

import numpy as np

from deformbench.registry import Registry
from deformbench.shape import Shape

__all__ = ["Controller", "SecondOrder", "available", "per_robot", "get", "make", "register", "saturate", "weight"]

_REGISTRY: Registry[type[Controller]] = Registry("control law")


def register(name: str):
    """Class decorator: register a :class:`Controller` subclass under ``name`` (ValueError if taken)."""

    def deco(cls: type[Controller]) -> type[Controller]:
        _REGISTRY.register(name, cls)
        cls.name = name
        return cls

    return deco


def available() -> list[str]:
    """Names of the registered control laws, sorted."""
    return sorted(_REGISTRY)


def get(name: str) -> type[Controller]:
    """The controller class registered as ``name``; ConfigError (a ValueError) with the closest
    name if unknown."""
    return _REGISTRY.get(name)


def make(name: str, shape: Shape, **kwargs) -> Controller:
    """Build the controller registered as ``name`` for the desired ``shape``."""
    return get(name)(shape, **kwargs)


def per_robot(value, n: int, what: str, *, positive: bool = True) -> float | np.ndarray:
    """Validate a per-robot parameter: one number, or N numbers (one per robot).

    With ``positive`` every value must be > 0, else only finite. Returns a float, or an (N, 1)
    array that broadcasts over (N, d) vectors.
    """
    kind = "positive" if positive else "finite"
    try:
        k = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be one or N = {n} {kind} numbers, got {value!r}") from None
    ok = np.isfinite(k) & (k > 0) if positive else np.isfinite(k)
    if k.ndim > 1 or (k.ndim == 1 and k.shape != (n,)) or not np.all(ok):
        raise ValueError(f"{what} must be one or N = {n} {kind} numbers, got {value!r}")
    return float(k) if k.ndim == 0 else k.reshape(n, 1)


def weight(value, name: str) -> float:
    """A term's weight or rate ``name`` as a float >= 0 (0 switches the term off); ValueError
    for anything else."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a number >= 0 (0 switches its term off), got {value!r}")
    return float(value)


def saturate(u: np.ndarray, max_speed: float | np.ndarray) -> np.ndarray:
    """Scale down in place every row of u, (N, d), faster than its limit; keep directions.

    ``max_speed`` is one limit for every robot (a float) or one per robot, an (N,) or (N, 1)
    array. A row at or below its limit is left exactly as it is.
    """
    speed = np.hypot.reduce(u, axis=1) if u.shape[1] == 2 else np.sqrt(np.einsum("ij,ij->i", u, u))
    limit = max_speed
    if isinstance(limit, np.ndarray):
        limit = limit.reshape(-1)
        if limit.shape != speed.shape:
            raise ValueError(f"max_speed must be one number or N = {speed.size} (one per robot), "
                             f"got {limit.size}")
        too_fast = (speed > limit).any()
    else:
        too_fast = np.maximum.reduce(speed) > limit  # speed.max() without its Python wrapper
    if too_fast:
        u *= (limit / np.maximum(speed, limit))[:, None]  # exactly 1 for the slower ones
    return u


class Controller(abc.ABC):
    """Base of every control law: ``u = controller(q, t)``.

    Args:
        shape: the desired geometry, a :class:`~deformbench.shape.Shape` (or an (N, d) array).
        gain: k_c, or N individual gains k_i (all > 0).
        centroid_velocity: optional (d,) velocity added to every command (transport).
        max_speed: optional speed limit, m/s: one for every robot or N (one per robot), all
            > 0, saturating with direction kept.

    Subclasses implement :meth:`velocity`. ``q`` must be a float array of shape (N, d); it is
    not checked for finiteness on this hot path (the simulators check their state).
    """

    name: ClassVar[str] = ""
    dims: ClassVar[tuple[int, ...]] = (2, 3)
    #: What the law outputs: "velocity" (m/s) or "acceleration" (m/s^2, :class:`SecondOrder`).
    output: ClassVar[str] = "velocity"

    def __init__(self, shape, *, gain=1.0, centroid_velocity=None, max_speed=None):
        self.shape = shape if isinstance(shape, Shape) else Shape(shape)
        if self.shape.dim not in self.dims:
            raise ValueError(
                f"control law {self.name!r} is defined for d in {self.dims}, "
                f"got a {self.shape.dim}D desired shape"
            )
        self.k = per_robot(gain, self.shape.N, "gain")
        self._expected = (self.shape.N, self.shape.dim)
        if centroid_velocity is None:
            self.centroid_velocity = None
        else:
            v = np.array(centroid_velocity, dtype=float)
            if v.shape != (self.shape.dim,) or not np.all(np.isfinite(v)):
                raise ValueError(
                    f"centroid_velocity must be {self.shape.dim} finite numbers, got {centroid_velocity!r}"
                )
            self.centroid_velocity = v
        self.max_speed = None if max_speed is None else per_robot(max_speed, self.shape.N, "max_speed")
        #: a bound on sum_i |u_i|^2 under which no robot can be faster than the lowest limit (a
        #: margin of 1e-9 of it covers the rounding of the sum): such commands skip :func:`saturate`
        self._slow2 = None if max_speed is None else (float(np.min(self.max_speed)) * (1.0 - 1e-9))**2

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.shape!r})"

    def gain_of(self, robot: int) -> float:
        """The gain k_i of one robot."""
        return self.k if isinstance(self.k, float) else float(self.k[robot, 0])

    def special_robot(self, robot: int) -> int:
        """Validate the index of a special robot: in range, with c_0o != 0 (Sec. V-B)."""
        if not (isinstance(robot, (int, np.integer)) and 0 <= robot < self.shape.N):
            raise ValueError(f"special robot must be an index in 0..{self.shape.N - 1}, got {robot!r}")
        if float(np.sum(self.shape.c_io[robot] ** 2)) <= 1e-24 * self.shape.c_s:
            raise ValueError(
                f"robot {robot} sits at the centroid of the desired shape (c_io = 0) and cannot "
                "steer H: pick another special robot"
            )
        return int(robot)

    def _aim_at_size(self, size: float) -> None:
        """S1's target (Sec. V-B): the team size ``size`` (s_d, m) and its scale s_1 (eq. 7)."""
        self.s_1 = self.shape.scale_of(size)
        self.size = float(size)

    def reset(self) -> None:  # noqa: B027 (a hook with a default, not an abstract method)
        """Forget internal state before a new run. Stateless laws keep this no-op."""

    def __call__(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """(N, d) velocity commands for measured positions q, (N, d), at time t."""
        if q.shape != self._expected:
            raise ValueError(f"positions q must have shape {self._expected}, got {q.shape}")
        u = self.velocity(q, t)
        if self.centroid_velocity is not None:
            u += self.centroid_velocity
        if self.max_speed is not None and not self._slow(u):
            saturate(u, self.max_speed)
        return u

    def _slow(self, u: np.ndarray) -> bool:
        """Whether every command of u, (N, d), is surely below its robot's limit: one dot
        product (False for non-finite commands: :func:`saturate` then decides)."""
        x = u.reshape(-1)
        return bool(np.dot(x, x) < self._slow2)

    @abc.abstractmethod
    def velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        """The law itself: a new (N, d) array of commands for positions q, (N, d)."""


class SecondOrder(Controller):
    """Base of a law that outputs accelerations: ``a = controller(q, t, v)``, (N, d) m/s^2, for
    measured positions q and velocities v, (N, d) each. It drives double integrators directly.

    Its gains are its own (per term): the shared ``gain``, ``centroid_velocity`` and
    ``max_speed`` of velocity laws are refused (ValueError) unless left at their defaults.
    Subclasses implement :meth:`acceleration`.
    """

    output: ClassVar[str] = "acceleration"

    def __init__(self, shape, *, gain=1.0, centroid_velocity=None, max_speed=None):
        for key, value, default in (("gain", gain, 1.0), ("centroid_velocity", centroid_velocity, None),
                                    ("max_speed", max_speed, None)):
            if value != default:
                raise ValueError(f"the {self.name} law outputs accelerations and sets its gains per term: "
                                 f"{key} (a velocity law's option) must be left at {default!r}, got {value!r}")
        super().__init__(shape)

    def __call__(self, q: np.ndarray, t: float = 0.0, v: np.ndarray | None = None) -> np.ndarray:
        """(N, d) accelerations for measured positions q and velocities v, (N, d) each, at time t."""
        if q.shape != self._expected:
            raise ValueError(f"positions q must have shape {self._expected}, got {q.shape}")
        if v is None or v.shape != self._expected:
            got = "none" if v is None else f"shape {v.shape}"
            raise ValueError(f"the {self.name} law outputs accelerations from the positions and the velocities: "
                             f"velocities v must have shape {self._expected}, got {got}")
        return self.acceleration(q, v, t)

    def velocity(self, q, t):
        raise TypeError(f"the {self.name} law outputs accelerations: call it as law(q, t, v)")

    @abc.abstractmethod
    def acceleration(self, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
        """The law itself: a new (N, d) array of accelerations for positions q and velocities v."""

"""The robots' world (docs/world.md): obstacles, static or moving, and the bounds of the arena,
as planar geometry, and the violation counters of a run.

An obstacle is a circle (centre, radius) or a box (centre, half sides, angle), whose centre is
fixed, moves at a constant velocity, or follows waypoints (piecewise linear in time, held before
the first and after the last). Its signed distance to a point is exact: negative inside, zero
on the boundary, the Euclidean distance to it outside:

- circle: |p - c| - r;
- box: with p' = R(-angle) (p - c) the point in the box frame and e = |p'| - h (per axis, h the
  half sides), |max(e, 0)| + min(max(e_x, e_y), 0).

:func:`flags` marks, per recorded sample, the violations :data:`COUNTERS` names: robot-robot
collisions (discs of radius r overlap, |q_i - q_j| < 2 r, or two robots coincide), robot discs
penetrating an obstacle (signed distance < r), object vertices inside one (signed distance < 0),
robots outside the bounds and samples at an actuator limit. Every function is vectorised over
points and samples; nothing here knows a config.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["COUNTERS", "Bounds", "Motion", "Obstacle", "World", "flags", "in_bounds", "rectangle",
           "signed_distances"]

#: The violation counters of every run (summary.json's ``violations``), in order.
COUNTERS = ("robot_collisions", "robot_obstacle", "object_obstacle", "boundary_exits", "at_limit")
#: Points measured against the obstacles at once by :func:`flags` (memory, not results).
BLOCK = 2**16


@dataclass(frozen=True)
class Motion:
    """How an obstacle's centre moves: ``times`` (K,) increasing, s, and ``points`` (K, 2), m,
    the waypoints, with ``velocity`` (2,) m/s the motion after the last one. A static centre is
    one waypoint at velocity zero; a constant velocity one waypoint at t = 0; waypoints a zero
    velocity (held after the last)."""

    times: np.ndarray
    points: np.ndarray
    velocity: np.ndarray

    @classmethod
    def static(cls, center) -> Motion:
        """A centre (2,) that never moves."""
        return cls(np.zeros(1), np.asarray(center, dtype=float).reshape(1, 2), np.zeros(2))

    @classmethod
    def constant(cls, center, velocity) -> Motion:
        """A centre (2,) at t = 0 moving at ``velocity`` (2,), m/s."""
        return cls(np.zeros(1), np.asarray(center, dtype=float).reshape(1, 2), np.asarray(velocity, dtype=float))

    @classmethod
    def waypoints(cls, times, points) -> Motion:
        """Waypoints: ``times`` (K,) increasing, s, ``points`` (K, 2), m."""
        return cls(np.asarray(times, dtype=float), np.asarray(points, dtype=float).reshape(-1, 2), np.zeros(2))

    @property
    def moves(self) -> bool:
        """Whether the centre ever moves."""
        return len(self.times) > 1 or bool(np.any(self.velocity))

    def at(self, t) -> np.ndarray:
        """(..., 2) the centre at the times ``t`` (scalar or (...,) array), m."""
        t = np.asarray(t, dtype=float)
        if len(self.times) == 1:  # static, or one waypoint and a velocity: held before it
            return self.points[0] + np.maximum(t - self.times[0], 0.0)[..., None] * self.velocity
        x = np.stack([np.interp(t, self.times, self.points[:, k]) for k in range(2)], axis=-1)
        return x + np.maximum(t - self.times[-1], 0.0)[..., None] * self.velocity

    def velocity_at(self, t: float) -> np.ndarray:
        """(2,) the centre's velocity at the time ``t``, m/s: the waypoint segment's (zero before
        the first waypoint), ``velocity`` after the last; at a waypoint, the segment it starts."""
        if t >= self.times[-1]:
            return self.velocity.copy()
        k = int(np.searchsorted(self.times, t, side="right"))
        if k == 0:
            return np.zeros(2)
        return (self.points[k] - self.points[k - 1]) / (self.times[k] - self.times[k - 1])


@dataclass(frozen=True)
class Obstacle:
    """A circle (``half`` None) of ``radius``, or a box of half sides ``half`` (2,) turned by
    ``angle`` (rad, counter-clockwise), its centre moving by ``motion``."""

    motion: Motion
    radius: float = 0.0
    half: np.ndarray | None = None
    angle: float = 0.0

    @property
    def shape(self) -> str:
        """"circle" or "box"."""
        return "circle" if self.half is None else "box"

    def outline(self, t: float, count: int = 64) -> np.ndarray:
        """(count + 1, 2) the closed boundary at time t, m: ``count`` points around a circle, or
        spread along a box's sides (its corners among them), the first repeated last."""
        if self.half is None:
            a = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
            local = self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)
            local = np.concatenate([local, local[:1]])
        else:
            local = rectangle(self.half, count)
        c, s = np.cos(self.angle), np.sin(self.angle)
        return local @ np.array([[c, s], [-s, c]]) + self.motion.at(t)

    def signed_distance(self, points: np.ndarray, t) -> np.ndarray:
        """(..., M) the signed distances of ``points`` (..., M, 2) from the obstacle at the times
        ``t`` (scalar, or (...,) matching the points' leading axes), m: negative inside."""
        rel = np.asarray(points, dtype=float)[..., :2] - self.motion.at(t)[..., None, :]
        if self.half is None:
            return np.sqrt(np.sum(rel * rel, axis=-1)) - self.radius
        c, s = np.cos(self.angle), np.sin(self.angle)
        local = np.stack([c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]], axis=-1)
        e = np.abs(local) - self.half
        outside = np.sqrt(np.sum(np.maximum(e, 0.0) ** 2, axis=-1))
        return outside + np.minimum(np.max(e, axis=-1), 0.0)

    def normal(self, points: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The signed distance d (M,) of ``points`` (M, 2) at the time ``t`` (as
        :meth:`signed_distance`), its gradient n (M, 2) there (unit, pointing away from the
        obstacle) and its curvature kappa (M,), 1/m, such that its Hessian there is kappa
        (I - n n^T).

        - circle: n = (p - c) / |p - c|, kappa = 1 / |p - c| (n = +x, kappa = 0 at the centre);
        - box, outside: n from the nearest point of the box to p; kappa = 1 / |p - corner| in a
          corner's region, 0 beside a side; inside: n the outward normal of the nearest side,
          kappa = 0.
        """
        rel = np.asarray(points, dtype=float)[:, :2] - self.motion.at(t)
        if self.half is None:
            r = np.sqrt(np.sum(rel * rel, axis=-1))
            at_centre = r == 0.0
            n = np.where(at_centre[:, None], np.array([1.0, 0.0]), rel / np.where(at_centre, 1.0, r)[:, None])
            return r - self.radius, n, np.where(at_centre, 0.0, 1.0 / np.where(at_centre, 1.0, r))
        c, s = np.cos(self.angle), np.sin(self.angle)
        local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], axis=-1)
        e = np.abs(local) - self.half
        out = np.maximum(e, 0.0)
        far = np.sqrt(np.sum(out * out, axis=-1))
        inside = far == 0.0
        if inside.any():  # the outward normal of the nearest side (the first of two at a diagonal)
            first = e[:, 0] >= e[:, 1]
            out[inside] = np.column_stack([first, ~first])[inside]
        n_local = np.where(local >= 0.0, out, -out) / np.where(inside, 1.0, far)[:, None]
        kappa = np.where(out.min(axis=-1) > 0.0, 1.0 / np.where(inside, 1.0, far), 0.0)  # a corner's region
        d = far + np.minimum(e.max(axis=-1), 0.0)
        return d, n_local @ np.array([[c, s], [-s, c]]), kappa


@dataclass(frozen=True)
class Bounds:
    """The arena [lo, hi]: ``lo`` and ``hi`` (2,) its corners, m."""

    lo: np.ndarray
    hi: np.ndarray

    def outline(self, count: int = 64) -> np.ndarray:
        """(count + 1, 2) the closed boundary of the arena (as :meth:`Obstacle.outline`), m."""
        return rectangle(0.5 * (self.hi - self.lo), count) + 0.5 * (self.lo + self.hi)


def rectangle(half: np.ndarray, count: int) -> np.ndarray:
    """(4 (count // 4) + 1, 2) the closed boundary of the rectangle [-half, half] (half (2,)),
    counter-clockwise from the corner +half, count // 4 points a side, corners included."""
    hx, hy = half
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
    k = max(count // 4, 1)
    sides = [np.linspace(a, b, k, endpoint=False) for a, b in zip(corners[:-1], corners[1:])]
    return np.concatenate([*sides, corners[-1:]])


@dataclass(frozen=True)
class World:
    """The obstacles and, optionally, the bounds of a planar world."""

    obstacles: tuple[Obstacle, ...] = ()
    bounds: Bounds | None = None


def signed_distances(world: World, points: np.ndarray, t) -> np.ndarray:
    """(..., M, O) the signed distance of each of ``points`` (..., M, 2) from each of the O
    obstacles at the times ``t`` (scalar or (...,)), m; O may be 0."""
    points = np.asarray(points, dtype=float)
    columns = [o.signed_distance(points, t) for o in world.obstacles]
    return np.stack(columns, axis=-1) if columns else np.zeros((*points.shape[:-1], 0))


def in_bounds(bounds: Bounds, points: np.ndarray) -> np.ndarray:
    """(..., M) whether each of ``points`` (..., M, 2) lies in the bounds (boundary included)."""
    p = np.asarray(points, dtype=float)[..., :2]
    return np.all((p >= bounds.lo) & (p <= bounds.hi), axis=-1)


def _near(world: World, points: np.ndarray, t: np.ndarray, margin: float) -> np.ndarray:
    """(T,) whether some of ``points`` (T, M, 2 or 3) lies closer than ``margin`` to some
    obstacle (signed distance < margin) at the times ``t`` (T,): in blocks of about
    :data:`BLOCK` points, so that a long recording of a large object needs no (T, M, O) array."""
    hit = np.zeros(len(t), dtype=bool)
    rows = max(1, BLOCK // max(points.shape[1], 1))
    for a in range(0, len(t), rows):
        block, at = points[a:a + rows], t[a:a + rows]
        for o in world.obstacles:
            hit[a:a + rows] |= np.any(o.signed_distance(block, at) < margin, axis=-1)
    return hit


def flags(data, world: World | None, radius: float) -> dict[str, np.ndarray]:
    """{counter of :data:`COUNTERS`: (T,) bool} the samples of a recorded timeseries ``data``
    (``t`` (T,), ``q`` (T, N, d), ``distance`` (T, N, N), and ``object`` (T, V, 3),
    ``obstacle_contact``, ``base_contact``, ``base_obstacle_contact`` and ``at_limit`` (T,) where
    recorded) at which the violation holds, for robots of ``radius`` m in ``world`` (None: no
    obstacles, no bounds). An object touches an obstacle where a physics run recorded a contact
    (``obstacle_contact``), else where one of its vertices lies inside it; so do two robots, or
    a robot and an obstacle, on actuated bases (their body discs' contacts, ``base_contact`` and
    ``base_obstacle_contact``), else where their discs of ``radius`` overlap."""
    t, q, d = data["t"], data["q"], data["distance"]
    rows, n = len(t), q.shape[1]
    apart = d[:, ~np.eye(n, dtype=bool)]
    none = np.zeros(rows, dtype=bool)
    touching = np.any((apart < 2.0 * radius) | (apart == 0.0), axis=-1)
    out = {"robot_collisions": np.asarray(data["base_contact"], dtype=bool) if "base_contact" in data else touching,
           "robot_obstacle": none, "object_obstacle": none, "boundary_exits": none,
           "at_limit": np.asarray(data["at_limit"], dtype=bool) if "at_limit" in data else none}
    if world is None:
        return out
    if world.obstacles:
        out["robot_obstacle"] = (np.asarray(data["base_obstacle_contact"], dtype=bool)
                                 if "base_obstacle_contact" in data else _near(world, q, t, radius))
        if "obstacle_contact" in data:
            out["object_obstacle"] = np.asarray(data["obstacle_contact"], dtype=bool)
        elif "object" in data:
            out["object_obstacle"] = _near(world, data["object"], t, 0.0)
    if world.bounds is not None:
        out["boundary_exits"] = ~np.all(in_bounds(world.bounds, q), axis=-1)
    return out

"""Where the object's vertices are and which of them the grippers hold.

The vertex numbering is MuJoCo's flexcomp numbering: a rod's (and a cable's) vertices run
from x = -L/2 to x = +L/2; a ring's run counter-clockwise from (R, 0); a sheet's (and a
cloth's) index is ix * n + iy for the grid point (-S/2 + ix h, -S/2 + iy h). At rest all objects
lie in the plane z = radius + height.

A gripper holds two adjacent vertices (a rigid grasp, ``grippers.grasp: clamp``: position and
tangent), a cloth's gripper three (the held vertex and its neighbours along both grid directions:
position and the whole local frame; :func:`clamped`); a pin (``grippers.grasp: pin``, planar
objects) holds the held vertex alone, and the object turns freely about it; ``grippers.hold_edge``
clamps a whole side of a sheet or cloth (:func:`held`). Its *held* vertex is the grasp vertex,
where the gripper's origin sits; the *tangent* edge (from, to) gives the gripper's orientation
theta = angle of x_to - x_from, the rod's tangent angle at the robot (Sec. VI of the paper).
"""

from __future__ import annotations

import math

import numpy as np

from deformbench import msm
from deformbench.config.objects import GRID_KINDS, ObjectSpec, arc
from deformbench.errors import SpecError

__all__ = ["SIDES", "arc", "boundary", "clamped", "contour", "default_grasp", "grasp_rest_distances", "held",
           "rest_vertices", "ring_length", "side", "tangent_edges"]

#: Objects whose vertices form a chain from end to end.
_OPEN = ("rod", "cable")
#: The sides of a sheet or cloth (``grippers.hold_edge``), in contour order: y = -S/2, x = +S/2,
#: y = +S/2, x = -S/2 of the flat rest sheet seen from above.
SIDES = ("bottom", "right", "top", "left")
#: The index step from a vertex of each side to its neighbour toward the interior (ix * n + iy).
_INWARD = {"bottom": lambda n: 1, "right": lambda n: -n, "top": lambda n: -1, "left": lambda n: n}


def rest_vertices(obj: ObjectSpec) -> np.ndarray:
    """(V, 3) rest positions of the vertices, m: straight, circular or flat, centred at 0 in
    the plane z = radius + height."""
    n, z = obj.vertices, obj.radius + obj.rest_height
    if obj.kind in _OPEN:
        x = np.linspace(-obj.length / 2, obj.length / 2, n)
        return np.column_stack([x, np.zeros(n), np.full(n, z)])
    if obj.kind == "ring":
        a = 2.0 * math.pi * np.arange(n) / n
        R = obj.ring_radius
        return np.column_stack([R * np.cos(a), R * np.sin(a), np.full(n, z)])
    g = np.linspace(-obj.length / 2, obj.length / 2, n)
    ix, iy = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.column_stack([g[ix.ravel()], g[iy.ravel()], np.full(n * n, z)])


def ring_length(radius: float, vertices: int) -> float:
    """The ``length`` (circumference of the V-gon) of a ring of ``radius`` R, m: 2 V R sin(pi / V),
    the inverse of :attr:`ObjectSpec.ring_radius <deformbench.config.objects.ObjectSpec.ring_radius>`."""
    return radius * (2.0 * vertices * math.sin(math.pi / vertices))


def contour(obj: ObjectSpec) -> np.ndarray:
    """Vertex indices of the object's boundary, counter-clockwise (a rod, a cable: end to end)."""
    n = obj.vertices
    if obj.kind not in GRID_KINDS:
        return np.arange(n)
    k = np.arange(n - 1)
    bottom = k * n  # iy = 0, ix increasing
    right = (n - 1) * n + k  # ix = n-1, iy increasing
    top = (n - 1 - k) * n + (n - 1)  # iy = n-1, ix decreasing
    left = n - 1 - k  # ix = 0, iy decreasing
    return np.concatenate([bottom, right, top, left])



def boundary(obj: ObjectSpec) -> tuple[np.ndarray, bool]:
    """The object's boundary, for the measures of :class:`deformbench.measures.ObjectMeasure`:
    (B,) vertex (MSM: particle) indices along it, and whether it is closed. A flex object's is
    its :func:`contour` (open for a rod or a cable); an MSM sheet's and bar's (2 or more rows)
    the outer border of its grid (:func:`deformbench.msm.grid_boundary`), a one-row bar's its
    open chain, a ring's its first (outer) row."""
    if obj.model == "flex":
        return contour(obj), obj.kind not in _OPEN
    if obj.kind == "ring" or (obj.kind == "bar" and obj.msm_key("rows") == 1):
        return np.arange(obj.vertices), obj.kind == "ring"
    step = obj.length / (obj.vertices - 1)
    if obj.kind == "bar":
        step = (step, obj.msm_key("width") / (obj.msm_key("rows") - 1))
    return msm.grid_boundary(obj.particles(), step), True

def side(obj: ObjectSpec, name: str) -> np.ndarray:
    """(n,) the vertices of the sheet's or cloth's side ``name`` (:data:`SIDES`), counter-clockwise."""
    n = obj.vertices
    k = SIDES.index(name)
    return np.take(contour(obj), np.arange(k * (n - 1), k * (n - 1) + n), mode="wrap")


def _chunks(obj: ObjectSpec, name: str, robots: int) -> np.ndarray:
    """(N, n / N) side ``name`` cut into one run of consecutive vertices per gripper, in order."""
    n = obj.vertices
    if n % robots:
        raise SpecError(("grippers", "hold_edge"),
                        f"{name}: its {n} vertices do not split evenly among {robots} grippers: give object.vertices "
                        f"a multiple of {robots}")
    return side(obj, name).reshape(robots, n // robots)


def default_grasp(obj: ObjectSpec, robots: int, edge: str | None = None) -> tuple[int, ...]:
    """One vertex per robot, in chain order, spread along the object.

    Rod, cable: evenly from end to end (both ends included). Ring: evenly around the loop.
    Sheet, cloth: the four corners (counter-clockwise from (-S/2, -S/2)) for 4 robots, evenly
    along the contour otherwise; holding the side ``edge`` (``grippers.hold_edge``): the middle
    vertex of each gripper's run of it (:func:`_chunks`; of two, the one nearer the side's middle).
    """
    if edge is not None:
        runs = _chunks(obj, edge, robots)
        c, n = runs.shape[1], obj.vertices
        middle = np.arange(robots) * c + (c - 1) / 2  # each run's middle, in vertices along the side
        j = np.where(middle < (n - 1) / 2, np.ceil(middle), np.floor(middle)).astype(int) - np.arange(robots) * c
        return tuple(int(v) for v in runs[np.arange(robots), j])
    if obj.kind in _OPEN:
        return tuple(int(v) for v in np.rint(np.linspace(0, obj.vertices - 1, robots)))
    c = contour(obj)
    return tuple(int(c[int(round(k * len(c) / robots)) % len(c)]) for k in range(robots))


def tangent_edges(obj: ObjectSpec, grasp) -> np.ndarray:
    """(N, 2) vertex pairs (from, to): the edge each gripper clamps, oriented along the chain.

    Rod, cable: (v, v+1), or (v-1, v) at the last vertex. Ring, sheet, cloth: v to the next
    contour vertex counter-clockwise. Raises ValueError when two grippers would hold one vertex.
    """
    c = contour(obj)
    pos = {int(v): k for k, v in enumerate(c)}
    edges = []
    for i, v in enumerate(grasp):
        if obj.kind in _OPEN:
            edges.append((v, v + 1) if v < obj.vertices - 1 else (v - 1, v))
        elif v not in pos:
            raise SpecError(("object", "grasp"), f"[{i}] = {v} is not on the {obj.kind}'s contour; grasp a "
                             f"boundary vertex (ix or iy in {{0, {obj.vertices - 1}}})")
        else:
            edges.append((v, int(c[(pos[v] + 1) % len(c)])))
    e = np.array(edges, dtype=int)
    _unshared(e, grasp, "its vertex and the next one")
    return e


def held(spec) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """What the grippers of a :class:`~deformbench.config.scene.SceneSpec` hold: (N,) their
    grasp vertices (``object.grasp``, or :func:`default_grasp`), (N, 2) their tangent edges
    (:func:`tangent_edges`) and (N, K) the vertices their connects hold (:func:`clamped`)."""
    obj, g = spec.object, spec.grippers
    grasp = tuple(obj.grasp) if obj.grasp is not None else default_grasp(obj, spec.robots, g.hold_edge)
    edges = tangent_edges(obj, grasp)
    return grasp, edges, clamped(obj, grasp, edges, g.pinned, g.hold_edge)


def clamped(obj: ObjectSpec, grasp, edges: np.ndarray, pin: bool = False, edge: str | None = None) -> np.ndarray:
    """(N, K) the vertices each gripper holds by a connect, its held vertex first.

    K = 1 under a ``pin`` (the held vertex alone: the object turns freely about it); else K = 2
    (held vertex and the other end of its tangent edge ``edges``, (N, 2)) but for the cloth,
    where K = 3: the held vertex (ix, iy) and its grid neighbours (ix +- 1, iy) and
    (ix, iy +- 1) toward the interior, so that the grasp keeps the cloth's whole local frame.
    Holding a sheet's or cloth's side ``edge`` (:data:`SIDES`; ``grasp`` its :func:`default_grasp`):
    K = n / N, each gripper's run of the side, its held vertex first, and on a cloth also the held
    vertex's neighbour toward the interior (K = n / N + 1: the run alone is a line, about which
    the cloth could turn). Raises ValueError when two grippers would hold one vertex.
    """
    held = np.asarray(grasp, dtype=int)
    if pin:
        return held[:, None]
    if edge is not None:
        runs = _chunks(obj, edge, len(held))
        rest = np.array([[v for v in run if v != h] for run, h in zip(runs, held)], dtype=int).reshape(len(held), -1)
        out = [held[:, None], rest]
        if obj.kind == "cloth":
            out.append(held[:, None] + _INWARD[edge](obj.vertices))
        return np.hstack(out)
    if obj.kind != "cloth":
        return np.column_stack([held, edges.sum(axis=1) - held])
    n = obj.vertices
    ix, iy = np.divmod(held, n)
    along_x = np.where(ix < n - 1, ix + 1, ix - 1) * n + iy
    along_y = ix * n + np.where(iy < n - 1, iy + 1, iy - 1)
    out = np.column_stack([held, along_x, along_y])
    _unshared(out, grasp, "its vertex and its two grid neighbours")
    return out


def _unshared(held: np.ndarray, grasp, what: str) -> None:
    """ValueError if two grippers' clamped vertices (rows of ``held``) overlap."""
    flat = held.ravel()
    if len(set(flat.tolist())) != flat.size:
        raise SpecError(("object", "grasp"),
            f"{tuple(grasp)}: each gripper clamps {what}, so two grippers would "
            "share a vertex; keep grasp vertices at least 2 apart"
        )


def grasp_rest_distances(spec) -> np.ndarray:
    """(N, N) the farthest each pair of grippers may be apart without asking the object to
    stretch, m (the safety filter's ``max_distance: object``); inf on the diagonal.

    On a chain (rod, cable, ring: along the shorter way round) between held vertices g_i and g_j
    the rest length is L = |g_j - g_i| l0 (l0 an edge's rest length); pinned grippers
    (``grippers.grasp: pin``) clamp no edge, so the bound is L itself. A gripper's clamped edge
    that lies on that stretch is rigid, so what can stretch is the free part between the clamped
    ends, of rest length L - k l0 with k (0 to 2) such edges: the bound is that free length.
    Held along the line between the grippers, the clamped ends are then k l0 inside it (slack);
    turned fully away from it they can be k l0 beyond it (the triangle inequality), which only
    the bound L - 2 k l0 excludes, and that refuses unstretched configurations such as the Fig. 2
    rod's start. Measured on compare_rod with the affine law: peak strain 107 % without the
    filter, 0.84 % with it (2.6 % with the bound L, 1.01 % with L - 2 k l0; docs/safety.md).
    On a sheet or cloth it is the distance across the flat rest sheet (a necessary condition
    only).

    Args:
        spec: a :class:`~deformbench.physics.SceneSpec` (its object, robots, grasp and grippers).
    """
    obj = spec.object
    grasp, edges, holds = held(spec)
    grasp = np.array(grasp)
    rest = rest_vertices(obj)
    if obj.kind in GRID_KINDS:
        diff = rest[grasp][:, None, :] - rest[grasp][None, :, :]
        D = np.sqrt(np.sum(diff * diff, axis=-1))
        np.fill_diagonal(D, np.inf)
        return D
    l0 = float(np.linalg.norm(rest[1] - rest[0]))
    # the other end of each clamped edge (a pin's held vertex itself: no edge lies on the stretch)
    other = holds[:, -1]
    V, n = len(rest), len(grasp)
    D = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(n):
            if i != j:
                D[i, j] = _free_chain(grasp[i], grasp[j], other[i], other[j], V, obj.kind == "ring") * l0
    return D


def _free_chain(a: int, b: int, a_other: int, b_other: int, V: int, closed: bool) -> float:
    """Edges between vertices a and b along the chain (the shorter way on a closed one) minus
    the clamped edges (a, a_other), (b, b_other) that lie on that stretch."""
    def on(x, lo, steps, forward):  # vertex x within the stretch from lo, ``steps`` edges long
        k = (x - lo) % V if forward else (lo - x) % V
        return 0 < k <= steps if closed else (lo < x <= lo + steps if forward else lo - steps <= x < lo)

    forward = (b - a) % V if closed else b - a
    if closed and forward > V - forward or (not closed and forward < 0):
        a, b, a_other, b_other = b, a, b_other, a_other  # walk from the lower end (or the shorter way)
        forward = (b - a) % V if closed else b - a
    inside = int(on(a_other, a, forward, True)) + int(on(b_other, b, forward, False))
    return float(forward - inside)

"""Textbook checks of the MuJoCo physics layer (``deformbench check-physics``).

Every planar case builds a small zero-gravity scene through :class:`~deformbench.physics.SceneSpec`,
:func:`~deformbench.physics.build` and :class:`~deformbench.physics.MujocoPlant` (the 3D cases,
cable_weight .. grasp_frame_3d, a cable or cloth under gravity, on a table or in zero gravity,
with :class:`~deformbench.physics.SpatialPlant`), holds or moves
the object with mocap grippers (``plant.apply`` + ``plant.step``), loads a vertex body
(``plant.data.xfrc_applied``) where the case needs a load, reads the public readouts (grasp
wrench, strain, vertices) and compares one measured number with a textbook formula, corrected
for MuJoCo's discrete rod where the two differ. :data:`CASES` is the table of cases, each
measurement registered beside its code by :func:`case`: name, formula, tolerance, the kind of
comparison and why that tolerance; :func:`run` runs them and returns :class:`Result` rows;
:func:`format_table` and :func:`write_json` report them.

The discrete rod (MuJoCo 4, XMLreference "flex/elasticity", after Bergou et al., *Discrete
elastic rods*, 2008): V vertices, V - 1 edges of rest length h; the interior vertex k between
edges of turning angle psi_k stores k_b |kb_k|^2 with k_b = E I / (2 h), |kb| = 2 tan(psi / 2)
and I = pi r^4 / 4. To first order that is E I psi_k^2 / (2 h): the bending moment carried
across vertex k is M_k = E I psi_k / h, and the edges between vertices are rigid links. A
gripper clamps two adjacent vertices (position and tangent of one edge), or, in the pinned
cases (``grippers.grasp: pin``), holds one vertex and lets the rod turn about it. The linear-beam
corrections below follow from these two facts, summed exactly over the vertices.

Textbook references: [GT] J. M. Gere, S. P. Timoshenko, *Mechanics of Materials*, 4th ed.
(cantilever and fixed-guided beam deflections, Appendix G; pure bending M = E I kappa, sect.
5.4 and 9.2; axial members, sect. 2.2; thin rings, sect. 2.7 thin-walled pressure vessels and
rings); [TG] S. P. Timoshenko, J. M. Gere, *Theory of Elastic Stability*, 2nd ed. (bending
energy of a bar, sect. 2.1; the elastica of a buckled bar, sect. 2.7); Newton's laws for the
balance of a body at rest.

Every case uses the object's defaults: contact on, edges that stretch as E A / l0.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy import optimize, special

from deformbench.config.scene import Floor, GripperSpec, ObjectSpec, SceneSpec
from deformbench.config.topology import ring_length
from deformbench.loop import Diverged
from deformbench.physics import log
from deformbench.physics import scene as names
from deformbench.physics.energy import second_moment
from deformbench.physics.plant import MujocoPlant
from deformbench.physics.plant3d import SpatialPlant, align
from deformbench.physics.scene import build
from deformbench.shape import rotation, rotation_vector

__all__ = ["CASES", "Case", "Measurement", "Result", "discrete_arc", "format_table", "run",
           "segment_distances", "select", "write_json"]

#: Ways a measurement is compared with its theory, given the tolerance tol.
SENSES = {
    "ratio": "|measured / theory - 1| <= tol",
    "at least": "measured / theory >= 1 - tol",
    "at most": "measured / theory <= 1 + tol",
    "zero": "|measured| <= tol (measured is already relative; theory 0)",
}


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Measurement:
    """One measured number of a case, before its tolerance is applied.

    Attributes:
        label: the configuration, e.g. "V = 80". quantity: what was measured, with its unit.
        measured, theory: the two numbers (theory 0 for a "zero" comparison).
        note: how the scene settled, or anything else the reader needs.
    """

    label: str
    quantity: str
    measured: float
    theory: float
    note: str = ""


@dataclass(frozen=True)
class Result:
    """A measurement judged against its case's tolerance (a row of the table), with the
    MuJoCo warnings of its case (:class:`deformbench.physics.log.Tally`: the simulation-warning
    counters' total, the messages printed and the first of them)."""

    case: str
    label: str
    quantity: str
    measured: float
    theory: float
    tolerance: float
    sense: str
    note: str = ""
    mujoco_warnings: int = 0
    mujoco_messages: int = 0
    mujoco_first_message: str | None = None

    @property
    def ratio(self) -> float | None:
        """measured / theory, or None for a "zero" comparison."""
        return None if self.sense == "zero" else self.measured / self.theory

    @property
    def ok(self) -> bool:
        """Whether the measurement is within tolerance (never for a non-finite measurement)."""
        if not math.isfinite(self.measured):
            return False
        if self.sense == "zero":
            return abs(self.measured) <= self.tolerance
        r = self.ratio
        return {"ratio": abs(r - 1.0) <= self.tolerance, "at least": r >= 1.0 - self.tolerance,
                "at most": r <= 1.0 + self.tolerance}[self.sense]

    def as_dict(self) -> dict:
        return dataclasses.asdict(self) | {"ratio": self.ratio, "ok": self.ok}


Memo = dict  # per-run store of scenes shared by cases (moment and energy of one arc)


# --------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class Case:
    """A row of :data:`CASES`: what is compared, how strictly and why; ``measure(memo)`` runs it."""

    name: str
    formula: str
    tolerance: float
    sense: str
    why: str
    measure: Callable[[Memo], list[Measurement]]


#: The cases by name, in the order they are defined below (the table's order).
CASES: dict[str, Case] = {}


def case(formula: str, tolerance: float, sense: str, why: str):
    """Register the decorated ``measure(memo)`` as the case named after it: what it compares
    (``formula``), how strictly (``tolerance``, in the ``sense`` of :data:`SENSES`) and ``why``."""
    def add(measure: Callable[[Memo], list[Measurement]]) -> Callable[[Memo], list[Measurement]]:
        CASES[measure.__name__] = Case(measure.__name__, formula, tolerance, sense, why, measure)
        return measure
    return add


# --------------------------------------------------------------------------- helpers
def _once(memo: Memo, key, make: Callable):
    """``memo[key]``, computing it with ``make()`` the first time; the MuJoCo warnings of
    making it count in every case that uses it."""
    if key not in memo:
        with log.tally() as warnings:
            memo[key] = make(), warnings
        return memo[key][0]
    value, warnings = memo[key]
    log.include(warnings)
    return value


def _points(vertices: np.ndarray) -> dict:
    """The ``start`` of an object from its (V, 2) or (V, 3) vertices, m."""
    return {"points": np.asarray(vertices).tolist()}


def _plant(obj: ObjectSpec, robots: int, in_plane: bool = True, grasp: str = "clamp",
           gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> MujocoPlant:
    """A plant of ``obj`` held by ``robots`` mocap grippers at rest (no ghosts; ``in_plane``
    and ``gravity``, m/s^2, zero by default: :class:`~deformbench.config.scene.SceneSpec`'s;
    ``grasp``: clamp or pin, :class:`~deformbench.config.scene.GripperSpec`'s)."""
    plant = MujocoPlant(build(SceneSpec(object=obj, robots=robots, ghosts=False, in_plane=in_plane,
                                        grippers=GripperSpec(grasp=grasp), gravity=gravity)))
    _hold(plant)
    return plant


def _hold(plant: MujocoPlant) -> None:
    """Command every gripper to stay where it is, without turning."""
    plant.apply(np.zeros((plant.N, 2)), omega=np.zeros(plant.N))


def _drive(plant: MujocoPlant, velocity: np.ndarray, omega: np.ndarray, steps: int,
           each: Callable[[], None] | None = None) -> None:
    """Move the grippers at ``velocity`` (N, 2) m/s and ``omega`` (N,) rad/s for ``steps``
    steps, calling ``each()`` after every step when given; then hold them."""
    plant.apply(velocity, omega=omega)
    for _ in range(steps):
        plant.step()
        if each is not None:
            each()
    _hold(plant)


def _settle(plant: MujocoPlant, measure: Callable[[], float], *, chunk: int = 50,
            rtol: float = 1e-4, most: int = 4000) -> tuple[float, str]:
    """Step until ``measure()`` changes by less than ``rtol`` (relative) over two chunks of
    ``chunk`` steps in a row, at most ``most`` steps; returns the last value and a note."""
    last, calm = measure(), 0
    for done in range(chunk, most + 1, chunk):
        for _ in range(chunk):
            plant.step()
        now = measure()
        calm = calm + 1 if abs(now - last) <= rtol * abs(now) else 0
        last = now
        if calm == 2:
            return now, f"settled in {done} steps"
    return last, f"NOT settled after {most} steps"


def _edges(plant: MujocoPlant) -> np.ndarray:
    """(E, 2) vertex pairs of the object's flex edges, in the order of ``plant.strain()``."""
    m = plant.model
    a = m.flex_edgeadr[0]
    return m.flex_edge[a:a + m.flex_edgenum[0]]


def _free_edges(plant: MujocoPlant) -> np.ndarray:
    """(E,) bool, the edges no gripper clamps (their strain is the object's, not the grasp's)."""
    clamped = {frozenset(e) for e in plant.scene.edges.tolist()}
    return np.array([frozenset(e) not in clamped for e in _edges(plant).tolist()])


def _chain(h: float, angles: np.ndarray) -> np.ndarray:
    """(len(angles) + 1, 2) vertices of a chain of edges of length h at ``angles`` (rad),
    centred on the mean vertex."""
    x = np.vstack([[0.0, 0.0], np.cumsum(h * np.column_stack([np.cos(angles), np.sin(angles)]), axis=0)])
    return x - x.mean(axis=0)


def discrete_arc(vertices: int, h: float, kappa: float) -> tuple[np.ndarray, float]:
    """The discrete rod of V vertices in pure bending: chords of rest length h on a circle of
    curvature kappa, turning by psi = 2 asin(kappa h / 2) at every interior vertex.

    Returns (V, 2) vertices (centred) and psi, rad.
    """
    psi = 2.0 * math.asin(kappa * h / 2.0)
    return _chain(h, (np.arange(vertices - 1) - (vertices - 2) / 2.0) * psi), psi


def segment_distances(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(...,) smallest distances between segments p0-p1 and q0-q1, each (..., 3).

    The closest points of the two lines, clamped to the segments (C. Ericson, *Real-Time
    Collision Detection*, sect. 5.1.9); segments have positive length.
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = np.einsum("...i,...i", d1, d1), np.einsum("...i,...i", d2, d2)
    b, c, f = np.einsum("...i,...i", d1, d2), np.einsum("...i,...i", d1, r), np.einsum("...i,...i", d2, r)
    denom = a * e - b * b
    parallel = denom <= 1e-12 * a * e
    s = np.where(parallel, 0.0, np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
    t = (b * s + f) / e
    s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = p0 + d1 * s[..., None] - q0 - d2 * t[..., None]
    return np.sqrt(np.einsum("...i,...i", gap, gap))


def _apart(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j), i < j, of the element pairs that share no vertex (non-adjacent)."""
    i, j = np.triu_indices(len(edges), k=1)
    shared = (edges[i, :, None] == edges[j, None, :]).any(axis=(1, 2))
    return i[~shared], j[~shared]


# --------------------------------------------------------------------------- balance
def _balance(plant: MujocoPlant, label: str) -> list[Measurement]:
    """Settle a held object and measure |sum F_i| / max |F_i| and |sum M_o,i| / max |M_o,i|,
    M_o,i = M_i + (p_i - o) x F_i the moment of gripper i's wrench about the grippers'
    centroid o (Newton's second law for the object at rest: both sums vanish)."""
    def biggest() -> float:
        return float(np.abs(plant.grasp_force()).max())

    _, note = _settle(plant, biggest, rtol=1e-5)
    force, moment = plant.grasp_wrench()
    p = plant.positions()
    arm = p - p.mean(axis=0)
    about = moment[:, 2] + arm[:, 0] * force[:, 1] - arm[:, 1] * force[:, 0]  # (N,) N m
    f = force[:, :2]
    return [
        Measurement(f"{label}: forces", "|sum F_i| / max |F_i|",
                    float(np.linalg.norm(f.sum(axis=0)) / np.linalg.norm(f, axis=1).max()), 0.0, note),
        Measurement(f"{label}: moments", "|sum M_o,i| / max |M_o,i|",
                    float(abs(about.sum()) / np.abs(about).max()), 0.0, note),
    ]


@case("sum_i F_i = 0, sum_i (M_i + (p_i - o) x F_i) = 0 at rest", 1e-3, "zero",
      "Newton's laws: at rest the sums are the object's m a and dL/dt, which settling drives "
      "to 1e-8 .. 1e-6 of a single grasp force; a force the grasp readouts missed (they hold "
      "the connects and the jaw pads' contacts) would show as O(1)")
def balance(memo: Memo) -> list[Measurement]:
    """A bent rod (4 grippers) and a ring bent into an oval (4 grippers), held at rest.

    Rod: L = 1 m, V = 40, tangent angle 0.6 sin(2 pi s / L) + 0.3 rad (an S). Ring: R = 0.2 m,
    V = 40, edge angles phi + 0.15 sin(2 phi) (closed by symmetry). Both start in the bent
    shape with edges at rest length and settle with Rayleigh damping 1 s.
    """
    V = 40
    k = np.arange(V - 1) + 0.5
    rod = ObjectSpec(kind="rod", length=1.0, vertices=V, radius=0.01, young=1e6, damping=1.0, mass=0.1,
                     start=_points(_chain(1.0 / (V - 1), 0.6 * np.sin(2 * np.pi * k / (V - 1)) + 0.3)))
    phi = 2 * np.pi * (np.arange(V) + 0.5) / V + np.pi / 2  # edge directions of the circle
    R = 0.2
    ring = ObjectSpec(kind="ring", length=ring_length(R, V), vertices=V, radius=0.01, young=1e6, damping=1.0,
                      mass=0.1, start=_points(_chain(2 * R * math.sin(math.pi / V),
                                                     (phi + 0.15 * np.sin(2 * phi))[:-1])))
    return _balance(_plant(rod, 4), "rod") + _balance(_plant(ring, 4), "ring")


# --------------------------------------------------------------------------- pure bending
BEND = {"length": 1.0, "radius": 0.002, "young": 1e7, "kappa": 2.0, "mass": 0.1, "damping": 1.0}
BEND_VERTICES = (40, 80, 160)


def _held_arc(V: int) -> dict:
    """Two grippers hold the rod's end edges on the discrete arc of curvature kappa (the rod
    starts there: MuJoCo's rest shape stays straight); measured after settling: the end
    moment (M_1 - M_0) / 2 and the bending energy, with psi and the note. The vertices have
    their vertical slides (``in_plane=False``; zero gravity keeps the arc in the plane): under
    ``dof="2d"`` MuJoCo's stiffness solve does not converge at V = 160 (docs/physics.md)."""
    p = BEND
    h = p["length"] / (V - 1)
    start, psi = discrete_arc(V, h, p["kappa"])
    obj = ObjectSpec(kind="rod", length=p["length"], vertices=V, radius=p["radius"], young=p["young"],
                     damping=p["damping"], mass=p["mass"], start=_points(start))
    plant = _plant(obj, 2, in_plane=False)

    def moment() -> float:
        m = plant.grasp_moment()
        return float(m[1] - m[0]) / 2.0

    value, note = _settle(plant, moment, rtol=1e-5)
    return {"moment": value, "energy": plant.bending_energy(), "psi": psi, "note": note}


@case("M = E I kappa / cos^3(psi / 2)", 0.01, "ratio",
      "the discrete formula is exact for MuJoCo's rod: what is left is the grasp's rotational "
      "compliance, which lets the clamped edges turn back and lowers the curvature")
def bending_moment(memo: Memo) -> list[Measurement]:
    """End moment of the rod held on an arc of curvature kappa: M = E I kappa ([GT] 5.4),
    discrete: M = (2 E I / h) tan(psi / 2) / cos^2(psi / 2) = E I kappa / cos^3(psi / 2)
    (d(k_b |kb|^2) / d psi with kappa = 2 sin(psi / 2) / h, the circle through the vertices).
    L = 1 m, r = 2 mm, E = 10 MPa, kappa = 2 / m, V = 40, 80, 160."""
    EI = BEND["young"] * second_moment(BEND["radius"])
    out = []
    for V in BEND_VERTICES:
        arc = _once(memo, ("arc", V), lambda V=V: _held_arc(V))
        out.append(Measurement(f"V = {V}", "end moment, N m", arc["moment"],
                               EI * BEND["kappa"] / math.cos(arc["psi"] / 2) ** 3, arc["note"]))
    return out


@case("U = E I kappa^2 L_int / (2 cos^2(psi / 2)), L_int = (V - 2) h", 0.02, "ratio",
      "quadratic in curvature: the 1 % allowed on the moment is 2 % on the energy")
def bending_energy(memo: Memo) -> list[Measurement]:
    """Bending energy of the held arc: E I kappa^2 L / 2 ([TG] 2.1), stored at the V - 2
    interior vertices only, so L -> L_int = (V - 2) h; discrete: every vertex stores
    k_b (2 tan(psi / 2))^2 = (2 E I / h) tan^2(psi / 2), i.e. E I kappa^2 L_int / (2 cos^2(psi / 2)).
    Read with ``plant.bending_energy()``, the energy whose gradient is MuJoCo's bending force
    (tests/physics/test_energy.py)."""
    EI = BEND["young"] * second_moment(BEND["radius"])
    out = []
    for V in BEND_VERTICES:
        arc = _once(memo, ("arc", V), lambda V=V: _held_arc(V))
        interior = (V - 2) * BEND["length"] / (V - 1)
        theory = EI * BEND["kappa"] ** 2 * interior / (2 * math.cos(arc["psi"] / 2) ** 2)
        out.append(Measurement(f"V = {V}", "bending energy, J", arc["energy"], theory, arc["note"]))
    return out


# --------------------------------------------------------------------------- beams
BEAM = {"length": 0.5, "vertices": 21, "radius": 0.01, "young": 1e7, "mass": 0.05, "damping": 0.1}


def _beam(robots: int, gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[MujocoPlant, float, int]:
    """The straight beam of :data:`BEAM` held by ``robots`` grippers (default grasp: the end
    edges) under ``gravity``, m/s^2, its E I and its edge count n = V - 1."""
    b = BEAM
    obj = ObjectSpec(kind="rod", length=b["length"], vertices=b["vertices"], radius=b["radius"],
                     young=b["young"], damping=b["damping"], mass=b["mass"])
    return _plant(obj, robots, gravity=gravity), b["young"] * second_moment(b["radius"]), b["vertices"] - 1


@case("w = F L^3 / (3 E I) (1 - 1/n)(1 - 1/(2n))", 0.02, "ratio",
      "exact for the linear discrete rod (2e-5 with a pinned edge); what is left is the "
      "grasp's rotational compliance (the clamp turns by theta under F L, adding theta L to "
      "w) and nonlinearity ~ (w / L)^2 = 2.5e-5")
def cantilever(memo: Memo) -> list[Measurement]:
    """Cantilever with a transverse tip force F: w = F L^3 / (3 E I) ([GT] App. G, case 1).

    One gripper clamps edge (0, 1); F acts on the tip vertex V - 1 (``xfrc_applied``), sized
    for w / L = 0.5 % (geometric nonlinearity ~ (w / L)^2). Discrete correction: vertex k
    (1 .. n - 1, n = V - 1 edges) carries M_k = F (n - k) h, so it turns by
    psi_k = M_k h / (E I); edge j is at angle theta_j = sum_{k <= j} psi_k and the tip rises by
    w = h sum_j theta_j = (F h^3 / E I) sum_{m=1}^{n-1} m^2 = F h^3 (n - 1) n (2 n - 1) / (6 E I)
    = F L^3 / (3 E I) * (1 - 1/n) (1 - 1/(2n)). (Checked to 2e-5 with MuJoCo's own pinned edge.)
    """
    plant, EI, n = _beam(1)
    L = BEAM["length"]
    factor = (1 - 1 / n) * (1 - 1 / (2 * n))
    F = 0.005 * L * 3 * EI / (L**3 * factor)
    tip = n  # vertex V - 1
    plant.data.xfrc_applied[plant.model.body(names.vertex(tip)).id, 1] = F
    w, note = _settle(plant, lambda: float(plant.vertices()[tip, 1]), rtol=1e-5)
    return [Measurement(f"V = {n + 1}, F = {F:.3g} N", "tip deflection, m", w,
                        F * L**3 / (3 * EI) * factor, note)]


#: The gravity in the plane of :func:`cantilever_weight`, m/s^2: weak, so the beam of BEAM sags by
#: 0.5 % of its length (linear beam theory; the nonlinearity is ~ (w / L)^2).
WEAK_GRAVITY = 0.25


@case("w = q L^4 / (8 E I) (discrete: sum over the vertices' weights)", 0.02, "ratio",
      "exact for the linear discrete rod; what is left is the grasp's rotational compliance (the clamp "
      "turns under the root moment q L^2 / 2, adding ~ 4 E I / (K L) = 0.3 % to w) and nonlinearity "
      "~ (w / L)^2 = 2.5e-5")
def cantilever_weight(memo: Memo) -> list[Measurement]:
    """Cantilever under its own weight, q = m g / L: w = q L^4 / (8 E I) ([GT] App. G, case 1
    under a uniform load). One gripper clamps edge (0, 1) of the beam of :data:`BEAM`, gravity
    (0, -g) in its plane (the config's ``gravity``), g = :data:`WEAK_GRAVITY`. Discrete
    correction: each of the V vertices weighs m g / V, so vertex k (1 .. n - 1) carries
    M_k = (m g / V) h sum_{i=1}^{n-k} i and the tip sinks by w = h sum_k (n - k) M_k h / (E I)
    = (m g / V) h^3 / (2 E I) sum_{i=1}^{n-1} i^2 (i + 1) (-> q L^4 / (8 E I) as n grows)."""
    b = BEAM
    plant, EI, n = _beam(1, gravity=(0.0, -WEAK_GRAVITY, 0.0))
    h = b["length"] / n
    sag, note = _settle(plant, lambda: float(plant.vertices()[0, 1] - plant.vertices()[n, 1]), rtol=1e-5)
    i = np.arange(1, n)
    weight = b["mass"] * WEAK_GRAVITY / b["vertices"]
    return [Measurement(f"V = {n + 1}, g = {WEAK_GRAVITY:g} m/s^2", "tip deflection, m", sag,
                        weight * h**3 / (2 * EI) * float(np.sum(i**2 * (i + 1))), note)]


@case("F = 12 E I delta / L^3 / ((1 - 1/n)(1 - 2/n))", 0.02, "ratio",
      "exact for the linear discrete rod; both clamps carry F L / 2 and turn with the grasp's "
      "compliance; the discrete beam loses 6 % more projection than 3/5 delta^2 / L (n = 20), "
      "a strain 0.035 (delta / L)^2 whose tension stiffens F by under 0.1 %")
def guided_beam(memo: Memo) -> list[Measurement]:
    """Fixed-guided beam: both ends clamped, one moved transversally by delta: the transverse
    force is F = 12 E I delta / L^3 ([GT] App. G, a beam with both ends fixed against rotation).

    Gripper 1 moves by delta = 0.5 % L in y over 0.2 s, and by -(3/5) delta^2 / L in x, the
    projection the bent beam loses (w = delta (3 xi^2 - 2 xi^3), int w'^2 / 2 dx), so no axial
    force builds up (the end is guided, not held axially). Discrete correction: the clamps hold
    edges (0, 1) and (n - 1, n); the moment is antisymmetric about the middle, M_k = F (k - n/2) h,
    the end edges stay parallel (sum psi_k = 0) and delta = h sum_j theta_j
    = (F h^3 / E I) sum_{k=1}^{n-1} (k - n/2)^2 = F h^3 n (n - 1) (n - 2) / (12 E I), so
    F = 12 E I delta / L^3 / ((1 - 1/n) (1 - 2/n)).
    """
    plant, EI, n = _beam(2)
    L = BEAM["length"]
    delta, steps = 0.005 * L, 100
    T = steps * plant.dt
    _drive(plant, np.array([[0.0, 0.0], [-0.6 * delta**2 / L / T, delta / T]]), np.zeros(2), steps)
    force, note = _settle(plant, lambda: float(plant.grasp_force()[1, 1]), rtol=1e-5)
    return [Measurement(f"V = {n + 1}, delta = {delta * 1e3:.3g} mm", "transverse grasp force, N", force,
                        12 * EI * delta / L**3 / ((1 - 1 / n) * (1 - 2 / n)), note)]


# --------------------------------------------------------------------------- pinned grasps
#: The pinned-pinned elastica: a rod pinned at its end vertices, ends CHORD L apart.
ELASTICA = {"length": 1.0, "radius": 0.005, "young": 1e7, "mass": 0.1, "damping": 0.1, "chord": 0.9}
ELASTICA_VERTICES = (20, 40, 80)


def elastica(chord: float) -> tuple[float, float]:
    """The pinned-pinned elastica whose ends are ``chord`` L apart, 0 < chord < 1 ([TG] 2.7):
    with p = sin(alpha / 2) (alpha the end slope) and m = p^2, D / L = 2 E(m) / K(m) - 1 (K, E
    the complete elliptic integrals) fixes m. Returns P L^2 / E I = 4 K(m)^2 (the end force; pi^2
    at the onset, Euler's load of the full length) and delta / L = p / K(m) (the mid-span rise)."""
    m = optimize.brentq(lambda m: 2.0 * special.ellipe(m) / special.ellipk(m) - 1.0 - chord, 1e-15, 1.0 - 1e-15)
    K = float(special.ellipk(m))
    return 4.0 * K**2, math.sqrt(m) / K


def _pinned_elastica(V: int) -> dict:
    """A rod of :data:`ELASTICA` pinned at its end vertices by two grippers (``grasp: pin``), its
    ends ``chord`` L apart: it starts on the discrete arc of that chord (its straight rest shape
    is past Euler's load) and settles on the elastica. Measured: the axial end force
    (F_0x - F_1x) / 2, the mid-span rise (the farthest vertex from the chord), the largest end
    moment |M_z| about the pins, with the note."""
    p = ELASTICA
    L, h = p["length"], p["length"] / (V - 1)

    def chord(kappa: float) -> float:
        x, _ = discrete_arc(V, h, kappa)
        return float(x[-1, 0] - x[0, 0])

    kappa = optimize.brentq(lambda k: chord(k) - p["chord"] * L, 1e-9, math.pi / L)
    start, _ = discrete_arc(V, h, kappa)
    obj = ObjectSpec(kind="rod", length=L, vertices=V, radius=p["radius"], young=p["young"], damping=p["damping"],
                     mass=p["mass"], start=_points(start))
    plant = _plant(obj, 2, grasp="pin")
    force, note = _settle(plant, lambda: float(plant.grasp_force()[0, 0] - plant.grasp_force()[1, 0]) / 2.0,
                          rtol=1e-5)
    x = plant.vertices()
    return {"force": force, "rise": float(np.abs(x[:, 1] - x[0, 1]).max()), "note": note,
            "moment": float(np.abs(plant.grasp_moment()).max())}


@case("P = 4 K(m)^2 E I / L^2, delta = sqrt(m) L / K(m), D / L = 2 E(m) / K(m) - 1", 0.01, "ratio",
      "the discrete rod converges to the elastica as 1 / V^2 (measured 1 + 6e-4 at V = 20, 1 + 6e-5 at "
      "80) and a pin holds the full length L (a clamp holds one edge, h, of it); edge strain P / E A "
      "~ 6e-5 and the pin's slip (1e-7 m) are below the tolerance")
def pinned_elastica(memo: Memo) -> list[Measurement]:
    """The pinned-pinned elastica ([TG] 2.7, large deflections of buckled bars): a rod of
    :data:`ELASTICA` (L = 1 m, r = 5 mm, E = 10 MPa) pinned at both ends (``grippers.grasp:
    pin``) with its ends 0.9 L apart, past Euler's load pi^2 E I / L^2 of its full length: the
    end force and the mid-span rise against the elastica (:func:`elastica`), V = 20, 40, 80."""
    EI = ELASTICA["young"] * second_moment(ELASTICA["radius"])
    L = ELASTICA["length"]
    load, rise = elastica(ELASTICA["chord"])
    out = []
    for V in ELASTICA_VERTICES:
        e = _once(memo, ("elastica", V), lambda V=V: _pinned_elastica(V))
        out.append(Measurement(f"V = {V}, D = {ELASTICA['chord']:g} L", "axial end force, N", e["force"],
                               load * EI / L**2, e["note"]))
    e = _once(memo, ("elastica", 40), lambda: _pinned_elastica(40))
    out.append(Measurement(f"V = 40, D = {ELASTICA['chord']:g} L: rise", "mid-span rise, m", e["rise"], rise * L,
                           e["note"]))
    return out


@case("|M_z| / (P delta) = 0 at a pin", 1e-6, "zero",
      "a pin's connect acts at the gripper origin and carries no moment: what is left is its slip "
      "(the grasp error, 1e-7 m) times its force, 1e-6 of P delta at most (measured 1e-13, rounding)")
def pinned_moment(memo: Memo) -> list[Measurement]:
    """The moment the pins of :func:`pinned_elastica` carry, relative to the largest bending
    moment in the rod, P delta at mid-span: zero (a pin joint transmits force only), V = 40."""
    e = _once(memo, ("elastica", 40), lambda: _pinned_elastica(40))
    return [Measurement(f"V = 40, D = {ELASTICA['chord']:g} L", "largest |grasp moment| / (P delta)",
                        e["moment"] / (e["force"] * e["rise"]), 0.0, e["note"])]


# --------------------------------------------------------------------------- stretching
AXIAL = {"radius": 0.005, "young": 1e6, "damping": 0.01}
STRAINS = (0.001, 0.005, 0.01)
MASSES = (0.05, 0.2)


def _stretched(kind: str, length: Callable[[int], float], sizes: tuple[int, ...],
               start: Callable[[int, float], np.ndarray], robots: Callable[[int], int],
               measure: Callable[[MujocoPlant], float], quantity: str) -> list[Measurement]:
    """For V in ``sizes``, every mass in MASSES and strain in STRAINS: the object (``kind``,
    ``length(V)``, :data:`AXIAL`) starts at ``start(V, strain)`` ((V, 2) m, uniformly stretched;
    its rest shape is not), held by ``robots(V)`` grippers; after settling, ``measure(plant)``
    against E A eps, A = pi r^2, eps the mean measured strain of the edges no gripper clamps."""
    EA = AXIAL["young"] * math.pi * AXIAL["radius"] ** 2
    out = []
    for V, mass, strain in itertools.product(sizes, MASSES, STRAINS):
        obj = ObjectSpec(kind=kind, length=length(V), vertices=V, mass=mass, start=_points(start(V, strain)),
                         **AXIAL)
        plant = _plant(obj, robots(V))
        value, note = _settle(plant, functools.partial(measure, plant))
        eps = float(plant.strain()[_free_edges(plant)].mean())
        out.append(Measurement(f"V = {V}, m = {mass:g} kg, strain {100 * strain:g} %", quantity, value,
                               EA * eps, f"{note}; edge strain {eps:.4g}"))
    return out


def _pull(plant: MujocoPlant) -> float:
    """(F_1x - F_0x) / 2, the mean axial pull of two grippers on the object, N."""
    f = plant.grasp_force()
    return float(f[1, 0] - f[0, 0]) / 2.0


@case("F = E A eps (eps: strain of the unclamped edges)", 0.05, "ratio",
      "engineering, Green and logarithmic strain differ by O(eps) <= 1 % at 1 %; the rest is "
      "left for the edge model (the 5 % users were promised)")
def axial_rod(memo: Memo) -> list[Measurement]:
    """Axial stretch of a bar: F = E A eps ([GT] 2.2). Two grippers hold the end edges of a
    straight rod (L = 1 m) that starts stretched by 0.1, 0.5, 1 %, at V = 20, 40, 80 and masses
    0.05, 0.2 kg; F is their mean pull (:func:`_pull`)."""
    def line(V: int, strain: float) -> np.ndarray:
        return np.column_stack([np.linspace(-0.5, 0.5, V) * (1 + strain), np.zeros(V)])

    return _stretched("rod", lambda V: 1.0, (20, 40, 80), line, lambda V: 2, _pull, "axial grasp force, N")


def _hoop_tension(plant: MujocoPlant) -> float:
    """Hoop tension T from the radial grasp forces of N evenly spaced grippers that hold every
    vertex: each holds a pair whose outer edges turn by 2 pi / N, so sum_i F_r,i
    = 2 N sin(pi / N) T (-> 2 pi T for many grippers, the thin ring of [GT] 2.7), N."""
    x = plant.vertices()[:, :2]
    mid = x[plant.scene.edges].mean(axis=1)  # (N, 2) middles of the clamped edges
    out = mid - x.mean(axis=0)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    N = plant.N
    return float(np.einsum("ij,ij", plant.grasp_force(), out)) / (2 * N * math.sin(math.pi / N))


@case("T = sum F_r / (2 N sin(pi / N)) = E A eps", 0.05, "ratio",
      "as axial_rod: the ring stays a regular polygon, so its bending energy does not enter")
def hoop_ring(memo: Memo) -> list[Measurement]:
    """A ring expanded radially: hoop tension T = E A eps ([GT] 2.7), T from the radial grasp
    forces (:func:`_hoop_tension`). R = 0.2 m, V = 20, 40, 80 with N = V / 2 grippers (every
    vertex held: the ring stays a regular polygon, whose bending energy does not change with
    its size), expanded by 0.1, 0.5, 1 %, masses 0.05, 0.2 kg."""
    R = 0.2

    def circle(V: int, strain: float) -> np.ndarray:
        a = 2 * np.pi * np.arange(V) / V
        return R * (1 + strain) * np.column_stack([np.cos(a), np.sin(a)])

    return _stretched("ring", lambda V: ring_length(R, V), (20, 40, 80), circle, lambda V: V // 2, _hoop_tension,
                      "hoop tension, N")


# --------------------------------------------------------------------------- contact
CROWD = {"radius": 0.01, "young": 1e6, "damping": 0.1, "mass": 0.1}
SQUEEZE_TIME, HOLD_TIME, SAMPLE_EVERY = 3.0, 0.5, 10  # s, s, steps


def _closest_approach(plant: MujocoPlant, velocity: np.ndarray, omega: np.ndarray) -> tuple[float, str]:
    """Drive the grippers for SQUEEZE_TIME, hold them for HOLD_TIME, and return the smallest
    centreline distance between non-adjacent elements seen every SAMPLE_EVERY steps, m, and
    the pair where it happened."""
    i, j = _apart(_edges(plant))
    a, b = _edges(plant)[i], _edges(plant)[j]
    seen = {"d": np.inf, "at": ""}

    def look() -> None:
        if plant.k % SAMPLE_EVERY:
            return
        x = plant.vertices()
        d = segment_distances(x[a[:, 0]], x[a[:, 1]], x[b[:, 0]], x[b[:, 1]])
        k = int(np.argmin(d))
        if d[k] < seen["d"]:
            pair = f"{a[k].tolist()} and {b[k].tolist()}"
            seen["d"], seen["at"] = float(d[k]), f"elements {pair} at t = {plant.t:.3g} s"

    _drive(plant, velocity, omega, round(SQUEEZE_TIME / plant.dt), look)
    _drive(plant, np.zeros((plant.N, 2)), np.zeros(plant.N), round(HOLD_TIME / plant.dt), look)
    return seen["d"], seen["at"]


@case("min distance(non-adjacent centrelines) >= 2 r (1 - tol)", 0.05, "at least",
      "contact is a soft constraint: it lets capsules overlap a little under load; 0.05 "
      "allows 0.1 r. With contact solref 0.004 (2 dt) and solimp (0.95, 0.99, 1e-4) these scenes "
      "keep 0.991 and 0.987 on MuJoCo 4.0 and 4.1, 0.970 and 0.977 on 4.2 (which merges duplicate "
      "flex contacts); with MuJoCo's default solimp 4.2 kept only 0.884 and 0.920, with its "
      "default contact solref 0.02 4.0 kept only 0.5 (rod) and 0.77 (ring)")
def interpenetration(memo: Memo) -> list[Measurement]:
    """No interpenetration: the smallest distance between the centrelines of elements that
    share no vertex stays >= 2 r (capsules of radius r do not overlap).

    Rod: L = 1 m, V = 40, starting with three bumps (tangent angle 0.3 sin(6 pi s / L)), four
    grippers (ends and thirds) brought together along x to 8 r apart in 3 s: each third
    buckles into a loop and the loops press against each other. Ring "squeezed flat": R =
    0.2 m, V = 48, six grippers (every 60 degrees) moved in 3 s onto a flat hexagon 4 r high
    (corners (+-0.06, 0), (+-0.025, +-0.02) m), the four off-axis ones turned by 30 degrees to
    lie along x: the six arcs buckle into loops that press against their neighbours. Without
    contact both cross themselves.
    """
    r = CROWD["radius"]
    V = 40
    s = (np.arange(V - 1) + 0.5) / (V - 1)
    bumps = _chain(1.0 / (V - 1), 0.3 * np.sin(6 * np.pi * s))
    rod = _plant(ObjectSpec(kind="rod", length=1.0, vertices=V, start=_points(bumps), **CROWD), 4)
    q = rod.positions()
    target = np.column_stack([(np.arange(4) - 1.5) * 8 * r, q[:, 1]])
    rod_d, rod_at = _closest_approach(rod, (target - q) / SQUEEZE_TIME, np.zeros(4))

    V = 48
    every_60_degrees = list(range(0, V, V // 6))
    ring = _plant(ObjectSpec(kind="ring", length=ring_length(0.2, V), vertices=V, grasp=every_60_degrees, **CROWD), 6)
    flat = np.array([[0.06, 0.0], [0.025, 0.02], [-0.025, 0.02],
                     [-0.06, 0.0], [-0.025, -0.02], [0.025, -0.02]])  # m
    turn = np.radians([0.0, 30.0, -30.0, 0.0, 30.0, -30.0])
    ring_d, ring_at = _closest_approach(ring, (flat - ring.positions()) / SQUEEZE_TIME, turn / SQUEEZE_TIME)
    quantity = "smallest centreline distance / 2 r"
    return [Measurement("rod bunched by 4 grippers", quantity, rod_d / (2 * r), 1.0, rod_at),
            Measurement("ring squeezed flat by 6 grippers", quantity, ring_d / (2 * r), 1.0, ring_at)]


# --------------------------------------------------------------------------- ring path
PATH_SAMPLES = 50  # none falls exactly on the flip (at 2/3 of the path)


def _vertex_slides(plant: MujocoPlant, v: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qpos addresses (J,), dof addresses (J,) and world axes (J, 3) of vertex v's slides (3
    with dof "full", 2 with dof "2d"; vertex bodies are world children)."""
    m = plant.model
    b = m.body(names.vertex(v)).id
    j = m.body_jntadr[b] + np.arange(m.body_jntnum[b])
    return m.jnt_qposadr[j], m.jnt_dofadr[j], m.jnt_axis[j]


def _ring_path() -> dict:
    """Move vertex V/2 of a ring at rest (R = 0.2 m, V = 40) radially inward, every other vertex
    fixed, from 0 to 1.5 d* in PATH_SAMPLES steps (d* = R (1 - cos(2 pi / V)): there the vertex
    reaches the chord of its neighbours and its turning flips sign). At each position
    (``mj_forward``, no stepping) the restoring force f = -u . F_v is the vertex's elastic
    (passive) force against the inward direction u; the energy is its work, the trapezoidal
    integral of f ds. Returns s (M,) m, f (M,) N and energy (M,) J."""
    V, R = 40, 0.2
    plant = _plant(ObjectSpec(kind="ring", length=ring_length(R, V), vertices=V, radius=0.01, young=1e6,
                              damping=0.0, mass=0.1), 1)
    m, d = plant.model, plant.data
    v = V // 2
    qadr, dadr, axes = _vertex_slides(plant, v)
    inward = -plant.vertices()[v] * [1.0, 1.0, 0.0]
    inward /= np.linalg.norm(inward)
    home = d.qpos[qadr].copy()
    s = np.linspace(0.0, 1.5 * R * (1 - math.cos(2 * math.pi / V)), PATH_SAMPLES)
    f = np.empty_like(s)
    for k, sk in enumerate(s):
        d.qpos[qadr] = home + axes @ (sk * inward)
        mujoco.mj_forward(m, d)
        f[k] = -inward @ (axes.T @ d.qfrc_passive[dadr])
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s))])
    return {"s": s, "force": f, "energy": energy}


@case("max |delta f| / first |delta f| ~ 1 (a continuous force)", 0.25, "at most",
      "the force grows by ~1 % per sample from stiffening; 25 % tells curvature from a jump")
def ring_path_force(memo: Memo) -> list[Measurement]:
    """Continuity of the ring's restoring force along the path of :func:`_ring_path`: the
    largest change of f between neighbouring samples over its first change. A smooth (here
    nearly linear) force gives about 1; a jump where the turning flips gives far more."""
    f = _once(memo, "ring_path", _ring_path)["force"]
    jumps = np.abs(np.diff(f))
    k = int(np.argmax(jumps))
    return [Measurement("R = 0.2 m, V = 40, vertex 20", "max |delta f| / first |delta f|",
                        float(jumps[k] / jumps[0]), 1.0, f"largest jump {jumps[k]:.3g} N after sample {k}")]


@case("energy never dips along the path", 1e-6, "zero",
      "any dip is a wrong energy; 1e-6 is round-off in the trapezoidal sum")
def ring_path_energy(memo: Memo) -> list[Measurement]:
    """Monotone energy along the path of :func:`_ring_path` (moving away from the rest shape
    only adds elastic energy): the largest drop of the energy below its running maximum,
    relative to that maximum."""
    e = _once(memo, "ring_path", _ring_path)["energy"]
    top = np.maximum.accumulate(e)
    drop = top - e
    k = int(np.argmax(drop))
    return [Measurement("R = 0.2 m, V = 40, vertex 20", "largest energy dip / max energy",
                        float(drop[k] / top.max()), 0.0, f"energy {e[-1]:.3g} J at the end of the path")]


# --------------------------------------------------------------------------- 3D
GRAVITY = 9.81
CABLE = {"length": 1.0, "span": 0.8, "vertices": 31, "radius": 0.005, "young": 1e4, "mass": 0.1,
         "damping": 0.2, "height": 0.5}
CLOTH = {"length": 0.4, "vertices": 9, "radius": 0.003, "young": 1e5, "mass": 0.1, "damping": 0.05}
#: The 3D grasp-frame check: one gripper turns by TURN_DEG about TURN_AXIS in TURN_TIME.
TURN_DEG, TURN_AXIS, TURN_TIME = 60.0, (1.0, 1.0, 1.0), 1.0


def catenary(length: float, span: float) -> float:
    """The parameter a (m) of the catenary of ``length`` hanging between supports ``span``
    apart at one height: length = 2 a sinh(span / (2 a)) (solved by bisection; span < length)."""
    lo, hi = span / 1e3, 1e3 * length
    for _ in range(200):
        a = math.sqrt(lo * hi)
        lo, hi = (a, hi) if 2 * a * math.sinh(span / (2 * a)) > length else (lo, a)
    return math.sqrt(lo * hi)


def _spatial(obj: ObjectSpec, robots: int, *, gravity: float = GRAVITY, floor=None) -> SpatialPlant:
    """A 3D plant of ``obj`` held by ``robots`` mocap grippers at rest (no ghosts), under
    gravity (0, 0, -gravity) or on ``floor``."""
    plant = SpatialPlant(build(SceneSpec(object=obj, robots=robots, ghosts=False, floor=floor,
                                         gravity=(0.0, 0.0, 0.0) if floor else (0.0, 0.0, -gravity))))
    plant.apply(np.zeros((robots, 3)))
    return plant


def _hanging_cable() -> dict:
    """A cable hanging at rest between two grippers at one height, settled: its sag, the sum
    of the vertical grasp forces, the catenary's sag and a note.

    L = 1 m, span s = 0.8 m, V = 31, E = 10 kPa (bending length sqrt(E I / T) = 5 mm, so the
    cable is nearly flexible), inextensible edges. It starts on the catenary sampled at equal
    arc length (x = a asinh(s_k / a), z = sqrt(a^2 + s_k^2)), the grippers along its end
    edges, and settles under Rayleigh damping 0.2 s."""
    c = CABLE
    a = catenary(c["length"], c["span"])
    arc = np.linspace(-c["length"] / 2, c["length"] / 2, c["vertices"])
    z = np.sqrt(a**2 + arc**2)
    start = np.column_stack([a * np.arcsinh(arc / a), np.zeros_like(arc), c["height"] + z - z[0]])
    obj = ObjectSpec(kind="cable", length=c["length"], vertices=c["vertices"], radius=c["radius"],
                     young=c["young"], mass=c["mass"], damping=c["damping"], start=_points(start),
                     height=0.0, stretch="inextensible")
    plant = _spatial(obj, 2)
    sag, note = _settle(plant, plant.sag, rtol=1e-4)
    return {"sag": sag, "lift": float(plant.grasp_force()[:, 2].sum()), "note": note,
            "catenary": a * (math.cosh(c["span"] / (2 * a)) - 1.0),
            "label": f"L = {c['length']:g} m, span {c['span']:g} m, V = {c['vertices']}"}


@case("sum_i F_y,i = m g (planar rod at rest under gravity g along -y in its plane)", 1e-3, "ratio",
      "Newton's first law with gravity in the plane (the config's gravity [0, -g]): the grasp connects "
      "carry the rod's whole weight (measured 1 + 3e-5); a missed load path would show as O(1)")
def rod_weight_in_plane(memo: Memo) -> list[Measurement]:
    """A 1 m rod of 21 vertices held at its two ends by mocap grippers, under gravity (0, -g)
    in its plane (a vertical workspace), settled: the grippers carry its weight."""
    obj = ObjectSpec(kind="rod", length=1.0, vertices=21, damping=0.05)
    plant = MujocoPlant(build(SceneSpec(object=obj, robots=2, ghosts=False, gravity=(0.0, -GRAVITY, 0.0))))
    _hold(plant)
    lift, note = _settle(plant, lambda: float(plant.grasp_force()[:, 1].sum()))
    return [Measurement("rod L = 1 m, V = 21, held at its ends", "sum of in-plane grasp forces along +y, N", lift,
                        obj.mass * GRAVITY, note)]


@case("sum_i F_z,i = m g (3D cable at rest)", 1e-3, "ratio",
      "Newton's first law: the grasp connects carry all of it (measured 1 + 1e-8); a missed "
      "load path would show as O(1)")
def cable_weight(memo: Memo) -> list[Measurement]:
    """The hanging cable's grippers carry its weight: sum_i F_z,i = m g (Newton's first law)."""
    c = _once(memo, "cable", _hanging_cable)
    return [Measurement(c["label"], "sum of vertical grasp forces, N", c["lift"], CABLE["mass"] * GRAVITY,
                        c["note"])]


@case("sag = a (cosh(s / 2a) - 1), L = 2 a sinh(s / 2a)", 0.01, "ratio",
      "the discrete chain converges to the catenary as 1/V^2 and its bending length (5 mm) "
      "is 1 % of the span; measured 6e-4")
def cable_sag(memo: Memo) -> list[Measurement]:
    """The hanging cable sags as the inextensible chain: by a (cosh(s / (2 a)) - 1) below its
    supports, with L = 2 a sinh(s / (2 a)) (the catenary of a flexible cable under its own
    weight; H. M. Irvine, *Cable Structures*, 1981, ch. 1)."""
    c = _once(memo, "cable", _hanging_cable)
    return [Measurement(c["label"], "sag below the grippers, m", c["sag"], c["catenary"], c["note"])]


def _cloth(**kw) -> ObjectSpec:
    return ObjectSpec(kind="cloth", **CLOTH, **kw)


@case("sum_i F_z,i = m g (cloth held at 4 corners)", 1e-3, "ratio",
      "Newton's first law, as cable_weight (measured 1 - 3e-6)")
def cloth_weight(memo: Memo) -> list[Measurement]:
    """A cloth held at its 4 corners at rest: the grippers carry its weight, sum_i F_z,i = m g
    (Newton's first law). S = 0.4 m, 9 x 9 vertices, E = 100 kPa, 6 mm thick, at 0.3 m in
    gravity without a floor; the corners first move 10 % of their distance inward in 0.5 s so
    that the cloth hangs slack, then hold."""
    plant = _spatial(_cloth(height=0.3), 4)
    q = plant.positions()
    inward = np.column_stack([-0.2 * q[:, :2], np.zeros(4)])  # 10 % in 0.5 s
    plant.apply(inward)
    plant.advance(round(0.5 / plant.dt))
    plant.apply(np.zeros((4, 3)))
    _, note = _settle(plant, lambda: float(plant.grasp_force()[:, 2].sum()), rtol=1e-5)
    return [Measurement("4 corners", "sum of vertical grasp forces, N", float(plant.grasp_force()[:, 2].sum()),
                        CLOTH["mass"] * GRAVITY, note)]


@case("max (r - min_v z_v) / (2 r) ~ 0 (no penetration of the table)", 0.1, "zero",
      "contact is soft: allow a tenth of the thickness. Without the early contact margin "
      "(margin = gap = r) the lift reached 0.17 of it; with it the cloth stays above")
def cloth_table(memo: Memo) -> list[Measurement]:
    """No interpenetration of cloth and table: the cloth lies on the floor (friction 0.5),
    held at its corners; the grippers drag it 0.1 m along x in 1 s, then lift it 0.1 m while
    closing by 10 % in 1 s. Measured every 10 steps: the deepest penetration r - min_v z_v
    (the vertices are spheres of radius r, half the thickness) relative to the thickness 2 r."""
    plant = _spatial(_cloth(), 4, floor=Floor())
    r, deepest = CLOTH["radius"], -math.inf
    q = plant.positions()
    steps = round(1.0 / plant.dt)
    for v in (np.tile([0.1, 0.0, 0.0], (4, 1)),
              np.column_stack([-0.1 * (q[:, :2] - q[:, :2].mean(axis=0)), np.full(4, 0.1)])):
        plant.apply(v)
        for _ in range(steps // 10):
            plant.advance(10)
            deepest = max(deepest, r - float(plant.vertices()[:, 2].min()))
    return [Measurement("dragged 0.1 m, lifted 0.1 m", "deepest penetration / thickness",
                        deepest / (2 * r), 0.0, f"lowest vertex {r - deepest:.4g} m, r = {r:g} m")]


def _turn(plant: SpatialPlant) -> np.ndarray:
    """Turn gripper 0 of ``plant`` by TURN_DEG about TURN_AXIS in TURN_TIME and hold it 0.2 s;
    returns the commanded rotation (3, 3)."""
    angle = math.radians(TURN_DEG)
    axis = np.array(TURN_AXIS) / np.linalg.norm(TURN_AXIS)
    plant.apply(np.zeros((1, 3)), (angle / TURN_TIME * axis)[None])
    plant.advance(round(TURN_TIME / plant.dt))
    plant.apply(np.zeros((1, 3)))
    plant.advance(round(0.2 / plant.dt))
    return rotation(axis, angle)


@case("held frame turns with the gripper (angle error / turn angle ~ 0)", 0.01, "zero",
      "the connects are the stiffest springs the step allows; under 1 % of the turn "
      "(measured 1e-5 for the cable's edge, 4e-5 for the cloth's corner frame)")
def grasp_frame_3d(memo: Memo) -> list[Measurement]:
    """The 3D grasp keeps the held frame: one gripper (zero gravity) turns by 60 degrees about
    (1, 1, 1); the held frame must turn with it. Cable (V = 21, the gripper on edge (0, 1)):
    the angle between the held edge and the turned rest tangent. Cloth corner (9 x 9, the
    gripper on vertex 0 and its two grid neighbours): the angle of the rotation that best
    turns the rest offsets of the neighbours into the measured ones (Kabsch) relative to the
    commanded one. Both relative to the turn angle."""
    out = []
    cable = ObjectSpec(kind="cable", length=0.5, vertices=21, radius=0.005, young=1e6, mass=0.05, damping=0.1,
                       height=0.0)
    for label, obj in (("cable end edge", cable), ("cloth corner frame", _cloth())):
        plant = _spatial(obj, 1, gravity=0.0)
        rows = plant.scene.clamped[0]
        rest = plant.scene.rest[rows[1:]] - plant.scene.rest[rows[0]]
        R = _turn(plant)
        x = plant.vertices()
        now = x[rows[1:]] - x[rows[0]]
        if len(rest) == 1:
            want = R @ rest[0]
            error = math.acos(min(1.0, float(now[0] @ want) / (np.linalg.norm(now[0]) * np.linalg.norm(want))))
        else:
            error = float(np.linalg.norm(rotation_vector(align(rest, now) @ R.T)))
        out.append(Measurement(label, "frame angle error / turn angle", error / math.radians(TURN_DEG), 0.0,
                               f"error {math.degrees(error):.3g} deg"))
    return out




#: The drag check: a cable of drag c (1/s) released in zero gravity with a uniform velocity
#: (m/s), its momentum read after ``time`` s.
DRAG = {"drag": 2.0, "velocity": (0.0, 0.3, 0.1), "time": 0.5}


@case("P(t) = P(0) exp(-c t) (free cable, drag c)", 0.01, "ratio",
      "the drag -c m_v v on every vertex is the only external force, so the momentum obeys "
      "dP/dt = -c P; MuJoCo's implicit damping gives (1 + c dt)^(-t / dt), within c^2 dt t / 2 = "
      "2e-3 of the exponential here (measured 2e-3)")
def drag_decay(memo: Memo) -> list[Measurement]:
    """A free cable's momentum decays under object.drag as exp(-c t) (Newton's second law with
    the force -c m_v v on each vertex): L = 0.5 m, V = 21, c = 2 /s, in zero gravity, started
    straight with a uniform velocity; its one gripper's grasp connects are switched off, so
    nothing holds it. The mean vertex velocity (its momentum over its mass: equal vertex
    masses) after 0.5 s, against v0 exp(-c t)."""
    c = DRAG
    v0 = np.array(c["velocity"])
    rest = np.column_stack([np.linspace(-0.25, 0.25, 21), np.zeros(21), np.zeros(21)])
    obj = ObjectSpec(kind="cable", length=0.5, vertices=21, radius=0.005, young=1e6, mass=0.05, damping=0.1,
                     height=0.0, drag=c["drag"], start=_points(rest) | {"velocity": np.tile(v0, (21, 1)).tolist()})
    plant = _spatial(obj, 1, gravity=0.0)
    for k in range(len(plant.scene.clamped[0])):
        plant.data.eq_active[plant.model.eq(names.grasp(0, k)).id] = 0
    steps = round(c["time"] / plant.dt)
    plant.advance(steps)
    v = plant.vertex_velocities().mean(axis=0)
    t = steps * plant.dt
    turn = math.degrees(math.acos(min(1.0, float(v @ v0) / (np.linalg.norm(v) * np.linalg.norm(v0)))))
    return [Measurement(f"c = {c['drag']:g} /s, t = {t:g} s", "speed of the centre of mass, m/s",
                        float(np.linalg.norm(v)), float(np.linalg.norm(v0) * math.exp(-c["drag"] * t)),
                        f"direction error {turn:.2g} deg")]


# --------------------------------------------------------------------------- actuated bases
CARRIED = {"mass": 0.8, "accel": (0.3, -0.2), "steps": 250}


@case("P(t) = sum_i F_i t for bases pushed by motor forces F_i = m a_i, carrying a rod", 1e-9, "ratio",
      "Newton's second law for the whole system (bases, grasps, rod): the grasps' and the rod's "
      "forces are internal, so the total momentum grows by exactly the motors' impulse; MuJoCo's "
      "velocity step keeps that sum to round-off (measured 2e-16)")
def carried_momentum(memo: Memo) -> list[Measurement]:
    """Two actuated bases (team.dynamics: double_integrator, mass m, no damping) hold the ends
    of a rod at rest and their motors push with held forces m a_0 and m a_1 (a law's
    accelerations, :func:`deformbench.physics.scene._base_motors`) for 0.5 s: the momentum of
    bases and rod, M v_com, is (m a_0 + m a_1) t along each axis."""
    c = CARRIED
    obj = ObjectSpec(kind="rod", length=0.5, vertices=21, radius=0.01, young=1e6, damping=0.1, mass=0.1)
    spec = SceneSpec(object=obj, robots=2, ghosts=False,
                     grippers=GripperSpec(actuation="base", mass=c["mass"], tracking_gain=None))
    plant = MujocoPlant(build(spec))
    a = np.array([c["accel"], [-c["accel"][1], c["accel"][0]]])
    plant.apply(a, omega=np.zeros(2))
    plant.advance(c["steps"])
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)  # the body velocities of the state reached (mj_step leaves the previous step's)
    mujoco.mj_subtreeVel(m, d)
    momentum = m.body_subtreemass[0] * d.subtree_linvel[0, :2]
    impulse = c["mass"] * a.sum(axis=0) * c["steps"] * plant.dt
    axis = int(np.argmax(np.abs(impulse)))
    return [Measurement(f"2 bases of {c['mass']:g} kg, rod 0.1 kg, t = {c['steps'] * plant.dt:g} s",
                        f"momentum along {'xy'[axis]}, kg m/s", float(momentum[axis]), float(impulse[axis]),
                        f"other axis: {momentum[1 - axis]:.6g} vs {impulse[1 - axis]:.6g} kg m/s")]


def select(names: list[str] | None = None) -> list[Case]:
    """The cases called ``names`` (None: all, in table order). Raises ValueError naming the
    valid names for an unknown one."""
    if names is None:
        return list(CASES.values())
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ValueError(f"unknown physics check {unknown[0]!r}; valid names: {', '.join(CASES)}")
    return [CASES[n] for n in dict.fromkeys(names)]


def run(names: list[str] | None = None) -> list[Result]:
    """Run the cases ``names`` (None: all) and judge every measurement.

    A case whose simulation MuJoCo finds unstable gives one failing row saying where.
    """
    memo: Memo = {}
    rows = []
    for case in select(names):
        with log.tally(quiet=True) as warnings:  # counted per case, not printed
            try:
                measured = case.measure(memo)
            except Diverged as exc:
                measured = [Measurement("diverged", "", math.nan, math.nan, str(exc))]
        s = warnings.summary()
        rows += [Result(case.name, m.label, m.quantity, m.measured, m.theory, case.tolerance, case.sense,
                        m.note, s["mujoco_warnings"], s["mujoco_messages"], s["mujoco_first_message"])
                 for m in measured]
    return rows


# --------------------------------------------------------------------------- reports
def _num(x: float | None) -> str:
    if x is None:
        return "-"
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    return f"{x:.4g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.3e}"


def _bound(r: Result) -> str:
    return {"ratio": f"+-{r.tolerance:g}", "at least": f">= {1 - r.tolerance:g}",
            "at most": f"<= {1 + r.tolerance:g}", "zero": f"abs <= {r.tolerance:g}"}[r.sense]


def _warnings(r: Result) -> str:
    """The MuJoCo warnings cell of a row: the counters' total, with the messages printed."""
    if not r.mujoco_messages:
        return f"{r.mujoco_warnings}"
    return f"{r.mujoco_warnings}, {r.mujoco_messages} message{'s' * (r.mujoco_messages > 1)}"


def format_table(results: list[Result]) -> str:
    """The results as one markdown table: case | measured | theory | measured/theory |
    tolerance | ok | MuJoCo warnings (of the case: see :class:`Result`), the configuration in
    the case column; below it, the first message of every case that printed one."""
    lines = ["| case | measured | theory | measured/theory | tolerance | ok | MuJoCo warnings |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r.case} ({r.label}) | {_num(r.measured)} | {_num(r.theory)} | {_num(r.ratio)} | "
                     f"{_bound(r)} | {'yes' if r.ok else 'NO'} | {_warnings(r)} |")
    first = {r.case: r.mujoco_first_message for r in results if r.mujoco_first_message is not None}
    lines += [f"MuJoCo in {case}: {message}" for case, message in first.items()]
    return "\n".join(lines)


def write_json(results: list[Result], path: Path) -> None:
    """The results as JSON, with the table of the cases that ran: {"version", "ok", "cases":
    {name: {formula, tolerance, sense, why}}, "results": [...]} (non-finite numbers: null;
    every result has its case's mujoco_warnings, mujoco_messages and mujoco_first_message)."""
    from deformbench import __version__, rundir

    ran = dict.fromkeys(r.case for r in results)
    cases = {n: {"formula": CASES[n].formula, "tolerance": CASES[n].tolerance,
                 "sense": SENSES[CASES[n].sense], "why": CASES[n].why} for n in ran}
    rundir.write_json(Path(path), {"version": __version__, "ok": all(r.ok for r in results),
                                   "cases": cases, "results": [r.as_dict() for r in results]})

"""Team laws an experiment can select (``controller.law``) and the phase strategies each supports.

A law turns every phase strategy it supports into a :class:`~deformbench.control.Controller`.
The config validates ``controller.law`` and each ``phases[i].strategy`` against this registry;
the runner builds the controllers from it. Registered here: ``deformation`` (the paper's laws,
every strategy) and the five baselines of docs/design.md section 2 (``displacement``, ``distance``,
``coordinate_free``, ``affine``, ``anchored``; :mod:`deformbench.control.baselines`), which
support two strategies:

- ``standard``: hold the scale s = s_h of the positions at the start of the phase;
- ``fix_size``: hold the phase's target scale s = s_1 (eq. 7), so every law aims at one size.

``decoupled`` (the journal's full controller, :mod:`deformbench.control.decoupled`) runs its own
``decoupled`` strategy (weights and targets per phase), ``standard`` as U_H alone (eq. 11) and
``fix_size`` as U_H + U_s (the journal's eqs. 9 and 17 at unit rates), so it compares with the
baselines on their phases.

``herguedas`` (Herguedas et al. 2022, :mod:`deformbench.control.herguedas`) outputs accelerations
(``output``) for double-integrator teams and runs its own ``herguedas`` strategy: gains per term,
the affine weight and the targets of the phase.

The paper's other strategies (``rotate`` = S2, ``track`` = Prop. 6, ``spin`` = eq. 24) steer H
through the deformation gradient, which the baselines do not have: the config refuses them.
Baselines sense along a graph (``controller.edges``, complete by default); the deformation law
fits every robot at once (eq. 3) and takes no graph.

A strategy maps a validated phase and the team's dimension d (2 or 3) to ``(control-law name,
options)``, where the options are the keyword arguments of that control law: the deformation
law picks the planar laws of :mod:`deformbench.control.deformation` or their 3D forms of
:mod:`deformbench.control.spatial`. Phases carry their quantities in paper units, converted once
at load: ``size`` (target team size s_d, m), ``s_1`` (the matching target scale s_h, eq. 7),
``angle`` (rad), ``k_r``, ``rate`` (rad/s), ``centroid_velocity`` ((d,) m/s or None), and for 3D
teams ``target`` ((3, 3) rotation) and ``axis``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from deformbench import control
from deformbench.registry import Registry
from deformbench.shape import Shape, similarity

__all__ = ["Law", "available", "comparable", "get", "register"]

#: A strategy: (phase, d) -> (name of a registered control law, its keyword options).
Strategy = Callable[[Any, int], tuple[str, dict]]


@dataclass(frozen=True)
class Law:
    """A selectable team law: a one-line description and the strategies it supports."""

    name: str
    description: str
    strategies: Mapping[str, Strategy]
    graph: bool = False  #: whether the law senses along a graph (takes ``controller.edges``)
    #: what its controllers output (their ``Controller.output``): "velocity" or "acceleration"
    output: str = "velocity"

    def controller(self, phase, shape: Shape, *, gain, max_speed, edges=None) -> control.Controller:
        """The controller running ``phase`` for the desired ``shape``.

        Args:
            phase: a validated phase (see the module docstring for its attributes).
            shape: the desired geometry, (N, d).
            gain: k_c, or a list of N gains k_i.
            max_speed: per-robot speed limit (m/s) or None.
            edges: sensing graph as [i, j] pairs (None: complete); only for graph laws.

        Raises ValueError when the law cannot run this team (edges given to a global law, or
        what the control law itself refuses, e.g. ``affine`` with N < 4).
        """
        name, options = self.strategies[phase.strategy](phase, shape.dim)
        if self.graph:
            options["edges"] = edges
        elif edges is not None:
            raise ValueError(f"the {self.name} law fits every robot's position at once (eq. 3) and "
                             "takes no sensing graph: remove controller.edges or pick a baseline law")
        return control.make(name, shape, gain=gain, centroid_velocity=phase.centroid_velocity,
                            max_speed=max_speed, **options)

    def phased(self, phases, shape: Shape, *, gain, max_speed, edges=None) -> control.Phased:
        """The controllers of ``phases`` (validated phases, each with its ``until``) as one
        :class:`~deformbench.control.Phased` controller (a :class:`~deformbench.control.
        SecondOrderPhased` for a law that outputs accelerations); arguments and ValueError as for
        :meth:`controller`."""
        kind = control.SecondOrderPhased if self.output == "acceleration" else control.Phased
        return kind([(p.until, self.controller(p, shape, gain=gain, max_speed=max_speed, edges=edges))
                     for p in phases])


_LAWS: Registry[Law] = Registry("law")


def register(law: Law) -> Law:
    """Add ``law`` to the registry (its name must be new, else ValueError)."""
    return _LAWS.register(law.name, law)


def available() -> list[str]:
    """Names of the registered team laws, in registration order."""
    return _LAWS.names()


def comparable() -> list[str]:
    """The laws ``deformbench compare`` runs when ``--laws`` names none: every law that outputs
    velocities, in registration order. They all run one file's team and phases; a law that
    outputs accelerations (herguedas) needs double integrators and its own phases, so a
    comparison runs it only when named."""
    return [name for name in _LAWS.names() if _LAWS.get(name).output == "velocity"]


def get(name: str) -> Law:
    """The law registered as ``name``; ConfigError (a ValueError) naming the closest one if unknown."""
    return _LAWS.get(name)


register(Law(
    name="deformation",
    description="the paper's deformation-gradient laws (eqs. 11, 20, 24, 28; S1, S2; their 3D forms)",
    strategies={
        "standard": lambda p, d: ("standard", {}),
        "fix_size": lambda p, d: ("fix_size" if d == 2 else "fix_size3", {"size": p.size}),
        "rotate": lambda p, d: (("rotate", {"angle": p.angle, "k_r": p.k_r}) if d == 2
                                else ("rotate3", {"target": p.target, "k_r": p.k_r})),
        "track": lambda p, d: (("track", {"H1": similarity(p.s_1, p.angle)}) if d == 2
                               else ("track3", {"H1": p.s_1 * p.target, "k_r": p.rotation_gain})),
        "spin": lambda p, d: (("spin", {"rate": p.rate}) if d == 2
                              else ("spin3", {"rate": p.rate, "axis": p.axis})),
    },
))


def _decoupled(p, d: int) -> tuple[str, dict]:
    """The decoupled strategy: the journal's U_f (:mod:`deformbench.control.decoupled`) with the
    phase's weights and targets; planar teams add U_theta's, 3D teams take R_d for U_Hd."""
    options = {"alpha_h": p.alpha_h, "alpha_g": p.alpha_g, "alpha_0": p.alpha_0, "alpha_s": p.alpha_s,
               "alpha_hd": p.alpha_hd, "centroid": p.centroid, "size": p.size, "scale_term": p.scale_term}
    if d == 2:
        return "decoupled", {**options, "alpha_theta": p.theta_gain, "angle": p.angle,
                             "rotation_term": p.rotation_term}
    return "decoupled3", {**options, "target": p.target}


register(Law(
    name="decoupled",
    description="the journal's decoupled full controller U_f (Aranda et al. 2022, eqs. 12-21; 3D by "
                "Kabsch): shape, centroid, angle and size each by its own term",
    strategies={
        "standard": lambda p, d: ("standard", {}),  # U_H alone: eq. 11
        "fix_size": lambda p, d: ("decoupled" if d == 2 else "decoupled3", {"size": p.size}),  # U_H + U_s
        "decoupled": _decoupled,
    },
))


def _baseline(name: str, description: str) -> Law:
    """A baseline of docs/design.md section 2: ``standard`` holds the phase-start s_h, ``fix_size`` s_1."""
    return register(Law(
        name=name,
        description=description,
        strategies={
            "standard": lambda p, d: (name, {"scale": None}),
            "fix_size": lambda p, d: (name, {"scale": p.s_1}),
        },
        graph=True,
    ))


_baseline("displacement", "displacement consensus (Oh, Park, Ahn 2015): orientation and size fixed "
                          "in the world, translation free")
_baseline("distance", "distance-based gradient (Krick, Broucke, Francis 2009): rotation free, size "
                      "fixed, only locally stable")
_baseline("coordinate_free", "rotation-only Procrustes (Aranda et al. 2015): the paper's law with the "
                             "scale frozen")
_baseline("affine", "stress-matrix formation (Zhao 2018): converges to an affine image of c; N >= 4, "
                    "complete graph")
_baseline("anchored", "fixed targets from the optimal similarity at the start: nothing free")


def _herguedas(p, d: int) -> tuple[str, dict]:
    """The herguedas strategy: U_f of Herguedas et al. 2022 with the phase's weights, gains and targets."""
    return "herguedas", {"alpha_h": p.alpha_h, "alpha_g": p.alpha_g, "k_h": p.k_h, "k_g": p.k_g, "k_0": p.k_0,
                         "k_s": p.k_s, "k_theta": p.k_theta, "centroid": p.centroid, "size": p.size,
                         "angle": p.angle}


register(Law(
    name="herguedas",
    description="Herguedas et al. 2022's accelerations for double integrators (eqs. 8-10, 17, 19, 20): "
                "damped shape, affine, size, centroid and angle terms, gains k1/k2 per term",
    strategies={"herguedas": _herguedas},
    output="acceleration",
))

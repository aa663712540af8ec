"""Control laws: one interface (``u = controller(q, t)``), registered by name.

See :mod:`deformbench.control.deformation` for the paper's laws,
:mod:`deformbench.control.decoupled` for the journal's decoupled full controller,
:mod:`deformbench.control.herguedas` for Herguedas et al.'s law for double integrators (it
outputs accelerations: :class:`SecondOrder`),
:mod:`deformbench.control.spatial` for the strategies in 3D and
:mod:`deformbench.control.orientation` for the gripper orientation law (eq. 31).
"""

from deformbench.control.base import Controller, SecondOrder, available, get, make, register, saturate
from deformbench.control.baselines import Affine, Anchored, CoordinateFree, Displacement, Distance, adjacency
from deformbench.control.decoupled import Decoupled, Decoupled3
from deformbench.control.deformation import (
    FixSize,
    Rotate,
    RotationPreserving,
    ScalePreserving,
    Spin,
    Standard,
    Track,
)
from deformbench.control.herguedas import Herguedas
from deformbench.control.orientation import desired_orientations, orientation_rates, wrap
from deformbench.control.phased import Phased, SecondOrderPhased
from deformbench.control.spatial import FixSize3, Rotate3, Spin3, Track3

__all__ = [
    "Affine",
    "Anchored",
    "Controller",
    "CoordinateFree",
    "Decoupled",
    "Decoupled3",
    "Displacement",
    "Distance",
    "adjacency",
    "FixSize",
    "FixSize3",
    "Herguedas",
    "Phased",
    "Rotate",
    "Rotate3",
    "RotationPreserving",
    "SecondOrder",
    "SecondOrderPhased",
    "ScalePreserving",
    "Spin",
    "Spin3",
    "Standard",
    "Track",
    "Track3",
    "available",
    "desired_orientations",
    "get",
    "make",
    "orientation_rates",
    "register",
    "saturate",
    "wrap",
]

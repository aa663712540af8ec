"""Bending energy of an open rod, as MuJoCo 4's discrete elastic rod (1D flex) defines it.

For a rod whose rest shape is straight (the model's reference configuration), every interior
vertex between edges e0, e1 of rest lengths l0, l1 stores k |kb|^2 with k = E I / (l0 + l1),
I = pi r^4 / 4 (circular section) and the discrete curvature binormal
kb = 2 (e0 x e1) / (|e0| |e1| + e0 . e1); twist energy is zero for a planar rod. Summed over a
rod bent into an arc of curvature kappa this tends to E I kappa^2 L / 2. Its gradient is
MuJoCo's bending force (checked in tests/physics/test_energy.py).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rod_bending_energy", "second_moment"]


def second_moment(radius: float) -> float:
    """I = pi r^4 / 4 of a circular section of radius r, m^4."""
    return math.pi * radius**4 / 4.0


def rod_bending_energy(x: np.ndarray, young: float, radius: float, rest: np.ndarray) -> np.ndarray:
    """Bending energy, J, of an open rod with straight rest shape: shape (...).

    Args:
        x: (..., V, 3) vertex positions, m, in order along the rod (any leading sample axes).
        young: Young's modulus E, Pa. radius: section radius r, m.
        rest: (V - 1,) rest lengths of the edges, m.
    """
    e = np.diff(x, axis=-2)
    e0, e1 = e[..., :-1, :], e[..., 1:, :]
    dot = np.einsum("...i,...i->...", e0, e1)
    norm = np.sqrt(np.einsum("...i,...i->...", e0, e0) * np.einsum("...i,...i->...", e1, e1)) + dot
    kb = 2.0 * np.cross(e0, e1) / norm[..., None]
    k = young * second_moment(radius) / (rest[:-1] + rest[1:])
    return np.einsum("...i,...i->...", np.einsum("...i,...i->...", kb, kb), k)

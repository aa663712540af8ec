"""Team laws an experiment can select (``controller.law``) and the phase strategies each supports.

A law turns every phase strategy it supports into a :class:`~deformbench.control.Controller`.
The config validates ``controller.law`` and each ``phases[i].strategy`` against this registry;
the runner builds the controllers from it. Only ``deformation`` (the paper's laws) exists now;
the baselines of DESIGN.md section 2 register here with :func:`register` when they arrive.

A strategy maps a validated phase to ``(control-law name, options)``, where the options are the
keyword arguments of that control law. Phases carry their quantities in paper units, converted
once at load: ``size`` (target team size s_d, m), ``s_1`` (the matching target scale s_h, eq. 7),
``angle`` (rad), ``k_r``, ``rate`` (rad/s), ``centroid_velocity`` ((2,) m/s or None).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from deformbench import control
from deformbench.shape import Shape, similarity

__all__ = ["Law", "available", "get", "register"]

#: A strategy: phase -> (name of a registered control law, its keyword options).
Strategy = Callable[[Any], tuple[str, dict]]


@dataclass(frozen=True)
class Law:
    """A selectable team law: a one-line description and the strategies it supports."""

    name: str
    description: str
    strategies: Mapping[str, Strategy]

    def controller(self, phase, shape: Shape, *, gain, max_speed) -> control.Controller:
        """The controller running ``phase`` for the desired ``shape``.

        Args:
            phase: a validated phase (see the module docstring for its attributes).
            shape: the desired geometry, (N, 2).
            gain: k_c, or a list of N gains k_i.
            max_speed: per-robot speed limit (m/s) or None.
        """
        name, options = self.strategies[phase.strategy](phase)
        return control.make(name, shape, gain=gain, centroid_velocity=phase.centroid_velocity,
                            max_speed=max_speed, **options)


_LAWS: dict[str, Law] = {}


def register(law: Law) -> Law:
    """Add ``law`` to the registry (its name must be new)."""
    if law.name in _LAWS:
        raise ValueError(f"a team law named {law.name!r} is registered already")
    _LAWS[law.name] = law
    return law


def available() -> list[str]:
    """Names of the registered team laws, in registration order."""
    return list(_LAWS)


def get(name: str) -> Law:
    """The law registered as ``name``; ValueError naming the closest one if unknown."""
    try:
        return _LAWS[name]
    except KeyError:
        close = difflib.get_close_matches(name, _LAWS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown law {name!r}{hint}; allowed: {', '.join(_LAWS)}") from None


register(Law(
    name="deformation",
    description="the paper's deformation-gradient laws (eqs. 11, 20, 24, 28; S1, S2)",
    strategies={
        "standard": lambda p: ("standard", {}),
        "fix_size": lambda p: ("fix_size", {"size": p.size}),
        "rotate": lambda p: ("rotate", {"angle": p.angle, "k_r": p.k_r}),
        "track": lambda p: ("track", {"H1": similarity(p.s_1, p.angle)}),
        "spin": lambda p: ("spin", {"rate": p.rate}),
    },
))

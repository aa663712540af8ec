"""The simulator seam: what a simulator offers (:class:`Plant`, :class:`Capabilities`) and the
registry of simulators (:class:`Simulator`) the runner, the environment and the CLI ask.

An experiment's ``simulator:`` key names a registered :class:`Simulator`. Everything that
differs between simulators is an entry of it: the config model a file is validated with, how
to build the plant and draw its initial positions, the gripper orientation law, the records a
run adds to timeseries.npz and summary.json, and the video. Nothing
outside a simulator's own module compares simulator names or probes a plant for methods.

Registered here: ``kinematic`` (the paper's point robots, :mod:`deformbench.sim.kinematic`) and
``mujoco`` (the MuJoCo 4 testbed, :mod:`deformbench.sim.mujoco`; MuJoCo itself is imported only
when a mujoco experiment builds its plant). A third simulator is one module that calls
:func:`register`::

    from deformbench import sim

    sim.register(sim.Simulator(name="toy", config=ToyConfig, capabilities=sim.Capabilities(),
                               plant=build_toy_plant))

(``ToyConfig``: a :class:`~deformbench.config.Config` subclass whose ``simulator`` is the
Literal ``"toy"``.)
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from deformbench.config import SIMULATORS, Config
from deformbench.registry import Registry

if TYPE_CHECKING:
    from deformbench.recorder import Recorder
    from deformbench.shape import Shape

__all__ = ["Capabilities", "Plant", "Simulator", "available", "get", "register", "unregister"]


@dataclass(frozen=True)
class Capabilities:
    """What a simulator's plants offer beyond the :class:`Plant` core.

    Attributes:
        has_object: the team holds an object: ``vertices()`` (V, 3) m and ``strain()`` (E,).
        grasp_forces: ``grasp_force()`` (N, d) N and ``grasp_moment()``, the grippers' wrench
            on the object (what force feedback and the reward's force weight read).
        gripper_orientation: grippers that turn: ``heading()`` (what the orientation law
            turns) and ``apply(v, omega)`` with turn rates omega, rad/s.
        render: ``render_state()`` (S,), what a video frame depends on; the simulator's
            ``render`` writes video.mp4 from the recorded states.
    """

    has_object: bool = False
    grasp_forces: bool = False
    gripper_orientation: bool = False
    render: bool = False


@runtime_checkable
class Plant(Protocol):
    """What every simulated team offers the environment (N robots in d = 2 or 3 dimensions).

    The core below is every plant's; its simulator's :class:`Capabilities` say which of the
    optional readouts it adds (listed there). ``observables`` are the readouts an observation
    may hold (:mod:`deformbench.env.task`). A plant that takes accelerations rather than
    velocities in :meth:`apply` says so in an ``input`` attribute, "acceleration" (read with
    "velocity" as its default: a double integrator under an acceleration law, kinematic or
    MuJoCo's actuated bases).

    Attributes:
        dt: the physics step, s.
    """

    dt: float

    def reset(self) -> None:
        """Back to the start at rest. A plant whose simulator draws initial positions
        (:attr:`Simulator.initial`) also takes ``reset(q0)``, q0 (N, d): the new start."""

    def positions(self) -> np.ndarray:
        """The (N, d) robot positions, m (sensing)."""

    def apply(self, v: np.ndarray) -> None:
        """Hold the (N, d) velocities v, m/s, until the next call (grippers that turn also
        take ``apply(v, omega)``)."""

    def step(self) -> None:
        """One physics step under the held command."""

    def advance(self, n: int) -> None:
        """n physics steps under the held command (Diverged if the simulation fails)."""

    @property
    def observables(self) -> Mapping[str, Callable[[], np.ndarray]]:
        """Observation key -> the readout that computes it now (a new array); empty for a
        plant with nothing to read beyond its positions."""


def _nothing(config: Config) -> None:
    """No initial draw (the plant starts where it was built) or no orientation law: None."""


def _never(config: Config) -> bool:
    """The policy never turns the grippers."""
    return False


def _no_recording(plant: Plant, shape: Shape, recorder: Recorder) -> tuple[None, None]:
    """No records beyond the team's own: (sample, derive) both None."""
    return None, None


def _no_extras(plant: Plant, warnings: Any) -> dict:
    """No summary.json keys beyond the team's own."""
    return {}


@dataclass(frozen=True, eq=False)
class Simulator:
    """A registered simulator: what the runner, the environment and the CLI ask.

    Attributes:
        name: the ``simulator:`` value of its experiment files.
        config: its :class:`~deformbench.config.Config` subclass (``simulator`` is the Literal
            ``name``): :func:`register` adds it to :data:`deformbench.config.SIMULATORS`.
        capabilities: what its plants offer beyond the :class:`Plant` core.
        plant: config -> the :class:`Plant` of an experiment, where it starts.
        initial: config -> the initial draw at each reset, a Generator -> (N, d) positions
            callable; None (the default): the plant starts where it was built.
        orientation: config -> the gripper orientation law, (q (N, d), heading) -> turn rates;
            None (the default): the grippers hold their orientation (or there are none).
        turn_by_policy: config -> whether the action carries the gripper turn rates (default:
            never).
        warnings: () -> a context manager that tallies the run's warnings (what it yields is
            passed to ``extras``; default: none to count, None).
        recording: (plant, desired shape, recorder) -> (sample, derive): ``sample(row)`` stores
            the plant's readouts of a recorded row, ``derive(rows)`` fills derived keys after
            the loop; either may be None (the default: both, nothing of its own to record).
        extras: (plant, the warnings' tally) -> summary.json keys of its own (default: none).
        render: (config, recorded data, path) -> writes video.mp4, returns a one-line report;
            render_shapes: config -> the timeseries keys it reads. Both are given exactly when
            ``capabilities.render``.
    """

    name: str
    config: type[Config]
    capabilities: Capabilities
    plant: Callable[[Config], Plant]
    initial: Callable[[Config], Callable[[np.random.Generator], np.ndarray] | None] = _nothing
    orientation: Callable[[Config], Callable[[np.ndarray, np.ndarray], Any] | None] = _nothing
    turn_by_policy: Callable[[Config], bool] = _never
    warnings: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext
    recording: Callable[[Plant, Shape, Recorder], tuple] = _no_recording
    extras: Callable[[Plant, Any], dict] = _no_extras
    render: Callable[[Config, dict[str, np.ndarray], Path], str] | None = None
    render_shapes: Callable[[Config], dict[str, tuple]] | None = None

    def __post_init__(self):
        hooks = self.render is not None and self.render_shapes is not None
        if hooks != self.capabilities.render:
            raise ValueError(f"simulator {self.name!r}: give render and render_shapes exactly when "
                             f"capabilities.render (it is {self.capabilities.render})")


_SIMULATORS: Registry[Simulator] = Registry("simulator")


def register(simulator: Simulator) -> Simulator:
    """Add ``simulator`` to the registry and its config model to
    :data:`deformbench.config.SIMULATORS` (so files saying ``simulator: <name>`` load);
    ValueError if the name is taken, or held there by another config model."""
    held = SIMULATORS.get(simulator.name)
    if held is not None and held is not simulator.config:
        raise ValueError(f"simulator {simulator.name!r}: the config model {held.__name__} holds the name, "
                         f"not {simulator.config.__name__}")
    _SIMULATORS.register(simulator.name, simulator)
    SIMULATORS[simulator.name] = simulator.config
    return simulator


def unregister(name: str) -> Simulator:
    """Remove the simulator ``name`` (e.g. to undo a test's registration): its files no longer
    load. ConfigError if it is unknown."""
    simulator = _SIMULATORS.unregister(name)
    del SIMULATORS[name]
    return simulator


def available() -> list[str]:
    """Names of the registered simulators, in registration order."""
    return _SIMULATORS.names()


def get(name: str) -> Simulator:
    """The simulator registered as ``name``; ConfigError naming the closest one if unknown."""
    return _SIMULATORS.get(name)


# the built-in simulators register themselves (after the registry above exists)
from deformbench.sim import kinematic as _kinematic  # noqa: E402, F401
from deformbench.sim import mujoco as _mujoco  # noqa: E402, F401

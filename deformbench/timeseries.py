"""The timeseries schema: every key of timeseries.npz declared once (name, shape, dtype, unit,
when it is recorded, meaning).

The recorder allocates and checks its arrays here (:class:`deformbench.recorder.Recorder`), the
run-folder checks of ``deformbench plot`` and ``render`` take their shapes from
:func:`shapes`, and the table of recorded arrays in the docs is :func:`markdown`, written by
:func:`write_markdown`.

Shapes are tuples of symbols and numbers: T the samples, N the robots, d the team's dimension
(2 or 3), V the object's vertices, E its edges, S the numbers of one render state (and K the
vertices each gripper clamps, in the raw buffers :data:`RAW`); a key whose shape differs in 3D
declares that too (``shape_3d``). :func:`sizes` gives a config's symbols,
:func:`shapes` a config's concrete shapes (None for T).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["KEYS", "RAW", "REPLAY", "WHEN", "Key", "declared", "fit_row", "markdown", "raw_keys", "recorded",
           "robot_values", "row_shape", "shapes", "sizes", "team_keys", "write_markdown"]

#: Object kinds whose bending energy is recorded (deformbench.physics.plant.BENDING; not
#: imported: this module must not load MuJoCo).
BENDING = ("rod", "cable")


def _physics(config) -> bool:
    """Whether the config's runs record the physics testbed's keys (its simulator's config
    model says so: :attr:`deformbench.config.Config.records_object`)."""
    return config.records_object


#: When a key is recorded: name -> (the docs' words, whether a config records it).
WHEN: dict[str, tuple[str, Callable[..., bool]]] = {
    "always": ("always", lambda c: True),
    "2D": ("2D teams", lambda c: c.dim == 2),
    "3D": ("3D teams", lambda c: c.dim == 3),
    "physics": ("physics", _physics),
    "object": ("runs with an object (physics, or an MSM object)", lambda c: c.holds_object),
    "planar physics": ("planar physics", lambda c: _physics(c) and c.dim == 2),
    "3D physics": ("3D physics", lambda c: _physics(c) and c.dim == 3),
    "bending": ("physics, rod or cable", lambda c: _physics(c) and c.object.kind in BENDING),
    "floor": ("physics with a floor", lambda c: _physics(c) and c.scene_spec().floor is not None),
    "obstacles": ("physics among obstacles", lambda c: _physics(c) and bool(c.scene_spec().obstacles)),
    "bases": ("physics on actuated bases", lambda c: _physics(c) and c.team.model != "single_integrator"),
    "safety": ("with a safety filter", lambda c: c.safety is not None),
    "force feedback": ("with force feedback", lambda c: c.force_feedback is not None),
    "double integrator": ("double integrators", lambda c: c.team.model == "double_integrator"),
    "unicycle": ("unicycles", lambda c: c.team.model == "unicycle"),
    "dynamics": ("double integrators, unicycles", lambda c: c.team.model != "single_integrator"),
}


@dataclass(frozen=True)
class Key:
    """One recorded array.

    Attributes:
        name: its key in timeseries.npz.
        shape: its shape, T first: symbols of :func:`sizes` and numbers, e.g. ("T", "N", "d").
        unit: of its values ("1": none; "-": an index, a flag or mixed units).
        when: the :data:`WHEN` condition under which a run records it.
        description: what it holds.
        dtype: numpy dtype of its values.
        shape_3d: its shape in 3D, where it differs from ``shape``.
    """

    name: str
    shape: tuple[str | int, ...]
    unit: str
    when: str
    description: str
    dtype: type = np.float64
    shape_3d: tuple[str | int, ...] | None = None

    def shape_in(self, dim: int) -> tuple[str | int, ...]:
        """The declared shape in dimension ``dim`` (2 or 3)."""
        return self.shape_3d if dim == 3 and self.shape_3d is not None else self.shape


_KEYS = (
    Key("t", ("T",), "s", "always", "time of the sample"),
    Key("q", ("T", "N", "d"), "m", "always", "robot positions (eq. 1)"),
    Key("u", ("T", "N", "d"), "m/s", "always", "commanded velocities (before actuation noise); under a law that "
        "outputs accelerations (herguedas), the commanded accelerations, m/s^2"),
    Key("phase", ("T",), "-", "always", "index of the active phase", np.int64),
    Key("gamma", ("T",), "m^2", "always", "deformation (eq. 4)"),
    Key("s_h", ("T",), "1", "always", "scale of H (eq. 5)"),
    Key("alpha_h", ("T",), "rad", "2D", "angle of H (eq. 6)"),
    Key("rotation", ("T", 3), "rad", "3D", "rotation vector of R_h = H / s_h"),
    Key("s_d", ("T",), "m", "always", "destination team size (eq. 7)"),
    Key("s_q", ("T",), "m", "always", "current team size (eq. 8)"),
    Key("centroid", ("T", "d"), "m", "always", "the team's centroid q_o"),
    Key("H", ("T", "d", "d"), "1", "always", "optimal similarity (eq. 3; Umeyama's in 3D)"),
    Key("distance", ("T", "N", "N"), "m", "always", "inter-robot distances |q_ij|"),
    Key("distance_lower", ("T", "N", "N"), "m", "always",
        "Prop. 3 lower bound s_h |c_ij| - e, e = 2 sqrt(N) sqrt(gamma) (eq. 19)"),
    Key("distance_upper", ("T", "N", "N"), "m", "always", "Prop. 3 upper bound s_h |c_ij| + e (eq. 19)"),
    Key("team_self_intersects", ("T",), "-", "always",
        "1 where the team polygon (the robots in their order, closed; a 3D team projected onto its "
        "best-fit plane) self-intersects: two edges that share no robot have a point in common, "
        "touching included (deformbench.measures), else 0", np.int8),
    Key("render_state", ("T", "S"), "-", "object",
        "qpos and mocap poses (an MSM object's display model: mocap poses only): what a video frame "
        "depends on (`deformbench render`)"),
    Key("floor_force", ("T", 3), "N", "floor", "contact force of the floor on the object"),
    Key("obstacle_contact", ("T",), "-", "obstacles",
        "1 where the object touches an obstacle (a contact of the two that MuJoCo solved at the "
        "sample's step), else 0: the object_obstacle counter of a physics run", np.int8),
    Key("base_contact", ("T",), "-", "bases",
        "1 where two actuated bases' body discs touch (a contact MuJoCo solved at the sample's step), "
        "else 0: the robot_collisions counter of a run on bases", np.int8),
    Key("base_obstacle_contact", ("T",), "-", "bases",
        "1 where an actuated base's body disc touches an obstacle (a contact MuJoCo solved at the "
        "sample's step), else 0: the robot_obstacle counter of a run on bases", np.int8),
    Key("ghost", ("T", "N", "d"), "m", "object", "the desired shape H c_io + q_o shown in the video"),
    Key("theta", ("T", "N"), "rad", "planar physics", "gripper angles (eq. 31)"),
    Key("orientation", ("T", "N", 4), "1", "3D physics",
        "gripper orientations since the rest configuration, unit quaternions w, x, y, z"),
    Key("object", ("T", "V", 3), "m", "object", "object vertex positions (an MSM object's particles, z = 0)"),
    Key("grasp_force", ("T", "N", "d"), "N", "physics", "force each gripper exerts on the object, world frame"),
    Key("grasp_moment", ("T", "N"), "N m", "physics",
        "moment each gripper exerts on the object about its origin: about z in the plane, the "
        "world-frame vector in 3D", shape_3d=("T", "N", 3)),
    Key("grasp_error", ("T", "N"), "m", "physics",
        "largest distance of a gripper's held vertices from their grasp points (position and frame)"),
    Key("strain", ("T", "E"), "1", "physics", "edge stretch relative to rest length"),
    Key("gamma_obj", ("T",), "m^2", "object",
        "gamma_obj: the deformation (eq. 4) of all the object's vertices against its rest shape "
        "(not its start shape), optimal similarity fit; planar objects in the plane, 3D ones in 3D "
        "(deformbench.measures)"),
    Key("gamma_obj_rigid", ("T",), "m^2", "object",
        "gamma_obj with a rotation and translation fit only (scale fixed at 1): gamma_obj + "
        "c_s (s_h - 1)^2 / 2, c_s the rest shape's sum of squared centred vertices"),
    Key("object_self_intersects", ("T",), "-", "object",
        "1 where the object's boundary self-intersects (ring: its vertex loop; rod, cable: the open "
        "polyline; sheet, cloth: the loop of boundary vertices; 3D objects projected onto their "
        "best-fit plane; touching included), else 0", np.int8),
    Key("overstretched", ("T",), "-", "physics",
        "1 where strain or grasp error passed its limit (deformbench.physics.STRAIN_LIMIT, "
        "GRASP_ERROR_LIMIT), else 0", np.int8),
    Key("bending_energy", ("T",), "J", "bending", "bending energy of the rod or cable"),
    Key("sag", ("T",), "m", "3D physics", "how far the lowest vertex hangs below the lowest gripper origin"),
    Key("safety_change", ("T",), "m/s", "safety",
        "max_i |u_i - u_nom,i|: how much the safety filter changed the command"),
    Key("safety_slack", ("T",), "-", "safety",
        "total violation of the distance bounds the filter had to allow, 0 when every bound held "
        "(docs/safety.md)"),
    Key("safety_status", ("T",), "-", "safety",
        "the most severe safety status since the previous sample: 0 ok, 1 active, 2 relaxed, 3 fallback",
        np.int8),
    Key("feedback_scale", ("T",), "1", "force feedback", "the team's scale sigma under force feedback"),
    Key("velocity", ("T", "N", "d"), "m/s", "double integrator",
        "robot velocities v (team.dynamics, docs/dynamics.md)"),
    Key("heading", ("T", "N"), "rad", "unicycle",
        "robot headings th (counter-clockwise from +x); q holds the offset points ahead of the axles"),
    Key("at_limit", ("T",), "-", "dynamics",
        "1 where a limit (max_accel, max_turn_rate, max_wheel_speed) clipped some robot's input in a step "
        "since the previous sample (MuJoCo's actuated bases: where a base motor is at its force or torque limit "
        "at the sample's step), else 0", np.int8),
)

#: Every declared key by name, in declaration order.
KEYS: dict[str, Key] = {k.name: k for k in _KEYS}

#: The physics plants' raw buffers (``raw()`` of deformbench.physics.MujocoPlant and
#: SpatialPlant): a run gathers them per sample beside the keys above and derives the grasp
#: readouts from them after the loop (deformbench.testbed.recording), but timeseries.npz does
#: not hold them. K: the vertices each gripper clamps by a connect (its held vertex first).
RAW: dict[str, Key] = {k.name: k for k in (
    Key("grasp_connect", ("T", "N", "K", 3), "N", "physics", "grasp constraint forces on the clamped vertices"),
    Key("grasp_arm", ("T", "N", "K", 3), "m", "physics", "the clamped vertices minus the gripper origin"),
    Key("grasp_pads", ("T", "N", 10), "-", "physics",
        "each gripper's contact sensor (found, force, torque, position: the net wrench of its jaw pads)"),
    Key("gripper_xpos", ("T", "N", 3), "m", "physics", "the gripper origins"),
    Key("gripper_yaw", ("T", "N"), "rad", "planar physics", "gripper turns since the start"),
)}


#: The arrays of a replay run folder's replay.npz (``deformbench replay``, deformbench.replay):
#: the recording's markers and the simulated cable sampled at the same normalised arc lengths,
#: frame by frame (T the recording's frames, M its markers), and their distances; each is always
#: there.
REPLAY: dict[str, Key] = {k.name: k for k in (
    Key("t", ("T",), "s", "always", "time of the recorded frame, from the first frame's"),
    Key("real_markers", ("T", "M", 3), "m", "always", "the recorded markers"),
    Key("sim_markers", ("T", "M", 3), "m", "always",
        "the simulated cable at each marker's frame-0 normalised arc length"),
    Key("marker_error", ("T", "M"), "m", "always", "each marker's Euclidean distance, simulated to recorded"),
    Key("free_error", ("T",), "m", "always", "the free (not held) markers' mean Euclidean distance"),
    Key("baseline_straight", ("T",), "m", "always",
        "free_error of the straight-segment baseline (deformbench.recordings.baselines.straight)"),
    Key("baseline_rigid", ("T",), "m", "always",
        "free_error of frame 0 carried rigidly by the first held end (baselines.rigid)"),
)}


def declared(name: str) -> Key:
    """The declaration of key ``name``; ValueError naming the declared keys if there is none."""
    try:
        return KEYS[name]
    except KeyError:
        raise ValueError(f"timeseries key {name!r} is not declared in deformbench.timeseries; "
                         f"declared: {', '.join(KEYS)}") from None


def sizes(config) -> dict[str, int]:
    """The symbols of a config's shapes: N, d and, for a physics run, V, E, S and K."""
    return {"N": config.N, "d": config.dim, **config.record_sizes()}


def row_shape(name: str, known: Mapping[str, int]) -> tuple[int, ...]:
    """The shape of one row (T left out) of key ``name`` for the symbols ``known`` (d among
    them); KeyError naming a symbol ``known`` lacks."""
    key = declared(name)
    return tuple(known[n] if isinstance(n, str) else n for n in key.shape_in(known["d"])[1:])


def fit_row(name: str, shape: tuple[int, ...], dtype, known: Mapping[str, int]) -> dict[str, int]:
    """Check a row shape and dtype of key ``name`` against its declaration for the symbols
    ``known`` (d among them); returns the symbols the shape sets that ``known`` lacks (V, E, S
    ...). ValueError naming the key, the shape and the declaration when they differ."""
    key = declared(name)
    want = key.shape_in(known["d"])[1:]
    found: dict[str, int] = {}
    fits = len(shape) == len(want) and np.dtype(dtype) == np.dtype(key.dtype)
    for n, size in zip(want, shape) if fits else ():
        if isinstance(n, str) and n not in known:
            found.setdefault(n, size)
        fits = fits and size == (n if isinstance(n, int) else {**found, **known}[n])
    if not fits:
        raise ValueError(f"timeseries key {name!r}: rows of shape {tuple(shape)} and dtype {np.dtype(dtype).name}, "
                         f"declared {_shape_text(want)} {np.dtype(key.dtype).name} with {dict(known) | found}")
    return found


#: A :data:`WHEN` condition of every dimension -> its 2D and its 3D form.
_BY_DIM = {"always": ("2D", "3D"), "physics": ("planar physics", "3D physics")}


def _named(keys: Iterable[Key], dim: int, when: str) -> list[str]:
    """The names of ``keys`` recorded under ``when`` or its form in dimension ``dim``, in order."""
    return [k.name for k in keys if k.when in (when, _BY_DIM[when][dim - 2])]


def team_keys(dim: int) -> list[str]:
    """The keys every run of a team of dimension ``dim`` records (the recorder's own), in
    declaration order."""
    return _named(_KEYS, dim, "always")


def raw_keys(dim: int) -> tuple[str, ...]:
    """The :data:`RAW` buffers a physics plant of dimension ``dim`` gathers, in declaration order."""
    return tuple(_named(RAW.values(), dim, "physics"))


def robot_values(config) -> int:
    """Numbers per robot in one sample of a run of ``config`` beyond the team's own keys
    (:func:`team_keys`): every recorded key and :data:`RAW` buffer whose rows have one N axis
    adds the product of its other axes (the recording's memory estimate multiplies this by N)."""
    known, team = sizes(config), set(team_keys(config.dim))
    total = 0
    for key in (*_KEYS, *RAW.values()):
        row = key.shape_in(config.dim)[1:]
        if key.name not in team and WHEN[key.when][1](config) and row.count("N") == 1:
            total += math.prod(known[n] if isinstance(n, str) else n for n in row if n != "N")
    return total


def recorded(config) -> list[str]:
    """The keys a run of ``config`` records, in declaration order."""
    return [k.name for k in _KEYS if WHEN[k.when][1](config)]


def shapes(config, keys: Iterable[str] | None = None) -> dict[str, tuple]:
    """{key: shape} of the keys a run of ``config`` records (only those of ``keys`` when given),
    in declaration order; None in a shape is the samples axis T (as
    :func:`deformbench.rundir.check_arrays` takes it)."""
    known = sizes(config)
    wanted = None if keys is None else set(keys)
    return {name: (None, *row_shape(name, known)) for name in recorded(config)
            if wanted is None or name in wanted}


def _shape_text(shape: tuple[str | int, ...]) -> str:
    return "(" + ", ".join(map(str, shape)) + (",)" if len(shape) == 1 else ")")


def _cell(text: str) -> str:
    """``text`` as a markdown table cell: its bars (|q_ij|) escaped."""
    return text.replace("|", r"\|")


def markdown() -> str:
    """The table of recorded arrays (key, shape, dtype, unit, when, description), markdown."""
    lines = ["| key | shape | dtype | unit | recorded | description |",
             "| --- | --- | --- | --- | --- | --- |"]
    for k in _KEYS:
        shape = _shape_text(k.shape) + ("" if k.shape_3d is None else f"; 3D: {_shape_text(k.shape_3d)}")
        lines.append(f"| `{k.name}` | {shape} | {np.dtype(k.dtype).name} | {k.unit} | {WHEN[k.when][0]} "
                     f"| {_cell(k.description)} |")
    legend = ("T samples, N robots, d the team's dimension (2 or 3), V object vertices, E object "
              "edges, S the numbers of one render state. Unit 1: none; -: an index, a flag or mixed units.")
    return "\n".join(lines) + "\n\n" + legend + "\n"


BEGIN, END = "<!-- timeseries:begin -->", "<!-- timeseries:end -->"


def write_markdown(path: str | Path) -> bool:
    """Replace what lies between the markers BEGIN and END in the file ``path`` with
    :func:`markdown`; returns whether the file changed. ValueError when the file does not hold
    each marker once, BEGIN first."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"{path} must hold {BEGIN} and then {END}, once each, around the table of recorded arrays")
    head, rest = text.split(BEGIN)
    tail = rest.split(END)[1]
    new = f"{head}{BEGIN}\n{markdown()}{END}{tail}"
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text

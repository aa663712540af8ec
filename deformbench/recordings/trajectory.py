"""Gripper pose trajectories: recorded (or planned) absolute poses that drive grippers instead of
velocity commands (``team.trajectory: FILE``, docs/recordings.md "Driving grippers by pose").

A :class:`PoseTrajectory` holds N grippers' poses at T sample times: positions (T, N, 3) m and
optionally rotations (T, N, 3, 3), each gripper's rotation since the scene's rest configuration
(where every gripper is world-aligned). :meth:`PoseTrajectory.at` gives the pose at any times:
linear in position, normalised-linear in the quaternion (the shorter way round), the first
sample before the first time and the last after the last (held).

The file (.npz, no pickles): ``t`` (T,) s, strictly increasing; ``position`` (T, N, 3) m;
optionally ``rotation`` (T, N, 3, 3), proper rotations (orthonormal within
:data:`ORTHONORMAL`, det +1). Without ``rotation`` the grippers keep their start orientations.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deformbench import quaternion, rundir
from deformbench.errors import RecordingError

__all__ = ["KEYS", "ORTHONORMAL", "PoseTrajectory", "read", "write"]

#: The arrays a trajectory file may hold.
KEYS = ("t", "position", "rotation")
#: How far R^T R may be from the identity (largest entry) for a rotation of a trajectory.
ORTHONORMAL = 1e-6


@dataclass(frozen=True, eq=False)
class PoseTrajectory:
    """N grippers' poses at T times, checked when made.

    Args:
        t: (T,) s, strictly increasing, T >= 1.
        position: (T, N, 3) m.
        rotation: (T, N, 3, 3) proper rotations, or None (the orientations are not driven).
        source: where it came from, the prefix of every error about it.
    """

    t: np.ndarray
    position: np.ndarray
    rotation: np.ndarray | None
    source: str

    def __post_init__(self):
        object.__setattr__(self, "t", _readonly(self.t))
        object.__setattr__(self, "position", _readonly(self.position))
        if self.rotation is not None:
            object.__setattr__(self, "rotation", _readonly(self.rotation))
        self._check()
        quats = None if self.rotation is None else _quaternions(self.rotation)
        object.__setattr__(self, "_quats", quats)

    @property
    def N(self) -> int:
        """The number of grippers."""
        return self.position.shape[1]

    def _fail(self, problem: str) -> RecordingError:
        return RecordingError(f"{self.source}: {problem}")

    def _check(self) -> None:
        t, p, R = self.t, self.position, self.rotation
        if t.ndim != 1 or len(t) < 1:
            raise self._fail(f"t must be (T,) seconds with T >= 1, got shape {t.shape}")
        if p.ndim != 3 or p.shape[0] != len(t) or p.shape[2] != 3:
            raise self._fail(f"position must be ({len(t)}, N, 3) metres (one row per time, N grippers), "
                             f"got shape {p.shape}")
        if not (np.isfinite(t).all() and np.isfinite(p).all()):
            raise self._fail("t and position must be finite numbers")
        if (np.diff(t) <= 0).any():
            i = int(np.argmax(np.diff(t) <= 0))
            raise self._fail(f"t must be strictly increasing: t[{i + 1}] = {t[i + 1]:g} s after t[{i}] = {t[i]:g} s")
        if R is None:
            return
        if R.shape != (*p.shape[:2], 3, 3):
            raise self._fail(f"rotation must be {(*p.shape[:2], 3, 3)} (a 3 x 3 matrix per time and gripper), "
                             f"got shape {R.shape}")
        if not np.isfinite(R).all():
            raise self._fail("rotation must be finite numbers")
        off = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-1, -2))
        bad = np.argwhere((off > ORTHONORMAL) | (np.linalg.det(R) < 0))
        if len(bad):
            k, i = bad[0]
            raise self._fail(f"rotation[{k}, {i}] is not a proper rotation (orthonormal within {ORTHONORMAL:g}, "
                             f"det +1): {R[k, i].tolist()}")

    def check_run(self, robots: int, duration: float) -> None:
        """RecordingError unless the trajectory drives ``robots`` grippers from t = 0 to
        ``duration`` s (its first time <= 0 and its last >= duration)."""
        if self.N != robots:
            raise self._fail(f"it holds poses of {self.N} grippers, the team has {robots}: give one "
                             "position column per robot, in team order")
        if self.t[0] > 0.0 or self.t[-1] < duration - 1e-9:
            raise self._fail(f"its times {self.t[0]:g} .. {self.t[-1]:g} s do not cover the run, 0 .. {duration:g} s: "
                             "give poses from t = 0 (or before) to the duration (or after), or shorten it")

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The poses at ``times`` (n,) s: positions (n, N, 3) m and unit quaternions (n, N, 4)
        (w, x, y, z), or None without rotations. Linear in position, normalised-linear in the
        quaternion, held before the first and after the last sample."""
        t = self.t
        times = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
        k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, max(len(t) - 2, 0))
        if len(t) == 1:
            w = np.zeros(len(times))
        else:
            w = (times - t[k]) / (t[k + 1] - t[k])
        j = np.minimum(k + 1, len(t) - 1)
        a = w[:, None, None]
        position = (1.0 - a) * self.position[k] + a * self.position[j]
        if self._quats is None:
            return position, None
        q = (1.0 - a) * self._quats[k] + a * self._quats[j]
        return position, q / np.linalg.norm(q, axis=-1, keepdims=True)


def _quaternions(R: np.ndarray) -> np.ndarray:
    """(T, N, 4) unit quaternions of rotations ``R`` (T, N, 3, 3), each gripper's signs made
    continuous in time (consecutive ones have a positive dot product: interpolation goes the
    shorter way)."""
    T, N = R.shape[:2]
    q = np.array([[quaternion.from_matrix(R[k, i]) for i in range(N)] for k in range(T)]).reshape(T, N, 4)
    flip = np.einsum("tni,tni->tn", q[1:], q[:-1]) < 0
    sign = np.concatenate([np.ones((1, N)), np.cumprod(np.where(flip, -1.0, 1.0), axis=0)])
    return q * sign[..., None]


def _readonly(values) -> np.ndarray:
    out = np.array(values, dtype=np.float64)
    out.flags.writeable = False
    return out


def read(path: str | Path) -> PoseTrajectory:
    """The trajectory in the .npz file ``path`` (see the module docstring), checked."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read it: {exc.strerror}") from None
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: not a readable .npz of arrays ({exc}): a trajectory file holds t, "
                             "position and optionally rotation") from None
    unknown = sorted(set(arrays) - set(KEYS))
    if unknown or not {"t", "position"} <= set(arrays):
        raise RecordingError(f"{path}: a trajectory file holds t (T,), position (T, N, 3) and optionally rotation "
                             f"(T, N, 3, 3); this one has {', '.join(sorted(arrays)) or 'no arrays'}")
    for key, value in arrays.items():
        if value.dtype.kind not in "iuf":
            raise RecordingError(f"{path}: the array {key} holds {value.dtype} values, not numbers")
    return PoseTrajectory(t=arrays["t"], position=arrays["position"], rotation=arrays.get("rotation"),
                          source=str(path))


def write(trajectory: PoseTrajectory, path: str | Path) -> None:
    """Write ``trajectory`` to the .npz file ``path`` atomically; :func:`read` gives it back."""
    arrays = {"t": trajectory.t, "position": trajectory.position}
    if trajectory.rotation is not None:
        arrays["rotation"] = trajectory.rotation
    rundir.write_npz(Path(path), arrays)

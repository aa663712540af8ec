"""Driving 3D mocap grippers by pose (team.trajectory): the grippers take the trajectory's poses
at every step, the file is checked against the team and the run, errors name the key and file."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, quaternion, runner
from deformbench.recordings import trajectory
from deformbench.recordings.geometry import tangent_frames
from deformbench.recordings.trajectory import PoseTrajectory
from tests.support import invalid

DURATION = 0.2


def experiment(track: str, **team) -> dict:
    """A 0.4 m, 11-vertex cable held at its ends by two mocap grippers driven by ``track``."""
    return {"name": "pose", "simulator": "mujoco", "duration": DURATION, "dt": 0.002, "control_dt": 0.01,
            "team": {"shape": {"points": [[-1, 0, 0], [1, 0, 0]]}, "trajectory": track, **team},
            "controller": {"law": "deformation", "gain": 1.0},
            "object": {"kind": "cable", "length": 0.4, "vertices": 11, "mass": 0.05, "young": 1e6},
            "record": {"every": 0.01}}


def moving(times: np.ndarray) -> PoseTrajectory:
    """Two grippers that start at the cable's ends (x = -+0.2 m, z = 0.305 m) and move apart and
    up while turning about z: end 0's tangent frame turns by 0.6 rad/s, end 1's by -0.6 rad/s."""
    t = times[:, None]
    position = np.stack([np.column_stack([-0.2 - 0.05 * times, 0.0 * times, 0.305 + 0.1 * times]),
                         np.column_stack([0.2 + 0.05 * times, 0.02 * times, 0.305 + 0.1 * times])], axis=1)
    angle = np.concatenate([0.6 * t, -0.6 * t], axis=1)  # (T, 2)
    tangent = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=-1)
    return PoseTrajectory(t=times, position=position, rotation=tangent_frames(tangent), source="moving")


@pytest.fixture(scope="module")
def driven(tmp_path_factory):
    """The run of the cable driven by :func:`moving` sampled every 30 ms (not a multiple of the step)."""
    path = tmp_path_factory.mktemp("pose") / "track.npz"
    track = moving(np.arange(0.0, DURATION + 0.03, 0.03))
    trajectory.write(track, path)
    return track, runner.execute(config.validate(experiment(str(path))))


def test_gripper_positions_are_the_trajectory_at_every_sample(driven):
    """Every recorded gripper position is the trajectory's (linear between its samples) to 1e-12 m."""
    track, run = driven
    position, _ = track.at(run.data["t"])
    assert run.status == "completed" and len(run.data["t"]) == 21
    np.testing.assert_allclose(run.data["q"], position, rtol=0, atol=1e-12)


def test_gripper_orientations_are_the_trajectory_and_orthonormal(driven):
    """The recorded orientations are unit quaternions equal (up to sign) to the trajectory's,
    and at the trajectory's own sample times their matrices are its rotations to 1e-12."""
    track, run = driven
    q = run.data["orientation"]
    _, expected = track.at(run.data["t"])
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-12
    np.testing.assert_allclose(np.abs(np.einsum("tni,tni->tn", q, expected)), 1.0, rtol=0, atol=1e-12)
    on_sample = np.isclose(run.data["t"][:, None], track.t[None]).any(axis=1)  # t = 0, 0.03 ... 0.18: 0.09
    R = quaternion.to_matrix(q[on_sample])
    np.testing.assert_allclose(R, track.rotation[np.isin(np.round(track.t, 9), np.round(run.data["t"], 9))],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)


def test_trajectory_is_held_after_its_last_sample():
    """Past the last sample the pose stays the last one; between samples it is linear."""
    track = moving(np.array([0.0, 0.1]))
    position, quats = track.at(np.array([0.05, 0.1, 0.5]))
    np.testing.assert_allclose(position[0], (track.position[0] + track.position[1]) / 2, atol=1e-15)
    np.testing.assert_array_equal(position[1], position[2])
    np.testing.assert_array_equal(quats[1], quats[2])


def test_config_keeps_the_trajectory_path_absolute(tmp_path, monkeypatch):
    """A relative team.trajectory is read from the working directory and kept absolute."""
    monkeypatch.chdir(tmp_path)
    trajectory.write(moving(np.array([0.0, 1.0])), tmp_path / "track.npz")
    cfg = config.validate(experiment("track.npz"))
    assert cfg.team.trajectory == str(tmp_path / "track.npz")
    assert cfg.scene_spec().trajectory.N == 2


def test_trajectory_of_the_wrong_team_size_names_key_and_file(tmp_path):
    track = moving(np.array([0.0, 1.0]))
    path = tmp_path / "three.npz"
    trajectory.write(PoseTrajectory(t=track.t, position=np.concatenate([track.position, track.position[:, :1]], 1),
                                    rotation=None, source="x"), path)
    message = invalid(experiment(str(path)))
    assert "team.trajectory" in message and str(path) in message
    assert "poses of 3 grippers, the team has 2" in message


def test_trajectory_that_ends_before_the_run_names_key_and_file(tmp_path):
    path = tmp_path / "short.npz"
    trajectory.write(moving(np.array([0.0, 0.1])), path)
    message = invalid(experiment(str(path)))
    assert "team.trajectory" in message and str(path) in message
    assert "do not cover the run, 0 .. 0.2 s" in message


def test_trajectory_of_the_wrong_shape_names_key_and_file(tmp_path):
    path = tmp_path / "flat.npz"
    np.savez(path, t=np.array([0.0, 1.0]), position=np.zeros((2, 3)))
    message = invalid(experiment(str(path)))
    assert "team.trajectory" in message and str(path) in message
    assert "position must be (2, N, 3) metres" in message


def test_missing_trajectory_file_names_key_and_file(tmp_path):
    message = invalid(experiment(str(tmp_path / "none.npz")))
    assert "team.trajectory" in message and "none.npz: cannot read it" in message


def test_trajectory_with_an_unknown_array_is_refused(tmp_path):
    path = tmp_path / "extra.npz"
    np.savez(path, t=np.array([0.0, 1.0]), position=np.zeros((2, 2, 3)), speed=np.zeros(2))
    assert "this one has position, speed, t" in invalid(experiment(str(path)))


def test_rotation_that_is_not_proper_is_refused():
    track = moving(np.array([0.0, 1.0]))
    bad = track.rotation.copy()
    bad[1, 0] *= -1.0
    with pytest.raises(ValueError, match=r"rotation\[1, 0\] is not a proper rotation"):
        PoseTrajectory(t=track.t, position=track.position, rotation=bad, source="bad")


def test_trajectory_needs_mocap_grippers(tmp_path):
    path = tmp_path / "track.npz"
    trajectory.write(moving(np.array([0.0, 1.0])), path)
    message = invalid(experiment(str(path)) | {"grippers": {"actuation": "position"}})
    assert "team.trajectory" in message and "grippers.actuation: mocap" in message

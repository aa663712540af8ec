"""The runner: shipped experiments against the paper's claims, the run folder, faults, determinism."""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from deformbench import config, figures, rundir, runner, signals, simulate
from deformbench.errors import Status
from deformbench.recorder import Recorder
from tests.support import shortened

REPO = Path(__file__).resolve().parent.parent
EXPERIMENTS = REPO / "experiments"
FILES = ["config.yaml", "figure.png", "summary.json", "timeseries.npz"]
#: The one run of ``runs`` that draws figure.png (drawing is most of a short run's time);
#: test_every_kinematic_experiment_draws_its_figure (slow) draws the others' from their data.
FIGURED = "paper_fig3_pentagon"
#: The runs whose trajectories the tests below check against the paper, at half their duration;
#: the others are held only to the run-folder contract, which a tenth of theirs shows as well.
CLAIMED = {"paper_fig3_pentagon", "paper_fig3_pentagon_noiseless", "kinematic_rotate", "kinematic_track",
           "kinematic_transport"}


def png_size(png: bytes) -> tuple[int, int]:
    """(width, height) of a PNG, after checking its signature."""
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", png[16:24])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every shipped kinematic experiment, the CLAIMED ones at half their duration and the others
    at a tenth: name -> (config, outcome, timeseries, folder); only FIGURED's folder has a
    figure.png. The physics experiments have tests of their own (test_testbed.py)."""
    out = {}
    for path in sorted(EXPERIMENTS.glob("*.yaml")):
        cfg = shortened(path.stem)
        if path.stem not in CLAIMED:  # a tenth, ending on a recorded sample as the shipped durations do
            every = cfg.record.every
            cfg = shortened(path.stem, 0.1, [f"duration={round(math.ceil(cfg.duration / 5 / every) * every, 9)!r}"])
        if cfg.simulator != "kinematic":
            continue
        folder = tmp_path_factory.mktemp(path.stem) / "run"
        outcome = runner.run(cfg, folder, figure=path.stem == FIGURED)
        out[path.stem] = (cfg, outcome, rundir.read_timeseries(folder), folder)
    return out


def k_f1(cfg) -> float:
    """The tracking rate gain |c_0o|^2 / c_s of Prop. 6."""
    s = cfg.team.shape.geometry
    return cfg.controller.gain * float(np.sum(s.c_io[0] ** 2)) / s.c_s


def in_phase(ts, i):
    return ts["phase"] == i


def test_run_folder_contract(runs):
    for name, (cfg, outcome, ts, folder) in runs.items():
        assert outcome.status == Status.COMPLETED
        # no temporary files left behind
        assert sorted(os.listdir(folder)) == [f for f in FILES if name == FIGURED or f != "figure.png"]
        T, N, d = cfg.samples, cfg.N, cfg.dim
        angle = {"alpha_h": (T,)} if d == 2 else {"rotation": (T, 3)}  # 3D: the rotation vector of R_h
        shapes = {"t": (T,), "q": (T, N, d), "u": (T, N, d), "phase": (T,), "gamma": (T,), "s_h": (T,),
                  **angle, "s_d": (T,), "s_q": (T,), "centroid": (T, d), "H": (T, d, d),
                  "distance": (T, N, N), "distance_lower": (T, N, N), "distance_upper": (T, N, N),
                  "team_self_intersects": (T,)}
        if cfg.holds_object:  # an MSM object: its particles, the ghosts and the display model's states
            V, S = cfg.object.vertex_count, cfg.render_state_size()
            shapes |= {"object": (T, V, 3), "ghost": (T, N, d), "render_state": (T, S), "gamma_obj": (T,),
                       "gamma_obj_rigid": (T,), "object_self_intersects": (T,)}
        if cfg.team.model == "unicycle":  # robots with dynamics (docs/dynamics.md): headings and the limit flag
            shapes |= {"heading": (T, N), "at_limit": (T,)}
        if cfg.team.model == "double_integrator":  # velocities and the limit flag
            shapes |= {"velocity": (T, N, d), "at_limit": (T,)}
        if cfg.safety is not None:  # what the filter did (docs/safety.md)
            shapes |= {"safety_change": (T,), "safety_slack": (T,), "safety_status": (T,)}
        assert {k: v.shape for k, v in ts.items()} == shapes
        assert ts["phase"].dtype == np.int64 and all(np.isfinite(v).all() for v in ts.values())
        np.testing.assert_allclose(ts["t"], np.arange(T) * cfg.record.every, rtol=0, atol=1e-9)
        summary = json.loads((folder / "summary.json").read_text())
        assert summary == json.loads(json.dumps(outcome.summary))
        assert summary["status"] == "completed" and summary["samples"] == T
        assert summary["seed"] == cfg.seed and summary["version"] == runner.__version__
        assert summary["bound_violations"] == 0  # Prop. 3 holds at every sample
        assert summary["gamma_final"] == ts["gamma"][-1] and summary["t_final"] == cfg.duration
        again = config.load(folder / "config.yaml")
        assert again.model_dump() == cfg.model_dump()
    assert png_size((runs[FIGURED][3] / "figure.png").read_bytes()) == figure_size(runs[FIGURED][0])


def figure_size(cfg) -> tuple[int, int]:
    """figure.png's pixels: an object adds the row of snapshots above the main rows."""
    return (1600, 1306) if cfg.holds_object else (1600, 950)


@pytest.mark.slow  # test_run_folder_contract checks FIGURED's figure.png, written by the run
def test_every_kinematic_experiment_draws_its_figure(runs):
    for cfg, outcome, ts, _ in runs.values():
        assert png_size(figures.png(ts, cfg, outcome.status)) == figure_size(cfg)


def test_metrics_agree_with_the_data(runs):
    cfg, outcome, ts, _ = runs["paper_fig3_pentagon_noiseless"]
    g = ts["gamma"]
    assert outcome.summary["time_to_1pct"] == ts["t"][np.flatnonzero(g <= 0.01 * g[0])[0]]
    steps = np.linalg.norm(np.diff(ts["q"], axis=0), axis=-1)
    assert math.isclose(outcome.summary["path_length"], steps.sum(), rel_tol=1e-12)
    d, lo, hi = ts["distance"], ts["distance_lower"], ts["distance_upper"]
    assert np.all(d >= lo - 1e-12) and np.all(d <= hi + 1e-12)


def test_fig3_noiseless_s1_sets_the_size_without_rotating(runs):
    """S1 (Sec. V-B): alpha_h constant (Prop. 4); s_h -> s_1 at rate k_f1, exactly under Euler."""
    cfg, _, ts, _ = runs["paper_fig3_pentagon_noiseless"]
    s_1 = cfg.phases[0].s_1
    np.testing.assert_allclose(ts["alpha_h"], ts["alpha_h"][0], rtol=0, atol=1e-12)
    k = np.round(ts["t"] / cfg.dt)
    predicted = s_1 + (ts["s_h"][0] - s_1) * (1.0 - k_f1(cfg) * cfg.dt) ** k
    np.testing.assert_allclose(ts["s_h"], predicted, rtol=1e-10)
    assert abs(ts["s_d"][-1] - 1.0) < 0.04  # half the run: e^-3 of the initial 0.6 m gap
    assert ts["gamma"][-1] < 1e-3 * ts["gamma"][0]


def test_fig3_noisy_keeps_gamma_low_and_the_size_near_1m(runs):
    """Sec. VI: despite noise and the velocity bias, gamma stays low and s_d near s_1 = 1 m."""
    cfg, outcome, ts, _ = runs["paper_fig3_pentagon"]
    assert cfg.noise.measurement_std > 0 and cfg.noise.actuation_std > 0 and cfg.noise.bias.robot == 2
    late = ts["t"] >= cfg.duration / 2
    assert ts["gamma"][late].max() < 0.01 * ts["gamma"][0]
    assert abs(ts["s_d"][-1] - 1.0) < 0.06
    assert outcome.summary["centroid_drift"] > 0.1  # the biased robot drags the team


def test_rotate_s1_then_s2(runs):
    """S1 keeps alpha_h; S2 turns alpha_h to 90 degrees at (nearly, under Euler) constant s_h.

    S2: d(alpha_h)/dt = -gain k_r |c_0o|^2 / c_s (alpha_1 - alpha_h), an exponential approach.
    """
    cfg, _, ts, _ = runs["kinematic_rotate"]
    s1, s2 = in_phase(ts, 0), in_phase(ts, 1)
    np.testing.assert_allclose(ts["alpha_h"][s1], ts["alpha_h"][0], rtol=0, atol=1e-12)
    rows = np.flatnonzero(s2)
    error = cfg.phases[1].angle - ts["alpha_h"][rows]
    rate = -k_f1(cfg) * cfg.phases[1].k_r
    elapsed = ts["t"][rows] - ts["t"][rows[0]]
    np.testing.assert_allclose(error, error[0] * np.exp(-rate * elapsed), rtol=2e-2, atol=1e-9)
    start = ts["s_h"][rows[0]]
    # each Euler step of the rotation scales H by sqrt(1 + (omega dt)^2): a small growth only
    assert np.all(np.abs(ts["s_h"][s2] / start - 1.0) < 2e-2)


def test_track_follows_prop6_exactly(runs):
    """Prop. 6: H - H_1 shrinks by (1 - k_f1 dt) every Euler step, in each phase."""
    cfg, _, ts, _ = runs["kinematic_track"]
    rate = 1.0 - k_f1(cfg) * cfg.dt
    for i, phase in enumerate(cfg.phases):
        rows = np.flatnonzero(in_phase(ts, i))
        H1 = phase.s_1 * np.array([[math.cos(phase.angle), -math.sin(phase.angle)],
                                   [math.sin(phase.angle), math.cos(phase.angle)]])
        k = np.round((ts["t"][rows] - ts["t"][rows[0]]) / cfg.dt)[:, None, None]
        predicted = H1 + (ts["H"][rows[0]] - H1) * rate**k
        np.testing.assert_allclose(ts["H"][rows], predicted, rtol=0, atol=1e-10)


def test_transport_moves_the_centroid_without_changing_h(runs):
    """Standard law + common velocity: H constant (Prop. 2), centroid at v, gamma *= (1 - k dt)^2."""
    cfg, _, ts, _ = runs["kinematic_transport"]
    move = np.flatnonzero(in_phase(ts, 1))
    v = np.array(cfg.phases[1].centroid_velocity)
    np.testing.assert_allclose(ts["H"][move], np.broadcast_to(ts["H"][move[0]], (len(move), 2, 2)),
                               rtol=0, atol=1e-12)
    dt = ts["t"][move] - ts["t"][move[0]]
    np.testing.assert_allclose(ts["centroid"][move], ts["centroid"][move[0]] + dt[:, None] * v, atol=1e-12)
    g = ts["gamma"][move]
    per_sample = (1.0 - cfg.controller.gain * cfg.dt) ** (2 * cfg.record_every)
    np.testing.assert_allclose(g[1:], g[:-1] * per_sample, rtol=1e-6, atol=1e-28)
    spin = np.flatnonzero(in_phase(ts, 2))
    rate = np.diff(np.unwrap(ts["alpha_h"][spin])) / np.diff(ts["t"][spin])
    np.testing.assert_allclose(rate, math.radians(cfg.phases[2].rate_deg_s), rtol=1e-3)
    assert np.all(np.abs(ts["s_h"][spin] / ts["s_h"][spin[0]] - 1.0) < 1e-3)
    assert np.linalg.norm(ts["u"], axis=-1).max() <= cfg.team.max_speed + 1e-12


def test_runner_matches_the_kinematic_simulator(runs):
    """The runner's loop is kinematic.simulate's: same controller, start and noise, same q."""
    cfg, _, ts, _ = runs["paper_fig3_pentagon"]
    noise_rng = np.random.default_rng(np.random.SeedSequence(cfg.seed).spawn(2)[1])
    traj = simulate(runner.build_controller(cfg), np.array(cfg.team.initial.points), dt=cfg.dt,
                    duration=cfg.duration, noise=runner.build_noise(cfg), seed=noise_rng,
                    record_every=cfg.record_every)
    np.testing.assert_array_equal(traj.q, ts["q"])
    np.testing.assert_array_equal(traj.u, ts["u"])


def digest(folder: Path) -> str:
    return hashlib.sha256((folder / "timeseries.npz").read_bytes()).hexdigest()


def test_same_config_and_seed_give_identical_files(tmp_path):
    cfg = shortened("kinematic_track", 0.1, ["noise.measurement_std=0.01", "noise.actuation_std=0.02"])
    a, b, c, other = (tmp_path / name for name in "abcd")
    runner.run(cfg, a, figure=False)  # the data is compared, not the figure
    runner.run(cfg, b, figure=False)
    runner.run(config.load(a / "config.yaml"), c, figure=False)
    assert digest(a) == digest(b) == digest(c)
    runner.run(config.load(a / "config.yaml", seed=cfg.seed + 1), other, figure=False)
    q = [rundir.read_timeseries(f)["q"] for f in (a, other)]
    assert not np.array_equal(*q)  # another seed: another random start and other noise


def test_diverged_run_keeps_its_data(tmp_path):
    cfg = shortened("paper_fig3_pentagon_noiseless", 1.0,
                    ["controller.gain=1000", "control_dt=0.1", "record.every=0.1"])
    folder = tmp_path / "run"
    outcome = runner.run(cfg, folder)
    assert outcome.status == Status.DIVERGED
    assert outcome.message == ("diverged: robot positions left the bound: mean |coordinate| 4.02e+07 m "
                               "> 1e+06 m at step 40 (t = 0.4 s)")
    ts = rundir.read_timeseries(folder)
    assert len(ts["t"]) == 4 and np.isfinite(ts["q"]).all()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "diverged" and summary["samples"] == 4
    assert (folder / "figure.png").stat().st_size > 10_000


# SIGTERM's 143 in the slow step: the same gate, another exit status
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130),
                                          pytest.param(signal.SIGTERM, 143, marks=pytest.mark.slow)])
def test_signal_before_the_first_step_still_writes_a_valid_folder(tmp_path, signum, code):
    stop = signals.Stop()
    stop.handler(signum, None)
    folder = tmp_path / "run"
    outcome = runner.run(shortened("kinematic_rotate", 0.05), folder, stop=stop)
    assert (outcome.status, stop.exit_status) == ("interrupted", code)
    assert outcome.message == f"interrupted by {signal.Signals(signum).name} at step 0 (t = 0 s)"
    assert sorted(os.listdir(folder)) == FILES
    assert rundir.read_timeseries(folder)["q"].shape == (0, 4, 2)
    assert outcome.summary["samples"] == 0 and outcome.summary["gamma_final"] is None


def test_existing_folder_needs_force(tmp_path):
    cfg = shortened("kinematic_rotate", 0.05)
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(rundir.RunFolderError, match="exists and is not empty: pass --force"):
        runner.run(cfg, folder)
    assert os.listdir(folder) == ["notes.txt"]
    runner.run(cfg, folder, force=True, figure=False)
    first = digest(folder)
    runner.run(cfg, folder, force=True)  # draws figure.png into the reused folder
    assert sorted(os.listdir(folder)) == sorted([*FILES, "notes.txt"]) and digest(folder) == first
    with pytest.raises(rundir.RunFolderError, match="exists and is not a folder"):
        runner.run(cfg, folder / "notes.txt")


def test_writes_are_atomic(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    target.write_text("old")

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(rundir.os, "replace", fail)
    with pytest.raises(rundir.RunFolderError, match=r"^cannot write .*summary.json: disk full$"):
        rundir.write_json(target, {"status": "completed"})
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["summary.json"]


def test_progress_bar_on_request(tmp_path, capsys):
    runner.run(shortened("kinematic_rotate", 0.05), tmp_path / "quiet", figure=False)
    assert capsys.readouterr().err == ""
    runner.run(shortened("kinematic_rotate", 0.05), tmp_path / "bar", figure=False, progress=True)
    assert "kinematic_rotate:" in capsys.readouterr().err


def test_recorder_takes_extra_keys():
    rec = Recorder(capacity=3, n=2)
    theta = rec.add("theta", (2,))
    for k in range(2):
        row = rec.append(0.1 * k, np.full((2, 2), k), np.zeros((2, 2)), phase=0)
        theta[row] = [k, -k]
    assert rec.rows == 2 and rec["theta"].tolist() == [[0, 0], [1, -1]]
    assert np.isnan(theta[2]).all()  # an unfilled row is visible
    rec.append(0.2, np.zeros((2, 2)), np.zeros((2, 2)), phase=1)
    with pytest.raises(IndexError, match="full"):
        rec.append(0.3, np.zeros((2, 2)), np.zeros((2, 2)), phase=1)
    with pytest.raises(ValueError, match="'theta' exists already"):
        rec.add("theta", (2,))
    assert list(rec.data())[:4] == ["t", "q", "u", "phase"] and "theta" in rec.data()


@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_a_run_cleanly(tmp_path, signum, code):
    folder = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "deformbench", "run", str(EXPERIMENTS / "paper_fig3_pentagon_noiseless.yaml"),
         "--out", str(folder), "--quiet", "--set", "duration=1000", "--set", "dt=0.001",
         "--set", "record.every=0.1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not (folder / "config.yaml").exists():  # written once the handlers are installed
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    name = signal.Signals(signum).name
    assert out.strip() == str(folder)
    assert err.startswith(f"deformbench: interrupted by {name} at step ") and "Traceback" not in err
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["message"].startswith(f"interrupted by {name}")
    ts = rundir.read_timeseries(folder)
    assert 0 < len(ts["t"]) == summary["samples"] < 10001
    assert np.all(np.diff(ts["t"]) > 0) and np.isfinite(ts["q"]).all()
    assert sorted(os.listdir(folder)) == FILES

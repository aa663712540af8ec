"""Shared helpers: random team configurations for the property tests, and the grouping that
builds each shared fixture once under pytest-xdist."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"

settings.register_profile(
    "deformbench", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("deformbench")


def random_rotation(rng: np.random.Generator, dim: int) -> np.ndarray:
    """A uniformly random proper rotation, (dim, dim)."""
    Q, R = np.linalg.qr(rng.normal(size=(dim, dim)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_team(rng: np.random.Generator, n: int, dim: int = 2, spread: float = 1.0) -> np.ndarray:
    """(n, dim) points, scattered with a random offset."""
    return rng.normal(size=(n, dim)) * spread + rng.uniform(-5, 5, size=dim)


def random_similarity_image(rng, c, *, scale_range=(0.1, 10.0)):
    """(q, s, R, t): q = s R c + t for a random proper similarity."""
    dim = c.shape[1]
    s = rng.uniform(*scale_range)
    R = random_rotation(rng, dim)
    t = rng.uniform(-10, 10, size=dim)
    return c @ (s * R).T + t, s, R, t


def team_file(*, duration: float = 2.0, sides: int = 5, noise: str | None = None,
              record: float | None = None) -> str:
    """YAML text of a small kinematic experiment: a regular ``sides``-gon team from a random
    start, dt = 0.01 s; ``noise`` a YAML mapping for the noise section, ``record`` record.every."""
    text = (f"duration: {duration}\ndt: 0.01\nteam:\n  shape: {{polygon: {{sides: {sides}}}}}\n"
            "  initial: {random: {spread: 2.0}}\n")
    if noise is not None:
        text += f"noise: {noise}\n"
    if record is not None:
        text += f"record: {{every: {record}}}\n"
    return text


def write(tmp_path: Path, text: str, name: str = "exp.yaml") -> Path:
    """An experiment file ``name`` holding ``text`` in ``tmp_path``."""
    path = tmp_path / name
    path.write_text(text)
    return path


def shortened(name: str, factor: float = 0.5, sets=()):
    """A shipped experiment with its duration and phase end times scaled by ``factor``.

    ``sets`` are ``--set`` expressions applied after the scaling.
    """
    from deformbench import config

    raw = config.scale_times(config.read(EXPERIMENTS / f"{name}.yaml"), factor)
    raw.setdefault("name", name)
    return config.validate(raw, name, [config.overrides.parse(s) for s in sets])


@pytest.fixture
def rng(request):
    """A Generator seeded from the test's name: the same draws in every process and session
    (Python's hash() of a str changes with each process), different ones for each test."""
    return np.random.default_rng(zlib.crc32(request.node.name.encode()))


def pytest_collection_modifyitems(items):
    """Under ``-n 2 --dist loadgroup`` (pyproject's addopts), put the tests that use one of this
    suite's module- or session-scoped fixtures (e.g. test_runner.py's ``runs``) in one xdist group,
    so that fixture is built by one worker only instead of by each worker that gets such a test."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        shared = sorted(f"{defs[-1].baseid}::{name}" for name, defs in info.name2fixturedefs.items()
                        if defs and defs[-1].scope in ("module", "session") and defs[-1].baseid)
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))


def refused(capsys, *argv, fragments=()) -> str:
    """Run the CLI: exit 2 and one line on stderr without a traceback, holding ``fragments``."""
    from deformbench import cli

    status = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("deformbench: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err

"""The suite's fixtures and settings: the hypothesis profile, the seeded ``rng`` and the grouping
that builds each shared fixture once under pytest-xdist. Plain helpers are in tests/support.py."""

from __future__ import annotations

import gc
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# Two example counts for the property tests (issue 21: the fast suite within 45 s). "deformbench",
# the default, is the fast suite's; `make test-slow` (CI's second step) runs every property test
# again under "thorough" (``-m "slow or hypothesis" --hypothesis-profile=thorough``), so CI draws
# 10 + 200 examples per test where it drew 60 in one suite before. A test's own @settings wins
# (tests/control/test_baselines.py caps its 3D properties at min(20, the profile's count)).
_PROFILE = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("deformbench", max_examples=10, **_PROFILE)
settings.register_profile("thorough", max_examples=200, **_PROFILE)
settings.load_profile("deformbench")  # --hypothesis-profile, applied after this file, replaces it


@pytest.fixture
def rng(request):
    """A Generator seeded from the test's name: the same draws in every process and session
    (Python's hash() of a str changes with each process), different ones for each test."""
    return np.random.default_rng(zlib.crc32(request.node.name.encode()))


def pytest_collection_finish(session):
    """Move everything collection imported (the package, MuJoCo, matplotlib, the test modules) to
    the collector's permanent generation: a collection during a test then walks only what tests
    made since, not the whole process (measured: 2.5 to 3.1 s of a worker's 40 s went to
    collections, 1.4 s with the freeze)."""
    gc.freeze()


def pytest_collection_modifyitems(items):
    """Under ``-n 2 --dist loadgroup`` (pyproject's addopts), put the tests that use one of this
    suite's module- or session-scoped fixtures (e.g. tests/test_runner.py's ``runs``) in one xdist group,
    so that fixture is built by one worker only instead of by each worker that gets such a test."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        shared = sorted(f"{defs[-1].baseid}::{name}" for name, defs in info.name2fixturedefs.items()
                        if defs and defs[-1].scope in ("module", "session") and defs[-1].baseid)
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))

"""The version: written once, as pyproject.toml's static ``project.version``, and read from the
installed distribution's metadata (or from that file in a source tree that is not installed)."""

from __future__ import annotations

import importlib.metadata
import tomllib
from pathlib import Path

import deformbench

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


def project_table() -> dict:
    """The [project] table of the repository's pyproject.toml."""
    return tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]


def test_pyproject_writes_the_version_statically():
    project = project_table()
    assert "version" not in project.get("dynamic", [])
    assert project["version"] == "0.11.0"


def test_version_is_the_installed_distributions_metadata():
    assert deformbench.__version__ == importlib.metadata.version("deformbench")


def test_source_tree_not_installed_reads_pyproject(monkeypatch):
    def not_installed(name: str) -> str:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", not_installed)
    assert deformbench._version() == project_table()["version"] == "0.11.0"

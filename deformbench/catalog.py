"""The shipped experiments: the YAML files of the package's experiments/ folder.

They are package data (the repository's top-level experiments/ links to
``deformbench/experiments``), so an editable install and a wheel both find them. A shipped
experiment can be named by its stem (``deformbench run paper_fig3_pentagon``) as well as by
its path.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from deformbench.config import ConfigError
from deformbench.registry import did_you_mean

__all__ = ["FOLDER", "resolve", "shipped"]

#: Where the shipped experiments are.
FOLDER = Path(str(resources.files("deformbench") / "experiments"))


def shipped() -> dict[str, Path]:
    """Shipped experiment name (file stem) -> path, sorted by name; empty if the folder is absent."""
    return {p.stem: p for p in sorted(FOLDER.glob("*.yaml"))} if FOLDER.is_dir() else {}


def resolve(name: str) -> Path:
    """The experiment file for a path or a shipped experiment's name; ConfigError if neither."""
    path = Path(name)
    if _exists(path):
        return path
    known = shipped()
    if name in known:
        return known[name]
    hint = did_you_mean(path.stem, known, what="the shipped experiment")
    raise ConfigError(f"{name}: no such file{hint}; `deformbench list` shows the shipped experiments")


def _exists(path: Path) -> bool:
    """Whether ``path`` may name a file: a name the system cannot look up (too long, say) counts
    as one, so that reading it says why it cannot be read."""
    try:
        return path.exists()
    except OSError:
        return True

"""Experiment files: the typed schema, loading with ``--set`` overrides, and clear errors.

``load(path)`` reads a YAML experiment (docs/design.md section 5) and returns the validated
:class:`Config` of its simulator, or raises :class:`ConfigError` with one line naming the file,
the key path (``phases[1].size``), what is wrong and what is allowed. ``schema_markdown()``
documents every key, generated from the models.
"""

from deformbench.config.errors import ConfigError
from deformbench.config.kinematic import KinematicConfig
from deformbench.config.loader import load, read, scale_times, validate
from deformbench.config.models import (
    SIMULATORS,
    STRATEGIES,
    Config,
)
from deformbench.config.overrides import Override
from deformbench.config.physics import MujocoConfig
from deformbench.config.schema import schema_markdown
from deformbench.config.yamlio import dump

__all__ = [
    "SIMULATORS",
    "STRATEGIES",
    "Config",
    "ConfigError",
    "KinematicConfig",
    "MujocoConfig",
    "Override",
    "dump",
    "load",
    "read",
    "scale_times",
    "schema_markdown",
    "validate",
]

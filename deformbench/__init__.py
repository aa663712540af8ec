"""deformbench: a testbed for multirobot shape control of deformable objects.

It implements Aranda, Corrales and Mezouar, "Deformation-based shape control with a multirobot
system": the Procrustes deformation gamma (:mod:`deformbench.shape`), its gradient control laws
and formation-control baselines (:mod:`deformbench.control`), a kinematic simulator of the
paper's point robots (:mod:`deformbench.kinematic`), and a MuJoCo 4 testbed of grippers holding a
deformable object (:mod:`deformbench.physics`, imported on demand). Experiments come from YAML
files (:mod:`deformbench.config`, :mod:`deformbench.runner`, the ``deformbench`` command);
:mod:`deformbench.sweep` and :mod:`deformbench.compare` run many of them, and
:mod:`deformbench.bench` measures the cost of each layer.
"""

import importlib.metadata
import tomllib
from pathlib import Path

from deformbench import control, shape
from deformbench.errors import Error, Status
from deformbench.noise import Noise


def _version() -> str:
    """The version of the installed distribution; in a source tree that is not installed, the
    ``version`` of the pyproject.toml beside the package (the one place the version is written)."""
    try:
        return importlib.metadata.version("deformbench")
    except importlib.metadata.PackageNotFoundError:
        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        return tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["version"]


__version__ = _version()

__all__ = ["Error", "Noise", "Status", "Trajectory", "__version__", "control", "shape", "simulate"]


def __getattr__(name: str):
    """``simulate`` and ``Trajectory`` of :mod:`deformbench.kinematic`, imported at first use
    (they load the environment and the config schema, which ``import deformbench`` does not)."""
    if name in ("Trajectory", "simulate"):
        from deformbench import kinematic

        return getattr(kinematic, name)
    raise AttributeError(f"module 'deformbench' has no attribute {name!r}")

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

from deformbench import control, shape
from deformbench.errors import Error, Status
from deformbench.noise import Noise

__version__ = "0.1.0"

__all__ = ["Error", "Noise", "Status", "Trajectory", "__version__", "control", "shape", "simulate"]


def __getattr__(name: str):
    """``simulate`` and ``Trajectory`` of :mod:`deformbench.kinematic`, imported at first use
    (they load the environment and the config schema, which ``import deformbench`` does not)."""
    if name in ("Trajectory", "simulate"):
        from deformbench import kinematic

        return getattr(kinematic, name)
    raise AttributeError(f"module 'deformbench' has no attribute {name!r}")

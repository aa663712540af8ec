"""deformbench: a testbed for multirobot shape control of deformable objects.

It implements Aranda, Corrales and Mezouar, "Deformation-based shape control with a multirobot
system": the Procrustes deformation gamma (:mod:`deformbench.shape`), its gradient control laws
(:mod:`deformbench.control`) and a kinematic simulator of the paper's point robots
(:mod:`deformbench.kinematic`).
"""

from deformbench import control, shape
from deformbench.kinematic import Trajectory, simulate
from deformbench.noise import Noise

__version__ = "0.1.0"

__all__ = ["Noise", "Trajectory", "__version__", "control", "shape", "simulate"]

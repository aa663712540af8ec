"""Recordings as data: markers of a real (or simulated) object over time, read from files and
measured (docs/recordings.md).

- :mod:`~deformbench.recordings.schema`: the :class:`Recording` every reader returns, checked
  when it is made (shapes, finiteness, held markers, the rate);
- :mod:`~deformbench.recordings.readers`: :func:`read` of DEFORM pickles (by an unpickler that
  refuses every global), .npz and .csv files, and :func:`write` of the last two;
- :mod:`~deformbench.recordings.geometry`: the object's length along a spline through the
  markers, the markers' arc-length positions, the held ends' poses, velocities, the steps where
  frames were likely dropped.
"""

from deformbench.recordings import baselines, trajectory
from deformbench.recordings.geometry import (
           arc_lengths,
           curve,
           end_poses,
           jumps,
           lengths,
           normalised,
           tangent_frames,
           velocities,
)
from deformbench.recordings.readers import read, write
from deformbench.recordings.schema import Recording, ends

__all__ = ["Recording", "arc_lengths", "baselines", "curve", "end_poses", "ends", "jumps", "lengths", "normalised",
           "read", "tangent_frames", "trajectory", "velocities", "write"]

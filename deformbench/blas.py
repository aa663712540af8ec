"""Level-1 BLAS over long vectors, on the calling thread: scipy's routines called in blocks.

OpenBLAS runs a call over more than 10 000 elements (100 000 for asum) on its thread pool,
whose spinning workers stall numpy's pool (a separate one) and other processes on a machine
with few cores; calls of at most :data:`BLOCK` elements stay on the caller's thread. The
kinematic plant's Euler update, the loop's finiteness check and the standard law at large N
use it.
"""

from __future__ import annotations

__all__ = ["BLOCK", "blocks", "routine"]

#: Elements per BLAS call.
BLOCK = 8192


def blocks(n: int) -> list[tuple[int, int]]:
    """(offset, length) of the pieces of n elements, each at most BLOCK long, for the
    ``offx``/``n`` arguments of scipy.linalg.blas."""
    return [(i, min(BLOCK, n - i)) for i in range(0, n, BLOCK)]


def routine(name: str):
    """The scipy.linalg.blas routine ``name`` (imported on first use: scipy.linalg takes 0.1 s)."""
    from scipy.linalg import blas

    return getattr(blas, name)

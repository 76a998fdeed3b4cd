"""Small compiled numeric helpers shared by every subsystem."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def interp_clamped(x: float, xs: np.ndarray, ys: np.ndarray, start: int, count: int) -> float:
    """Linear interpolation in ``xs[start:start+count]``, held constant beyond the ends.

    Tables of several configurations live back to back in one flat array, hence the
    ``start``/``count`` window instead of slicing (slices would allocate in the hot loop).
    """
    if count == 1 or x <= xs[start]:
        return ys[start]
    last = start + count - 1
    if x >= xs[last]:
        return ys[last]
    lo = start
    hi = last
    while hi - lo > 1:  # bisection: tables are short, but wind grids are not
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    w = (x - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + w * (ys[hi] - ys[lo])


@njit(cache=True, inline="always")
def interp_table(x: float, table: np.ndarray, row: int, start: int, count: int) -> float:
    """:func:`interp_clamped` in a 2-D table whose row 0 holds the abscissae: the value of
    row ``row`` at ``x`` within columns ``start:start+count`` (no views, no allocation)."""
    if count == 1 or x <= table[0, start]:
        return table[row, start]
    last = start + count - 1
    if x >= table[0, last]:
        return table[row, last]
    lo = start
    hi = last
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if table[0, mid] <= x:
            lo = mid
        else:
            hi = mid
    w = (x - table[0, lo]) / (table[0, hi] - table[0, lo])
    return table[row, lo] + w * (table[row, hi] - table[row, lo])


@njit(cache=True, inline="always")
def copy_into(destination: np.ndarray, source: np.ndarray):
    """``destination[:] = source`` for 1-D arrays as a loop (no temporaries: usable in the
    reference-count-free hot path)."""
    for i in range(source.shape[0]):
        destination[i] = source[i]


@njit(cache=True, inline="always")
def dot3(a: np.ndarray, b: np.ndarray) -> float:
    """Dot product of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def norm3(a: np.ndarray) -> float:
    """Euclidean norm of a 3-vector."""
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True, inline="always")
def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi) (floor, not %: numba's float modulo is a library call)."""
    shifted = angle_rad + np.pi
    return shifted - 2.0 * np.pi * np.floor(shifted / (2.0 * np.pi)) - np.pi


# Reference counting of arrays dominated the hot path: every call that binds a record and
# every row view bumps an atomic counter (53 % of a trajectory's CPU with the records
# already trimmed). The functions of the hot path neither allocate nor return arrays, so
# they are compiled without the runtime's reference counting: numba's private ``_nrt``
# target option. It is pinned by the numba range in pyproject.toml, and
# tests/test_compiled_core.py checks that the option still takes effect and changes no
# number; :data:`REFCOUNT_FREE` False falls back to ordinary (slower) compilation.
REFCOUNT_FREE = True


def hot(function):
    """``njit(cache=True)`` for a hot-path function that allocates nothing: compiled without
    reference counting (see :data:`REFCOUNT_FREE`)."""
    if REFCOUNT_FREE:
        return njit(cache=True, _nrt=False)(function)
    return njit(cache=True)(function)

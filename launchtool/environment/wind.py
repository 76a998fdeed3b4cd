"""Launch-site wind: its record and the compiled lookup.

A profile is held as the north and east components of the air's velocity against geodetic
altitude (converted once from speed and meteorological direction when the file is read,
:mod:`launchtool.config.wind`), interpolated linearly in altitude and held beyond the ends.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import bracket, bracket_near, value_at

# Rows of Wind.table
WIND_ALTITUDE = 0
WIND_NORTH = 1
WIND_EAST = 2


class Wind(NamedTuple):
    """A wind profile: rows altitude (m), air velocity north and east (m/s)."""

    table: np.ndarray  # (3, n)


def compile_wind(altitude_m: np.ndarray, north_mps: np.ndarray, east_mps: np.ndarray) -> Wind:
    """The record of a profile (a single row means the same wind everywhere)."""
    table = np.ascontiguousarray(np.vstack([altitude_m, north_mps, east_mps]), dtype=np.float64)
    return Wind(table)


@njit(cache=True, inline="always")
def wind_north_east(wind: Wind, altitude_m: float):
    """Air velocity (north, east) in m/s at a geodetic altitude."""
    table = wind.table
    n = table.shape[1]
    lo, hi, w = bracket(altitude_m, table, 0, n)
    return value_at(table, WIND_NORTH, lo, hi, w), value_at(table, WIND_EAST, lo, hi, w)


@njit(cache=True, inline="always")
def wind_north_east_near(wind: Wind, altitude_m: float, memory: np.ndarray, slot: int):
    """:func:`wind_north_east`, the level found from the one ``memory[slot]`` keeps
    (:func:`launchtool.numerics.bracket_near`: the same values, found in a step or two)."""
    table = wind.table
    lo, hi, w = bracket_near(altitude_m, table, 0, table.shape[1], memory, slot)
    return value_at(table, WIND_NORTH, lo, hi, w), value_at(table, WIND_EAST, lo, hi, w)

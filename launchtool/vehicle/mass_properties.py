"""Mass properties of the rotational models against propellant on board (compiled lookup)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import bracket, bracket_near, value_at

# Rows of MassProperties.table
MP_PROPELLANT = 0  # propellant on board (kg), increasing
MP_XCG = 1  # centre of gravity (m from the nose)
MP_IYY = 2  # pitch, roll and yaw inertia (kg m^2)
MP_IXX = 3
MP_IZZ = 4
MP_SIZE = 5


class MassProperties(NamedTuple):
    """Centre of gravity and inertias against propellant on board."""

    table: np.ndarray  # (MP_SIZE, n)


def compile_mass_properties(propellant_kg, xcg_m, iyy_kg_m2, ixx_kg_m2, izz_kg_m2
                            ) -> MassProperties:
    """The record from its columns (lists or arrays of one length)."""
    table = np.vstack([propellant_kg, xcg_m, iyy_kg_m2, ixx_kg_m2, izz_kg_m2])
    return MassProperties(np.ascontiguousarray(table, dtype=np.float64))


def no_mass_properties() -> MassProperties:
    """Stand-in for the point-mass models (never read)."""
    return compile_mass_properties([0.0], [0.0], [1.0], [1.0], [1.0])


@njit(cache=True, inline="always")
def mass_properties_at(mass: MassProperties, propellant_kg: float):
    """``(x_cg, I_yy, I_xx, I_zz)`` for the propellant on board."""
    table = mass.table
    n = table.shape[1]
    lo, hi, w = bracket(propellant_kg, table, 0, n)
    return (value_at(table, MP_XCG, lo, hi, w), value_at(table, MP_IYY, lo, hi, w),
            value_at(table, MP_IXX, lo, hi, w), value_at(table, MP_IZZ, lo, hi, w))


@njit(cache=True, inline="always")
def cg_and_pitch_inertia(mass: MassProperties, propellant_kg: float, memory: np.ndarray,
                         slot: int):
    """``(x_cg, I_yy)`` for the propellant on board (the enhanced 3DOF's pitch plane), the
    table's bracket found from the one ``memory[slot]`` keeps
    (:func:`launchtool.numerics.bracket_near`: the same values)."""
    table = mass.table
    n = table.shape[1]
    lo, hi, w = bracket_near(propellant_kg, table, 0, n, memory, slot)
    return value_at(table, MP_XCG, lo, hi, w), value_at(table, MP_IYY, lo, hi, w)

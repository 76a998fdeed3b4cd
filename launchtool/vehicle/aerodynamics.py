"""Aerodynamic coefficients against Mach number: the aero record and its lookups (compiled)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import bracket, bracket_near, value_at

# Columns of Aero.sets
AE_START = 0  # first column of the set's curves
AE_COUNT = 1
AE_SREF = 2  # reference area (m^2)
AE_LREF = 3  # reference length (m)
AE_SPAN = 4  # reference span (m)
AE_CLP = 5  # roll, pitch and yaw damping derivatives (per rad)
AE_CMQ = 6
AE_CNR = 7
AE_POINT_MASS = 8  # 1: drag along the air-relative velocity and lift normal to it
AE_SIZE = 9

# Rows of Aero.curves
AC_MACH = 0
AC_CA_ON = 1  # axial force coefficient, power on (point-mass form: drag coefficient)
AC_CA_OFF = 2  # power off (point-mass form: drag coefficient)
AC_CNA = 3  # normal-force slope (per rad; point-mass form: lift-coefficient slope)
AC_XCP = 4  # centre of pressure (m from the nose)
AC_SIZE = 5


class Aero(NamedTuple):
    """Every aerodynamic set of the vehicle: constants and curves against Mach."""

    sets: np.ndarray  # (A, AE_SIZE)
    curves: np.ndarray  # (AC_SIZE, n): the sets' curves back to back


class AeroSetSpec(NamedTuple):
    """One aerodynamic set: reference geometry, damping derivatives and curves vs Mach."""

    reference_area_m2: float
    reference_length_m: float
    reference_span_m: float
    roll_damping_per_rad: float
    pitch_damping_per_rad: float
    yaw_damping_per_rad: float
    mach: tuple[float, ...]
    axial_power_on: tuple[float, ...]
    axial_power_off: tuple[float, ...]
    normal_slope_per_rad: tuple[float, ...]
    center_of_pressure_m: tuple[float, ...]
    point_mass: bool = False  # the two rows hold C_D and C_L_alpha


def compile_aero(sets: list[AeroSetSpec]) -> Aero:
    """The record of a vehicle's aerodynamic sets."""
    rows = np.zeros((len(sets), AE_SIZE))
    curves: list[list[float]] = [[] for _ in range(AC_SIZE)]
    for a, spec in enumerate(sets):
        rows[a, AE_START] = len(curves[AC_MACH])
        rows[a, AE_COUNT] = len(spec.mach)
        rows[a, AE_SREF] = spec.reference_area_m2
        rows[a, AE_LREF] = spec.reference_length_m
        rows[a, AE_SPAN] = spec.reference_span_m
        rows[a, AE_CLP] = spec.roll_damping_per_rad
        rows[a, AE_CMQ] = spec.pitch_damping_per_rad
        rows[a, AE_CNR] = spec.yaw_damping_per_rad
        rows[a, AE_POINT_MASS] = 1.0 if spec.point_mass else 0.0
        for row, values in ((AC_MACH, spec.mach), (AC_CA_ON, spec.axial_power_on),
                            (AC_CA_OFF, spec.axial_power_off),
                            (AC_CNA, spec.normal_slope_per_rad),
                            (AC_XCP, spec.center_of_pressure_m)):
            curves[row] += list(values)
    return Aero(rows, np.ascontiguousarray(np.array(curves, dtype=np.float64)))


@njit(cache=True, inline="always")
def aero_coefficients(aero: Aero, set_index: int, mach: float, powered: bool):
    """Axial force coefficient and normal-force slope (per rad) of one aerodynamic set."""
    start = int(aero.sets[set_index, AE_START])
    count = int(aero.sets[set_index, AE_COUNT])
    lo, hi, w = bracket(mach, aero.curves, start, count)
    return coefficients_at(aero, lo, hi, w, powered)


@njit(cache=True, inline="always")
def aero_bracket(aero: Aero, set_index: int, mach: float, memory: np.ndarray, slot: int):
    """Where ``mach`` falls in one aerodynamic set's curves (a :func:`bracket`, found from
    the one ``memory[slot]`` keeps: :func:`launchtool.numerics.bracket_near`): every
    coefficient of the set at that Mach number is read from it."""
    start = int(aero.sets[set_index, AE_START])
    count = int(aero.sets[set_index, AE_COUNT])
    return bracket_near(mach, aero.curves, start, count, memory, slot)


@njit(cache=True, inline="always")
def coefficients_at(aero: Aero, lo: int, hi: int, w: float, powered: bool):
    """:func:`aero_coefficients` at an :func:`aero_bracket`."""
    curves = aero.curves
    ca = value_at(curves, AC_CA_ON if powered else AC_CA_OFF, lo, hi, w)
    return ca, value_at(curves, AC_CNA, lo, hi, w)


@njit(cache=True, inline="always")
def center_of_pressure(aero: Aero, set_index: int, mach: float) -> float:
    """Centre of pressure of one aerodynamic set, m from the nose."""
    start = int(aero.sets[set_index, AE_START])
    count = int(aero.sets[set_index, AE_COUNT])
    lo, hi, w = bracket(mach, aero.curves, start, count)
    return center_of_pressure_at(aero, lo, hi, w)


@njit(cache=True, inline="always")
def center_of_pressure_at(aero: Aero, lo: int, hi: int, w: float) -> float:
    """:func:`center_of_pressure` at an :func:`aero_bracket`."""
    return value_at(aero.curves, AC_XCP, lo, hi, w)

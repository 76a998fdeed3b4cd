"""Engine thrust and propellant flow: the propulsion record and its kernels (compiled).

Liquid engines: constant vacuum thrust and mass flow ``m_dot = F_vac / (g0 Isp_vac)``.
Solid motors: vacuum thrust and mass flow tabulated against time since ignition.
Delivered thrust is the vacuum thrust less ambient pressure times nozzle exit area.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import bracket, hot, value_at

# Columns of Propulsion.elements
EL_KIND = 0  # KIND_LIQUID or KIND_SOLID
EL_DRY = 1  # dry mass (kg)
EL_PROP0 = 2  # propellant loaded (kg)
EL_THRUST_VAC = 3  # total over the element's engines, throttle applied (liquid, N)
EL_MDOT = 4  # total mass flow (liquid, kg/s)
EL_EXIT_AREA = 5  # total nozzle exit area (m^2)
EL_TAB_START = 6  # first column of the element's thrust curve (solid)
EL_TAB_COUNT = 7
EL_TAB_END = 8  # burn time of the curve (solid, s)
EL_SIZE = 9
KIND_LIQUID = 0
KIND_SOLID = 1

# Rows of Propulsion.curves: time since ignition (s), vacuum thrust (N), mass flow (kg/s)
CURVE_TIME = 0
CURVE_THRUST = 1
CURVE_MDOT = 2

BURNOUT_SLACK_S = 1e-9


class Propulsion(NamedTuple):
    """Every element's engines and which elements burn and ride along in each phase."""

    elements: np.ndarray  # (E, EL_SIZE)
    curves: np.ndarray  # (3, n): solid thrust curves back to back
    burning: np.ndarray  # (P, E) bool
    attached: np.ndarray  # (P, E) bool
    inert_mass_kg: np.ndarray  # (P,) mass that is not element propellant


class ElementSpec(NamedTuple):
    """One element as the record needs it (SI, totals over the element's engines).

    A liquid element gives ``thrust_vac_N`` and ``mass_flow_kg_s``; a solid one its curve
    against time since ignition (``curve_*``, the flow already scaled to the load).
    """

    dry_mass_kg: float
    propellant_kg: float
    exit_area_m2: float
    thrust_vac_N: float = 0.0
    mass_flow_kg_s: float = 0.0
    curve_time_s: tuple[float, ...] = ()
    curve_thrust_vac_N: tuple[float, ...] = ()
    curve_mass_flow_kg_s: tuple[float, ...] = ()


def compile_propulsion(elements: list[ElementSpec], burning: np.ndarray, attached: np.ndarray,
                       inert_mass_kg: np.ndarray) -> Propulsion:
    """The record of a vehicle's elements and its phase table (``burning``/``attached``
    per phase and element, ``inert_mass_kg`` per phase)."""
    rows = np.zeros((max(len(elements), 1), EL_SIZE))[:len(elements)].copy()
    curves: list[list[float]] = [[], [], []]
    for e, spec in enumerate(elements):
        row = rows[e]
        row[EL_DRY] = spec.dry_mass_kg
        row[EL_PROP0] = spec.propellant_kg
        row[EL_EXIT_AREA] = spec.exit_area_m2
        if spec.curve_time_s:
            row[EL_KIND] = KIND_SOLID
            row[EL_TAB_START] = len(curves[0])
            row[EL_TAB_COUNT] = len(spec.curve_time_s)
            row[EL_TAB_END] = spec.curve_time_s[-1]
            curves[0] += list(spec.curve_time_s)
            curves[1] += list(spec.curve_thrust_vac_N)
            curves[2] += list(spec.curve_mass_flow_kg_s)
        else:
            row[EL_KIND] = KIND_LIQUID
            row[EL_THRUST_VAC] = spec.thrust_vac_N
            row[EL_MDOT] = spec.mass_flow_kg_s
    table = np.array(curves, dtype=np.float64) if curves[0] else np.zeros((3, 1))
    return Propulsion(rows, np.ascontiguousarray(table),
                      np.ascontiguousarray(burning, dtype=np.bool_),
                      np.ascontiguousarray(attached, dtype=np.bool_),
                      np.ascontiguousarray(inert_mass_kg, dtype=np.float64))


@njit(cache=True, inline="always")
def element_thrust_and_flow(elements: np.ndarray, curves: np.ndarray, e: int,
                            time_since_ignition_s: float, ambient_pressure_Pa: float):
    """Delivered thrust (N) and propellant mass flow (kg/s) of element ``e``."""
    if elements[e, EL_KIND] == KIND_SOLID:
        tau = time_since_ignition_s
        # The slack absorbs the rounding of t0 + k h at the last RK4 stage of a phase that
        # ends at burnout (without it the stage may see a spent motor 1 ulp early).
        if tau < 0.0 or tau > elements[e, EL_TAB_END] + BURNOUT_SLACK_S:
            return 0.0, 0.0
        start = int(elements[e, EL_TAB_START])
        count = int(elements[e, EL_TAB_COUNT])
        lo, hi, w = bracket(tau, curves, start, count)
        vac = value_at(curves, CURVE_THRUST, lo, hi, w)
        mdot = value_at(curves, CURVE_MDOT, lo, hi, w)
    else:
        vac = elements[e, EL_THRUST_VAC]
        mdot = elements[e, EL_MDOT]
    thrust = vac - ambient_pressure_Pa * elements[e, EL_EXIT_AREA]
    return max(thrust, 0.0), mdot


@njit(cache=True, inline="always")
def time_to_depletion(elements: np.ndarray, e: int, propellant_remaining_kg: float,
                      time_since_ignition_s: float) -> float:
    """Seconds until element ``e`` burns out, from its current state."""
    if elements[e, EL_KIND] == KIND_SOLID:
        return elements[e, EL_TAB_END] - time_since_ignition_s
    if elements[e, EL_MDOT] <= 0.0:
        return np.inf
    return propellant_remaining_kg / elements[e, EL_MDOT]


class PhaseStack(NamedTuple):
    """One phase's configuration as scalars: bit ``e`` of a mask is element ``e``."""

    burning: int
    attached: int
    inert_mass_kg: float


MAX_ELEMENTS = 62  # bits of a mask


@hot
def phase_stack(propulsion: Propulsion, p: int) -> PhaseStack:
    """Phase ``p``'s configuration as masks."""
    burning = 0
    attached = 0
    for e in range(propulsion.elements.shape[0]):
        if propulsion.burning[p, e]:
            burning |= 1 << e
        if propulsion.attached[p, e]:
            attached |= 1 << e
    return PhaseStack(burning, attached, propulsion.inert_mass_kg[p])


@hot
def mass_and_thrust(propulsion: Propulsion, stack: PhaseStack, t: float,
                    propellant: np.ndarray, first: int, ignition: np.ndarray,
                    ignition_first: int, pressure_Pa: float, dy: np.ndarray):
    """Mass, propellant on board and delivered thrust in a phase.

    ``propellant[first + e]`` is element ``e``'s propellant (the state vector) and
    ``ignition[ignition_first + e]`` its ignition time; the flows go to ``dy[first + e]``.
    Returns ``(mass, propellant_on_board, thrust)``.
    """
    elements = propulsion.elements
    curves = propulsion.curves
    mass = stack.inert_mass_kg
    on_board = 0.0
    thrust = 0.0
    for e in range(elements.shape[0]):
        dy[first + e] = 0.0
        if (stack.attached >> e) & 1:
            mass += propellant[first + e]
            on_board += propellant[first + e]
            if (stack.burning >> e) & 1:
                f_e, mdot_e = element_thrust_and_flow(
                    elements, curves, e, t - ignition[ignition_first + e], pressure_Pa)
                thrust += f_e
                dy[first + e] = -mdot_e
    return mass, on_board, thrust

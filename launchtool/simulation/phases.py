"""The phase sequence: how each phase ends, its step count, and what burns and rides along.

The propagator's own records: :class:`PhaseTable` (per phase, what ends it and how it is
integrated) and :class:`Integration` (the step and the insertion cut-off).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from launchtool.config.mission import Mission
from launchtool.config.vehicle import Vehicle
from launchtool.errors import InputError

END_TIME = 0
END_DURATION = 1
END_BURNOUT = 2
END_HEATING_BELOW = 3
END_ALTITUDE = 4
END_INSERTION = 5
END_CODES = {
    "time_s": END_TIME,
    "duration_s": END_DURATION,
    "burnout": END_BURNOUT,
    "heating_below_W_m2": END_HEATING_BELOW,
    "altitude_m": END_ALTITUDE,
    "insertion": END_INSERTION,
}


class PhaseTable(NamedTuple):
    """Per phase: the end condition, the integration and what the dynamics must know."""

    end_kind: np.ndarray  # (P,) int END_*
    end_value: np.ndarray  # (P,) float: time, duration, heating or altitude
    end_element: np.ndarray  # (P,) int: the element whose burnout ends the phase
    steps: np.ndarray  # (P,) int: equal RK4 steps; <= 0 sizes them at run time
    max_duration_s: np.ndarray  # (P,) float
    aero_set: np.ndarray  # (P,) int
    powered: np.ndarray  # (P,) bool: power-on axial coefficients
    closed_loop: np.ndarray  # (P,) bool: flown with the rotational model


class Integration(NamedTuple):
    """The nominal step, the time limit and the insertion cut-off."""

    step_s: float
    max_time_s: float
    target_speed_mps: float  # <= 0: local circular speed
    cutoff_on_energy: bool  # cut off on specific energy (orbit size fixed), else on speed
    target_energy_J_kg: float
    # The optimiser's continuation: liquid engines of the insertion phase burn on past an
    # empty tank (negative propellant), so the margin runs smoothly through zero instead of
    # switching to a surrogate with stationary points of its own. Never for a real flight.
    burn_past_depletion: bool = False


class PhaseSequence(NamedTuple):
    """The compiled sequence and the vehicle configuration of each phase."""

    table: PhaseTable
    burning: np.ndarray  # (P, E) bool
    attached: np.ndarray  # (P, E) bool
    inert_mass_kg: np.ndarray  # (P,) mass that is not element propellant


def compile_phases(mission: Mission, vehicle: Vehicle, file: str) -> PhaseSequence:
    """Walk the phases, checking each ignition, jettison and end against the vehicle."""
    elements = [e.name for e in vehicle.elements]
    items = [i.name for i in vehicle.jettison_items]
    aero_names = [a.name for a in vehicle.aerodynamics]
    n_p, n_e = len(mission.phases), len(elements)
    end_kind = np.zeros(n_p, dtype=np.int64)
    end_value = np.zeros(n_p)
    end_element = np.zeros(n_p, dtype=np.int64)
    aero_set = np.zeros(n_p, dtype=np.int64)
    burning = np.zeros((n_p, n_e), dtype=np.bool_)
    attached = np.zeros((n_p, n_e), dtype=np.bool_)
    inert = np.zeros(n_p)
    is_burning = np.zeros(n_e, dtype=np.bool_)
    is_attached = np.ones(n_e, dtype=np.bool_)
    ever_lit = np.zeros(n_e, dtype=np.bool_)
    item_attached = {name: True for name in items}
    for p, phase in enumerate(mission.phases):
        where = f"phases[{p}]"
        for k, name in enumerate(phase.jettison):
            gone = InputError(file, f"{where}.jettison[{k}]", f"{name!r} is already gone")
            if name in elements:
                e = elements.index(name)
                if not is_attached[e]:
                    raise gone
                is_attached[e] = False
                is_burning[e] = False
            elif name in items:
                if not item_attached[name]:
                    raise gone
                item_attached[name] = False
            else:
                raise InputError(file, f"{where}.jettison[{k}]",
                                 f"{name!r} is not an element or jettison item of the vehicle")
        for k, name in enumerate(phase.ignite):
            if name not in elements:
                raise InputError(file, f"{where}.ignite[{k}]", f"{name!r} is not an element")
            e = elements.index(name)
            if ever_lit[e] or not is_attached[e]:
                raise InputError(file, f"{where}.ignite[{k}]",
                                 f"{name!r} was already lit or jettisoned")
            is_burning[e] = True
            ever_lit[e] = True
        kind = phase.end.kind
        end_kind[p] = END_CODES[kind]
        if kind == "burnout":
            name = phase.end.burnout
            if name not in elements or not is_burning[elements.index(name)]:
                raise InputError(file, f"{where}.end.burnout",
                                 f"{name!r} is not an element burning here")
            end_element[p] = elements.index(name)
        elif kind != "insertion":
            end_value[p] = float(getattr(phase.end, kind))
        if phase.aero is not None and phase.aero not in aero_names:
            raise InputError(file, f"{where}.aero", f"{phase.aero!r} is not an aerodynamic set")
        aero_set[p] = aero_names.index(phase.aero) if phase.aero else 0
        burning[p] = is_burning
        attached[p] = is_attached
        inert[p] = (
            vehicle.fixed_mass_kg + mission.payload_mass_kg
            + sum(i.mass_kg for i in vehicle.jettison_items if item_attached[i.name])
            + sum(el.dry_mass_kg for el, a in zip(vehicle.elements, is_attached, strict=True)
                  if a)
        )
        loaded = sum(el.propellant_mass_kg
                     for el, a in zip(vehicle.elements, is_attached, strict=True) if a)
        if inert[p] + loaded <= 0.0:
            raise InputError(file, where, "the vehicle has no mass in this phase "
                             "(give fixed_mass_kg, payload or elements)")
        if kind == "burnout":
            is_burning[elements.index(phase.end.burnout)] = False  # spent from here on
    table = PhaseTable(
        end_kind, end_value, end_element,
        np.array([phase.steps or 0 for phase in mission.phases], dtype=np.int64),
        np.array([phase.max_duration_s for phase in mission.phases], dtype=np.float64),
        aero_set, burning.any(axis=1),
        np.array([phase.closed_loop for phase in mission.phases], dtype=np.bool_),
    )
    return PhaseSequence(table, burning, attached, inert)

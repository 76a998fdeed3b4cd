"""The phase sequence: how each phase ends, its step count, and what burns and rides along;
the mission's events.

The propagator's own records: :class:`PhaseTable` (per phase, what ends it and how it is
integrated), :class:`EventTable` (per event, its criterion and actions) and
:class:`Integration` (the step and the insertion cut-off).

What a phase fixes (which elements burn and ride along, the inert mass) is compiled per
phase, as the phase order gives it. An event's actions are not: the propagator applies
every event fired so far to the phase's configuration (``apply_events``), so the same
phase flies with or without a fairing an event dropped. An event and a phase never act on
the same element or item (checked here), so that sum is order-free.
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
# Criteria of events only: one-way crossings (a phase's altitude_m ends either way).
END_ALTITUDE_ABOVE = 6
END_DYNAMIC_PRESSURE_BELOW = 7
END_CODES = {
    "time_s": END_TIME,
    "duration_s": END_DURATION,
    "burnout": END_BURNOUT,
    "heating_below_W_m2": END_HEATING_BELOW,
    "altitude_m": END_ALTITUDE,
    "insertion": END_INSERTION,
}
EVENT_CODES = {
    "time_s": END_TIME,
    "burnout": END_BURNOUT,
    "heating_below_W_m2": END_HEATING_BELOW,
    "altitude_above_m": END_ALTITUDE_ABOVE,
    "dynamic_pressure_below_Pa": END_DYNAMIC_PRESSURE_BELOW,
}
NO_ELEMENT = -1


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
    # The known-time criteria of an ``end: {first_of: ...}`` besides its main one (the state
    # criterion, or the first): the phase ends normally at the first bound it reaches.
    bound_time_s: np.ndarray  # (P,) float: absolute time; inf for none
    bound_duration_s: np.ndarray  # (P,) float: since the phase start; inf for none
    bound_element: np.ndarray  # (P,) int: the element whose burnout ends it; -1 for none


class EventTable(NamedTuple):
    """Per mission event: its criterion (an END_* kind: time, burnout, or the state events
    heating below, altitude above, dynamic pressure below) and its actions as element bit
    masks, plus the mass of the jettison items it drops. Fired once, wherever the flight is."""

    kind: np.ndarray  # (N,) int END_*
    value: np.ndarray  # (N,) float: time (s), heating (W/m^2), altitude (m), q (Pa)
    element: np.ndarray  # (N,) int: the element of a burnout criterion; -1 otherwise
    jettison: np.ndarray  # (N,) int: bit e set, element e leaves
    ignite: np.ndarray  # (N,) int: bit e set, element e is lit
    cutoff: np.ndarray  # (N,) int: bit e set, element e shuts down
    item_mass_kg: np.ndarray  # (N,) float: mass of the jettison items it drops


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
    events: EventTable


def _first_of(phase, elements: list[str], is_burning: np.ndarray, where: str, file: str
              ) -> tuple[str, float | str, float, float, int]:
    """The main criterion of a phase's end ``(kind, value)`` and the bounds of the others
    (time, duration, burnout element). A state criterion is the main one; else the first."""
    criteria = phase.end.criteria()
    main = next((k for k, (kind, _) in enumerate(criteria)
                 if kind in ("heating_below_W_m2", "altitude_m")), 0)
    bound_time, bound_duration, bound_element = np.inf, np.inf, NO_ELEMENT
    for k, (kind, value) in enumerate(criteria):
        field = (f"{where}.end.first_of[{k}].{kind}" if phase.end.first_of
                 else f"{where}.end.{kind}")
        if kind == "burnout" and (value not in elements
                                  or not is_burning[elements.index(value)]):
            raise InputError(file, field, f"{value!r} is not an element burning here")
        if k == main:
            continue
        if kind == "time_s":
            bound_time = min(bound_time, float(value))
        elif kind == "duration_s":
            bound_duration = min(bound_duration, float(value))
        elif bound_element != NO_ELEMENT:
            raise InputError(file, field, "first_of takes one burnout criterion at most")
        else:
            bound_element = elements.index(value)
    kind, value = criteria[main]
    return kind, value, bound_time, bound_duration, bound_element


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
    bound_time = np.full(n_p, np.inf)
    bound_duration = np.full(n_p, np.inf)
    bound_element = np.full(n_p, NO_ELEMENT, dtype=np.int64)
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
        kind, value, bound_time[p], bound_duration[p], bound_element[p] = _first_of(
            phase, elements, is_burning, where, file)
        end_kind[p] = END_CODES[kind]
        if kind == "burnout":
            end_element[p] = elements.index(value)
        elif kind != "insertion":
            end_value[p] = float(value)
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
        if kind == "burnout" and not phase.end.first_of:
            is_burning[elements.index(value)] = False  # spent from here on
    table = PhaseTable(
        end_kind, end_value, end_element,
        np.array([phase.steps or 0 for phase in mission.phases], dtype=np.int64),
        np.array([phase.max_duration_s for phase in mission.phases], dtype=np.float64),
        aero_set, burning.any(axis=1),
        np.array([phase.closed_loop for phase in mission.phases], dtype=np.bool_),
        bound_time, bound_duration, bound_element,
    )
    return PhaseSequence(table, burning, attached, inert,
                         compile_events(mission, vehicle, file))


def compile_events(mission: Mission, vehicle: Vehicle, file: str) -> EventTable:
    """The mission's events as masks, each checked against the vehicle and the phases: an
    event acts on nothing a phase (or another event) also jettisons or ignites, so the
    configuration is the same whatever order phases and events come in."""
    elements = [e.name for e in vehicle.elements]
    items = {i.name: i.mass_kg for i in vehicle.jettison_items}
    phase_jettison = {name for phase in mission.phases for name in phase.jettison}
    phase_ignite = {name for phase in mission.phases for name in phase.ignite}
    n = len(mission.events)
    table = EventTable(np.zeros(n, dtype=np.int64), np.zeros(n),
                       np.full(n, NO_ELEMENT, dtype=np.int64), np.zeros(n, dtype=np.int64),
                       np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n))
    jettisoned: set[str] = set()
    ignited = {name for event in mission.events for name in event.ignite}
    lit = phase_ignite | ignited
    seen_ignite: set[str] = set()
    for i, event in enumerate(mission.events):
        where = f"events[{i}]"
        kind = event.when.kind
        value = getattr(event.when, kind)
        table.kind[i] = EVENT_CODES[kind]
        if kind == "burnout":
            if value not in elements:
                raise InputError(file, f"{where}.when.burnout", f"{value!r} is not an element")
            if value not in lit:
                raise InputError(file, f"{where}.when.burnout",
                                 f"{value!r} is never lit (no phase or event ignites it)")
            table.element[i] = elements.index(value)
        else:
            table.value[i] = float(value)
        for k, name in enumerate(event.jettison):
            field = f"{where}.jettison[{k}]"
            if name in phase_jettison:
                raise InputError(file, field, f"{name!r} is also jettisoned by a phase: "
                                 "drop it by the event or by the phase, not both")
            if name in jettisoned:
                raise InputError(file, field, f"{name!r} is jettisoned by another event")
            jettisoned.add(name)
            if name in elements:
                table.jettison[i] |= 1 << elements.index(name)
            elif name in items:
                table.item_mass_kg[i] += items[name]
            else:
                raise InputError(file, field, f"{name!r} is not an element or jettison item "
                                 "of the vehicle")
        for k, name in enumerate(event.ignite):
            field = f"{where}.ignite[{k}]"
            if name not in elements:
                raise InputError(file, field, f"{name!r} is not an element")
            if name in phase_ignite:
                raise InputError(file, field, f"{name!r} is also ignited by a phase: light "
                                 "it by the event or by the phase, not both")
            if name in seen_ignite:
                raise InputError(file, field, f"{name!r} is ignited by another event")
            if name in event.jettison:
                raise InputError(file, field, f"{name!r} is jettisoned by the same event")
            seen_ignite.add(name)
            table.ignite[i] |= 1 << elements.index(name)
        for k, name in enumerate(event.cutoff):
            field = f"{where}.cutoff[{k}]"
            if name not in elements:
                raise InputError(file, field, f"{name!r} is not an element")
            if vehicle.elements[elements.index(name)].kind != "liquid":
                raise InputError(file, field, f"{name!r} is a solid motor: it cannot be "
                                 "cut off")
            if name not in lit:
                raise InputError(file, field,
                                 f"{name!r} is never lit (no phase or event ignites it)")
            table.cutoff[i] |= 1 << elements.index(name)
    return table

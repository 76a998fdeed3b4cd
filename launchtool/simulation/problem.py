"""Assemble a validated mission into the records the kernels fly, and cross-check them.

A :class:`Problem` is a NamedTuple of subsystem records (numba passes it by value); names
and file paths stay outside it in :class:`ProblemInfo`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from launchtool.config.files import LoadedMission
from launchtool.config.mission import Mission
from launchtool.config.vehicle import Vehicle
from launchtool.config.wind import WindProfile
from launchtool.dynamics.rigid_body import NoRigidBody, RigidBody, no_rigid_body
from launchtool.dynamics.state import MODEL_NAMES, StateLayout, state_layout
from launchtool.environment.atmosphere import Atmosphere, atmosphere_properties
from launchtool.environment.earth import Earth, gravity_of
from launchtool.environment.wind import Wind
from launchtool.errors import InputError
from launchtool.guidance.enhanced import PitchLoop
from launchtool.guidance.steering import Steering
from launchtool.simulation import records
from launchtool.simulation.phases import (
    EventTable,
    Integration,
    PhaseSequence,
    PhaseTable,
    compile_phases,
)
from launchtool.simulation.propagator import apply_events, dynamics_of
from launchtool.vehicle.aerodynamics import Aero
from launchtool.vehicle.mass_properties import MassProperties
from launchtool.vehicle.propulsion import (
    MAX_ELEMENTS,
    Propulsion,
    compile_propulsion,
    element_thrust_and_flow,
    phase_stack,
)


class Problem(NamedTuple):
    """One trajectory problem: every subsystem's record and the initial state."""

    model: int  # MODEL_*
    layout: StateLayout
    earth: Earth
    atmosphere: Atmosphere
    wind: Wind
    propulsion: Propulsion
    aero: Aero
    mass_properties: MassProperties
    steering: Steering
    pitch_loop: PitchLoop
    rigid_body: RigidBody | NoRigidBody  # NoRigidBody: the 6DOF is not compiled at all
    phases: PhaseTable
    events: EventTable
    integration: Integration
    initial_state: np.ndarray


@dataclass
class ProblemInfo:
    """Names and provenance that travel beside a problem."""

    mission: Mission
    vehicle: Vehicle
    mission_path: Path
    vehicle_path: Path
    wind: WindProfile
    element_names: list[str]
    phase_names: list[str]
    item_names: list[str]
    event_names: list[str] = field(default_factory=list)
    final_elements: list[int] = field(default_factory=list)  # burning at the last phase
    model: str = "3dof"


def final_elements(sequence: PhaseSequence) -> list[int]:
    """The elements whose propellant is the margin: those burning in the last phase as the
    phases give it, and those an event lights and none drops (an event's burn may reach
    the last phase whatever the order)."""
    events = sequence.events
    lit = int(np.bitwise_or.reduce(events.ignite)) if len(events.ignite) else 0
    gone = int(np.bitwise_or.reduce(events.jettison)) if len(events.jettison) else 0
    attached = sequence.attached[-1]
    return [e for e in range(len(attached))
            if sequence.burning[-1, e] or ((lit >> e) & 1 and not (gone >> e) & 1
                                           and attached[e])]


def _check_model(mission: Mission, vehicle: Vehicle, model: str, files: tuple[str, str]
                 ) -> None:
    """The rotational models need closed-loop phases, mass properties and an autopilot."""
    if model not in MODEL_NAMES:
        raise InputError(None, "--model", f"unknown model {model!r}")
    if model == "3dof":
        return
    if not any(phase.closed_loop for phase in mission.phases):
        raise InputError(files[0], "phases",
                         f"model {model} needs closed_loop: true on the first-stage phases")
    point_mass_sets = {a.name for a in vehicle.aerodynamics if a.point_mass_form}
    for p, phase in enumerate(mission.phases):
        if phase.closed_loop and phase.aero in point_mass_sets:
            raise InputError(files[0], f"phases[{p}].aero", f"model {model} flies this phase "
                             f"as a rotating body: aerodynamic set {phase.aero!r} gives "
                             "drag_coefficient (point-mass form), which has no body axes")
    needed = ("mass_properties",) if model == "6dof" else ("mass_properties", "autopilot")
    for name in needed:
        if getattr(vehicle, name) is None:
            raise InputError(files[1], name, f"model {model} needs the vehicle's {name}")
    if model != "6dof":
        return
    for p, phase in enumerate(mission.phases):
        if phase.closed_loop and not phase.end.known_time():
            raise InputError(files[0], f"phases[{p}].end", "a 6DOF closed-loop phase must "
                             "end on time_s, duration_s or burnout (or the first of them)")
    forward = vehicle.autopilot.forward_block if vehicle.autopilot else None
    if forward is not None and forward.domain == "s" and len(forward.denominator) > 1:
        raise InputError(None, "autopilot.forward_block", "the forward (compensator) block "
                         "is digital: give it in the w-plane, or a pure gain")


def compile_problem(
    mission: Mission, vehicle: Vehicle, wind: WindProfile, mission_path: Path,
    vehicle_path: Path, model: str = "3dof",
    command: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[Problem, ProblemInfo]:
    """Assemble the records; cross-references are checked here.

    ``command`` is the 6DOF's commanded attitude history (time, launch-frame pitch and yaw)
    during the closed-loop phases: the steering of a 3DOF run.
    """
    files = (str(mission_path), str(vehicle_path))
    _check_model(mission, vehicle, model, files)
    if len(vehicle.elements) > MAX_ELEMENTS:
        raise InputError(files[1], "elements", f"at most {MAX_ELEMENTS} elements (the phase "
                         "masks are bit fields)")
    six = model == "6dof"
    earth = records.earth_record(mission)
    sequence = compile_phases(mission, vehicle, files[0])
    propulsion = compile_propulsion(records.element_specs(vehicle), sequence.burning,
                                    sequence.attached, sequence.inert_mass_kg)
    r0, v0, frame, theta0, psi0 = records.initial_conditions(mission, earth)
    n_elements = len(vehicle.elements)
    layout = state_layout(n_elements)
    autopilot = vehicle.autopilot if model != "3dof" else None
    rigid: RigidBody | NoRigidBody = no_rigid_body()
    if six:
        rigid, n_filters = records.rigid_body_record(mission, autopilot, layout.filters, command)
        if command is None and autopilot is not None:
            raise InputError(files[0], "phases", "the 6DOF flies a commanded attitude history "
                             "from a 3DOF run (launchtool compare provides it)")
        layout = state_layout(n_elements, rigid_body=True, filters_per_channel=n_filters)
    target = mission.target
    energy = target is not None and target.cutoff() == "energy"
    sma = target.target_semi_major_axis_m(earth.radius_m) if energy and target else None
    integration = Integration(
        mission.integration.step_s, mission.integration.max_time_s,
        (target.inertial_speed_mps or 0.0) if target else 0.0, energy,
        -earth.mu_m3_s2 / (2.0 * sma) if sma else 0.0)
    y0 = np.zeros(layout.size)
    y0[0:3], y0[3:6] = r0, v0
    y0[layout.propellant:layout.propellant + n_elements] = [e.propellant_mass_kg
                                                            for e in vehicle.elements]
    y0[layout.pitch] = theta0
    if six:
        quaternion, rates = records.rigid_body_initial_attitude(mission, frame, theta0, psi0)
        y0[layout.quaternion:layout.quaternion + 4] = quaternion
        y0[layout.body_rates:layout.body_rates + 3] = rates
    problem = Problem(
        MODEL_NAMES.index(model), layout, earth, records.atmosphere_record(mission),
        records.wind_record(wind), propulsion, records.aero_record(vehicle),
        records.mass_properties_record(vehicle),
        records.steering_record(mission, frame, theta0, psi0),
        records.pitch_loop_record(mission, autopilot),
        rigid, sequence.table, sequence.events, integration, y0)
    info = ProblemInfo(
        mission=mission, vehicle=vehicle, mission_path=mission_path, vehicle_path=vehicle_path,
        wind=wind, element_names=[e.name for e in vehicle.elements],
        phase_names=[p.name for p in mission.phases],
        item_names=[i.name for i in vehicle.jettison_items],
        event_names=[event.name for event in mission.events],
        final_elements=final_elements(sequence), model=model)
    if mission.launch_site is not None:
        check_liftoff(problem, files[0], mission.launch_site.altitude_m)
    return problem, info


def phase_configuration(problem: Problem, p: int, events: np.ndarray
                        ) -> tuple[float, np.ndarray]:
    """The inert mass (kg) and the attached elements (bool per element) of phase ``p`` once
    the events fired in ``events`` (the propagator's event rows: time NaN, not fired) have
    acted, as the propagator flies it."""
    stack = apply_events(dynamics_of(problem), phase_stack(problem.propulsion, p), events)
    attached = np.array([bool((stack.attached >> e) & 1)
                         for e in range(problem.layout.n_elements)], dtype=bool)
    return float(stack.inert_mass_kg), attached


def compile_mission(loaded: LoadedMission, model: str = "3dof",
                    command: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                    ) -> tuple[Problem, ProblemInfo]:
    """:func:`compile_problem` of a loaded mission: as its files gave it, or changed in
    memory (a dispersion set's plan wind, a steering applied); ``command`` as there."""
    return compile_problem(loaded.mission, loaded.vehicle, loaded.wind, loaded.mission_path,
                           loaded.vehicle_path, model=model, command=command)


def check_liftoff(problem: Problem, file: str, site_altitude_m: float) -> None:
    """A vehicle that cannot rise off the pad is an input error, not a trajectory."""
    # The model's pressure (air_at's, which scales only the density) from the function the
    # flight compiles anyway: air_at called from Python was a compile of its own (~1.2 s
    # of a first run: the whole atmosphere linked, optimised and made machine code again).
    atmosphere = problem.atmosphere
    _, pressure, _, _ = atmosphere_properties(
        atmosphere.model, float(site_altitude_m), atmosphere.density0_kg_m3,
        atmosphere.scale_height_m, atmosphere.temperature_K)
    propulsion = problem.propulsion
    thrust = 0.0
    for e in np.flatnonzero(propulsion.burning[0]):
        thrust += element_thrust_and_flow(propulsion.elements, propulsion.curves, int(e), 0.0,
                                          pressure)[0]
    layout = problem.layout
    propellant = problem.initial_state[layout.propellant:layout.propellant + layout.n_elements]
    mass = propulsion.inert_mass_kg[0] + float(np.sum(propellant[propulsion.attached[0]]))
    g = np.zeros(3)
    gravity_of(problem.earth, problem.initial_state[:3], g)
    weight = mass * float(np.linalg.norm(g))
    if thrust <= weight:
        raise InputError(
            file, "phases[0].ignite",
            f"vehicle cannot lift off: liftoff thrust {thrust / 1e3:.0f} kN is not more than "
            f"its weight {weight / 1e3:.0f} kN (thrust-to-weight {thrust / weight:.3f})",
        )

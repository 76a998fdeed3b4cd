"""Phase-by-phase propagation with fixed-step RK4 and exact event location (compiled).

Every phase is integrated with a fixed number of equal RK4 steps ``n`` over its length
``L``: ``h = L / n``. A phase whose length is known when it starts (a time, a duration, the
burnout of an element) takes that length directly. A phase that ends at a state event
(heating threshold, altitude, insertion) is found in three moves, none of which
re-integrates the phase:

1. a march at the bracketing step (four nominal steps, or four of ``max_duration / steps``)
   finds the step in which the event function changes sign; the derivative at each step's
   end is the next step's first stage, so the march costs four evaluations a step;
2. the root inside that step comes from the step's own data: the cubic Hermite interpolant
   of the state through both ends (values and derivatives), the event function evaluated
   on it, Illinois iterations on the time;
3. the phase is then flown once in its ``n`` equal steps to that length, and a short RK4
   step from its end (``|dt|`` about the interpolation error, 1e-5 s) lands on the event to
   ~1e-10 s, by secant iterations on the event function.

The terminal state is therefore a smooth function of the steering parameters to the
integrator's precision (the step count is fixed), which the optimiser relies on. A guided
phase flies a step per guidance cycle instead: a heating or altitude event is located
inside the step it falls in (as in 2.) and that step flown again to it; an insertion
phase's last step ends at the predicted cutoff, and lands on the cutoff event as in 3.

:func:`propagate` allocates a trajectory's arrays; :func:`_fly_phases` (hot, the helpers
below inlined into it) flies each phase in named parts: the hand-over at its start
(:func:`_hand_over`: ignition times, the attitude and air data the phase starts from); its
length (:func:`_known_length`, or the march, :func:`_march_length`); the integrator that
flies it, point mass, 6DOF rigid body or guided (:func:`_fly_point_mass_phase`,
:func:`_fly_6dof_phase`, :func:`_fly_guided_phase`; the last two through overloads that
compile to stubs for a problem without a rigid body or a guided phase); the landing on
its event, written once (:func:`_land_on_event`: the state events and the guided
insertion cutoff differ only in their bracket and in what they check afterwards); and the
bookkeeping
(:func:`_flight_status`). The arrays that travel together go as records: the recorded
history (:class:`Recorder`), the guidance (:class:`Guidance`), all the arrays a phase is
flown into (:class:`Flight`), and how a phase ends (:class:`PhaseEnd`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from launchtool.dynamics.channels import (
    AX_ALPHA,
    AX_ALPHA_TOTAL,
    AX_ALTITUDE,
    AX_BETA,
    AX_DYNAMIC_PRESSURE,
    AX_HEATING,
    AX_INERTIAL_SPEED,
    AX_PITCH,
    AX_PITCH_COMMAND,
    AX_PRESSURE,
    AX_Q_ALPHA,
    AX_SIZE,
    AX_YAW,
)
from launchtool.dynamics.rigid_body import (
    NoRigidBody,
    RigidBody,
    autopilot_sample,
    evaluate_6dof,
)
from launchtool.dynamics.state import MODEL_6DOF, MODEL_ENHANCED, StateLayout
from launchtool.dynamics.translational import (
    W_COUNT,
    W_HELD,
    WC_ALL_CHANNELS,
    WC_EVALUATIONS,
    WORK_ROWS,
    PhaseModel,
    evaluate,
)
from launchtool.environment.atmosphere import Atmosphere
from launchtool.environment.earth import Earth
from launchtool.environment.wind import Wind
from launchtool.guidance.autopilot import DS_NEXT_SAMPLE
from launchtool.guidance.enhanced import PitchLoop
from launchtool.guidance.peg import (
    CYCLE_PASSES,
    ENGAGE_PASSES,
    GS_ENGAGED,
    GS_SIZE,
    GW_ROWS,
    MAX_STAGES,
    ST_DURATION,
    ST_SIZE,
    ST_TAU,
    ST_VE,
    GuidanceTarget,
    NoGuidance,
    engage,
    peg_cycle,
)
from launchtool.guidance.phase_start import (
    PS_ALPHA0,
    PS_BETA0,
    PS_HEATING,
    PS_IGNITION,
    PS_LENGTH,
    PS_PSI,
    PS_T_START,
    PS_THETA,
)
from launchtool.guidance.steering import LAW_GUIDED, law_of
from launchtool.numerics import (
    OVERLOAD_OPTIONS,
    cold,
    copy_into,
    hot,
    linked_only,
    once_a_flight,
)
from launchtool.simulation.phases import (
    END_ALTITUDE,
    END_ALTITUDE_ABOVE,
    END_BURNOUT,
    END_DURATION,
    END_DYNAMIC_PRESSURE_BELOW,
    END_HEATING_BELOW,
    END_INSERTION,
    END_TIME,
    EventTable,
    Integration,
)
from launchtool.vehicle.aerodynamics import Aero
from launchtool.vehicle.mass_properties import MassProperties
from launchtool.vehicle.propulsion import (
    EL_DRY,
    EL_KIND,
    KIND_LIQUID,
    PhaseStack,
    Propulsion,
    element_thrust_and_flow,
    mass_and_thrust,
    phase_stack,
    time_to_depletion,
)

# Trajectory status
STATUS_RUNNING = 0
STATUS_INSERTED = 1
STATUS_IMPACT = 2
STATUS_DIVERGED = 3
STATUS_DEPLETED = 4
STATUS_TIME_LIMIT = 5
STATUS_COMPLETED = 6
STATUS_TUMBLING = 7
STATUS_NAMES = (
    "running",
    "inserted",
    "impact",
    "diverged",
    "propellant_depleted",
    "time_limit",
    "completed",
    "tumbling",
)

# Summary vector of one trajectory: placard maxima and when they occur
SU_MAX_Q = 0
SU_T_MAX_Q = 1
SU_MAX_Q_ALPHA = 2
SU_T_MAX_Q_ALPHA = 3
SU_EVALUATIONS = 4  # derivative evaluations the trajectory cost
SU_SIZE = 5

IMPACT_ALTITUDE_M = -1.0  # below the ellipsoid by more than this ends the flight
TUMBLE_ALPHA_RAD = 0.5  # 6DOF: a total angle of attack beyond ~29 deg ...
TUMBLE_MIN_Q_PA = 1000.0  # ... with real dynamic pressure means control is lost
LENGTH_TOLERANCE_S = 1e-10
# The march brackets a state event at this many of the phase's steps (the nominal step, or
# max_duration / steps): it only brackets, the event is located on the phase's own steps.
BRACKET_STEPS = 4
MAX_REFINEMENTS = 12

# Rows of the stage array of a workspace
K1, K2, K3, K4, Y_STAGE, Y_SAVE, Y_A, K_A, Y_B, K_B = range(10)
STAGE_ROWS = 10

# Columns of a flight's event record: when each event fired (NaN: not yet) and the
# free-molecular heating there (the fairing placard).
EV_TIME = 0
EV_HEATING = 1
EV_SIZE = 2
NO_STOP = -1  # no known-time event ahead
DEPLETION_STOP = -2  # the stop ahead is an element running dry (ends the flight)


class Dynamics(NamedTuple):
    """The records the equations of motion read (the hot path binds only these)."""

    model: int
    layout: StateLayout
    earth: Earth
    atmosphere: Atmosphere
    wind: Wind
    propulsion: Propulsion
    aero: Aero
    mass_properties: MassProperties
    frame: np.ndarray
    steer_table: np.ndarray
    pitch_loop: PitchLoop
    rigid_body: RigidBody | NoRigidBody
    events: EventTable  # the mission's events (what they do to the configuration)


class PhaseEnd(NamedTuple):
    """How a phase ends, as its event function reads it: the END_* kind, its value (W/m^2
    or m for a state event) and the insertion cutoff (speed or energy)."""

    kind: int
    value: float
    integration: Integration


class Recorder(NamedTuple):
    """The recorded history, a row per step start and phase end: time (s), state, derived
    quantities (AX_* channels) and phase index. Arrays of no rows record nothing; a
    derived-quantity array of one column records q-alpha alone there (and no state: the
    flight then derives only what it reads, as unrecorded)."""

    t: np.ndarray
    y: np.ndarray
    aux: np.ndarray
    phase: np.ndarray


class Guidance(NamedTuple):
    """The closed-loop guidance of a flight (launchtool.guidance.peg): the cutoff state it
    aims at, and its memory, engaged at the first guided phase and carried across the later
    ones: its state (GS_* slots), its vector work rows (GW_ROWS x 3), the stage table of
    the burn left (MAX_STAGES x ST_SIZE) and each stage's burn time (s)."""

    target: GuidanceTarget | NoGuidance  # NoGuidance: no phase is guided
    state: np.ndarray
    work: np.ndarray
    stage_table: np.ndarray
    burn: np.ndarray


class Flight(NamedTuple):
    """The arrays one trajectory's phases are flown into, besides its state and the
    phase-start values: the workspace (:func:`new_workspace`), the state at the phase's
    end, the phase's placard maxima (SU_* slots), the recorded history, the guidance, the
    6DOF flight computer's discrete state (DS_* slots), and the hand-over's scratch (the
    previous phase's start values, a derivative), and the events: when each fired
    (EV_* columns; rows already fired on entry are a hand-over's), the event functions at
    the last point looked at and now, and the march's own copy of the firings."""

    ws: tuple
    y_end: np.ndarray
    local: np.ndarray
    rec: Recorder
    guidance: Guidance
    dstate: np.ndarray
    prev_ps: np.ndarray
    dy: np.ndarray
    events: np.ndarray  # (N, EV_SIZE)
    event_g: np.ndarray  # (N, 2): previous, current
    march_events: np.ndarray  # (N, EV_SIZE)


class PhaseStarts(NamedTuple):
    """What a flight held where each of its phases started, all a later flight needs to
    fly on from there (:func:`propagate`'s ``start_phase``): the state, the placard
    summary so far (its SU_EVALUATIONS slot: the derivative evaluations so far) and the
    event rows (EV_* columns). Arrays of no rows keep nothing."""

    state: np.ndarray  # (P, n_state)
    summary: np.ndarray  # (P, SU_SIZE)
    events: np.ndarray  # (P, n_events, EV_SIZE)


def phase_starts(n_phases: int, n_state: int, n_events: int, cases: int | None = None
                 ) -> PhaseStarts:
    """Room for what a flight holds at each of its ``n_phases`` phase starts (zero: keeps
    none); with ``cases``, for that many flights, the case first."""
    lead = () if cases is None else (cases,)
    return PhaseStarts(np.zeros((*lead, n_phases, n_state)), np.zeros((*lead, n_phases, SU_SIZE)),
                       np.zeros((*lead, n_phases, n_events, EV_SIZE)))


@linked_only
def new_guidance(target: GuidanceTarget | NoGuidance) -> Guidance:
    """The guidance of a flight, not yet engaged."""
    return Guidance(target, np.zeros(GS_SIZE), np.zeros((GW_ROWS, 3)),
                    np.zeros((MAX_STAGES, ST_SIZE)), np.zeros(MAX_STAGES))


@njit(cache=True, inline="always")
def dynamics_of(problem) -> Dynamics:
    """The hot path's view of a problem."""
    return Dynamics(problem.model, problem.layout, problem.earth, problem.atmosphere,
                    problem.wind, problem.propulsion, problem.aero, problem.mass_properties,
                    problem.steering.frame, problem.steering.table, problem.pitch_loop,
                    problem.rigid_body, problem.events)


@linked_only
def phase_model(problem, p: int) -> PhaseModel:
    """Phase ``p`` as the scalars the equations of motion read."""
    table = problem.phases
    return PhaseModel(p, table.aero_set[p], table.powered[p], table.closed_loop[p],
                      law_of(problem.steering, p), phase_stack(problem.propulsion, p))


@linked_only
def new_workspace(n_state: int):
    """Scratch arrays of one trajectory: RK4 stages and march buffers, aux at the step start
    and a scratch aux, and the kernels' vector work rows (the 6DOF's held gimbal commands
    among them)."""
    return np.zeros((STAGE_ROWS, n_state)), np.zeros((2, AX_SIZE)), np.zeros((WORK_ROWS, 3))


@njit(cache=True, inline="always")
def is_rigid_body(dyn: Dynamics, phase: PhaseModel) -> bool:
    """The phase is flown with the 6DOF rigid-body model."""
    return dyn.model == MODEL_6DOF and phase.closed_loop


def _carries_rigid_body(dyn) -> bool:
    """At compile time: does this Dynamics type carry a RigidBody (not NoRigidBody)?"""
    field_type = dyn.types[dyn.fields.index("rigid_body")]
    return getattr(field_type, "instance_class", None) is not NoRigidBody


def rigid_body_derivative(dyn, phase, t, y, ps, dy, aux, work, full):
    """The 6DOF's derivative; compiled only for problems that carry a rigid body."""


@overload(rigid_body_derivative, jit_options=OVERLOAD_OPTIONS)
def _rigid_body_derivative(dyn, phase, t, y, ps, dy, aux, work, full):
    if not _carries_rigid_body(dyn):
        return lambda dyn, phase, t, y, ps, dy, aux, work, full: None

    def impl(dyn, phase, t, y, ps, dy, aux, work, full):
        evaluate_6dof(dyn.earth, dyn.atmosphere, dyn.wind, dyn.propulsion, dyn.aero,
                      dyn.mass_properties, dyn.pitch_loop, dyn.rigid_body, dyn.frame,
                      dyn.layout, phase, t, y, ps, dy, aux, work, full)
    return impl


@hot
def derivative(dyn: Dynamics, phase: PhaseModel, t: float, y: np.ndarray, ps: np.ndarray,
               dy: np.ndarray, aux: np.ndarray, work: np.ndarray, full: bool):
    """State derivative of the model that flies the phase (counted in ``work[W_COUNT]``)."""
    work[W_COUNT, WC_EVALUATIONS] += 1.0
    if is_rigid_body(dyn, phase):
        rigid_body_derivative(dyn, phase, t, y, ps, dy, aux, work, full)
    else:
        evaluate(dyn.earth, dyn.atmosphere, dyn.wind, dyn.propulsion, dyn.aero,
                 dyn.mass_properties, dyn.pitch_loop, dyn.frame, dyn.steer_table, dyn.layout,
                 dyn.model == MODEL_ENHANCED, phase, t, y, ps, dy, aux, work, full)


@hot
def rk4_rest(dyn: Dynamics, phase: PhaseModel, t: float, y: np.ndarray, h: float,
             ps: np.ndarray, stages: np.ndarray, k1: int, scratch: np.ndarray,
             work: np.ndarray, y_out: np.ndarray):
    """The rest of a classical RK4 step whose first stage ``stages[k1]`` is known."""
    n = y.shape[0]
    ys = stages[Y_STAGE]
    f1 = stages[k1]
    k2 = stages[K2]
    k3 = stages[K3]
    k4 = stages[K4]
    for i in range(n):
        ys[i] = y[i] + 0.5 * h * f1[i]
    derivative(dyn, phase, t + 0.5 * h, ys, ps, k2, scratch, work, False)
    for i in range(n):
        ys[i] = y[i] + 0.5 * h * k2[i]
    derivative(dyn, phase, t + 0.5 * h, ys, ps, k3, scratch, work, False)
    for i in range(n):
        ys[i] = y[i] + h * k3[i]
    derivative(dyn, phase, t + h, ys, ps, k4, scratch, work, False)
    for i in range(n):
        y_out[i] = y[i] + h / 6.0 * (f1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@hot
def rk4_step(dyn: Dynamics, phase: PhaseModel, t: float, y: np.ndarray, h: float,
             ps: np.ndarray, stages: np.ndarray, auxes: np.ndarray, work: np.ndarray,
             y_out: np.ndarray):
    """One classical RK4 step; ``auxes[0]`` is left holding the values at the step start."""
    derivative(dyn, phase, t, y, ps, stages[K1], auxes[0], work, True)
    rk4_rest(dyn, phase, t, y, h, ps, stages, K1, auxes[1], work, y_out)


@hot
def event_value(dyn: Dynamics, end: PhaseEnd, y: np.ndarray, aux: np.ndarray) -> float:
    """Event function of a state-event phase; the event is where it crosses zero."""
    if end.kind == END_HEATING_BELOW:
        return end.value - aux[AX_HEATING]
    if end.kind == END_ALTITUDE or end.kind == END_ALTITUDE_ABOVE:
        return aux[AX_ALTITUDE] - end.value
    if end.kind == END_DYNAMIC_PRESSURE_BELOW:
        return end.value - aux[AX_DYNAMIC_PRESSURE]
    integration = end.integration
    r = np.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    if integration.cutoff_on_energy:
        # Insertion: specific orbital energy reaches the target orbit's (its semi-major axis).
        v2 = y[3] ** 2 + y[4] ** 2 + y[5] ** 2
        return 0.5 * v2 - dyn.earth.mu_m3_s2 / r - integration.target_energy_J_kg
    # Insertion: inertial speed reaches the target (or the local circular speed).
    target = integration.target_speed_mps
    if target <= 0.0:
        target = np.sqrt(dyn.earth.mu_m3_s2 / r)
    return aux[AX_INERTIAL_SPEED] - target


# --- events: criteria met wherever the flight is ------------------------------------------


class DepletionRule(NamedTuple):
    """Which burning elements running dry end a phase's flight: all but the one whose
    burnout ends it (``skip_end``) or bounds it (``skip_bound``, a first_of), and, with
    ``past`` (the optimiser's continuation), no liquid one."""

    skip_end: int
    skip_bound: int
    past: bool


@njit(cache=True, inline="always")
def _fired(events: np.ndarray, i: int) -> bool:
    return not np.isnan(events[i, EV_TIME])


@hot
def apply_events(dyn: Dynamics, stack: PhaseStack, events: np.ndarray) -> PhaseStack:
    """A phase's configuration as the phase order gives it (``stack``) with the actions of
    every event fired so far: jettisoned elements and items leave (their dry and item mass
    with them), lit elements burn, cut-off and burned-out ones stop."""
    table = dyn.events
    inert = stack.inert_mass_kg
    gone = 0
    lit = 0
    off = 0
    for i in range(table.kind.shape[0]):
        if not _fired(events, i):
            continue
        gone |= table.jettison[i]
        lit |= table.ignite[i]
        off |= table.cutoff[i]
        if table.kind[i] == END_BURNOUT:
            off |= 1 << table.element[i]
        inert -= table.item_mass_kg[i]
    elements = dyn.propulsion.elements
    attached = stack.attached
    for e in range(elements.shape[0]):
        if (gone >> e) & 1 and (attached >> e) & 1:
            inert -= elements[e, EL_DRY]
    attached &= ~gone
    return PhaseStack((stack.burning | lit) & ~off & attached, attached, inert)


@njit(cache=True, inline="always")
def _configured(dyn: Dynamics, phase: PhaseModel, events: np.ndarray) -> PhaseModel:
    """``phase`` in the configuration the events fired so far leave (itself when the
    mission has no events)."""
    if dyn.events.kind.shape[0] == 0:
        return phase
    stack = apply_events(dyn, phase_stack(dyn.propulsion, phase.index), events)
    return PhaseModel(phase.index, phase.aero_set, stack.burning != 0, phase.closed_loop,
                      phase.law, stack)


@njit(cache=True, inline="always")
def _event_end(dyn: Dynamics, end: PhaseEnd, i: int) -> PhaseEnd:
    """Event ``i``'s criterion as an event function reads it."""
    return PhaseEnd(dyn.events.kind[i], dyn.events.value[i], end.integration)


@njit(cache=True, inline="always")
def _watched(dyn: Dynamics, end: PhaseEnd, events: np.ndarray, i: int) -> bool:
    """Event ``i`` is a state event not yet fired, looked for in a phase ending at ``end``:
    one with the phase end's own criterion is not (it fires where the phase ends on it)."""
    kind = dyn.events.kind[i]
    if _fired(events, i) or kind in (END_TIME, END_BURNOUT):
        return False
    return not (kind == end.kind and dyn.events.value[i] == end.value)


@njit(cache=True, inline="always")
def _any_watched(dyn: Dynamics, end: PhaseEnd, events: np.ndarray) -> bool:
    for i in range(dyn.events.kind.shape[0]):  # noqa: SIM110 (numba compiles loops)
        if _watched(dyn, end, events, i):
            return True
    return False


@hot
def _event_values(dyn: Dynamics, end: PhaseEnd, events: np.ndarray, y: np.ndarray,
                  aux: np.ndarray, g: np.ndarray) -> bool:
    """The watched events' functions at a point (``aux`` its derived quantities) into
    ``g[:, 1]``; whether one crossed zero upward since ``g[:, 0]``."""
    crossed = False
    for i in range(dyn.events.kind.shape[0]):
        if _watched(dyn, end, events, i):
            g[i, 1] = event_value(dyn, _event_end(dyn, end, i), y, aux)
            crossed = crossed or (g[i, 0] < 0.0 <= g[i, 1])
    return crossed


@njit(cache=True, inline="always")
def _shift_values(g: np.ndarray):
    """The current event functions become the previous ones."""
    for i in range(g.shape[0]):
        g[i, 0] = g[i, 1]


@hot
def _earliest_crossing(dyn, end, phase, events, g, t, h, ps, ws):
    """Of the watched events that crossed inside the step ``[t, t + h]`` (its ends and
    derivatives in ``stages[Y_A], [K_A], [Y_B], [K_B]``), the first: located on the step's
    Hermite interpolant. Returns ``(i, tau, rate)``; ``i`` -1 when none crossed."""
    best = -1
    tau_best = np.inf
    rate_best = 0.0
    for i in range(dyn.events.kind.shape[0]):
        if _watched(dyn, end, events, i) and g[i, 0] < 0.0 <= g[i, 1]:
            tau, rate = _locate_in_step(dyn, _event_end(dyn, end, i), phase, t, h, g[i, 0],
                                        g[i, 1], ps, ws)
            if tau < tau_best:
                best, tau_best, rate_best = i, tau, rate
    return best, tau_best, rate_best


@hot
def _time_to_first_depletion(dyn, stack, events, t, y, ps, rule) -> float:
    """When (s from ``t``) the first element burning in ``stack`` runs dry, of those whose
    running dry ends the flight (``rule``; an element whose burnout is an event yet to fire
    is not one: its burnout is that event)."""
    elements = dyn.propulsion.elements
    first = dyn.layout.propellant
    table = dyn.events
    limit = np.inf
    for e in range(elements.shape[0]):
        if rule.past and elements[e, EL_KIND] == KIND_LIQUID:
            continue
        if not ((stack.burning >> e) & 1 and (stack.attached >> e) & 1) or (
                e == rule.skip_end or e == rule.skip_bound):
            continue
        pending = False
        for i in range(table.kind.shape[0]):
            pending = pending or (table.kind[i] == END_BURNOUT and table.element[i] == e
                                  and not _fired(events, i))
        if not pending:
            limit = min(limit, time_to_depletion(elements, e, y[first + e],
                                                 t - ps[PS_IGNITION + e]))
    return limit


@hot
def _next_stop(dyn, phase, t, y, ps, events, rule, with_depletion):
    """The first known-time event ahead of ``t`` (a time, a burning element's burnout) as
    ``(time, i)``, or with ``with_depletion`` an element running dry first (``i``
    DEPLETION_STOP); ``(inf, NO_STOP)`` when there is none."""
    table = dyn.events
    elements = dyn.propulsion.elements
    first = dyn.layout.propellant
    best = np.inf
    which = NO_STOP
    for i in range(table.kind.shape[0]):
        if _fired(events, i):
            continue
        kind = table.kind[i]
        t_i = np.inf
        if kind == END_TIME:
            t_i = max(table.value[i], t)
        elif kind == END_BURNOUT:
            e = table.element[i]
            if (phase.stack.burning >> e) & 1:
                t_i = t + max(0.0, time_to_depletion(elements, e, y[first + e],
                                                     t - ps[PS_IGNITION + e]))
        if t_i < best:
            best, which = t_i, i
    if with_depletion:
        t_dry = t + _time_to_first_depletion(dyn, phase.stack, events, t, y, ps, rule)
        if t_dry < best:
            best, which = t_dry, DEPLETION_STOP
    return best, which


@hot
def _fire(dyn: Dynamics, i: int, t: float, aux: np.ndarray, events: np.ndarray,
          ps: np.ndarray):
    """Event ``i`` fires at ``t`` (``aux`` the derived quantities there): its time and
    heating recorded, the elements it lights given their ignition time."""
    events[i, EV_TIME] = t
    events[i, EV_HEATING] = aux[AX_HEATING]
    lit = dyn.events.ignite[i]
    for e in range(dyn.layout.n_elements):
        if (lit >> e) & 1:
            ps[PS_IGNITION + e] = t


@hot
def _fire_due(dyn, phase, t, y, ps, events, rule, aux, t_end):
    """Fire every known-time event due by ``t_end`` (a phase's end, or its start),
    returning the phase in the configuration they leave."""
    for _ in range(dyn.events.kind.shape[0]):
        t_stop, i = _next_stop(dyn, phase, t, y, ps, events, rule, False)
        if i < 0 or t_stop > t_end + 1e-9:
            break
        _fire(dyn, i, t, aux, events, ps)
        phase = _configured(dyn, phase, events)
    return phase


@hot
def _state_ok(y: np.ndarray) -> bool:
    for i in range(y.shape[0]):  # noqa: SIM110 (numba compiles loops, not all(genexpr))
        if not np.isfinite(y[i]):
            return False
    return True


@njit(cache=True, inline="always")
def _track_placards(aux: np.ndarray, t: float, local_summary: np.ndarray):
    """Keep the phase's max dynamic pressure and max q-alpha (at step starts)."""
    if aux[AX_DYNAMIC_PRESSURE] > local_summary[SU_MAX_Q]:
        local_summary[SU_MAX_Q] = aux[AX_DYNAMIC_PRESSURE]
        local_summary[SU_T_MAX_Q] = t
    if aux[AX_Q_ALPHA] > local_summary[SU_MAX_Q_ALPHA]:
        local_summary[SU_MAX_Q_ALPHA] = aux[AX_Q_ALPHA]
        local_summary[SU_T_MAX_Q_ALPHA] = t


@njit(cache=True, inline="always")
def _keep_larger(summary: np.ndarray, local: np.ndarray, value: int, time: int):
    """The flight's maximum of a placard quantity (slot ``value``, its time in slot
    ``time``) updated with a phase's."""
    if local[value] > summary[value]:
        summary[value] = local[value]
        summary[time] = local[time]


@hot
def _record(rec: Recorder, row: int, t: float, y: np.ndarray, aux: np.ndarray, p: int):
    """Row ``row`` of the history, when the recorder has room for it (q-alpha alone in a
    recorder of one derived column)."""
    if row < rec.t.shape[0]:
        rec.t[row] = t
        if rec.aux.shape[1] == 1:
            rec.aux[row, 0] = aux[AX_Q_ALPHA]
        else:
            copy_into(rec.y[row], y)
            copy_into(rec.aux[row], aux)
        rec.phase[row] = p


@njit(cache=True, inline="always")
def _step_stop(y_start: np.ndarray, y_out: np.ndarray, aux: np.ndarray) -> int:
    """Whether a step from ``y_start`` (``aux`` its derived quantities) to ``y_out`` ends
    the flight: STATUS_DIVERGED when the state stopped being finite, STATUS_IMPACT when
    the step started below ground (``y_out`` is set back to its start), else
    STATUS_RUNNING."""
    if not _state_ok(y_out):
        return STATUS_DIVERGED
    if aux[AX_ALTITUDE] < IMPACT_ALTITUDE_M:
        copy_into(y_out, y_start)
        return STATUS_IMPACT
    return STATUS_RUNNING


@hot
def integrate_phase(dyn, end, phase, t0, y0, length, n, ps, ws, y_out, local_summary, rec,
                    rec_start, events, g, rule):
    """Integrate a phase over ``length`` seconds in ``n`` equal RK4 steps.

    Records ``n + 1`` rows from ``rec_start`` (when recording) and tracks the phase's
    placard maxima. With events still to fire, :func:`_integrate_phase_with_events` flies
    it. Returns ``(status, steps_done, rows, length_flown, phase)``: status running, impact
    (the state is left at the start of the step that began below ground), diverged, or
    (events) depleted; ``phase`` in the configuration the events left.
    """
    if _events_ahead(dyn, events):
        return _integrate_phase_with_events(dyn, end, phase, t0, y0, length, n, ps, ws, y_out,
                                            local_summary, rec, rec_start, events, g, rule)
    stages, auxes, work = ws
    aux = auxes[0]
    h = length / n
    copy_into(y_out, y0)
    ycur = stages[Y_SAVE]
    local_summary[:] = 0.0
    p = phase.index
    for k in range(n):
        t = t0 + k * h
        copy_into(ycur, y_out)
        rk4_step(dyn, phase, t, ycur, h, ps, stages, auxes, work, y_out)
        _record(rec, rec_start + k, t, ycur, aux, p)
        _track_placards(aux, t, local_summary)
        stop = _step_stop(ycur, y_out, aux)
        if stop != STATUS_RUNNING:
            done = k + 1 if stop == STATUS_DIVERGED else k
            rows = done + (1 if stop == STATUS_IMPACT else 0)
            return stop, done, rows, done * length / n, phase
    # End point: one more evaluation for its derived quantities.
    derivative(dyn, phase, t0 + length, y_out, ps, stages[K1], aux, work, True)
    _record(rec, rec_start + n, t0 + length, y_out, aux, p)
    if aux[AX_ALTITUDE] < IMPACT_ALTITUDE_M and length > 0.0:
        return STATUS_IMPACT, n, n + 1, length, phase
    return STATUS_RUNNING, n, n + 1, length, phase


@njit(cache=True, inline="always")
def _events_ahead(dyn: Dynamics, events: np.ndarray) -> bool:
    """Some event has not fired yet."""
    for i in range(dyn.events.kind.shape[0]):  # noqa: SIM110 (numba compiles loops)
        if not _fired(events, i):
            return True
    return False


@njit(cache=True, inline="always")
def _back_to_crossing(dyn, end, phase, events, g, t_prev, span, here, ps, ws, y_out):
    """A watched event crossed zero over the step just flown from ``stages[Y_A]`` at
    ``t_prev`` (``span`` s, ``stages[K_A]`` its start's derivative) to ``here``
    (``stages[K1]`` its derivative): the first crossing located on the step's Hermite
    interpolant, and the step flown again from its start to there into ``y_out`` (which may
    be ``here``). Returns ``(i, tau, rate)``."""
    stages, auxes, work = ws
    copy_into(stages[Y_B], here)
    copy_into(stages[K_B], stages[K1])
    i, tau, rate = _earliest_crossing(dyn, end, phase, events, g, t_prev, span, ps, ws)
    rk4_step(dyn, phase, t_prev, stages[Y_A], tau, ps, stages, auxes, work, y_out)
    return i, tau, rate


@hot
def _integrate_phase_with_events(dyn, end, phase, t0, y0, length, n, ps, ws, y_out,
                                 local_summary, rec, rec_start, events, g, rule):
    """:func:`integrate_phase` with events to fire on the way, on the phase's own grid
    ``t0 + k h``:

    - a known-time event (a time, a burnout) inside a step ends a part-step there, fires,
      and a part-step goes on to the grid point;
    - a state event is looked for at each step start, whose derivative is evaluated anyway:
      when its function changed sign over the step before, the crossing is located on that
      step's Hermite interpolant, the step is flown again from its start to there and landed
      on it exactly (secant RK4 steps, :func:`_land_on_event`), the event fires, and a
      part-step goes on to the grid point. The step flown past it is thrown away.

    The grid does not move with the event, so the end state is continuous in the event's
    time (a step count that changed with it would jump). An event records two rows at its
    time (before and after its actions), as a phase boundary does."""
    stages, auxes, work = ws
    aux = auxes[0]
    h = length / n
    copy_into(y_out, y0)
    ycur = stages[Y_SAVE]
    local_summary[:] = 0.0
    p = phase.index
    t_end = t0 + length
    row = rec_start
    k = 0  # the grid step being flown: t0 + k h to t0 + (k + 1) h
    mid = False  # resumed inside step k, from t_mid (an event), not from its start
    t_mid = t0
    have_prev = False  # stages[Y_A], [K_A] and g[:, 0] hold the last point looked at
    t_prev = t0
    k_prev = 0
    at_stop = False
    watching = _any_watched(dyn, end, events)
    t_stop, i_stop = _next_stop(dyn, phase, t0, y0, ps, events, rule, True)
    steps = 0
    while True:
        t = t_mid if mid else (t_end if k >= n else t0 + k * h)
        copy_into(ycur, y_out)
        derivative(dyn, phase, t, ycur, ps, stages[K1], aux, work, True)
        if watching and _event_values(dyn, end, events, ycur, aux, g) and have_prev:
            # A state event inside the last step: fly that step again, to it.
            span = t - t_prev
            i, tau, rate = _back_to_crossing(dyn, end, phase, events, g, t_prev, span, ycur,
                                             ps, ws, y_out)
            derivative(dyn, phase, t_prev + tau, y_out, ps, stages[K1], aux, work, True)
            tau, finite = _land_on_event(dyn, _event_end(dyn, end, i), phase, t_prev, tau,
                                         rate, tau, span - tau, ps, ws, y_out, rec, row)
            row += 1
            if not finite:
                return STATUS_DIVERGED, steps, row - rec_start, t_prev - t0, phase
            _fire(dyn, i, t_prev + tau, aux, events, ps)
            phase = _configured(dyn, phase, events)
            mid, t_mid, k, have_prev, at_stop = True, t_prev + tau, k_prev, False, False
            watching = _any_watched(dyn, end, events)
            t_stop, i_stop = _next_stop(dyn, phase, t_mid, y_out, ps, events, rule, True)
            continue
        if at_stop:
            _record(rec, row, t, ycur, aux, p)
            row += 1
            if i_stop == DEPLETION_STOP:
                return STATUS_DEPLETED, steps, row - rec_start, t - t0, phase
            _fire(dyn, i_stop, t, aux, events, ps)
            phase = _configured(dyn, phase, events)
            have_prev, at_stop = False, False
            watching = _any_watched(dyn, end, events)
            t_stop, i_stop = _next_stop(dyn, phase, t, y_out, ps, events, rule, True)
            continue
        if k >= n:
            break
        t_next = t_end if k + 1 >= n else t0 + (k + 1) * h
        step = h if not mid else t_next - t
        to_stop = i_stop != NO_STOP and t_stop < t + step - 1e-9
        if to_stop:
            step = max(t_stop - t, 0.0)
        rk4_rest(dyn, phase, t, ycur, step, ps, stages, K1, auxes[1], work, y_out)
        steps += 1
        _record(rec, row, t, ycur, aux, p)
        row += 1
        _track_placards(aux, t, local_summary)
        stop = _step_stop(ycur, y_out, aux)
        if stop != STATUS_RUNNING:
            if stop == STATUS_IMPACT:
                return stop, steps - 1, row - rec_start, t - t0, phase
            return stop, steps, row - rec_start, t + step - t0, phase
        if watching:
            copy_into(stages[Y_A], ycur)
            copy_into(stages[K_A], stages[K1])
            _shift_values(g)
            have_prev, t_prev, k_prev = True, t, k
        if to_stop:
            mid, t_mid, at_stop = True, t + step, True
        else:
            mid = False
            k += 1
    # The end point (stages[K1] and aux hold its derivative and derived quantities).
    _record(rec, row, t_end, y_out, aux, p)
    row += 1
    if aux[AX_ALTITUDE] < IMPACT_ALTITUDE_M and length > 0.0:
        return STATUS_IMPACT, n, row - rec_start, length, phase
    return STATUS_RUNNING, n, row - rec_start, length, phase


@hot
def guided_stages(propulsion, layout, p, t, y, ps, mass, thrust, flow, stages, removed_kg,
                  removed):
    """The burn still to fly from phase ``p`` to the end, as the guidance's stage table
    (launchtool.guidance.peg ST_* rows): the current stage (``mass``, ``thrust`` and
    ``flow`` as measured) until its elements burn out, then each later set of burning
    elements from its ignition, in vacuum; the last stage is open-ended. Mass dropped
    within a stage (a fairing) is not foreseen: the guidance absorbs it when it happens.
    What events have dropped already (``removed_kg`` of inert mass, the elements of mask
    ``removed``) is left out of the later stages. Returns the number of stages."""
    elements = propulsion.elements
    burning = propulsion.burning
    attached = propulsion.attached
    n_phases = burning.shape[0]
    n_elements = layout.n_elements
    first = layout.propellant
    n = 0
    q = p
    while q < n_phases and n < MAX_STAGES:
        # The phases that burn the same elements as q form one stage.
        last = q
        while last + 1 < n_phases and _same_burning(burning, last + 1, q, n_elements):
            last += 1
        final = last == n_phases - 1 or n == MAX_STAGES - 1
        if n == 0:
            stage_mass, stage_thrust, stage_flow = mass, thrust, flow
        else:
            stage_mass = propulsion.inert_mass_kg[q] - removed_kg
            stage_thrust = 0.0
            stage_flow = 0.0
            for e in range(n_elements):
                if attached[q, e] and not (removed >> e) & 1:
                    # Elements burning in an earlier stage are spent by now.
                    spent = False
                    for r in range(p, q):
                        spent = spent or burning[r, e]
                    stage_mass += 0.0 if spent else y[first + e]
                if burning[q, e]:
                    f_e, m_e = element_thrust_and_flow(elements, propulsion.curves, e, 0.0, 0.0)
                    stage_thrust += f_e
                    stage_flow += m_e
        if not (stage_flow > 0.0 and stage_thrust > 0.0):
            break
        duration = np.inf
        if not final:
            for e in range(n_elements):
                if burning[q, e]:
                    since = t - ps[PS_IGNITION + e] if n == 0 else 0.0
                    duration = min(duration, time_to_depletion(elements, e, y[first + e],
                                                               since))
        stages[n, ST_DURATION] = duration
        stages[n, ST_VE] = stage_thrust / stage_flow
        stages[n, ST_TAU] = stage_mass / stage_flow
        n += 1
        q = last + 1
    return n


@njit(cache=True, inline="always")
def _same_burning(burning, a, b, n_elements) -> bool:
    for e in range(n_elements):  # noqa: SIM110 (numba compiles loops, not all(genexpr))
        if burning[a, e] != burning[b, e]:
            return False
    return True


@njit(cache=True, inline="always")
def _guidance_cycle(dyn: Dynamics, guidance: Guidance, phase: PhaseModel, t: float,
                    y: np.ndarray, ps: np.ndarray, pressure: float,
                    flows: np.ndarray, events: np.ndarray) -> float:
    """One cycle of the closed-loop guidance at time ``t`` from the vehicle as measured
    there (mass, thrust at the air ``pressure``, mass flow; ``flows`` is scratch): the
    stage table of the burn left, engagement at the first cycle, the solution re-solved.
    The later stages leave out what the events have dropped, and the jettison items of the
    events still to fire (a fairing that goes by event is planned gone by the next stage,
    as it was when a phase dropped it). Returns the time to go (s); NaN when nothing burns
    (the solution is held)."""
    layout = dyn.layout
    mass, _, thrust = mass_and_thrust(dyn.propulsion, phase.stack, t, y, layout.propellant,
                                      ps, PS_IGNITION, pressure, flows)
    flow = 0.0
    for e in range(layout.n_elements):
        flow -= flows[layout.propellant + e]
    if not (thrust > 0.0 and flow > 0.0):
        return np.nan
    stage_table = guidance.stage_table
    removed_kg = 0.0
    removed = 0
    if dyn.events.kind.shape[0] > 0:
        as_ordered = phase_stack(dyn.propulsion, phase.index)
        removed_kg = as_ordered.inert_mass_kg - phase.stack.inert_mass_kg
        removed = as_ordered.attached & ~phase.stack.attached
        for i in range(dyn.events.kind.shape[0]):
            if not _fired(events, i):
                removed_kg += dyn.events.item_mass_kg[i]
    n_stages = guided_stages(dyn.propulsion, layout, phase.index, t, y, ps, mass, thrust,
                             flow, stage_table, removed_kg, removed)
    passes = CYCLE_PASSES
    if guidance.state[GS_ENGAGED] == 0.0:
        engage(dyn.earth, guidance.target, y, stage_table, n_stages, guidance.state,
               guidance.work, guidance.burn)
        passes = ENGAGE_PASSES
    return peg_cycle(dyn.earth, guidance.target, t, y, stage_table, n_stages, passes,
                     guidance.state, ps, guidance.work, guidance.burn)


@njit(cache=True, inline="always")
def _event_in_step(dyn, end, phase, t, h, g_a, y_start, ps, ws, y_out):
    """Whether the state event of a guided phase falls inside the step just flown from
    ``y_start`` at ``t`` to ``y_out`` at ``t + h`` (``g_a`` the event function at its
    start): located from the step's own data (Hermite interpolant), the step is flown
    again to exactly there. Returns ``(step, crossed, g_b)``: the step's length, whether
    the event ended it, and the event function at the full step's end. ``auxes[0]`` is left
    holding the values at the step start."""
    stages, auxes, work = ws
    aux = auxes[0]
    copy_into(stages[Y_A], y_start)
    copy_into(stages[K_A], stages[K1])
    copy_into(stages[Y_B], y_out)
    start_aux_row = auxes[1]
    copy_into(start_aux_row, aux)
    derivative(dyn, phase, t + h, y_out, ps, stages[K_B], aux, work, True)
    g_b = event_value(dyn, end, y_out, aux)
    if (g_b >= 0.0 and g_a < 0.0) or (end.kind == END_ALTITUDE and g_b * g_a <= 0.0
                                        and g_b != g_a):
        step, _ = _locate_in_step(dyn, end, phase, t, h, g_a, g_b, ps, ws)
        rk4_step(dyn, phase, t, y_start, step, ps, stages, auxes, work, y_out)
        return step, True, g_b
    copy_into(aux, start_aux_row)  # the record keeps the step start's values
    return h, False, g_b


@njit(cache=True, inline="always")
def _events_in_step(dyn, end, phase, t, h, y_start, ps, ws, y_out, events, g):
    """The first watched event whose function crosses zero in the step just flown from
    ``y_start`` at ``t`` to ``y_out`` at ``t + h`` (``stages[K1]`` and ``auxes[0]`` its start's
    derivative and derived quantities, left as they were), located on the step's Hermite
    interpolant (one more evaluation, at the step's end). Returns ``(i, tau)``: -1 when
    none crossed."""
    stages, auxes, work = ws
    aux = auxes[0]
    _event_values(dyn, end, events, y_start, aux, g)
    _shift_values(g)
    copy_into(stages[Y_A], y_start)
    copy_into(stages[K_A], stages[K1])
    copy_into(stages[Y_B], y_out)
    start_aux_row = auxes[1]
    copy_into(start_aux_row, aux)
    derivative(dyn, phase, t + h, y_out, ps, stages[K_B], aux, work, True)
    i, tau = -1, h
    if _event_values(dyn, end, events, y_out, aux, g):
        i, tau, _ = _earliest_crossing(dyn, end, phase, events, g, t, h, ps, ws)
    copy_into(aux, start_aux_row)
    return i, tau


@hot
def integrate_guided_phase(dyn, end, guidance, phase, t0, y0, limit, ps, ws, y_out,
                           local_summary, rec, rec_start, events, g, rule):
    """Fly a guided phase: one RK4 step per guidance cycle, the guidance re-solved at each
    step start from the state there (engaged at the first guided phase, continued across
    the later ones), until the phase ends:

    - the insertion phase at the predicted cutoff: once the time to go is within the freeze
      (or one cycle) the solution is held and the last step ends exactly at the predicted
      cutoff time (the caller then lands on the cutoff event);
    - a heating or altitude phase at its event, located inside the step from the step's
      own data (Hermite interpolant) and flown to exactly;
    - any phase after ``limit`` seconds (its own length, or what propellant and time
      allow).

    Events fire on the way: a known-time one ends a step there, a state event found in a
    step (as the phase's own, :func:`_events_in_step`) ends the step at it; the next
    cycle starts from there, in the configuration it leaves.

    Returns ``(status, steps, rows_recorded, length, ended, rate, phase)``: status running,
    impact, diverged or (an element an event lit running dry) depleted; ``ended`` true
    when the phase's own end (cutoff or event) was reached before ``limit``; ``rate`` the
    insertion event function's rate over the last step; ``phase`` as the events left it.
    """
    stages, auxes, work = ws
    aux = auxes[0]
    cycle = phase.law.a
    freeze = phase.law.b
    copy_into(y_out, y0)
    ycur = stages[Y_SAVE]
    local_summary[:] = 0.0
    p = phase.index
    kind = end.kind
    insertion = kind == END_INSERTION
    state_event = kind in (END_HEATING_BELOW, END_ALTITUDE)
    t_end = t0 + limit
    t = t0
    k = 0
    frozen = False
    rate = 0.0
    # Air pressure and the event function at the start (the boundary's evaluation).
    pressure = aux[AX_PRESSURE]
    g_a = event_value(dyn, end, y_out, aux) if state_event else 0.0
    # Already past its threshold, a heating phase lasts no time.
    ended = state_event and g_a >= 0.0 and kind != END_ALTITUDE
    t_cut = t0 if ended else t_end
    watching = _any_watched(dyn, end, events)
    t_stop, i_stop = np.inf, NO_STOP
    if _events_ahead(dyn, events):
        t_stop, i_stop = _next_stop(dyn, phase, t0, y0, ps, events, rule, True)
    while t < t_cut - 1e-9:
        if not frozen:
            t_go = _guidance_cycle(dyn, guidance, phase, t, y_out, ps, pressure, stages[Y_B],
                                   events)
            if insertion and np.isfinite(t_go) and (t_go <= freeze or t_go <= cycle):
                frozen = True  # hold the solution; cut off at the predicted time
                t_cut = min(t + max(t_go, 0.0), t_end)
        h = min(cycle, t_cut - t)
        if h <= 0.0:
            break
        to_stop = i_stop != NO_STOP and t_stop < t + h - 1e-9
        if to_stop:
            h = max(t_stop - t, 0.0)
        copy_into(ycur, y_out)
        rk4_step(dyn, phase, t, ycur, h, ps, stages, auxes, work, y_out)
        # The cutoff event's value at the step start (frozen: an insertion phase): only the
        # last step's is needed.
        g_start = (event_value(dyn, end, ycur, aux)
                   if frozen and t + h >= t_cut - 1e-9 else 0.0)
        stop = _step_stop(ycur, y_out, aux)
        if stop != STATUS_RUNNING:
            _record(rec, rec_start + k, t, ycur, aux, p)
            if stop == STATUS_DIVERGED:
                return STATUS_DIVERGED, k + 1, k + 1, t + h - t0, False, 0.0, phase
            return STATUS_IMPACT, k, k + 1, t - t0, False, 0.0, phase
        t_cut_before, ended_before = t_cut, ended
        if state_event:
            # A sign change of the event function ends the phase inside the step.
            h, crossed, g_a = _event_in_step(dyn, end, phase, t, h, g_a, ycur, ps, ws, y_out)
            if crossed:
                t_cut = t + h
                ended = True
        fired = NO_STOP
        if watching:
            i, tau = _events_in_step(dyn, end, phase, t, h, ycur, ps, ws, y_out, events, g)
            if i >= 0:
                # An event before the step's end (and before the phase's own, if that
                # came in it): the step ends at the event.
                rk4_step(dyn, phase, t, ycur, tau, ps, stages, auxes, work, y_out)
                h, fired = tau, i
                t_cut, ended = t_cut_before, ended_before
        if to_stop and fired == NO_STOP:
            fired = i_stop
        _record(rec, rec_start + k, t, ycur, aux, p)
        _track_placards(aux, t, local_summary)
        pressure = aux[AX_PRESSURE]
        k += 1
        t += h
        if fired != NO_STOP:
            scratch = auxes[1]
            derivative(dyn, phase, t, y_out, ps, stages[K_B], scratch, work, True)
            if fired == DEPLETION_STOP:
                derivative(dyn, phase, t, y_out, ps, stages[K1], aux, work, True)
                _record(rec, rec_start + k, t, y_out, aux, p)
                return STATUS_DEPLETED, k, k + 1, t - t0, False, 0.0, phase
            _fire(dyn, fired, t, scratch, events, ps)
            phase = _configured(dyn, phase, events)
            watching = _any_watched(dyn, end, events)
            t_stop, i_stop = _next_stop(dyn, phase, t, y_out, ps, events, rule, True)
            if state_event:
                g_a = event_value(dyn, end, y_out, scratch)
        if t >= t_cut - 1e-9:
            t = t_cut
            if insertion and frozen and t_cut < t_end:
                ended = True  # (else the propellant or the time ran out first)
                derivative(dyn, phase, t, y_out, ps, stages[K1], aux, work, True)
                rate = (event_value(dyn, end, y_out, aux) - g_start) / h
    # End point (stages[K1] and aux hold its derivative and derived quantities).
    derivative(dyn, phase, t, y_out, ps, stages[K1], aux, work, True)
    _record(rec, rec_start + k, t, y_out, aux, p)
    if aux[AX_ALTITUDE] < IMPACT_ALTITUDE_M and t > t0:
        return STATUS_IMPACT, k, k + 1, t - t0, False, 0.0, phase
    return STATUS_RUNNING, k, k + 1, t - t0, ended, rate, phase


@hot
def _normalise_rigid_body(dyn: Dynamics, y: np.ndarray):
    """Keep the quaternion unit and the actuator inside its rate and position limits."""
    q0 = dyn.layout.quaternion
    norm = np.sqrt(y[q0] ** 2 + y[q0 + 1] ** 2 + y[q0 + 2] ** 2 + y[q0 + 3] ** 2)
    for i in range(4):
        y[q0 + i] /= norm
    rigid = dyn.rigid_body
    if rigid.autopilot and not rigid.ideal_actuator:
        act = dyn.layout.actuator
        limit = dyn.pitch_loop.gimbal_limit_rad
        rate = rigid.rate_limit_rad_s
        for k in (act, act + 2):
            y[k + 1] = min(rate, max(-rate, y[k + 1]))
            if abs(y[k]) > limit:
                y[k] = min(limit, max(-limit, y[k]))
                y[k + 1] = 0.0


@hot
def integrate_phase_6dof(dyn, end, phase, t0, y0, length, ps, ws, y_out, local_summary,
                         dstate, rec, rec_start, events, g, rule):
    """Integrate a closed-loop phase with the 6DOF: RK4 sub-steps aligned to the flight
    computer's sample clock (the autopilot runs at each sample instant and its gimbal
    commands are held in between).

    Events fire on the way: a known-time one ends a sub-step there; a state event is looked
    for at each sub-step start, before the autopilot samples there (the derivative is
    evaluated anyway), and found to have crossed in the sub-step before, that sub-step is
    flown again from its start to the crossing on its Hermite interpolant (the gimbal
    commands it held are still held). Returns ``(status, rows_recorded, time_reached,
    phase)``."""
    stages, auxes, work = ws
    aux = auxes[0]
    rigid = dyn.rigid_body
    period = rigid.period_s
    h_max = period / rigid.substeps
    t_end = t0 + length
    copy_into(y_out, y0)
    ycur = stages[Y_SAVE]
    scratch = stages[Y_A]  # the autopilot's scratch (16 values at least: the state is longer)
    local_summary[:] = 0.0
    t = t0
    rows = 0
    p = phase.index
    watching = _any_watched(dyn, end, events)
    have_prev = False  # stages[Y_A], [K_A] and g[:, 0]: the last sub-step's start
    t_prev, h_prev = t0, 0.0
    t_stop, i_stop = np.inf, NO_STOP
    if _events_ahead(dyn, events):
        t_stop, i_stop = _next_stop(dyn, phase, t0, y0, ps, events, rule, True)
    while True:
        crossed = False
        while t < t_end - 1e-12:
            sampled = rigid.autopilot and t >= dstate[DS_NEXT_SAMPLE] - 1e-9
            if sampled:
                derivative(dyn, phase, t, y_out, ps, stages[K1], aux, work, True)
                if watching and _event_values(dyn, end, events, y_out, aux, g) and have_prev:
                    crossed = True
                    break
                work[W_HELD, 0], work[W_HELD, 1] = autopilot_sample(
                    rigid, dyn.pitch_loop, t, y_out, aux, dstate, scratch)
                while dstate[DS_NEXT_SAMPLE] <= t + 1e-9:
                    dstate[DS_NEXT_SAMPLE] += period
            h = min(h_max, t_end - t)
            if rigid.autopilot:
                h = min(h, dstate[DS_NEXT_SAMPLE] - t)
            to_stop = i_stop != NO_STOP and t_stop < t + h - 1e-9
            if to_stop:
                h = max(t_stop - t, 0.0)
            copy_into(ycur, y_out)
            rk4_step(dyn, phase, t, ycur, h, ps, stages, auxes, work, y_out)
            if (not sampled and watching and _event_values(dyn, end, events, ycur, aux, g)
                    and have_prev):
                copy_into(y_out, ycur)  # (the sub-step just flown is thrown away)
                crossed = True
                break
            _normalise_rigid_body(dyn, y_out)
            _record(rec, rec_start + rows, t, ycur, aux, p)
            rows += 1
            _track_placards(aux, t, local_summary)
            stop = _step_stop(ycur, y_out, aux)
            if stop != STATUS_RUNNING:
                return stop, rows, t + h if stop == STATUS_DIVERGED else t, phase
            if (rigid.autopilot and aux[AX_DYNAMIC_PRESSURE] > TUMBLE_MIN_Q_PA
                    and aux[AX_ALPHA_TOTAL] > TUMBLE_ALPHA_RAD):
                return STATUS_TUMBLING, rows, t + h, phase
            if watching:
                copy_into(stages[Y_A], ycur)
                copy_into(stages[K_A], stages[K1])
                _shift_values(g)
                have_prev, t_prev, h_prev = True, t, h
            t += h
            if to_stop:
                at_event = auxes[1]
                derivative(dyn, phase, t, y_out, ps, stages[K_B], at_event, work, True)
                if i_stop == DEPLETION_STOP:
                    derivative(dyn, phase, t, y_out, ps, stages[K1], aux, work, True)
                    _record(rec, rec_start + rows, t, y_out, aux, p)
                    return STATUS_DEPLETED, rows, t, phase
                _fire(dyn, i_stop, t, at_event, events, ps)
                phase = _configured(dyn, phase, events)
                watching = _any_watched(dyn, end, events)
                have_prev = False
                t_stop, i_stop = _next_stop(dyn, phase, t, y_out, ps, events, rule, True)
        if not crossed:
            # The end point; an event may have crossed in the last sub-step.
            derivative(dyn, phase, t_end, y_out, ps, stages[K1], aux, work, True)
            crossed = watching and _event_values(dyn, end, events, y_out, aux, g) and have_prev
            if not crossed:
                break
        # A state event crossed in the sub-step from t_prev: flown again, to it.
        i, tau, _ = _back_to_crossing(dyn, end, phase, events, g, t_prev, h_prev, y_out, ps,
                                      ws, y_out)
        _normalise_rigid_body(dyn, y_out)
        t = t_prev + tau
        at_event = auxes[1]
        derivative(dyn, phase, t, y_out, ps, stages[K_B], at_event, work, True)
        _fire(dyn, i, t, at_event, events, ps)
        phase = _configured(dyn, phase, events)
        watching = _any_watched(dyn, end, events)
        have_prev = False
        t_stop, i_stop = _next_stop(dyn, phase, t, y_out, ps, events, rule, True)
    _record(rec, rec_start + rows, t_end, y_out, aux, p)
    return STATUS_RUNNING, rows, t_end, phase


@njit(cache=True, inline="always")
def _depletion_rule(problem, p: int) -> DepletionRule:
    """Which elements running dry end phase ``p``'s flight: not the one whose burnout ends
    it (its own end) or bounds it (a first_of). The optimiser's continuation burns liquid
    engines on past an empty tank where the phase waits for a state event (the insertion,
    a heating or an altitude): a flight that runs dry before its event goes on, smoothly,
    instead of ending there (Integration.burn_past_depletion)."""
    table = problem.phases
    kind = table.end_kind[p]
    past = problem.integration.burn_past_depletion and kind >= END_HEATING_BELOW
    return DepletionRule(table.end_element[p] if kind == END_BURNOUT else -1,
                         table.bound_element[p], past)


@njit(cache=True, inline="always")
def _depletion_limit(problem, dyn, phase, t, y, ps, events):
    """When (s from ``t``) the first element burning in ``phase`` (as the events left it)
    runs dry, of those whose running dry ends the flight (:func:`_depletion_rule`)."""
    return _time_to_first_depletion(dyn, phase.stack, events, t, y, ps,
                                    _depletion_rule(problem, phase.index))


@njit(cache=True, inline="always")
def _hermite(y_a, f_a, y_b, f_b, h, s, out):
    """Cubic Hermite interpolant of a step at fraction ``s`` (values and derivatives at
    both ends: third-order accurate, continuous with the step's end points)."""
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = (s3 - 2.0 * s2 + s) * h
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = (s3 - s2) * h
    for i in range(out.shape[0]):
        out[i] = h00 * y_a[i] + h10 * f_a[i] + h01 * y_b[i] + h11 * f_b[i]


@hot
def _locate_in_step(dyn, end, phase, t, h, g_a, g_b, ps, ws):
    """Root of the event function inside the step ``[t, t + h]`` from its own data: Illinois
    iterations on the Hermite interpolant. Returns ``(tau, rate)``: the time into the step
    and the event function's rate there."""
    stages, auxes, work = ws
    aux = auxes[0]
    trial = stages[Y_STAGE]
    lo, hi = 0.0, h
    g_lo, g_hi = g_a, g_b
    rate = (g_b - g_a) / h
    side = 0
    tau = h
    for _ in range(60):
        tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        _hermite(stages[Y_A], stages[K_A], stages[Y_B], stages[K_B], h, tau / h, trial)
        derivative(dyn, phase, t + tau, trial, ps, stages[K4], aux, work, True)
        g = event_value(dyn, end, trial, aux)
        if g * g_hi > 0.0:
            hi, g_hi = tau, g
            if side == -1:
                g_lo *= 0.5
            side = -1
        else:
            lo, g_lo = tau, g
            if side == 1:
                g_hi *= 0.5
            side = 1
        if hi - lo < 1e-9 or g == 0.0 or abs(g) < 1e-12 * (abs(g_a) + abs(g_b)):
            break
    if hi > lo:
        rate = (g_hi - g_lo) / (hi - lo) if g_hi != g_lo else rate
    return tau, rate


@hot
def _march_to_event(dyn, end, phase, t, y, limit, coarse, ps, ws, events, g, rule):
    """March at the bracketing step until the event function changes sign.

    Events still to fire fire on the way, in the march's own copy of the firings
    (``events``): a known-time one ends a part-step there, a state event is put at its
    crossing on the step's Hermite interpolant; the march goes on from there in the
    configuration it leaves (the phase is flown afterwards, and its events located then).

    Returns ``(found, length, rate, stop)``: the event's time into the phase from the
    step's Hermite interpolant and the event function's rate there, or the distance
    marched when it was not found; ``stop`` is STATUS_IMPACT when the march went below
    ground first (a falling vehicle can reach any speed), STATUS_DIVERGED when the state
    stopped being finite, else STATUS_RUNNING.
    """
    stages, auxes, work = ws
    aux = auxes[0]
    y_a = stages[Y_A]
    y_b = stages[Y_B]
    copy_into(y_a, y)
    derivative(dyn, phase, t, y_a, ps, stages[K_A], aux, work, True)
    kind = end.kind
    g0 = event_value(dyn, end, y_a, aux)
    if g0 >= 0.0 and kind != END_ALTITUDE:
        return True, 0.0, 0.0, STATUS_RUNNING
    ahead = _events_ahead(dyn, events)
    t_stop, i_stop = np.inf, NO_STOP
    if ahead:
        _event_values(dyn, end, events, y_a, aux, g)
        _shift_values(g)
        t_stop, i_stop = _next_stop(dyn, phase, t, y_a, ps, events, rule, False)
    tau = 0.0
    g_a = g0
    while tau < limit - 1e-12:
        h = min(coarse, limit - tau)
        to_stop = i_stop != NO_STOP and t_stop < t + tau + h - 1e-9
        if to_stop:
            h = max(t_stop - t - tau, 0.0)
        rk4_rest(dyn, phase, t + tau, y_a, h, ps, stages, K_A, auxes[1], work, y_b)
        if not _state_ok(y_b):
            return False, tau + h, 0.0, STATUS_DIVERGED
        derivative(dyn, phase, t + tau + h, y_b, ps, stages[K_B], aux, work, True)
        if aux[AX_ALTITUDE] < IMPACT_ALTITUDE_M and kind != END_ALTITUDE:
            return False, tau + h, 0.0, STATUS_IMPACT
        g_b = event_value(dyn, end, y_b, aux)
        own = (g_b >= 0.0 and g_a < 0.0) or (kind == END_ALTITUDE and g_b * g0 <= 0.0)
        step, rate = h, 0.0
        if own:
            step, rate = _locate_in_step(dyn, end, phase, t + tau, h, g_a, g_b, ps, ws)
        first = -1
        tau_e = 0.0
        if ahead and _event_values(dyn, end, events, y_b, aux, g):
            i, tau_e, _ = _earliest_crossing(dyn, end, phase, events, g, t + tau, h, ps, ws)
            if not own or tau_e < step:
                first = i
        if first < 0 and own:
            return True, tau + step, rate, STATUS_RUNNING
        if first >= 0:
            # A state event first: on from its crossing (the step's interpolant).
            _hermite(y_a, stages[K_A], y_b, stages[K_B], h, tau_e / h, stages[Y_STAGE])
            copy_into(y_a, stages[Y_STAGE])
            tau += tau_e
        else:
            tau += h
            copy_into(y_a, y_b)
            copy_into(stages[K_A], stages[K_B])
            g_a = g_b
            if ahead:
                _shift_values(g)
            if not to_stop:
                continue
            first = i_stop
        # An event fires at t + tau: the march goes on in the configuration it leaves.
        derivative(dyn, phase, t + tau, y_a, ps, stages[K_A], aux, work, True)
        _fire(dyn, first, t + tau, aux, events, ps)
        phase = _configured(dyn, phase, events)
        derivative(dyn, phase, t + tau, y_a, ps, stages[K_A], aux, work, True)
        g_a = event_value(dyn, end, y_a, aux)
        _event_values(dyn, end, events, y_a, aux, g)
        _shift_values(g)
        ahead = _events_ahead(dyn, events)
        t_stop, i_stop = _next_stop(dyn, phase, t + tau, y_a, ps, events, rule, False)
    return False, tau, 0.0, STATUS_RUNNING


@hot
def _land_on_event(dyn, end, phase, t0, length, rate, back_s, ahead_s, ps, ws, y_end, rec,
                   row):
    """Land a phase flown from ``t0`` for ``length`` seconds exactly on its event: secant
    steps of RK4 from its end state ``y_end`` (in place), then the landed end point recorded
    in row ``row``. Returns ``(length, finite)``: the phase's length to the event and whether
    the state stayed finite.

    The move stays within ``[-back_s, ahead_s]`` of the end (the caller's bracket, never
    before the phase's start): at a grazing crossing the event function's rate is near zero
    and an unbounded secant step would jump to another root, or out of the phase.

    ``auxes[0]`` and ``stages[K1]`` hold the end point's derived quantities and derivative
    (the phase's last evaluation); ``auxes[0]`` is left holding the landed point's."""
    stages, auxes, work = ws
    aux = auxes[0]
    t_end = t0 + length
    start = stages[Y_A]
    copy_into(start, y_end)
    g_start = event_value(dyn, end, start, aux)
    moved = 0.0
    finite = True
    g = g_start
    prev_moved, prev_g = 0.0, g_start
    for _ in range(MAX_REFINEMENTS):
        if rate == 0.0 or not np.isfinite(rate):
            break
        correction = -g / rate
        if abs(correction) < LENGTH_TOLERANCE_S:
            break
        correction = min(max(moved + correction, -back_s), ahead_s) - moved
        if correction == 0.0:
            break  # pinned at the edge of the bracket: the crossing grazes zero
        moved += correction
        rk4_rest(dyn, phase, t_end, start, moved, ps, stages, K1, auxes[1], work, y_end)
        if not _state_ok(y_end):
            finite = False
            break
        derivative(dyn, phase, t_end + moved, y_end, ps, stages[K_B], aux, work, True)
        g = event_value(dyn, end, y_end, aux)
        if moved != prev_moved:
            rate = (g - prev_g) / (moved - prev_moved)
        prev_moved, prev_g = moved, g
    length += moved
    _record(rec, row, t0 + length, y_end, aux, phase.index)
    return length, finite


@njit(cache=True, inline="always")
def _ignition_times(problem, p: int, first_phase: int, t: float, ign0: np.ndarray,
                    ps: np.ndarray):
    """Ignition times of the elements lit at the start of phase ``p`` (time ``t``); a flight
    handed over at ``first_phase`` takes those of the elements already burning from
    ``ign0``."""
    burning = problem.propulsion.burning
    for e in range(problem.layout.n_elements):
        if burning[p, e] and (p == 0 or not burning[p - 1, e]):
            ps[PS_IGNITION + e] = t
        elif p == first_phase and p > 0:
            ps[PS_IGNITION + e] = ign0[e]


@njit(cache=True, inline="always")
def _hand_over(problem, dyn, previous, phase, first_phase, t, y, ign0, ps, flight):
    """The phase-start values ``ps`` of ``phase`` at time ``t`` (state ``y``): ignition
    times, the attitude where the ``previous`` phase's law left it (the steering record's
    initial pitch and yaw at the flight's first phase), and the air data there.
    ``auxes[0]`` is left holding the boundary's derived quantities."""
    _, auxes, work = flight.ws
    aux = auxes[0]
    prev_ps = flight.prev_ps
    dy = flight.dy
    copy_into(prev_ps, ps)
    _ignition_times(problem, phase.index, first_phase, t, ign0, ps)
    ps[PS_T_START] = t
    # The hand-over reads the attitude and the angles of attack: every channel, whether
    # the flight records or not.
    recording = work[W_COUNT, WC_ALL_CHANNELS]
    work[W_COUNT, WC_ALL_CHANNELS] = 1.0
    if phase.index == first_phase:
        ps[PS_THETA] = problem.steering.theta0_rad
        ps[PS_PSI] = problem.steering.psi0_rad
        derivative(dyn, phase, t, y, ps, dy, aux, work, True)
    else:
        derivative(dyn, previous, t, y, prev_ps, dy, aux, work, True)
    work[W_COUNT, WC_ALL_CHANNELS] = recording
    if phase.index != first_phase:
        # A closed-loop phase continues the previous *command* (the attitude lags it);
        # an open-loop phase starts from the actual attitude (continuous hand-over).
        closed = dyn.model == MODEL_ENHANCED and phase.closed_loop
        ps[PS_THETA] = aux[AX_PITCH_COMMAND] if closed else aux[AX_PITCH]
        ps[PS_PSI] = aux[AX_YAW]
    # Air-relative flight-path angle = body pitch - alpha; the ramp starts from the
    # command's angle of attack.
    ps[PS_ALPHA0] = ps[PS_THETA] - (aux[AX_PITCH] - aux[AX_ALPHA])
    ps[PS_BETA0] = aux[AX_BETA]
    ps[PS_HEATING] = aux[AX_HEATING]


@njit(cache=True, inline="always")
def _phase_end(problem, p: int) -> PhaseEnd:
    """How phase ``p`` ends."""
    return PhaseEnd(problem.phases.end_kind[p], problem.phases.end_value[p],
                    problem.integration)


@njit(cache=True, inline="always")
def _is_event(end: PhaseEnd) -> bool:
    """The phase ends at a state event (heating, altitude, insertion): its length is found
    in flight."""
    return end.kind >= END_HEATING_BELOW


@njit(cache=True, inline="always")
def _bound_length(problem, p, t, y, ps):
    """How long phase ``p`` starting at ``t`` may last before a first_of bound (a time, a
    duration, an element's burnout) ends it normally; inf without one."""
    table = problem.phases
    bound = min(table.bound_time_s[p] - t, table.bound_duration_s[p])
    e = table.bound_element[p]
    if e >= 0:
        bound = min(bound, time_to_depletion(problem.propulsion.elements, e,
                                             y[problem.layout.propellant + e],
                                             t - ps[PS_IGNITION + e]))
    return max(0.0, bound)


@njit(cache=True, inline="always")
def _known_length(problem, dyn, phase, t, y, ps, events):
    """The length (s) of ``phase`` starting at ``t`` whose end is known when it starts (a
    time, a duration, an element's burnout, or the first of them), cut short when the
    propellant or the flight's time runs out first. Returns ``(length, status)``: status
    running, or what cut it."""
    table = problem.phases
    p = phase.index
    kind = table.end_kind[p]
    value = table.end_value[p]
    depletion = _depletion_limit(problem, dyn, phase, t, y, ps, events)
    if kind == END_TIME:
        length = max(0.0, value - t)
    elif kind == END_DURATION:
        length = value
    else:
        e = table.end_element[p]
        length = time_to_depletion(problem.propulsion.elements, e,
                                   y[problem.layout.propellant + e], t - ps[PS_IGNITION + e])
        length = max(0.0, length)
        if not (phase.stack.burning >> e) & 1:
            length = 0.0  # an event cut it off or dropped it: its burn is over
    length = min(length, _bound_length(problem, p, t, y, ps))
    status = STATUS_RUNNING
    if depletion < length - 1e-9:
        length = depletion
        status = STATUS_DEPLETED
    if t + length > problem.integration.max_time_s:
        length = max(0.0, problem.integration.max_time_s - t)
        status = STATUS_TIME_LIMIT
    return length, status


@njit(cache=True, inline="always")
def _event_limit(problem, dyn, phase, t, y, ps, events):
    """How long state-event ``phase`` starting at ``t`` may last: its maximum duration,
    and what the propellant and the flight's time allow, or a first_of bound before them.
    Returns ``(limit, status)``: status the flight ends with when the limit comes before
    the event (running: a bound, which ends the phase normally)."""
    p = phase.index
    depletion = _depletion_limit(problem, dyn, phase, t, y, ps, events)
    limit = min(problem.phases.max_duration_s[p], depletion,
                problem.integration.max_time_s - t)
    status = STATUS_DEPLETED if limit == depletion else STATUS_TIME_LIMIT
    bound = _bound_length(problem, p, t, y, ps)
    if bound <= limit:
        return bound, STATUS_RUNNING
    return limit, status


@njit(cache=True, inline="always")
def _bracket_step(problem, p: int) -> float:
    """The march's step (s) for state-event phase ``p``: BRACKET_STEPS of its steps (the
    nominal step, or its maximum duration over its step count)."""
    step_nominal = problem.integration.step_s
    steps = problem.phases.steps[p]
    if steps > 0:
        return BRACKET_STEPS * max(step_nominal, problem.phases.max_duration_s[p] / steps)
    return BRACKET_STEPS * step_nominal


@njit(cache=True, inline="always")
def _step_count(problem, p: int, length: float) -> int:
    """The number of equal RK4 steps phase ``p`` is flown in over ``length`` seconds: its
    own, or as many nominal steps as it lasts."""
    steps = problem.phases.steps[p]
    if steps <= 0:
        steps = max(1, int(np.ceil(length / problem.integration.step_s - 1e-9)))
    return steps


@njit(cache=True, inline="always")
def _march_length(problem, dyn, phase, end, t, y, ps, flight):
    """The length of a state-event phase from the march (the time of its event), or how
    far the march got. Returns ``(found, length, rate, coarse, status)``: whether the event
    was found, the event function's rate at the event, the bracketing step, status running
    (the event, or a first_of bound) or what ended the march before the event (impact,
    divergence, the propellant or the time)."""
    p = phase.index
    limit, limit_status = _event_limit(problem, dyn, phase, t, y, ps, flight.events)
    ps[PS_LENGTH] = limit
    # The march only brackets the event; the phase is flown once afterwards. It fires the
    # events on its way in its own copy of the firings.
    coarse = _bracket_step(problem, p)
    for i in range(flight.events.shape[0]):
        copy_into(flight.march_events[i], flight.events[i])
    found, length, rate, stop = _march_to_event(dyn, end, phase, t, y, limit, coarse, ps,
                                                flight.ws, flight.march_events,
                                                flight.event_g, _depletion_rule(problem, p))
    status = STATUS_RUNNING
    if not found:
        status = stop if stop != STATUS_RUNNING else limit_status
    return found, length, rate, coarse, status


@njit(cache=True, inline="always")
def _fire_at_end(problem, dyn, end, phase, on_event, t, y, ps, flight):
    """The events a phase's end fires, at its end time ``t`` (``auxes[0]`` the derived
    quantities there): those with the phase end's own criterion when it ended on it
    (``on_event``), and the known-time ones due by then. Returns the phase in the
    configuration they leave."""
    events = flight.events
    if not _events_ahead(dyn, events):
        return phase
    aux = flight.ws[1][0]
    table = dyn.events
    for i in range(table.kind.shape[0]):
        if (on_event and not _fired(events, i) and table.kind[i] == end.kind
                and table.value[i] == end.value):
            _fire(dyn, i, t, aux, events, ps)
    phase = _configured(dyn, phase, events)
    return _fire_due(dyn, phase, t, y, ps, events, _depletion_rule(problem, phase.index), aux,
                     t)


@njit(cache=True, inline="always")
def _fly_point_mass_phase(problem, dyn, phase, t, y, ps, flight, row):
    """Fly an unguided phase with the point-mass model (3DOF or enhanced): its length known
    or found by the march, flown in its equal steps (firing the events met on the way)
    and, ending at a state event, landed on it from there (bracket: the march's step, never
    before the phase's start).

    Returns ``(status, phase_status, steps, rows, length, phase)``: how the integration
    ended (running, impact, diverged, or an element an event lit running dry), what ended
    the phase early (running if nothing), the steps flown, the rows recorded, the length
    flown (s) and the phase in the configuration the events left."""
    ws, y_end, rec = flight.ws, flight.y_end, flight.rec
    p = phase.index
    end = _phase_end(problem, p)
    event = _is_event(end)
    rate = 0.0
    coarse = 0.0
    found = False
    if event:
        found, length, rate, coarse, phase_status = _march_length(problem, dyn, phase, end, t,
                                                                  y, ps, flight)
    else:
        length, phase_status = _known_length(problem, dyn, phase, t, y, ps, flight.events)
    steps = _step_count(problem, p, length)
    ps[PS_LENGTH] = length
    status, _, rows, flown, phase = integrate_phase(
        dyn, end, phase, t, y, length, steps, ps, ws, y_end, flight.local, rec, row,
        flight.events, flight.event_g, _depletion_rule(problem, p))
    if status != STATUS_RUNNING:
        # Stopped inside the phase: the flight ends at the last good step.
        return status, phase_status, steps, rows, flown, phase
    if found and phase_status == STATUS_RUNNING and length > 0.0:
        # Land exactly on the event from the phase's end (a step of ~1e-5 s).
        length, finite = _land_on_event(dyn, end, phase, t, length, rate, min(coarse, length),
                                        coarse, ps, ws, y_end, rec, row + rows - 1)
        if not finite:
            return STATUS_DIVERGED, phase_status, steps, rows - 1, steps * length / steps, phase
        if ws[1][0, AX_ALTITUDE] < IMPACT_ALTITUDE_M:
            return STATUS_IMPACT, phase_status, steps, rows, steps * length / steps, phase
    if phase_status == STATUS_RUNNING:
        phase = _fire_at_end(problem, dyn, end, phase, found, t + length, y_end, ps, flight)
    return status, phase_status, steps, rows, length, phase


@njit(cache=True, inline="always")
def _fly_6dof_phase(problem, dyn, phase, t, y, ps, flight, row):
    """Fly a closed-loop phase with the 6DOF; its end is known when it starts (the
    compiler refuses state events there). Returns what :func:`_fly_point_mass_phase`
    does."""
    length, phase_status = _known_length(problem, dyn, phase, t, y, ps, flight.events)
    ps[PS_LENGTH] = length
    end = _phase_end(problem, phase.index)
    status, steps, t_reached, phase = integrate_phase_6dof(
        dyn, end, phase, t, y, length, ps, flight.ws, flight.y_end, flight.local,
        flight.dstate, flight.rec, row, flight.events, flight.event_g,
        _depletion_rule(problem, phase.index))
    if status == STATUS_RUNNING and phase_status == STATUS_RUNNING:
        phase = _fire_at_end(problem, dyn, end, phase, False, t_reached, flight.y_end, ps,
                             flight)
    return status, phase_status, steps, steps + 1, t_reached - t, phase


@njit(cache=True, inline="always")
def _fly_guided_phase(problem, dyn, phase, t, y, ps, flight, row):
    """Fly a guided phase: its length known, or at a state event at most what the
    propellant and the time allow (the guided march finds the event itself, cycle by
    cycle). An insertion phase that reached its predicted cutoff is then landed on the
    cutoff event (bracket: one guidance cycle, never before the phase's start nor past
    what the propellant and the time allow). Returns what :func:`_fly_point_mass_phase`
    does."""
    ws, y_end, rec = flight.ws, flight.y_end, flight.rec
    p = phase.index
    end = _phase_end(problem, p)
    event = _is_event(end)
    limit_status = STATUS_RUNNING
    if event:
        limit, limit_status = _event_limit(problem, dyn, phase, t, y, ps, flight.events)
        phase_status = STATUS_RUNNING
    else:
        limit, phase_status = _known_length(problem, dyn, phase, t, y, ps, flight.events)
    ps[PS_LENGTH] = limit
    status, steps, rows, length, ended, rate, phase = integrate_guided_phase(
        dyn, end, flight.guidance, phase, t, y, limit, ps, ws, y_end, flight.local, rec, row,
        flight.events, flight.event_g, _depletion_rule(problem, p))
    if status == STATUS_RUNNING and event:
        if not ended:
            phase_status = limit_status
        elif end.kind == END_INSERTION and length > 0.0:
            cycle = phase.law.a
            length, finite = _land_on_event(dyn, end, phase, t, length, rate,
                                            min(cycle, length), min(cycle, limit - length),
                                            ps, ws, y_end, rec, row + steps)
            # (A phase that lasts no time is not checked for impact: its start was.)
            if not finite:
                status = STATUS_DIVERGED
            elif length > 0.0 and ws[1][0, AX_ALTITUDE] < IMPACT_ALTITUDE_M:
                status = STATUS_IMPACT
    if status == STATUS_RUNNING and phase_status == STATUS_RUNNING:
        phase = _fire_at_end(problem, dyn, end, phase, event and ended, t + length, y_end, ps,
                             flight)
    return status, phase_status, steps, rows, length, phase


def _carries_guidance(flight) -> bool:
    """At compile time: does this Flight type carry a guidance target (not NoGuidance)?"""
    guidance = flight.types[flight.fields.index("guidance")]
    target = guidance.types[guidance.fields.index("target")]
    return getattr(target, "instance_class", None) is not NoGuidance


def fly_6dof_phase(problem, dyn, phase, t, y, ps, flight, row):
    """:func:`_fly_6dof_phase`; compiled only for problems that carry a rigid body."""


@overload(fly_6dof_phase, jit_options=OVERLOAD_OPTIONS)
def _fly_6dof_phase_when_rigid(problem, dyn, phase, t, y, ps, flight, row):
    if not _carries_rigid_body(dyn):
        # A point-mass model (is_rigid_body is false for every phase): never called.
        return lambda problem, dyn, phase, t, y, ps, flight, row: (
            STATUS_DIVERGED, STATUS_RUNNING, row * 0, row * 0, 0.0, phase)

    def impl(problem, dyn, phase, t, y, ps, flight, row):
        return _fly_6dof_phase(problem, dyn, phase, t, y, ps, flight, row)
    return impl


def fly_guided_phase(problem, dyn, phase, t, y, ps, flight, row):
    """:func:`_fly_guided_phase`; compiled only for flights that carry a guidance target."""


@overload(fly_guided_phase, jit_options=OVERLOAD_OPTIONS)
def _fly_guided_phase_when_guided(problem, dyn, phase, t, y, ps, flight, row):
    if not _carries_guidance(flight):
        # No phase of the mission is guided (steering_record): never called.
        return lambda problem, dyn, phase, t, y, ps, flight, row: (
            STATUS_DIVERGED, STATUS_RUNNING, row * 0, row * 0, 0.0, phase)

    def impl(problem, dyn, phase, t, y, ps, flight, row):
        return _fly_guided_phase(problem, dyn, phase, t, y, ps, flight, row)
    return impl


@njit(cache=True, inline="always")
def _flight_status(status, integration_status, phase_status, kind):
    """The flight's status after a phase, and whether the flight stops there: an integration
    that stopped, or a phase cut short, ends it; an insertion phase that reached its end
    makes it inserted."""
    if integration_status != STATUS_RUNNING:
        return integration_status, True
    if phase_status != STATUS_RUNNING:
        return phase_status, True
    if kind == END_INSERTION:
        return STATUS_INSERTED, False
    return status, False


@once_a_flight
@hot
def _fly_phases(problem, flight, first_phase, start_phase, ign0, t, y, ps, steps_out,
                phase_times, phase_ps, summary, starts):
    """The phases from ``start_phase`` on of a flight handed over at ``first_phase``, from
    time ``t`` and state ``y`` (in place; ``ps`` the phase-start values, the previous
    phase's when resuming), into ``flight`` and the outputs :func:`propagate` describes.
    Returns ``(status, t_end, rows)``."""
    dyn = dynamics_of(problem)
    local = flight.local
    status = STATUS_RUNNING
    row = 0
    # (Resumed, the phase before is the one the hand-over continues from; the configured
    # phase is a function of its index and the events fired: the one it ended in.)
    previous = _configured(dyn, phase_model(problem, max(first_phase, start_phase - 1)),
                           flight.events)
    for p in range(start_phase, problem.phases.end_kind.shape[0]):
        if p < starts.state.shape[0]:
            copy_into(starts.state[p], y)
            copy_into(starts.summary[p], summary)
            starts.summary[p, SU_EVALUATIONS] = flight.ws[2][W_COUNT, WC_EVALUATIONS]
            for i in range(flight.events.shape[0]):
                copy_into(starts.events[p, i], flight.events[i])
        phase = _configured(dyn, phase_model(problem, p), flight.events)
        _hand_over(problem, dyn, previous, phase, first_phase, t, y, ign0, ps, flight)
        if p == first_phase and _events_ahead(dyn, flight.events):
            # Known-time events already due where the flight starts (a time_s of 0).
            phase = _fire_due(dyn, phase, t, y, ps, flight.events, _depletion_rule(problem, p),
                              flight.ws[1][0], t)
        if phase.law.law == LAW_GUIDED:
            flown = fly_guided_phase(problem, dyn, phase, t, y, ps, flight, row)
        elif is_rigid_body(dyn, phase):
            flown = fly_6dof_phase(problem, dyn, phase, t, y, ps, flight, row)
        else:
            flown = _fly_point_mass_phase(problem, dyn, phase, t, y, ps, flight, row)
        integration_status, phase_status, steps, rows, length, previous = flown
        row += rows
        _keep_larger(summary, local, SU_MAX_Q, SU_T_MAX_Q)
        _keep_larger(summary, local, SU_MAX_Q_ALPHA, SU_T_MAX_Q_ALPHA)
        steps_out[p] = steps
        phase_times[p, 0] = t
        phase_times[p, 1] = t + length
        copy_into(phase_ps[p], ps)
        t = t + length
        copy_into(y, flight.y_end)
        status, stop = _flight_status(status, integration_status, phase_status,
                                      problem.phases.end_kind[p])
        if stop:
            break
    if status == STATUS_RUNNING:
        status = STATUS_COMPLETED
    return status, t, row


@cold
@njit(cache=True)
def propagate(problem, y0, t0, first_phase, start_phase, ign0, events, steps_out,
              phase_times, phase_ps, summary, starts, rec_t, rec_y, rec_aux, rec_phase):
    """Fly the phases from ``first_phase`` on, from state ``y0`` at time ``t0``.

    Starting later than phase 0 continues a flight handed over from another model: ``ign0``
    holds the ignition times of the elements already burning, ``events`` (one row per
    mission event, EV_* columns) the events fired before (time NaN: not yet), and the
    attitude the first phase starts from is the steering record's initial pitch and yaw.

    ``start_phase`` later than ``first_phase`` resumes such a flight where its phase
    ``start_phase`` starts, from what a flight of the same phases before it kept there
    (:class:`PhaseStarts`): ``y0``, ``t0`` and ``events`` its state, time and event rows
    there, ``summary`` its summary so far, ``phase_ps[start_phase - 1]`` the phase-start
    values of the phase before; the hand-over at ``start_phase`` is then the one the whole
    flight makes there (continuing the previous phase's law), so the flight from there on
    is the whole flight's to the bit (the rows of ``phase_times``, ``steps_out`` and
    ``phase_ps`` before ``start_phase`` are left as they are). A problem with a rigid body
    or a guidance engaged before ``start_phase`` is never resumed (the flight computer's
    and the guidance's memories are not kept).

    Outputs: ``steps_out[p]`` steps used, ``phase_times[p] = (start, end)``, the phase-start
    values (ignition times included) of each phase, ``events`` with the firings of this
    flight, the placard ``summary``, what the flight held at each phase's start when
    ``starts`` has rows for it, and, when ``rec_t`` has room, the recorded history (time,
    phase and q-alpha alone when ``rec_aux`` has one column: :class:`Recorder`).
    Returns ``(status, t_end, y_end, rows)``.
    """
    n_state = y0.shape[0]
    n_ps = PS_IGNITION + problem.layout.n_elements
    dstate = np.zeros(problem.rigid_body.dstate_size)
    dstate[DS_NEXT_SAMPLE] = t0
    flight = Flight(new_workspace(n_state), np.empty(n_state), np.zeros(SU_SIZE),
                    Recorder(rec_t, rec_y, rec_aux, rec_phase),
                    new_guidance(problem.steering.guidance),  # engaged at the first guided
                    dstate, np.zeros(n_ps), np.empty(n_state), events,
                    np.zeros((events.shape[0], 2)), np.empty_like(events))
    # A flight that records its whole history derives every channel at its step starts;
    # one that does not (or records q-alpha alone), only those it reads itself.
    flight.ws[2][W_COUNT, WC_ALL_CHANNELS] = (1.0 if rec_t.shape[0] > 0
                                              and rec_aux.shape[1] > 1 else 0.0)
    y = y0.copy()
    ps = np.zeros(n_ps)
    if start_phase > first_phase:
        # Resumed: the count of evaluations goes on from the one kept with the summary.
        copy_into(ps, phase_ps[start_phase - 1])
        flight.ws[2][W_COUNT, WC_EVALUATIONS] = summary[SU_EVALUATIONS]
        summary[SU_EVALUATIONS] = 0.0
    else:
        summary[:] = 0.0
    status, t, row = _fly_phases(problem, flight, first_phase, start_phase, ign0, t0, y, ps,
                                 steps_out, phase_times, phase_ps, summary, starts)
    summary[SU_EVALUATIONS] = flight.ws[2][W_COUNT, WC_EVALUATIONS]
    return status, t, y, min(row, rec_t.shape[0])

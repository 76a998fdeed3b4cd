"""Fly a compiled problem and collect the result: status, insertion state, history."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from launchtool.config.base import MAX_RECORD_STEPS
from launchtool.config.files import LoadedMission, load_mission
from launchtool.config.wind import ModelProfileReader
from launchtool.dynamics import channels as ch
from launchtool.errors import InputError
from launchtool.guidance.phase_start import PS_IGNITION
from launchtool.guidance.steering import LAW_GUIDED, SP_A
from launchtool.simulation.problem import Problem, ProblemInfo, compile_mission
from launchtool.simulation.propagator import (
    SU_EVALUATIONS,
    SU_SIZE,
    phase_starts,
    propagate,
)
from launchtool.simulation.results import (
    Placards,
    Status,
    Trajectory,
    cutoff_code,
    event_records,
    phase_records,
    unfired_events,
)


def record_capacity(problem: Problem) -> int:
    """Rows enough for any step sizing the mission allows."""
    explicit = problem.phases.steps
    sized = problem.integration.max_time_s / problem.integration.step_s
    steering = problem.steering
    guided = steering.laws == LAW_GUIDED  # flown in steps of one guidance cycle
    cycles = np.ceil(problem.phases.max_duration_s[guided] / steering.parameters[guided, SP_A])
    # An event splits a step in two and records two rows where it fires.
    events = 4 * problem.events.kind.shape[0]
    return int(explicit.sum() + sized + cycles.sum() + 2 * len(explicit) + 16 + events)


def sixdof_record_steps(first: Trajectory, problem: Problem) -> int:
    """The rows a 6DOF flight records, from an unrecorded first flight: at most
    MAX_RECORD_STEPS (config.base), else an InputError naming the mission's phases.

    Its closed-loop phases step at the flight computer's sample clock (at most
    RIGID_BODY_MAX_STEP_S), which the mission's ``max_time_s / step_s`` check cannot see: a
    long closed-loop phase or a fast autopilot would otherwise ask for any number of rows.
    """
    steps = sum(record.steps for record in first.phases)
    if steps <= MAX_RECORD_STEPS:
        return steps
    rigid = problem.rigid_body
    closed_s = sum(record.duration_s for record, phase in zip(first.phases,
                                                              first.info.mission.phases,
                                                              strict=True)
                   if phase.closed_loop and record.flown)
    clock = (f", the autopilot's sample_rate_hz {1.0 / rigid.period_s:g}" if rigid.autopilot
             else "")
    raise InputError(str(first.info.mission_path), "phases", (
        f"the 6DOF flight takes {steps} steps ({closed_s:.0f} s of closed-loop phases at "
        f"{rigid.period_s / rigid.substeps:.3g} s steps{clock}), more than the limit of "
        f"{MAX_RECORD_STEPS} recorded steps: shorten the closed-loop phases"
        f"{' or lower sample_rate_hz' if rigid.autopilot else ''}"))


@dataclass(frozen=True)
class Handover:
    """Where a flight continues: state, time, phase index, ignition times and the mission
    events fired before (the propagator's event rows; None: none has)."""

    state: np.ndarray
    time_s: float
    phase: int
    ignition_times: np.ndarray
    events: np.ndarray | None = None


def start_of(problem: Problem) -> Handover:
    """The start of a flight from liftoff (or the mission's initial state)."""
    return Handover(problem.initial_state, 0.0, 0, np.zeros(problem.layout.n_elements))


#: ``fly(..., record=Q_ALPHA)``: the history holds ``time``, ``phase`` and ``q_alpha`` alone,
#: the rows a whole record has (what a dispersed sample's q-alpha envelope is taken from),
#: and the flight derives only what it reads itself, as an unrecorded one: the same
#: flight, bit for bit, at an unrecorded flight's cost.
Q_ALPHA = "q_alpha"


def fly(problem: Problem, info: ProblemInfo, record: bool | Literal["q_alpha"] = True,
        model: str = "3dof", handover: Handover | None = None) -> Trajectory:
    """Propagate the problem from its initial state (or a hand-over) and collect the
    result: its whole history (``record`` True), none (False), or its q-alpha alone
    (:data:`Q_ALPHA`)."""
    n_phases = problem.phases.end_kind.shape[0]
    n_elements = problem.layout.n_elements
    whole = record is True
    capacity = record_capacity(problem) if record else 0
    if record and model == "6dof":
        # The 6DOF's fine, sample-aligned steps: size the record from a first flight (which
        # records nothing), within the limit the mission's own sizing is held to.
        first = fly(problem, info, record=False, model=model, handover=handover)
        capacity += sixdof_record_steps(first, problem)
    n_state = problem.layout.size
    steps = np.zeros(n_phases, dtype=np.int64)
    phase_times = np.full((n_phases, 2), np.nan)
    phase_ps = np.zeros((n_phases, PS_IGNITION + n_elements))
    summary = np.zeros(SU_SIZE)
    rec_t = np.zeros(capacity)
    # (A recorder of one derived column and no state records q-alpha alone.)
    rec_y = np.zeros((capacity, n_state if whole else 0))
    rec_aux = np.zeros((capacity, ch.AX_SIZE if whole else 1))
    rec_phase = np.zeros(capacity, dtype=np.int64)
    start = handover or start_of(problem)
    events = (unfired_events(problem.events.kind.shape[0]) if start.events is None
              else start.events.copy())
    status, t_end, y_end, rows = propagate(
        problem, start.state, start.time_s, start.phase, start.phase, start.ignition_times,
        events, steps, phase_times, phase_ps, summary,
        phase_starts(0, n_state, events.shape[0]), rec_t, rec_y, rec_aux, rec_phase,
    )
    layout = problem.layout
    trajectory = Trajectory(
        status=Status.from_code(cutoff_code(status, y_end, problem.earth)),
        time_s=float(t_end), state=y_end,
        placards=Placards.from_summary(summary),
        phases=phase_records(info.phase_names, phase_times, steps, phase_ps),
        evaluations=int(summary[SU_EVALUATIONS]), info=info,
        propellant=y_end[layout.propellant:layout.propellant + n_elements].copy(),
        model=model, mission_events=event_records(info.event_names, events),
    )
    if whole:
        trajectory.history = build_history(problem, model, rec_t[:rows], rec_y[:rows],
                                           rec_aux[:rows], rec_phase[:rows])
        trajectory.events = build_events(trajectory)
    elif record:
        trajectory.history = {"time": rec_t[:rows], "phase": rec_phase[:rows],
                              "q_alpha": rec_aux[:rows, 0]}
    return trajectory


def build_history(problem: Problem, model: str, t: np.ndarray, y: np.ndarray, aux: np.ndarray,
                  phase: np.ndarray) -> dict[str, np.ndarray]:
    """Named time histories (SI units, radians) of the recorded rows: the model's channels
    of :data:`launchtool.dynamics.channels.CHANNELS`."""
    layout = problem.layout
    state_blocks = {
        ch.FROM_POSITION: (0, 3), ch.FROM_VELOCITY: (3, 3),
        ch.FROM_PROPELLANT: (layout.propellant, layout.n_elements),
        ch.FROM_QUATERNION: (layout.quaternion, 4), ch.FROM_BODY_RATES: (layout.body_rates, 3),
    }
    history: dict[str, np.ndarray] = {}
    for channel in ch.recorded_channels(model):
        if channel.source == ch.FROM_TIME:
            history[channel.name] = t
        elif channel.source == ch.FROM_PHASE:
            history[channel.name] = phase
        elif channel.source == ch.FROM_AUX:
            column = ch.AUX_INDEX[channel.name]
            history[channel.name] = (aux[:, column] if channel.width == 1
                                     else aux[:, column:column + channel.width])
        else:
            first, width = state_blocks[channel.source]
            history[channel.name] = y[:, first:first + width]
    return history


def build_events(trajectory: Trajectory) -> list[tuple[str, float]]:
    """Event table: phase starts with what was lit or dropped there, the mission events
    that fired with what they did, and the end (in time order; at one time, a phase's
    start before an event there)."""
    events: list[tuple[float, int, str]] = []
    mission = trajectory.info.mission
    for record, phase in zip(trajectory.phases, mission.phases, strict=True):
        if not record.flown:
            break
        start = float(record.start_s)
        for name in phase.jettison:
            events.append((start, 0, f"jettison {name}"))
        for name in phase.ignite:
            events.append((start, 0, f"ignite {name}"))
        events.append((start, 0, f"start {phase.name}"))
    for fired, event in zip(trajectory.mission_events, mission.events, strict=True):
        if not fired.fired:
            continue
        # (Sorted before a phase starting at the same time: it fired as the last ended.)
        events.append((fired.time_s, -1, f"event {event.name}"))
        for verb, names in (("jettison", event.jettison), ("ignite", event.ignite),
                            ("cut off", event.cutoff)):
            events.extend((fired.time_s, -1, f"{verb} {name}") for name in names)
    events.sort(key=lambda row: (row[0], row[1]))
    table = [(name, time) for time, _, name in events]
    table.append((trajectory.status, trajectory.time_s))
    return table


def prepare(mission_path: Path, steering_path: Path | None = None, model: str = "3dof",
            command: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
            models: ModelProfileReader | None = None,
            ) -> tuple[Problem, ProblemInfo, LoadedMission]:
    """Load and compile a mission file for a model (3dof, enhanced, or 6dof with the
    commanded attitude history of a 3DOF run); ``models`` reads a wind named as a wind
    model's profile."""
    loaded = load_mission(mission_path, steering_path, models=models)
    problem, info = compile_mission(loaded, model=model, command=command)
    return problem, info, loaded


def simulate_file(mission_path: Path, steering_path: Path | None = None,
                  record: bool = True, model: str = "3dof") -> Trajectory:
    """Load, compile and fly a mission file."""
    problem, info, _ = prepare(mission_path, steering_path, model=model)
    return fly(problem, info, record=record, model=model)


def handover_at(trajectory: Trajectory, phase: int, problem: Problem
                ) -> tuple[Handover, float, float]:
    """The state where ``phase`` starts in a recorded flight, reduced to the point-mass
    states of ``problem``'s layout, with the pitch and yaw it starts from."""
    h = trajectory.history
    rows = np.flatnonzero(h["phase"] == phase)
    if rows.size == 0:
        raise ValueError(f"the flight never reached phase {phase} ({trajectory.status})")
    row = int(rows[0])
    layout = problem.layout
    state = np.zeros(layout.size)
    state[0:3] = h["position_eci"][row]
    state[3:6] = h["velocity_eci"][row]
    state[layout.propellant:layout.propellant + layout.n_elements] = (
        h["propellant_remaining"][row])
    record = trajectory.phases[phase]
    time_s = float(h["time"][row])
    # The events fired before the phase began (at its start, they fired at the previous
    # phase's end).
    events = unfired_events(len(trajectory.mission_events))
    for i, fired in enumerate(trajectory.mission_events):
        if fired.fired and fired.time_s <= time_s:
            events[i] = (fired.time_s, fired.heating_W_m2)
    return (Handover(state, time_s, phase, record.ignition_times_s.copy(), events),
            record.pitch_start_rad, record.yaw_start_rad)


def attitude_command_history(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """The commanded pitch and yaw against time of a recorded run's closed-loop phases (for
    the 6DOF).

    At phase boundaries two rows share a time; the later one is kept, so the table is
    strictly increasing.
    """
    h = trajectory.history
    # The 6DOF flies the command only in the closed-loop phases: the rows of the phase after
    # them (where a guided upper stage's command jumps) must not bend the last interval.
    closed = np.array([phase.closed_loop for phase in trajectory.info.mission.phases])
    rows = closed[h["phase"]] if closed.any() else np.ones(h["time"].shape, dtype=bool)
    time_s = h["time"][rows]
    keep = increasing_rows(time_s)
    return (time_s[keep], h["pitch_attitude_command"][rows][keep],
            h["yaw_attitude"][rows][keep])


def increasing_rows(time_s: np.ndarray) -> np.ndarray:
    """Mask of recorded rows with strictly increasing time: of the two rows a phase boundary
    records at one time, the later (the new phase's) is kept."""
    return np.append(np.diff(time_s) > 0.0, True)


def resample_history(history: dict[str, np.ndarray], name: str, times: np.ndarray
                     ) -> np.ndarray:
    """A recorded quantity interpolated linearly onto other times."""
    keep = increasing_rows(history["time"])
    return np.interp(times, history["time"][keep], history[name][keep])

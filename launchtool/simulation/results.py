"""What a flight hands the layers above simulation: named results, no packed arrays.

The compiled propagator speaks in integer codes and packed vectors (``STATUS_*``, the
placard summary ``SU_*``, the phase-start values ``PS_*``). This module is where they are
read, once, into a :class:`Status`, a :class:`Placards` record and one :class:`PhaseRecord`
per phase; nothing above ``simulation/`` indexes those vectors or imports their constants.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from launchtool.dynamics.channels import CHANNELS
from launchtool.environment.earth import Earth
from launchtool.guidance.phase_start import (
    PS_G_CONVERGED,
    PS_HEATING,
    PS_IGNITION,
    PS_PSI,
    PS_THETA,
)
from launchtool.simulation import propagator
from launchtool.simulation.orbit import orbit_conditions
from launchtool.simulation.problem import ProblemInfo


class Status(StrEnum):
    """How a flight ended (or, ``NOT_CONVERGED``, how a sample's re-planning did; ``NO_GO``,
    that a flight-day sample was not launched).

    A member equals its name as a string (``Status.INSERTED == "inserted"``), which is how
    reports and HDF5 attributes spell it; :attr:`code` is the integer a table of samples
    stores, the kernel's own code for a flight's end (``SUBORBITAL`` is the kernel's
    insertion code read with the orbit it left: :func:`cutoff_code`)."""

    RUNNING = "running"
    # The final burn was cut off into an orbit: its perigee above the Earth's surface
    # (the target's tolerances are a separate question).
    INSERTED = "inserted"
    IMPACT = "impact"
    DIVERGED = "diverged"
    PROPELLANT_DEPLETED = "propellant_depleted"
    TIME_LIMIT = "time_limit"
    COMPLETED = "completed"
    TUMBLING = "tumbling"
    # Never the end of a flight: a dispersed sample whose upper-stage re-optimisation did
    # not converge (dispersions --mode retarget).
    NOT_CONVERGED = "not_converged"
    # Never the end of a flight: a flight-day sample whose measured wind no first-stage
    # design flies within the placards (dispersions --procedure flight_day): not launched.
    NO_GO = "no_go"
    # The final burn was cut off (the insertion criterion was met) on a path that comes
    # back down: its perigee below the Earth's surface (reported as "inserted"
    # before this word was added).
    SUBORBITAL = "suborbital"

    @property
    def code(self) -> int:
        """The integer of this status in tables (the kernel's STATUS_* for a flight)."""
        return _CODES[self]

    @classmethod
    def from_code(cls, code: int) -> Status:
        """The status of an integer code (a kernel STATUS_* or a table's column)."""
        return _BY_CODE[int(code)]

    @property
    def reached_orbit(self) -> bool:
        """Inserted (the target's tolerances are a separate question)."""
        return self is Status.INSERTED

    @property
    def cut_off(self) -> bool:
        """The final burn was cut off, into an orbit or not (inserted or suborbital): the
        flight has a propellant margin and insertion conditions."""
        return self in CUTOFF_STATUSES


_CODES = {
    Status.RUNNING: propagator.STATUS_RUNNING,
    Status.INSERTED: propagator.STATUS_INSERTED,
    Status.IMPACT: propagator.STATUS_IMPACT,
    Status.DIVERGED: propagator.STATUS_DIVERGED,
    Status.PROPELLANT_DEPLETED: propagator.STATUS_DEPLETED,
    Status.TIME_LIMIT: propagator.STATUS_TIME_LIMIT,
    Status.COMPLETED: propagator.STATUS_COMPLETED,
    Status.TUMBLING: propagator.STATUS_TUMBLING,
}
_CODES[Status.NOT_CONVERGED] = max(_CODES.values()) + 1
_CODES[Status.NO_GO] = max(_CODES.values()) + 1
_CODES[Status.SUBORBITAL] = max(_CODES.values()) + 1  # after the others: tables keep theirs
_BY_CODE = {code: status for status, code in _CODES.items()}
#: Every status in code order: ``STATUS_NAMES[code]`` (HDF5's ``status_names`` attribute).
STATUS_NAMES: tuple[str, ...] = tuple(str(_BY_CODE[c]) for c in range(len(_BY_CODE)))

#: The statuses of a flight whose final burn was cut off (:attr:`Status.cut_off`).
CUTOFF_STATUSES: tuple[Status, ...] = (Status.INSERTED, Status.SUBORBITAL)
#: Their codes, for a table's ``status`` column.
CUTOFF_CODES: tuple[int, ...] = tuple(status.code for status in CUTOFF_STATUSES)


def cutoff_code(code: int, state: np.ndarray, earth: Earth) -> int:
    """The status code of a flight that ended with the kernel's ``code`` at ``state``
    (ECI position and velocity first): an insertion whose osculating orbit has its
    perigee below the Earth's surface (the equatorial radius, the reference of the
    reports' perigee altitude), and that is bound or descending, is suborbital; every
    other code is the kernel's."""
    if code != propagator.STATUS_INSERTED:
        return int(code)
    rx, ry, rz, vx, vy, vz = (float(state[i]) for i in range(6))
    r2 = rx * rx + ry * ry + rz * rz
    v2 = vx * vx + vy * vy + vz * vz
    radial = rx * vx + ry * vy + rz * vz  # r . v
    h2 = r2 * v2 - radial * radial  # |r x v|^2
    mu = earth.mu_m3_s2
    energy = 0.5 * v2 - mu / math.sqrt(r2)
    if not (math.isfinite(energy) and math.isfinite(h2)):
        return int(code)
    eccentricity = math.sqrt(max(0.0, 1.0 + 2.0 * energy * h2 / (mu * mu)))
    perigee_radius_m = h2 / (mu * (1.0 + eccentricity))
    if perigee_radius_m < earth.radius_m and (energy < 0.0 or radial < 0.0):
        return Status.SUBORBITAL.code
    return int(code)


def cutoff_codes(codes: np.ndarray, states: np.ndarray, mu_m3_s2: float | np.ndarray,
                 radius_m: float | np.ndarray) -> np.ndarray:
    """:func:`cutoff_code` of many flights at once (a batch's), in one vectorised pass with
    the same operations in the same order: ``codes`` (N,) the kernel's, ``states`` (N, n)
    where each ended, the Earth's ``mu_m3_s2`` and ``radius_m`` shared or one a flight."""
    codes = np.asarray(codes, dtype=np.int64)
    inserted = codes == propagator.STATUS_INSERTED
    if not inserted.any():
        return codes.copy()
    rx, ry, rz, vx, vy, vz = (states[:, i] for i in range(6))
    mu = np.broadcast_to(np.asarray(mu_m3_s2, dtype=np.float64), codes.shape)
    radius = np.broadcast_to(np.asarray(radius_m, dtype=np.float64), codes.shape)
    with np.errstate(all="ignore"):  # a non-finite end keeps its code, as there
        r2 = rx * rx + ry * ry + rz * rz
        v2 = vx * vx + vy * vy + vz * vz
        radial = rx * vx + ry * vy + rz * vz
        h2 = r2 * v2 - radial * radial
        energy = 0.5 * v2 - mu / np.sqrt(r2)
        finite = np.isfinite(energy) & np.isfinite(h2)
        eccentricity = np.sqrt(np.maximum(0.0, 1.0 + 2.0 * energy * h2 / (mu * mu)))
        perigee_radius_m = h2 / (mu * (1.0 + eccentricity))
        suborbital = (inserted & finite & (perigee_radius_m < radius)
                      & ((energy < 0.0) | (radial < 0.0)))
    return np.where(suborbital, Status.SUBORBITAL.code, codes)


#: The unit and the description of each channel a :attr:`Trajectory.history` may hold,
#: by name (from the one channel table the kernels write by): what a writer labels it with.
CHANNEL_UNITS: dict[str, str] = {channel.name: channel.unit for channel in CHANNELS}
CHANNEL_DESCRIPTIONS: dict[str, str] = {channel.name: channel.description
                                        for channel in CHANNELS}


@dataclass(frozen=True)
class Placards:
    """The placard quantities of a flight: maxima over its steps and when they occurred."""

    max_dynamic_pressure_Pa: float
    time_max_dynamic_pressure_s: float
    max_q_alpha_Pa_rad: float
    time_max_q_alpha_s: float

    @classmethod
    def from_summary(cls, summary: np.ndarray) -> Placards:
        """Read the propagator's summary vector."""
        return cls(float(summary[propagator.SU_MAX_Q]), float(summary[propagator.SU_T_MAX_Q]),
                   float(summary[propagator.SU_MAX_Q_ALPHA]),
                   float(summary[propagator.SU_T_MAX_Q_ALPHA]))


@dataclass(frozen=True)
class PhaseRecord:
    """One phase of a flight as flown: when, in how many steps, and what held at its
    start. A phase the flight never reached has NaN times and zero steps."""

    name: str
    start_s: float
    end_s: float
    steps: int
    heating_at_start_W_m2: float  # free-molecular heating as it began (jettison placards)
    pitch_start_rad: float  # the attitude its steering law started from
    yaw_start_rad: float
    ignition_times_s: np.ndarray  # of every element, as known when it began (s)
    guidance_converged: bool  # guided phases: the last cycle's miss was within tolerance

    @property
    def flown(self) -> bool:
        """The flight reached this phase."""
        return math.isfinite(self.start_s)

    @property
    def duration_s(self) -> float:
        """Its length (NaN when not flown)."""
        return self.end_s - self.start_s


@dataclass(frozen=True)
class EventRecord:
    """One mission event as flown: when it fired (NaN: it never did) and the free-molecular
    heating there (the fairing placard)."""

    name: str
    time_s: float
    heating_W_m2: float

    @property
    def fired(self) -> bool:
        """The event fired in this flight (or before its hand-over)."""
        return math.isfinite(self.time_s)


def event_records(names: Sequence[str], events: np.ndarray) -> tuple[EventRecord, ...]:
    """The per-event records of the propagator's event output (a row per event)."""
    return tuple(EventRecord(name, float(events[i, propagator.EV_TIME]),
                             float(events[i, propagator.EV_HEATING]))
                 for i, name in enumerate(names))


def unfired_events(count: int) -> np.ndarray:
    """The propagator's event rows of a flight in which no event has fired yet."""
    return np.full((count, propagator.EV_SIZE), np.nan)


def fired_mask(records: Sequence[EventRecord]) -> np.ndarray:
    """Which events fired, as a boolean array in the mission's order."""
    return np.array([record.fired for record in records], dtype=bool)


def phase_records(names: Sequence[str], phase_times: np.ndarray, steps: np.ndarray,
                  phase_ps: np.ndarray) -> tuple[PhaseRecord, ...]:
    """The per-phase records of the propagator's outputs (``phase_times[p] = (start, end)``,
    ``steps[p]``, the phase-start vector ``phase_ps[p]``)."""
    return tuple(
        PhaseRecord(name, float(phase_times[p, 0]), float(phase_times[p, 1]), int(steps[p]),
                    float(phase_ps[p, PS_HEATING]), float(phase_ps[p, PS_THETA]),
                    float(phase_ps[p, PS_PSI]), phase_ps[p, PS_IGNITION:].copy(),
                    bool(phase_ps[p, PS_G_CONVERGED] == 1.0))
        for p, name in enumerate(names))


@dataclass
class Trajectory:
    """One flown trajectory: how it ended, where, its placards, its phases and (recorded)
    its history."""

    status: Status
    time_s: float
    state: np.ndarray
    placards: Placards
    phases: tuple[PhaseRecord, ...]
    evaluations: int  # derivative evaluations the flight cost
    info: ProblemInfo
    propellant: np.ndarray  # final propellant of each element (kg)
    model: str = "3dof"
    history: dict[str, np.ndarray] = field(default_factory=dict)
    events: list[tuple[str, float]] = field(default_factory=list)  # the event table
    mission_events: tuple[EventRecord, ...] = ()  # each of the mission's ``events:``

    @property
    def propellant_margin_kg(self) -> float:
        """Propellant left in the elements burning in the last phase (NaN unless the final
        burn was cut off, into an orbit or not)."""
        if not self.status.cut_off:
            return math.nan
        return self.propellant_remaining_kg

    @property
    def propellant_remaining_kg(self) -> float:
        """Propellant left in the last phase's burning elements, whatever the status."""
        return float(sum(self.propellant[e] for e in self.info.final_elements))

    def insertion(self) -> dict[str, float]:
        """Final-state insertion conditions and osculating orbital elements."""
        return orbit_conditions(self.state[:3], self.state[3:6], self.time_s,
                                self.info.mission.environment.earth)

    def fairing_heating_W_m2(self) -> float:
        """Free-molecular heating when the placard's fairing is jettisoned, by an event or
        at a phase's start (NaN if never)."""
        mission = self.info.mission
        fairing = mission.placards.fairing
        for record, event in zip(self.mission_events, mission.events, strict=True):
            if fairing in event.jettison:
                return record.heating_W_m2 if record.fired else math.nan
        for record, phase in zip(self.phases, mission.phases, strict=True):
            if fairing in phase.jettison and record.flown:
                return record.heating_at_start_W_m2
        return math.nan

"""What one dispersed sample came to (:class:`SampleResult`) and the table of a set's samples.

A procedure flies a sample and hands back a :class:`SampleResult`, a typed record; its
:meth:`~SampleResult.row` is the sample's row of the table, one value per column of
:data:`OUTPUT_UNITS` (the ``/samples`` datasets of dispersions.h5), NaN where an output does
not exist. A failed sample (impact, diverged, not converged) is a row with its status.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from launchtool.simulation.results import Placards, Status
from launchtool.simulation.targets import insertion_residuals

if TYPE_CHECKING:
    from launchtool.config.mission import InsertionTarget
    from launchtool.simulation.run import Trajectory

# Output columns of every sample (name -> unit); inputs come before them.
OUTPUT_UNITS = {
    "status": "code",
    "propellant_margin_kg": "kg",
    "target_met": "1",
    "insertion_time_s": "s",
    "altitude_m": "m",
    "inertial_speed_mps": "m/s",
    "flight_path_angle_deg": "deg",
    "inclination_deg": "deg",
    "max_dynamic_pressure_Pa": "Pa",
    "time_max_dynamic_pressure_s": "s",
    "max_q_alpha_Pa_rad": "Pa rad",
    "time_max_q_alpha_s": "s",
    "fairing_heating_W_m2": "W/m^2",
    "retarget_iterations": "1",
    "trajectories": "1",  # flown for this sample (the retarget NLP's included)
    "guidance_converged": "1",  # guided: the last guidance cycle's flag (NaN otherwise)
}
#: Every status in code order: a table's ``status`` column holds the codes.
STATUSES: tuple[Status, ...] = tuple(sorted(Status, key=lambda status: status.code))


@dataclass(frozen=True)
class Insertion:
    """Where and when a sample inserted."""

    time_s: float
    altitude_m: float
    inertial_speed_mps: float
    flight_path_angle_deg: float
    inclination_deg: float

    @classmethod
    def of(cls, conditions: dict[str, float], time_s: float) -> Insertion:
        """From a flight's (or a re-plan's) insertion conditions."""
        def value(key: str) -> float:
            return float(conditions.get(key, math.nan))

        return cls(time_s, value("altitude_m"), value("speed_mps"),
                   value("flight_path_angle_deg"), value("inclination_deg"))


@dataclass(frozen=True)
class SampleResult:
    """One sample's outcome: how it ended, its margin, insertion and placards."""

    status: Status
    placards: Placards  # of the flight on the plan (a retarget's first stage included)
    fairing_heating_W_m2: float  # when the fairing went (NaN if it never did)
    propellant_margin_kg: float = math.nan  # NaN unless cut off (negative: burnt past empty)
    target_met: bool = False  # inserted with every target condition within tolerance
    insertion: Insertion | None = None
    retarget_iterations: int | None = None  # retarget: the re-plan's iterations
    trajectories: int = 1  # flown for this sample (a re-plan's included)
    guidance_converged: bool | None = None  # guided: the last cycle's flag, once it ran

    def row(self) -> dict[str, float]:
        """The sample's row: a value per column of :data:`OUTPUT_UNITS` (a procedure with
        columns of its own returns a subclass whose row adds them)."""
        insertion = self.insertion
        placards = self.placards
        return {
            "status": self.status.code,
            "propellant_margin_kg": self.propellant_margin_kg,
            "target_met": 1.0 if self.target_met else 0.0,
            "insertion_time_s": insertion.time_s if insertion else math.nan,
            "altitude_m": insertion.altitude_m if insertion else math.nan,
            "inertial_speed_mps": insertion.inertial_speed_mps if insertion else math.nan,
            "flight_path_angle_deg": insertion.flight_path_angle_deg if insertion else math.nan,
            "inclination_deg": insertion.inclination_deg if insertion else math.nan,
            "max_dynamic_pressure_Pa": placards.max_dynamic_pressure_Pa,
            "time_max_dynamic_pressure_s": placards.time_max_dynamic_pressure_s,
            "max_q_alpha_Pa_rad": placards.max_q_alpha_Pa_rad,
            "time_max_q_alpha_s": placards.time_max_q_alpha_s,
            "fairing_heating_W_m2": self.fairing_heating_W_m2,
            "retarget_iterations": (math.nan if self.retarget_iterations is None
                                    else float(self.retarget_iterations)),
            "trajectories": float(self.trajectories),
            "guidance_converged": (math.nan if self.guidance_converged is None
                                   else float(self.guidance_converged)),
        }


def target_met(conditions: dict[str, float], target: InsertionTarget | None) -> bool:
    """Every condition of the target within its tolerance (False without a target)."""
    return target is not None and all(r.satisfied for r in insertion_residuals(conditions,
                                                                               target))


def short_or_as_cut_off(margin_kg: float, status: Status = Status.INSERTED) -> Status:
    """A cutoff (``status``: inserted or suborbital) with a negative margin got there only by
    burning past an empty tank: propellant depleted."""
    return Status.PROPELLANT_DEPLETED if margin_kg < 0.0 else status


def measured(flight: Trajectory, target: InsertionTarget | None) -> SampleResult:
    """The result of a flight as flown: its status, placards and, inserted, its margin and
    insertion (``target_met`` is the insertion's, whatever the margin)."""
    result = SampleResult(flight.status, flight.placards, flight.fairing_heating_W_m2())
    if not flight.status.cut_off:
        return result
    conditions = flight.insertion()
    margin = flight.propellant_remaining_kg
    return replace(result, status=short_or_as_cut_off(margin, flight.status),
                   propellant_margin_kg=margin,
                   insertion=Insertion.of(conditions, flight.time_s),
                   target_met=target_met(conditions, target))


def status_names(codes: np.ndarray) -> np.ndarray:
    """The status names of a ``status`` column."""
    return np.array([str(Status.from_code(int(code))) for code in codes])

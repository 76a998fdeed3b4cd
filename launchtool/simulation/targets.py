"""Insertion target and placards as named residuals: for reports and for the optimiser."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from launchtool.config.mission import InsertionTarget, Placards

if TYPE_CHECKING:
    from launchtool.simulation.run import Trajectory

# Target fields compared with the orbit_conditions key of the same name.
TARGET_FIELDS = (
    "altitude_m",
    "inertial_speed_mps",
    "flight_path_angle_deg",
    "inclination_deg",
    "semi_major_axis_m",
    "perigee_altitude_m",
    "apogee_altitude_m",
    "eccentricity",
    "raan_deg",
    "argument_of_perigee_deg",
)
CONDITION_KEY = {"inertial_speed_mps": "speed_mps"}
TOLERANCE_KEY = {"inertial_speed_mps": "speed_mps"}
ANGLES = ("raan_deg", "argument_of_perigee_deg")


@dataclass(frozen=True)
class Residual:
    """One constraint: ``kind`` eq (value = target within tolerance) or ineq (value <= bound)."""

    name: str
    kind: str
    value: float
    target: float
    tolerance: float

    @property
    def error(self) -> float:
        """Signed distance from the target (eq) or excess over the bound (ineq, > 0 violates)."""
        difference = self.value - self.target
        if self.name in ANGLES:
            difference = (difference + 180.0) % 360.0 - 180.0
        return difference

    @property
    def value_near_target(self) -> float:
        """The value as a report prints it beside its target: an angle wrapped to within
        180 deg of the target (a RAAN of -89.99 deg against a target of 269.8 deg reads
        270.01), any other value as it is."""
        if self.name in ANGLES and math.isfinite(self.value):
            return self.target + self.error
        return self.value

    @property
    def satisfied(self) -> bool:
        """Within tolerance (eq) or at or below the bound (ineq)."""
        if not math.isfinite(self.value):
            return False
        if self.kind == "eq":
            return abs(self.error) <= self.tolerance
        # A placard met with equality (e.g. jettison on the same threshold) is met.
        return self.error <= 1e-9 * abs(self.target)

    def scaled(self) -> float:
        """O(1) value for the NLP: eq -> error/tolerance (0 at target), ineq -> >= 0 allowed."""
        if self.kind == "eq":
            return self.error / self.tolerance
        return -self.error / self.tolerance


def target_fields(target: InsertionTarget, cutoff_field: str | None = None) -> list[str]:
    """The target fields that are constraints (all given ones but the cutoff quantity)."""
    given = [name for name in TARGET_FIELDS if getattr(target, name) is not None]
    return [name for name in given if name != cutoff_field]


def cutoff_field(target: InsertionTarget) -> str | None:
    """The target field the cutoff itself satisfies (not a separate constraint)."""
    if target.cutoff() == "energy":
        return "semi_major_axis_m" if target.semi_major_axis_m is not None else None
    return "inertial_speed_mps" if target.inertial_speed_mps is not None else None


def insertion_residuals(conditions: dict[str, float], target: InsertionTarget) -> list[Residual]:
    """Equality residuals of the insertion conditions against the target."""
    residuals = []
    for name in target_fields(target, cutoff_field(target)):
        value = conditions[CONDITION_KEY.get(name, name)]
        tolerance = getattr(target.tolerances, TOLERANCE_KEY.get(name, name))
        residuals.append(Residual(name, "eq", value, float(getattr(target, name)), tolerance))
    return residuals


def placard_residuals(max_q_Pa: float, max_q_alpha_Pa_rad: float, fairing_heating_W_m2: float,
                      placards: Placards) -> list[Residual]:
    """Inequality residuals of the placards that the mission sets."""
    residuals = []
    for name, value, bound in (
        ("max_dynamic_pressure_Pa", max_q_Pa, placards.max_dynamic_pressure_Pa),
        ("max_q_alpha_Pa_rad", max_q_alpha_Pa_rad, placards.max_q_alpha_Pa_rad),
        ("fairing_heating_W_m2", fairing_heating_W_m2, placards.max_fairing_heating_W_m2),
    ):
        if bound is not None:
            residuals.append(Residual(name, "ineq", value, bound, bound))
    return residuals


def trajectory_residuals(trajectory: Trajectory) -> list[Residual]:
    """Target and placard residuals of a flown (recorded or not) trajectory."""
    mission = trajectory.info.mission
    assert mission.target is not None
    residuals = insertion_residuals(trajectory.insertion(), mission.target)
    heating = trajectory.fairing_heating_W_m2()
    placards = trajectory.placards
    residuals += placard_residuals(placards.max_dynamic_pressure_Pa, placards.max_q_alpha_Pa_rad,
                                   heating if math.isfinite(heating) else 0.0,
                                   mission.placards)
    return residuals

"""Short human-readable summaries of trajectories for the terminal."""

from __future__ import annotations

import math

from launchtool.simulation.orbit import perigee_reference
from launchtool.simulation.results import Status, Trajectory
from launchtool.simulation.targets import Residual, insertion_residuals


def _status_line(trajectory: Trajectory) -> str:
    return (f"mission {trajectory.info.mission.name} ({trajectory.model}): status "
            f"{trajectory.status} at t = {trajectory.time_s:.3f} s")


def headline(trajectory: Trajectory) -> str:
    """The flight in one line: status, end time and, when inserted, the margin."""
    if trajectory.status != Status.INSERTED:
        return _status_line(trajectory)
    return f"{_status_line(trajectory)}, propellant margin {trajectory.propellant_margin_kg:.1f} kg"


def residual_text(residual: Residual) -> str:
    """A target condition or placard: its value against its target or bound."""
    against = "target" if residual.kind == "eq" else "bound"
    return (f"{residual.name} {residual.value_near_target:.6g} ({against} {residual.target:.6g}, "
            f"tolerance {residual.tolerance:.3g})")


def phase_lines(trajectory: Trajectory) -> list[str]:
    """One line per phase flown: when it started and ended, and its integration steps."""
    lines = []
    for record in trajectory.phases:
        if not record.flown:
            break
        ended = f"{record.end_s:.3f} s" if math.isfinite(record.end_s) else "the end of the flight"
        lines.append(f"  phase {record.name}: {record.start_s:.3f} s to {ended}, "
                     f"{record.steps} steps")
    return lines


def describe(trajectory: Trajectory) -> str:
    """Status, final state, margin and placard maxima as a few lines of text."""
    mission = trajectory.info.mission
    ins = trajectory.insertion()
    lines = [_status_line(trajectory)]
    if trajectory.status == Status.DIVERGED:
        lines.append("  the trajectory diverged (non-finite state): no result")
        return "\n".join(lines)
    lines.append(
        f"  final: altitude {ins['altitude_m'] / 1e3:.3f} km (geodetic), inertial speed "
        f"{ins['speed_mps']:.2f} m/s, flight-path angle {ins['flight_path_angle_deg']:.4f} deg, "
        f"inclination {ins['inclination_deg']:.3f} deg"
    )
    if math.isfinite(ins["perigee_altitude_m"]):
        lines.append(
            f"  orbit: perigee {ins['perigee_altitude_m'] / 1e3:.2f} km, apogee "
            f"{ins['apogee_altitude_m'] / 1e3:.2f} km "
            f"({perigee_reference(mission.environment.earth)})"
        )
    if trajectory.status == Status.INSERTED:
        lines.append(f"  propellant margin {trajectory.propellant_margin_kg:.1f} kg")
    elif trajectory.status == Status.SUBORBITAL:
        lines.append(
            f"  cut off short of orbit (suborbital: the perigee is below the surface); "
            f"propellant left {trajectory.propellant_remaining_kg:.1f} kg")
    elif mission.target is not None:
        lines.append(
            f"  did not reach insertion ({trajectory.status}); propellant left "
            f"{trajectory.propellant_remaining_kg:.1f} kg"
        )
    placards = trajectory.placards
    q_alpha = placards.max_q_alpha_Pa_rad
    lines.append(
        f"  max dynamic pressure {placards.max_dynamic_pressure_Pa / 1e3:.2f} kPa at "
        f"{placards.time_max_dynamic_pressure_s:.1f} s; max q-alpha {q_alpha:.0f} Pa rad "
        f"({math.degrees(q_alpha) / 1e3:.2f} kPa deg) at {placards.time_max_q_alpha_s:.1f} s"
    )
    if mission.target is not None and trajectory.status.cut_off:
        parts = []
        for residual in insertion_residuals(ins, mission.target):
            mark = "ok" if residual.satisfied else "MISSED"
            parts.append(f"{residual.name} {residual.error:+.3g} ({mark}, "
                         f"tol {residual.tolerance:g})")
        lines.append("  target errors: " + ", ".join(parts))
    return "\n".join(lines)

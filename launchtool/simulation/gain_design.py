"""Gain schedules for the pitch autopilot from a trajectory's airframe coefficients.

For the rigid airframe ``theta'' = mu_alpha alpha + mu_c delta`` under
``delta = K_A (theta_c - theta) - K_R theta'``, the closed loop is
``s^2 + mu_c K_R s + (mu_c K_A - mu_alpha)``; placing its poles at natural frequency
``omega`` and damping ``zeta`` gives ``K_A = (omega^2 + mu_alpha) / mu_c`` and
``K_R = 2 zeta omega / mu_c``. The LASS gain is chosen as a fraction of the attitude gain
in alpha terms: ``K_L c = f K_A`` with ``c = (N_alpha/m)(1 + l_alpha/l_c)``, the
accelerometer's alpha sensitivity at the centre of percussion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GainDesign:
    """A designed schedule at breakpoints ``time_s``."""

    time_s: np.ndarray
    attitude: np.ndarray
    rate_s: np.ndarray
    lass_rad_per_mps2: np.ndarray


def design_schedule(time_s: np.ndarray, mu_alpha: np.ndarray, mu_c: np.ndarray,
                    lass_alpha_sensitivity: np.ndarray, breakpoints_s: np.ndarray,
                    omega_rad_s: float, zeta: float, lass_fraction: float,
                    lass_window_s: tuple[float, float]) -> GainDesign:
    """Attitude, rate and LASS gains at the breakpoints from coefficient histories."""
    mu_a = np.interp(breakpoints_s, time_s, mu_alpha)
    mu_control = np.interp(breakpoints_s, time_s, mu_c)
    if np.any(mu_control <= 0):
        raise ValueError("mu_c must be positive at every breakpoint (no thrust?)")
    attitude = (omega_rad_s**2 + mu_a) / mu_control
    rate = 2.0 * zeta * omega_rad_s / mu_control
    c = np.interp(breakpoints_s, time_s, lass_alpha_sensitivity)
    inside = (breakpoints_s >= lass_window_s[0]) & (breakpoints_s <= lass_window_s[1])
    lass = np.zeros_like(attitude)
    lass[inside] = lass_fraction * attitude[inside] / c[inside]
    # Hold the window's end values outside it (the window ramp switches the loop anyway).
    if inside.any():
        first, last = np.flatnonzero(inside)[[0, -1]]
        lass[:first] = lass[first]
        lass[last + 1:] = lass[last]
    return GainDesign(breakpoints_s, attitude, rate, lass)


def design_for_mission(mission_path: str, omega_rad_s: float = 2.0, zeta: float = 0.75,
                       lass_fraction: float = 0.6, spacing_s: float = 10.0) -> GainDesign:
    """Design a schedule from an enhanced-3DOF flight of a mission (its current gains only
    shape the trajectory slightly; iterate once for a consistent design)."""
    from pathlib import Path

    from launchtool.simulation.run import simulate_file

    trajectory = simulate_file(Path(mission_path), model="enhanced")
    h = trajectory.history
    closed = np.array([trajectory.info.mission.phases[int(p)].closed_loop for p in h["phase"]])
    t = h["time"][closed]
    c = h["normal_force_slope_per_mass"][closed] * (
        1.0 + h["cp_ahead_of_cg"][closed] / h["gimbal_behind_cg"][closed])
    autopilot = trajectory.info.vehicle.autopilot
    assert autopilot is not None
    window = (autopilot.lass_window.close_s, autopilot.lass_window.open_s)
    # The last breakpoint stays a spacing short of the end: the solid motors' tail-off drives
    # mu_c to zero there and the formula's gains would run away; the schedule holds its
    # last value beyond.
    breakpoints = np.arange(0.0, t[-1] - spacing_s + 1e-9, spacing_s)
    return design_schedule(t, h["mu_alpha"][closed], h["mu_c"][closed], c, breakpoints,
                           omega_rad_s, zeta, lass_fraction, window)


def main() -> None:
    """Print a designed schedule as vehicle-file YAML: ``python -m ... MISSION``."""
    import sys

    design = design_for_mission(sys.argv[1])

    def row(values: np.ndarray) -> str:
        return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"

    print("  schedule:")
    print(f"    time_s:            {row(design.time_s)}")
    print(f"    attitude:          {row(design.attitude)}")
    print(f"    rate_s:            {row(design.rate_s)}")
    print(f"    lass_rad_per_mps2: {row(design.lass_rad_per_mps2)}")


if __name__ == "__main__":
    main()

"""The enhanced 3DOF's simplified pitch guidance (Luke's Fig. 1), compiled.

    delta = K4 [K1 (theta_c - theta) - K2 theta_dot - K3 a_s]
    theta_ddot = mu_alpha alpha + mu_c delta            (airframe about the moving cg)
    a_s = (N_alpha alpha - T delta) / m + l_s theta_ddot (accelerometer l_s ahead of the cg)

Each K_i is the Bode gain of the 6DOF block: its scheduled coefficient g_i(t), piecewise
linear in time and re-evaluated at every derivative evaluation, times H_i(0). Because a_s
depends on delta, the algebraic loop is solved for delta in closed form. See
docs/enhanced_3dof.md for the derivation and sign conventions.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import bracket, bracket_near, value_at

MIN_LOOP_DENOMINATOR = 0.05  # 1 + K4 K3 dA/d(delta) below this: the LASS loop is ill-posed

# Rows of PitchLoop.schedule: breakpoint time (s), then the coefficients g1..g4
GS_TIME = 0
GS_ATTITUDE = 1
GS_RATE = 2
GS_LASS = 3
GS_FORWARD = 4


class PitchLoop(NamedTuple):
    """The autopilot as the rotational models see it: geometry, gains and their schedule."""

    mu_alpha_in_loop: bool  # keep the airframe's mu_alpha alpha term inside the loop
    lass_enabled: bool
    thrust_side_force: bool  # enhanced 3DOF: apply the gimbal's T sin(delta) side force
    gimbal_limit_rad: float
    sensor_from_nose_m: float  # the LASS accelerometer
    gimbal_from_nose_m: float
    lass_close_s: float
    lass_open_s: float
    lass_ramp_s: float
    h1: float  # Bode gains H_i(0) of the attitude, rate, LASS and forward blocks
    h2: float
    h3: float
    h4: float
    schedule: np.ndarray  # (5, n)


def compile_pitch_loop(mu_alpha_in_loop: bool, lass_enabled: bool, thrust_side_force: bool,
                       gimbal_limit_rad: float, sensor_from_nose_m: float,
                       gimbal_from_nose_m: float, lass_window_s: tuple[float, float, float],
                       bode_gains: tuple[float, float, float, float],
                       schedule: np.ndarray) -> PitchLoop:
    """The record; ``lass_window_s`` is (close, open, ramp), ``schedule`` its five rows."""
    close, open_, ramp = (float(v) for v in lass_window_s)
    h1, h2, h3, h4 = (float(v) for v in bode_gains)
    return PitchLoop(bool(mu_alpha_in_loop), bool(lass_enabled), bool(thrust_side_force),
                     float(gimbal_limit_rad), float(sensor_from_nose_m),
                     float(gimbal_from_nose_m), close, open_, ramp, h1, h2, h3, h4,
                     np.ascontiguousarray(schedule, dtype=np.float64))


def no_pitch_loop() -> PitchLoop:
    """Stand-in for the plain 3DOF (never read)."""
    return compile_pitch_loop(False, False, False, 0.0, 0.0, 0.0, (0.0, 1.0, 0.0),
                              (0.0, 0.0, 0.0, 0.0), np.zeros((5, 1)))


@njit(cache=True, inline="always")
def lass_factor(t: float, close_s: float, open_s: float, ramp_s: float) -> float:
    """0 before the LASS loop closes, ramping linearly to 1, and back to 0 when it opens."""
    if t <= close_s or t >= open_s:
        return 0.0
    if ramp_s <= 0.0:
        return 1.0
    return min(1.0, (t - close_s) / ramp_s, (open_s - t) / ramp_s)


@njit(cache=True, inline="always")
def scheduled_coefficients(loop: PitchLoop, t: float):
    """Gain coefficients g1..g4 of the schedule at flight time ``t`` (LASS window and the
    LASS switch applied to g3)."""
    table = loop.schedule
    lo, hi, w = bracket(t, table, 0, table.shape[1])
    return _coefficients_at(loop, t, lo, hi, w)


@njit(cache=True, inline="always")
def _coefficients_at(loop: PitchLoop, t: float, lo: int, hi: int, w: float):
    table = loop.schedule
    g1 = value_at(table, GS_ATTITUDE, lo, hi, w)
    g2 = value_at(table, GS_RATE, lo, hi, w)
    g3 = value_at(table, GS_LASS, lo, hi, w)
    g3 *= (1.0 if loop.lass_enabled else 0.0) * lass_factor(
        t, loop.lass_close_s, loop.lass_open_s, loop.lass_ramp_s)
    g4 = value_at(table, GS_FORWARD, lo, hi, w)
    return g1, g2, g3, g4


@njit(cache=True, inline="always")
def scheduled_gains(loop: PitchLoop, t: float, memory: np.ndarray, slot: int):
    """Bode gains K1 (rad/rad), K2 (s), K3 (rad per m/s^2), K4 at flight time ``t``, the
    schedule's bracket found from the one ``memory[slot]`` keeps
    (:func:`launchtool.numerics.bracket_near`: the same values as a bisection)."""
    table = loop.schedule
    lo, hi, w = bracket_near(t, table, 0, table.shape[1], memory, slot)
    g1, g2, g3, g4 = _coefficients_at(loop, t, lo, hi, w)
    return g1 * loop.h1, g2 * loop.h2, g3 * loop.h3, g4 * loop.h4


@njit(cache=True, inline="always")
def pitch_loop(attitude_error: float, pitch_rate: float, alpha: float, mu_alpha: float,
               mu_c: float, n_alpha_per_mass: float, thrust_per_mass: float,
               sensor_ahead_of_cg_m: float, k1: float, k2: float, k3: float, k4: float,
               gimbal_limit: float):
    """Solve the guidance loop for the thrust-vector angle.

    Returns ``(delta, theta_ddot, a_s, denominator)``. ``mu_alpha`` is the airframe term
    kept in the loop (0 for Luke's pure mu_c / s^2 block). A denominator at or below
    ``MIN_LOOP_DENOMINATOR`` means the loop is ill-posed (the caller reports divergence).
    """
    # a_s = a0 + a1 delta
    a0 = (n_alpha_per_mass + sensor_ahead_of_cg_m * mu_alpha) * alpha
    a1 = -thrust_per_mass + sensor_ahead_of_cg_m * mu_c
    denominator = 1.0 + k4 * k3 * a1
    delta = k4 * (k1 * attitude_error - k2 * pitch_rate - k3 * a0) / denominator
    delta = min(gimbal_limit, max(-gimbal_limit, delta))
    theta_ddot = mu_alpha * alpha + mu_c * delta
    return delta, theta_ddot, a0 + a1 * delta, denominator

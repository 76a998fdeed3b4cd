"""Open-loop steering laws of the 3DOF: the commanded body axis in the inertial launch frame.

The launch frame is fixed in inertial space at liftoff: ``U0`` the geodetic up of the
launch site, ``D0`` horizontal along the launch azimuth (downrange), ``C0 = D0 x U0`` to
the right of downrange. Pitch ``theta`` is the elevation of the body axis above the
D0-C0 plane; yaw ``psi`` its angle from D0 toward C0. The relative laws (hold,
pitch_over, pitch_rate) start from the attitude the previous phase ended with
(``theta_start``, ``psi_start``), so their command is continuous across phase boundaries;
the absolute ones (linear_tangent's pitch, attitude_table, guided, a given ``yaw_deg``)
command what their parameters fix (docs/physics_3dof.md, "Steering laws").
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.guidance.peg import GuidanceTarget, NoGuidance, guided_axis, no_guidance_target
from launchtool.guidance.phase_start import PS_T_START
from launchtool.numerics import bracket, hot, value_at, wrap_pi

LAW_HOLD = 0
LAW_PITCH_OVER = 1
LAW_ALPHA_RAMP = 2
LAW_ZERO_ALPHA = 3
LAW_PITCH_RATE = 4
LAW_LINEAR_TANGENT = 5
LAW_ATTITUDE_TABLE = 6
LAW_GUIDED = 7  # closed-loop upper-stage guidance (launchtool.guidance.peg)
LAW_CODES = {
    "hold": LAW_HOLD,
    "pitch_over": LAW_PITCH_OVER,
    "alpha_ramp": LAW_ALPHA_RAMP,
    "zero_alpha": LAW_ZERO_ALPHA,
    "pitch_rate": LAW_PITCH_RATE,
    "linear_tangent": LAW_LINEAR_TANGENT,
    "attitude_table": LAW_ATTITUDE_TABLE,
    "guided": LAW_GUIDED,
}

# Columns of Steering.parameters, per law:
#   pitch_over      A rate x1 (rad/s), B binomial ramp coefficient k
#   pitch_rate      A pitch rate, B yaw rate (rad/s), YAW_GIVEN (0/1), YAW (rad)
#   linear_tangent  A tan(theta) at the start, B its rate (1/s), YAW_GIVEN, YAW as pitch_rate
#   guided          A guidance cycle (s), B steering freeze before cutoff (s)
SP_A = 0
SP_B = 1
SP_YAW_GIVEN = 2
SP_YAW = 3
SP_SIZE = 4

# Rows of Steering.table (attitude-table nodes of every phase, back to back)
ST_TIME = 0
ST_PITCH = 1  # rad
ST_YAW = 2  # rad


class Steering(NamedTuple):
    """Every phase's steering law, the launch frame, the liftoff attitude and the guided
    phase's target."""

    frame: np.ndarray  # (3, 3): rows U0, D0, C0 of the inertial launch frame (ECI)
    laws: np.ndarray  # (P,) int: LAW_* of each phase
    parameters: np.ndarray  # (P, SP_SIZE) float, SI
    table_start: np.ndarray  # (P,) int: first node of an attitude_table phase
    table_count: np.ndarray  # (P,) int
    table: np.ndarray  # (3, n)
    theta0_rad: float  # attitude the first flown phase starts from
    psi0_rad: float
    guidance: GuidanceTarget | NoGuidance  # NoGuidance: no phase is guided


class SteeringLaw(NamedTuple):
    """One phase's law as scalars (what the derivative reads: no arrays to count)."""

    law: int
    a: float
    b: float
    yaw_given: bool
    yaw_rad: float
    table_start: int
    table_count: int


class LawSpec(NamedTuple):
    """One phase's law in SI units (see the SP_* columns for what ``a`` and ``b`` mean)."""

    law: str
    a: float = 0.0
    b: float = 0.0
    yaw_rad: float | None = None
    table_time_s: tuple[float, ...] = ()
    table_pitch_rad: tuple[float, ...] = ()
    table_yaw_rad: tuple[float, ...] = ()


def compile_steering(frame: np.ndarray, laws: list[LawSpec], theta0_rad: float,
                     psi0_rad: float, guidance: GuidanceTarget | None = None) -> Steering:
    """The record of every phase's law, in phase order (``guidance``: the target of a guided
    phase)."""
    parameters = np.zeros((len(laws), SP_SIZE))
    starts = np.zeros(len(laws), dtype=np.int64)
    counts = np.zeros(len(laws), dtype=np.int64)
    nodes: list[list[float]] = [[], [], []]
    for p, spec in enumerate(laws):
        parameters[p, SP_A] = spec.a
        parameters[p, SP_B] = spec.b
        if spec.yaw_rad is not None:
            parameters[p, SP_YAW_GIVEN] = 1.0
            parameters[p, SP_YAW] = spec.yaw_rad
        if spec.law == "attitude_table":
            starts[p] = len(nodes[0])
            counts[p] = len(spec.table_time_s)
            nodes[0] += list(spec.table_time_s)
            nodes[1] += list(spec.table_pitch_rad)
            nodes[2] += list(spec.table_yaw_rad or (0.0,) * len(spec.table_time_s))
    table = np.array(nodes, dtype=np.float64) if nodes[0] else np.zeros((3, 1))
    return Steering(np.ascontiguousarray(frame, dtype=np.float64),
                    np.array([LAW_CODES[spec.law] for spec in laws], dtype=np.int64),
                    parameters, starts, counts, np.ascontiguousarray(table), float(theta0_rad),
                    float(psi0_rad), guidance or no_guidance_target())


@hot
def law_of(steering: Steering, p: int) -> SteeringLaw:
    """Phase ``p``'s law as scalars."""
    row = steering.parameters
    return SteeringLaw(steering.laws[p], row[p, SP_A], row[p, SP_B], row[p, SP_YAW_GIVEN] > 0.0,
                       row[p, SP_YAW], steering.table_start[p], steering.table_count[p])


@njit(cache=True, inline="always")
def axis_from_angles(theta: float, psi: float, frame: np.ndarray, out: np.ndarray):
    """Body axis (ECI unit vector) for launch-frame pitch ``theta`` and yaw ``psi``."""
    axis_from_angles_cs(theta, np.cos(psi), np.sin(psi), frame, out)


@njit(cache=True, inline="always")
def axis_from_angles_cs(theta: float, cos_psi: float, sin_psi: float, frame: np.ndarray,
                        out: np.ndarray):
    """:func:`axis_from_angles` for a yaw given by its cosine and sine."""
    ct = np.cos(theta)
    a = np.sin(theta)
    b = ct * cos_psi
    c = ct * sin_psi
    for i in range(3):
        out[i] = a * frame[0, i] + b * frame[1, i] + c * frame[2, i]


@njit(cache=True, inline="always")
def yaw_trig(psi: float, memory: np.ndarray):
    """``(cos(psi), sin(psi))``, kept in ``memory`` (yaw, cosine, sine) for the next call:
    a phase's yaw seldom changes (most laws hold it), so most evaluations reuse the pair.
    (A kept pair is never (0, 0): a zeroed memory holds nothing.)"""
    if psi == memory[0] and (memory[1] != 0.0 or memory[2] != 0.0):
        return memory[1], memory[2]
    c = np.cos(psi)
    s = np.sin(psi)
    memory[0], memory[1], memory[2] = psi, c, s
    return c, s


@njit(cache=True, inline="always")
def axis_and_up_normal(theta: float, cos_psi: float, sin_psi: float, frame: np.ndarray,
                       axis: np.ndarray, normal: np.ndarray):
    """Body axis (as :func:`axis_from_angles`) and its up-normal, the axis pitched up by
    90 deg, from one set of trigonometric calls (``cos_psi``, ``sin_psi`` of the yaw)."""
    ct = np.cos(theta)
    st = np.sin(theta)
    b = ct * cos_psi
    c = ct * sin_psi
    nb = -st * cos_psi
    nc = -st * sin_psi
    for i in range(3):
        axis[i] = st * frame[0, i] + b * frame[1, i] + c * frame[2, i]
        normal[i] = ct * frame[0, i] + nb * frame[1, i] + nc * frame[2, i]


@njit(cache=True, inline="always")
def angles_from_axis(u: np.ndarray, frame: np.ndarray, psi_if_vertical: float):
    """Launch-frame pitch and yaw of a unit vector (yaw kept when the vector is vertical)."""
    up = u[0] * frame[0, 0] + u[1] * frame[0, 1] + u[2] * frame[0, 2]
    down = u[0] * frame[1, 0] + u[1] * frame[1, 1] + u[2] * frame[1, 2]
    cross = u[0] * frame[2, 0] + u[1] * frame[2, 1] + u[2] * frame[2, 2]
    theta = np.arcsin(min(1.0, max(-1.0, up)))
    if down * down + cross * cross < 1e-18:
        return theta, psi_if_vertical
    return theta, np.arctan2(cross, down)


@njit(cache=True, inline="always")
def pitch_in_plane(u: np.ndarray, frame: np.ndarray, psi: float) -> float:
    """Signed elevation of ``u`` in the vertical plane of heading ``psi`` (launch frame):
    past the vertical it keeps growing beyond 90 deg instead of folding back, so a body or
    a relative wind tilted backwards has the right sign of angle of attack."""
    return pitch_in_plane_cs(u, frame, np.cos(psi), np.sin(psi))


@njit(cache=True, inline="always")
def pitch_in_plane_cs(u: np.ndarray, frame: np.ndarray, c: float, s: float) -> float:
    """:func:`pitch_in_plane` for a heading given by its cosine ``c`` and sine ``s``."""
    up = u[0] * frame[0, 0] + u[1] * frame[0, 1] + u[2] * frame[0, 2]
    along = 0.0
    for i in range(3):
        along += u[i] * (c * frame[1, i] + s * frame[2, i])
    return np.arctan2(up, along)


@hot
def plane_angles(u: np.ndarray, frame: np.ndarray, psi_hint: float):
    """Pitch and yaw of ``u`` with the yaw kept within 90 deg of ``psi_hint``: a vector
    tilted back past the vertical gets a pitch above 90 deg in the hint's plane instead of a
    yaw flipped by 180 deg. ``axis_from_angles`` of the pair gives ``u`` back."""
    _, psi = angles_from_axis(u, frame, psi_hint)
    if abs(wrap_pi(psi - psi_hint)) > 0.5 * np.pi:
        psi = psi + np.pi
    psi = wrap_pi(psi)
    return pitch_in_plane(u, frame, psi), psi


@njit(cache=True, inline="always")
def _start_yaw(law: SteeringLaw, psi_start: float) -> float:
    return law.yaw_rad if law.yaw_given else psi_start


@njit(cache=True, inline="always")
def _axis(theta: float, psi: float, frame: np.ndarray, out: np.ndarray, needed: bool,
          yaw_memory: np.ndarray):
    if needed:
        c, s = yaw_trig(psi, yaw_memory)
        axis_from_angles_cs(theta, c, s, frame, out)


@hot
def commanded_axis(
    law: SteeringLaw,
    tau: float,
    length: float,
    theta_start: float,
    psi_start: float,
    alpha0: float,
    beta0: float,
    v_air_unit: np.ndarray,
    has_airspeed: bool,
    frame: np.ndarray,
    table: np.ndarray,
    ps: np.ndarray,
    out: np.ndarray,
    axis_needed: bool,
    yaw_memory: np.ndarray,
) -> tuple[float, float]:
    """Write the commanded body axis into ``out``; return the commanded pitch and yaw (rad,
    launch frame: ``axis_from_angles`` of the pair is ``out``).

    ``tau`` is the time since the phase started, ``length`` the phase's duration,
    ``table`` the steering record's attitude-table nodes and ``ps`` the phase's values (a
    guided phase's current solution among them). With ``axis_needed`` false a law that
    gives its angles leaves ``out`` as it was (a closed loop flies the angles, and reads
    the axis only to record it); ``yaw_memory`` keeps the yaw's cosine and sine
    (:func:`yaw_trig`).
    """
    kind = law.law
    if kind == LAW_GUIDED:
        guided_axis(ps, tau + ps[PS_T_START], out)
        return angles_from_axis(out, frame, psi_start)
    if kind == LAW_PITCH_OVER:
        ramp = tau - law.b * 0.5 * tau * tau / length if length > 0.0 else 0.0
        theta = theta_start - law.a * ramp
        _axis(theta, psi_start, frame, out, axis_needed, yaw_memory)
        return theta, psi_start
    if kind == LAW_PITCH_RATE:
        theta = theta_start + law.a * tau
        psi = _start_yaw(law, psi_start) + law.b * tau
        _axis(theta, psi, frame, out, axis_needed, yaw_memory)
        return theta, psi
    if kind == LAW_LINEAR_TANGENT:
        theta = np.arctan(law.a + law.b * tau)
        psi = _start_yaw(law, psi_start)
        _axis(theta, psi, frame, out, axis_needed, yaw_memory)
        return theta, psi
    if kind == LAW_ATTITUDE_TABLE:
        lo, hi, w = bracket(tau, table, law.table_start, law.table_count)
        theta = value_at(table, ST_PITCH, lo, hi, w)
        psi = value_at(table, ST_YAW, lo, hi, w)
        _axis(theta, psi, frame, out, axis_needed, yaw_memory)
        return theta, psi
    if kind in (LAW_ZERO_ALPHA, LAW_ALPHA_RAMP) and has_airspeed:
        gamma_air, psi_air = angles_from_axis(v_air_unit, frame, psi_start)
        if kind == LAW_ZERO_ALPHA:
            out[0], out[1], out[2] = v_air_unit[0], v_air_unit[1], v_air_unit[2]
            return gamma_air, psi_air
        remaining = 1.0 - tau / length if length > 0.0 else 0.0
        theta = gamma_air + alpha0 * remaining
        psi = psi_air + beta0 * remaining
        _axis(theta, psi, frame, out, axis_needed, yaw_memory)
        return theta, psi
    # LAW_HOLD, or an air-relative law with no airspeed to align with.
    _axis(theta_start, psi_start, frame, out, axis_needed, yaw_memory)
    return theta_start, psi_start

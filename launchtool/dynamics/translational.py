"""Point-mass translational equations of motion in ECI (compiled).

State (see :class:`launchtool.dynamics.state.StateLayout`): ``r_eci``, ``v_eci``, the
propellant remaining of each element, then the enhanced 3DOF's pitch attitude and rate::

    r' = v
    v' = (T b + F_axial + F_normal) / m + g(r)
    p_e' = -m_dot_e   for every burning element

with ``b`` the commanded body axis (instantaneous rotation, the plain 3DOF), the axial force
``-C_A q S b``, the normal force ``C_N_alpha q S (b (b.u) - u)`` (``u`` the air-relative
velocity direction; its magnitude is ``C_N_alpha sin(alpha) q S``), and the air-relative
velocity ``v - omega x r - wind``.

Each kernel takes the records it reads (environment, vehicle, guidance), never the whole
problem: a record's arrays are reference-counted at every call that binds it, so the hot
path binds few arrays.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.dynamics.channels import (
    AX_AIRSPEED,
    AX_ALPHA,
    AX_ALPHA_TOTAL,
    AX_ALTITUDE,
    AX_BETA,
    AX_COMMAND_DIRECTION,
    AX_DENSITY,
    AX_DYNAMIC_PRESSURE,
    AX_FLIGHT_PATH_ANGLE,
    AX_GIMBAL,
    AX_GUIDANCE_CONVERGED,
    AX_HEATING,
    AX_INERTIAL_SPEED,
    AX_L_ALPHA,
    AX_L_C,
    AX_LATITUDE,
    AX_LONGITUDE,
    AX_MACH,
    AX_MASS,
    AX_MISS_ALTITUDE,
    AX_MISS_FPA,
    AX_MISS_PLANE,
    AX_MISS_SPEED,
    AX_MU_ALPHA,
    AX_MU_C,
    AX_N_ALPHA_PER_MASS,
    AX_NORMAL_ACCEL,
    AX_PITCH,
    AX_PITCH_COMMAND,
    AX_PITCH_RATE,
    AX_PRESSURE,
    AX_Q_ALPHA,
    AX_SPEED_RELATIVE,
    AX_THRUST,
    AX_TIME_TO_GO,
    AX_VEL_DOWN,
    AX_VEL_EAST,
    AX_VEL_NORTH,
    AX_YAW,
)
from launchtool.dynamics.state import StateLayout
from launchtool.environment.atmosphere import Atmosphere, air_at
from launchtool.environment.earth import (
    Earth,
    geodetic_trig,
    gravity_of,
    ned_basis_from_trig,
)
from launchtool.environment.wind import Wind, wind_north_east_near
from launchtool.guidance.enhanced import (
    MIN_LOOP_DENOMINATOR,
    PitchLoop,
    pitch_loop,
    scheduled_gains,
)
from launchtool.guidance.phase_start import (
    PS_ALPHA0,
    PS_BETA0,
    PS_G_CONVERGED,
    PS_G_MISS_ALTITUDE,
    PS_G_MISS_FPA,
    PS_G_MISS_PLANE,
    PS_G_MISS_SPEED,
    PS_G_T_CUT,
    PS_IGNITION,
    PS_LENGTH,
    PS_PSI,
    PS_T_START,
    PS_THETA,
)
from launchtool.guidance.steering import (
    LAW_GUIDED,
    SteeringLaw,
    axis_and_up_normal,
    commanded_axis,
    pitch_in_plane,
    pitch_in_plane_cs,
    plane_angles,
    yaw_trig,
)
from launchtool.numerics import copy_into, hot, wrap_pi
from launchtool.vehicle.aerodynamics import (
    AE_POINT_MASS,
    AE_SREF,
    Aero,
    aero_bracket,
    center_of_pressure_at,
    coefficients_at,
)
from launchtool.vehicle.mass_properties import MassProperties, cg_and_pitch_inertia
from launchtool.vehicle.propulsion import PhaseStack, Propulsion, mass_and_thrust


class PhaseModel(NamedTuple):
    """What the equations of motion need of the phase being flown, as scalars (a record of
    scalars costs nothing to pass; its arrays would be reference-counted at every call)."""

    index: int
    aero_set: int
    powered: bool  # power-on axial coefficients
    closed_loop: bool  # flown with the rotational model (enhanced 3DOF; 6DOF)
    law: SteeringLaw
    stack: PhaseStack  # which elements burn and ride along


# Rows of the scratch array ``work`` (avoids allocating in the hot loop)
W_ECEF = 0
W_NORTH = 1
W_EAST = 2
W_DOWN = 3
W_AXIS = 4
W_GRAVITY = 5
W_VAIR = 6
W_VREL = 7
W_TMP = 8
W_COMMAND = 9
W_NORMAL = 10
W_SPARE = 11  # the 6DOF's two 3x3 frames (body, command) take rows 11-16
W_HELD = 17  # the 6DOF's gimbal commands held by the zero-order hold (pitch, yaw)
W_BODY_AIR = 18  # the 6DOF: air-relative direction in body axes
W_RELATIVE = 19  # the 6DOF: command frame seen from the body (rows 19-21)
W_COUNT = 22  # flight-wide slots, WC_* below
W_EARTH = 23  # the Earth angle's cosine and sine at the time last evaluated (WE_* below)
W_YAW = 24  # the commanded yaw, its cosine and sine last computed (steering.yaw_trig)
W_BRACKETS = 25  # the brackets last found in short tables (WB_* below; bracket_near)
WORK_ROWS = 26
# Slots of row W_COUNT
WC_EVALUATIONS = 0  # derivative evaluations so far (the propagator's cost counter)
WC_ALL_CHANNELS = 1  # 1.0: a full evaluation derives every recorded channel (a recording
#                      flight, a phase hand-over); 0.0: only FLIGHT_CHANNELS
WC_WIND_BRACKET = 2  # the wind profile's bracket last looked up (its lower level)
# Slots of row W_EARTH (the RK4 stages of a step evaluate twice at its middle and once at
# its end, which the next step starts from: the Earth angle's sine and cosine are kept)
WE_TIME = 0
WE_COS = 1
WE_SIN = 2
# Slots of row W_BRACKETS: consecutive evaluations look up nearby abscissae (a bisection's
# unpredictable branches cost more than the step or two from the last bracket)
WB_AERO = 0  # the Mach number in the phase's aerodynamic set
WB_MASS = 1  # the propellant on board in the mass properties (the closed loop)
WB_GAINS = 2  # the flight time in the autopilot's gain schedule (the closed loop)
# What a full evaluation derives when nothing records: what the flight itself reads (the
# placards, the impact check, the event functions, the guided phases' ambient pressure).
FLIGHT_CHANNELS = (AX_ALTITUDE, AX_DYNAMIC_PRESSURE, AX_Q_ALPHA, AX_HEATING,
                   AX_INERTIAL_SPEED, AX_PRESSURE)


@njit(cache=True, inline="always")
def _rotate_to_eci(vec_ecef: np.ndarray, c: float, s: float, out: np.ndarray):
    x, y = vec_ecef[0], vec_ecef[1]
    out[0] = c * x - s * y
    out[1] = s * x + c * y
    out[2] = vec_ecef[2]


@hot
def air_data(earth: Earth, atmosphere: Atmosphere, wind: Wind, frame: np.ndarray, t: float,
             y: np.ndarray, work: np.ndarray):
    """Geodetic position, local NED axes (ECI, in ``work``), Earth- and air-relative velocity
    (``work``; the air-relative direction in ``work[W_TMP]``) and the atmosphere.

    Returns ``(sin_lat, cos_lat, sin_lon, cos_lon, altitude, airspeed, has_airspeed,
    pressure, density, mach, dynamic_pressure)``.
    """
    omega = earth.rotation_rate_rad_s
    cached = work[W_EARTH]
    if t == cached[WE_TIME] and t != 0.0:
        c = cached[WE_COS]
        s = cached[WE_SIN]
    else:
        angle = omega * t
        c = np.cos(angle)
        s = np.sin(angle)
        cached[WE_TIME], cached[WE_COS], cached[WE_SIN] = t, c, s
    # Position in ECEF and geodetic coordinates.
    ecef = work[W_ECEF]
    ecef[0] = c * y[0] + s * y[1]
    ecef[1] = -s * y[0] + c * y[1]
    ecef[2] = y[2]
    sl, cl, so, co, h = geodetic_trig(ecef[0], ecef[1], ecef[2], earth.radius_m,
                                     earth.flattening)
    north = work[W_NORTH]
    east = work[W_EAST]
    down = work[W_DOWN]
    tmp = work[W_TMP]
    ned_basis_from_trig(sl, cl, so, co, north, east, down)
    copy_into(tmp, north)
    _rotate_to_eci(tmp, c, s, north)
    copy_into(tmp, east)
    _rotate_to_eci(tmp, c, s, east)
    copy_into(tmp, down)
    _rotate_to_eci(tmp, c, s, down)

    # Earth-relative and air-relative velocity.
    v_rel = work[W_VREL]
    v_rel[0] = y[3] + omega * y[1]
    v_rel[1] = y[4] - omega * y[0]
    v_rel[2] = y[5]
    wind_n, wind_e = wind_north_east_near(wind, h, work[W_COUNT], WC_WIND_BRACKET)
    v_air = work[W_VAIR]
    for i in range(3):
        v_air[i] = v_rel[i] - wind_n * north[i] - wind_e * east[i]
    airspeed = np.sqrt(v_air[0] ** 2 + v_air[1] ** 2 + v_air[2] ** 2)
    has_air = airspeed > 1e-6
    if has_air:
        for i in range(3):
            tmp[i] = v_air[i] / airspeed
    else:
        tmp[0], tmp[1], tmp[2] = frame[0, 0], frame[0, 1], frame[0, 2]

    _, pressure, density, sound = air_at(atmosphere, h)
    mach = airspeed / sound if sound > 0.0 else 0.0
    qbar = 0.5 * density * airspeed * airspeed
    return sl, cl, so, co, h, airspeed, has_air, pressure, density, mach, qbar


@njit(cache=True, inline="always")
def flight_aux(y: np.ndarray, work: np.ndarray, axis: np.ndarray, has_air: bool, h: float,
               airspeed: float, density: float, pressure: float, qbar: float,
               aux: np.ndarray):
    """The derived quantities the flight itself reads (:data:`FLIGHT_CHANNELS`, and the
    total angle of attack), for a body axis ``axis``."""
    tmp = work[W_TMP]
    cos_alpha = min(1.0, max(-1.0, axis[0] * tmp[0] + axis[1] * tmp[1] + axis[2] * tmp[2]))
    alpha_total = np.arccos(cos_alpha) if has_air else 0.0
    aux[AX_ALTITUDE] = h
    aux[AX_DYNAMIC_PRESSURE] = qbar
    aux[AX_ALPHA_TOTAL] = alpha_total
    aux[AX_Q_ALPHA] = qbar * alpha_total
    aux[AX_HEATING] = 0.5 * density * airspeed * airspeed * airspeed
    aux[AX_INERTIAL_SPEED] = np.sqrt(y[3] ** 2 + y[4] ** 2 + y[5] ** 2)
    aux[AX_PRESSURE] = pressure


@hot
def common_aux(y: np.ndarray, work: np.ndarray, axis: np.ndarray, frame: np.ndarray,
               psi_hint: float, has_air: bool, sl: float, cl: float, so: float, co: float,
               h: float, airspeed: float, density: float, pressure: float, mach: float,
               qbar: float, thrust: float, mass: float, theta_cmd: float, aux: np.ndarray):
    """Derived quantities every model records, for a body axis ``axis``."""
    flight_aux(y, work, axis, has_air, h, airspeed, density, pressure, qbar, aux)
    tmp = work[W_TMP]
    v_rel = work[W_VREL]
    north = work[W_NORTH]
    east = work[W_EAST]
    down = work[W_DOWN]
    # Pitch and the pitch-plane angle of attack signed through the vertical (a backward
    # tilt is a pitch above 90 deg, not a yaw flipped by 180 deg).
    theta_body, psi_body = plane_angles(axis, frame, psi_hint)
    alpha_pitch = 0.0
    beta = 0.0
    if has_air:
        gamma_air, psi_air = plane_angles(tmp, frame, psi_body)
        alpha_pitch = theta_body - pitch_in_plane(tmp, frame, psi_body)
        beta = wrap_pi(psi_body - psi_air) if abs(gamma_air) < 0.5 * np.pi else 0.0
    r_norm = np.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    v_norm = aux[AX_INERTIAL_SPEED]
    radial_speed = (y[0] * y[3] + y[1] * y[4] + y[2] * y[5]) / r_norm
    aux[AX_LATITUDE] = np.arctan2(sl, cl)
    aux[AX_LONGITUDE] = np.arctan2(so, co)
    aux[AX_MACH] = mach
    aux[AX_ALPHA] = alpha_pitch
    aux[AX_THRUST] = thrust
    aux[AX_PITCH] = theta_body
    aux[AX_YAW] = psi_body
    aux[AX_PITCH_COMMAND] = theta_cmd
    aux[AX_MASS] = mass
    aux[AX_SPEED_RELATIVE] = np.sqrt(v_rel[0] ** 2 + v_rel[1] ** 2 + v_rel[2] ** 2)
    aux[AX_VEL_NORTH] = v_rel[0] * north[0] + v_rel[1] * north[1] + v_rel[2] * north[2]
    aux[AX_VEL_EAST] = v_rel[0] * east[0] + v_rel[1] * east[1] + v_rel[2] * east[2]
    aux[AX_VEL_DOWN] = v_rel[0] * down[0] + v_rel[1] * down[1] + v_rel[2] * down[2]
    aux[AX_FLIGHT_PATH_ANGLE] = np.arcsin(min(1.0, max(-1.0, radial_speed / v_norm))) if (
        v_norm > 0.0) else 0.0
    aux[AX_AIRSPEED] = airspeed
    aux[AX_DENSITY] = density
    aux[AX_BETA] = beta


@hot
def guidance_aux(guided: bool, t: float, ps: np.ndarray, command: np.ndarray,
                 aux: np.ndarray):
    """The commanded direction, and a guided phase's time to go, convergence flag and
    predicted cutoff errors (the values of its last cycle; NaN in other phases)."""
    for i in range(3):
        aux[AX_COMMAND_DIRECTION + i] = command[i]
    if guided:
        aux[AX_TIME_TO_GO] = ps[PS_G_T_CUT] - t
        aux[AX_GUIDANCE_CONVERGED] = ps[PS_G_CONVERGED]
        aux[AX_MISS_ALTITUDE] = ps[PS_G_MISS_ALTITUDE]
        aux[AX_MISS_SPEED] = ps[PS_G_MISS_SPEED]
        aux[AX_MISS_FPA] = ps[PS_G_MISS_FPA]
        aux[AX_MISS_PLANE] = ps[PS_G_MISS_PLANE]
    else:
        for k in (AX_TIME_TO_GO, AX_GUIDANCE_CONVERGED, AX_MISS_ALTITUDE, AX_MISS_SPEED,
                  AX_MISS_FPA, AX_MISS_PLANE):
            aux[k] = np.nan


@hot
def evaluate(earth: Earth, atmosphere: Atmosphere, wind: Wind, propulsion: Propulsion,
             aero: Aero, mass_properties: MassProperties, loop: PitchLoop, frame: np.ndarray,
             steer_table: np.ndarray, layout: StateLayout, enhanced: bool, phase: PhaseModel,
             t: float, y: np.ndarray, ps: np.ndarray, dy: np.ndarray, aux: np.ndarray,
             work: np.ndarray, full: bool):
    """State derivative ``dy`` and derived quantities ``aux`` at time ``t`` (plain and
    enhanced 3DOF; ``enhanced`` flies the phase's closed loop when it has one).

    With ``full`` false only ``dy`` is computed (the inner RK4 stages need no more); with
    it, every recorded channel, or when ``work[W_COUNT, WC_ALL_CHANNELS]`` is 0 (nothing
    records) only :data:`FLIGHT_CHANNELS`.
    """
    tmp = work[W_TMP]
    sl, cl, so, co, h, airspeed, has_air, pressure, density, mach, qbar = air_data(
        earth, atmosphere, wind, frame, t, y, work)
    mass, propellant, thrust = mass_and_thrust(propulsion, phase.stack, t, y,
                                               layout.propellant, ps, PS_IGNITION, pressure, dy)

    # Steering: the command, and the body axis (the command itself in the plain 3DOF; a
    # closed loop flies the commanded angles and needs the command's axis only to record).
    i_theta = layout.pitch
    command = work[W_COMMAND]
    closed = enhanced and phase.closed_loop
    yaw_memory = work[W_YAW]
    theta_cmd, psi_cmd = commanded_axis(
        phase.law, t - ps[PS_T_START], ps[PS_LENGTH], ps[PS_THETA], ps[PS_PSI], ps[PS_ALPHA0],
        ps[PS_BETA0], tmp, has_air, frame, steer_table, ps, command,
        not closed or (full and work[W_COUNT, WC_ALL_CHANNELS] != 0.0), yaw_memory,
    )
    aero_set = phase.aero_set
    brackets = work[W_BRACKETS]
    mach_lo, mach_hi, mach_w = aero_bracket(aero, aero_set, mach, brackets, WB_AERO)
    ca, cna = coefficients_at(aero, mach_lo, mach_hi, mach_w, phase.powered)
    qs = qbar * aero.sets[aero_set, AE_SREF]
    axis = work[W_AXIS]
    delta = 0.0
    sensed = 0.0
    mu_alpha = 0.0
    mu_c = 0.0
    n_alpha_per_mass = 0.0
    l_alpha = 0.0
    l_c = 0.0
    for i in range(i_theta, y.shape[0]):  # rotational states are inert here
        dy[i] = 0.0
    side = 0.0  # thrust component along the body's up-normal (pitch-plane gimbal)
    normal_up = work[W_NORMAL]
    if closed:
        # Enhanced 3DOF: the pitch attitude is a state driven by the simplified guidance;
        # yaw stays the command (pitch plane only).
        theta = y[i_theta]
        theta_dot = y[i_theta + 1]
        cos_psi, sin_psi = yaw_trig(psi_cmd, yaw_memory)
        axis_and_up_normal(theta, cos_psi, sin_psi, frame, axis, normal_up)
        alpha = 0.0
        if has_air:
            alpha = theta - pitch_in_plane_cs(tmp, frame, cos_psi, sin_psi)
        x_cg, inertia = cg_and_pitch_inertia(mass_properties, propellant, brackets, WB_MASS)
        x_cp = center_of_pressure_at(aero, mach_lo, mach_hi, mach_w)
        n_alpha = qs * cna
        n_alpha_per_mass = n_alpha / mass
        l_alpha = x_cg - x_cp
        l_c = loop.gimbal_from_nose_m - x_cg
        mu_alpha = n_alpha * l_alpha / inertia
        mu_c = thrust * l_c / inertia
        mu_alpha_loop = mu_alpha if loop.mu_alpha_in_loop else 0.0
        k1, k2, k3, k4 = scheduled_gains(loop, t, brackets, WB_GAINS)
        delta, theta_ddot, sensed, denominator = pitch_loop(
            theta_cmd - theta, theta_dot, alpha, mu_alpha_loop, mu_c, n_alpha_per_mass,
            thrust / mass, x_cg - loop.sensor_from_nose_m, k1, k2, k3, k4,
            loop.gimbal_limit_rad,
        )
        if denominator <= MIN_LOOP_DENOMINATOR:
            theta_ddot = np.nan  # ill-posed LASS loop: the run reports diverged
        dy[i_theta] = theta_dot
        dy[i_theta + 1] = theta_ddot
        if loop.thrust_side_force:
            # A nose-up deflection pushes the tail down: the side force is -T sin(delta)
            # along the up-normal, and the axial thrust T cos(delta).
            side = -thrust * np.sin(delta)
            thrust_axial = thrust * np.cos(delta)
        else:
            thrust_axial = thrust
    else:
        axis[0], axis[1], axis[2] = command[0], command[1], command[2]

    # Aerodynamic forces on the body axis.
    cos_alpha = axis[0] * tmp[0] + axis[1] * tmp[1] + axis[2] * tmp[2]
    cos_alpha = min(1.0, max(-1.0, cos_alpha))
    gravity = work[W_GRAVITY]
    gravity_of(earth, y, gravity)
    if not closed:
        thrust_axial = thrust
    side_acc = side / mass
    if aero.sets[aero_set, AE_POINT_MASS] > 0.0:
        # Point-mass form: drag C_D q S against the air-relative velocity u, lift
        # C_L_alpha alpha q S along the unit normal (b - u cos(alpha)) / sin(alpha).
        drag = ca * qs / mass
        sin_alpha = np.sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha))
        alpha_over_sin = np.arccos(cos_alpha) / sin_alpha if sin_alpha > 1e-8 else 1.0
        lift = cna * qs / mass * alpha_over_sin
        push = thrust_axial / mass
        for i in range(3):
            dy[i] = y[3 + i]
            dy[3 + i] = (push * axis[i] - drag * tmp[i]
                         + lift * (axis[i] - tmp[i] * cos_alpha) + gravity[i])
    else:
        along = (thrust_axial - ca * qs) / mass
        normal = cna * qs / mass
        for i in range(3):
            dy[i] = y[3 + i]
            dy[3 + i] = (
                along * axis[i] + normal * (axis[i] * cos_alpha - tmp[i]) + gravity[i]
            )
    if side_acc != 0.0:
        for i in range(3):
            dy[3 + i] += side_acc * normal_up[i]

    if not full:
        return
    if work[W_COUNT, WC_ALL_CHANNELS] == 0.0:
        # Nothing records: only what the flight reads (placards, impact, events).
        flight_aux(y, work, axis, has_air, h, airspeed, density, pressure, qbar, aux)
        return
    # Derived quantities for recording, events and placards.
    common_aux(y, work, axis, frame, ps[PS_PSI], has_air, sl, cl, so, co, h, airspeed, density,
               pressure, mach, qbar, thrust, mass, theta_cmd, aux)
    guidance_aux(phase.law.law == LAW_GUIDED, t, ps, command, aux)
    aux[AX_GIMBAL] = delta
    aux[AX_PITCH_RATE] = y[i_theta + 1] if closed else 0.0
    aux[AX_NORMAL_ACCEL] = sensed
    aux[AX_MU_ALPHA] = mu_alpha
    aux[AX_MU_C] = mu_c
    aux[AX_N_ALPHA_PER_MASS] = n_alpha_per_mass
    aux[AX_L_ALPHA] = l_alpha
    aux[AX_L_C] = l_c

"""6DOF rigid-body equations of motion during first-stage flight (compiled).

State: the 3DOF state, then the attitude quaternion (body to ECI, scalar first), the
inertial body rates, the gimbal actuator states and the analog autopilot filters (offsets
in :class:`launchtool.dynamics.state.StateLayout`). Body axes: x forward along the
vehicle, y to the right (``C0`` at liftoff), z down. Forces and moments:

- thrust ``T [cos dp cos dy, -cos dp sin dy, sin dp]`` at the gimbal ``l_c`` behind the cg:
  ``dp > 0`` gives a nose-up (+y) moment, ``dy > 0`` a nose-right (+z) moment;
- aerodynamic axial force, normal force ``C_N_alpha q S (x (x.u) - u)`` at the centre of
  pressure ``l_alpha`` ahead of the cg, and damping moments when the vehicle gives them;
- a roll-control moment ``I_xx (k_phi e_roll - k_p p)``;
- ``I w' = M - w x (I w)`` with the diagonal inertia of the current propellant load.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.dynamics.channels import (
    AX_ACC_YAW,
    AX_ERR_PITCH,
    AX_ERR_ROLL,
    AX_ERR_YAW,
    AX_GIMBAL,
    AX_L_ALPHA,
    AX_L_C,
    AX_MU_ALPHA,
    AX_MU_C,
    AX_N_ALPHA_PER_MASS,
    AX_NORMAL_ACCEL,
    AX_PITCH_COMMAND,
    AX_PITCH_RATE,
    AX_ROLL_RATE,
    AX_YAW_GIMBAL,
    AX_YAW_RATE,
)
from launchtool.dynamics.state import StateLayout
from launchtool.dynamics.translational import (
    W_AXIS,
    W_BODY_AIR,
    W_GRAVITY,
    W_HELD,
    W_RELATIVE,
    W_SPARE,
    W_TMP,
    PhaseModel,
    air_data,
    common_aux,
    guidance_aux,
)
from launchtool.environment.atmosphere import Atmosphere
from launchtool.environment.earth import Earth, gravity_of
from launchtool.environment.wind import Wind
from launchtool.guidance.autopilot import (
    BK_KIND,
    BK_ORDER,
    BK_STATE,
    BLOCK_KIND_S,
    DS_HEADER,
    block_derivative,
    block_output,
    block_step,
)
from launchtool.guidance.enhanced import PitchLoop, scheduled_coefficients
from launchtool.guidance.phase_start import PS_IGNITION, PS_PSI
from launchtool.guidance.steering import angles_from_axis
from launchtool.numerics import bracket, hot, value_at
from launchtool.vehicle.aerodynamics import (
    AE_CLP,
    AE_CMQ,
    AE_CNR,
    AE_LREF,
    AE_SPAN,
    AE_SREF,
    Aero,
    aero_coefficients,
    center_of_pressure,
)
from launchtool.vehicle.mass_properties import MassProperties, mass_properties_at
from launchtool.vehicle.propulsion import Propulsion, mass_and_thrust

# Rows of RigidBody.command: the commanded attitude history the 6DOF flies
CMD_TIME = 0
CMD_PITCH = 1
CMD_YAW = 2


class RigidBody(NamedTuple):
    """The 6DOF's flight computer, actuator and commanded attitude."""

    autopilot: bool  # False: a free rigid body (no control at all)
    ideal_actuator: bool
    has_command: bool
    period_s: float  # autopilot sample period
    substeps: int  # integration steps per sample
    natural_frequency_rad_s: float  # actuator
    damping: float
    rate_limit_rad_s: float
    roll_kp: float  # roll attitude gain (1/s^2)
    roll_kd: float  # roll rate gain (1/s)
    filters_per_channel: int  # continuous autopilot states per channel
    discrete_per_channel: int
    delay_samples: int
    dstate_size: int  # size of the autopilot's discrete state
    blocks: np.ndarray  # (N_BLOCKS, BK_SIZE) int, guidance.autopilot
    matrices: np.ndarray  # the blocks' state-space matrices, flat
    command: np.ndarray  # (3, n): time (s), launch-frame pitch and yaw (rad)


def compile_rigid_body(autopilot: bool, ideal_actuator: bool, period_s: float, substeps: int,
                       natural_frequency_rad_s: float, damping: float, rate_limit_rad_s: float,
                       roll_kp: float, roll_kd: float, filters_per_channel: int,
                       discrete_per_channel: int, delay: int, blocks: np.ndarray,
                       matrices: np.ndarray, command: np.ndarray | None) -> RigidBody:
    """The record (``command`` None: no commanded attitude)."""
    has_command = command is not None
    table = np.zeros((3, 1)) if command is None else np.vstack(command)
    return RigidBody(bool(autopilot), bool(ideal_actuator), has_command, float(period_s),
                     int(substeps), float(natural_frequency_rad_s), float(damping),
                     float(rate_limit_rad_s), float(roll_kp), float(roll_kd),
                     int(filters_per_channel), int(discrete_per_channel), int(delay),
                     DS_HEADER + 2 * int(discrete_per_channel) + 2 * (int(delay) + 1),
                     np.ascontiguousarray(blocks, dtype=np.int64),
                     np.ascontiguousarray(matrices, dtype=np.float64),
                     np.ascontiguousarray(table, dtype=np.float64))


class NoRigidBody(NamedTuple):
    """What the point-mass models carry instead of a :class:`RigidBody`. Being another type,
    it lets the propagator leave the whole 6DOF uncompiled for them (half the compile time
    of a first 3DOF run)."""

    dstate_size: int


def no_rigid_body() -> NoRigidBody:
    """Stand-in for the point-mass models."""
    return NoRigidBody(DS_HEADER)


N_SENSOR_BLOCKS = 3  # attitude, rate, LASS: analog (s) or digital (w); forward is digital


@hot
def quaternion_to_dcm(q0: float, q1: float, q2: float, q3: float, out: np.ndarray):
    """Rotation matrix body -> ECI of a unit quaternion (scalar first)."""
    out[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    out[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    out[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    out[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    out[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    out[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    out[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    out[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    out[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3


@njit(cache=True)
def dcm_to_quaternion(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (scalar first) of a rotation matrix (Shepperd's method)."""
    q = np.zeros(4)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q[0] = 0.25 * s
        q[1] = (m[2, 1] - m[1, 2]) / s
        q[2] = (m[0, 2] - m[2, 0]) / s
        q[3] = (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q[0] = (m[2, 1] - m[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (m[0, 1] + m[1, 0]) / s
        q[3] = (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q[0] = (m[0, 2] - m[2, 0]) / s
        q[1] = (m[0, 1] + m[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q[0] = (m[1, 0] - m[0, 1]) / s
        q[1] = (m[0, 2] + m[2, 0]) / s
        q[2] = (m[1, 2] + m[2, 1]) / s
        q[3] = 0.25 * s
    if q[0] < 0.0:
        q = -q
    return q


@hot(from_python=True)  # also the 6DOF's initial attitude (simulation/records.py)
def command_frame(theta: float, psi: float, frame: np.ndarray, out: np.ndarray):
    """Commanded body axes (columns x, y, z in ECI) for launch-frame pitch and yaw: x along
    the commanded axis, y horizontal to its right, z = x cross y (zero roll)."""
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    for i in range(3):
        x = st * frame[0, i] + ct * cp * frame[1, i] + ct * sp * frame[2, i]
        yv = -sp * frame[1, i] + cp * frame[2, i]
        out[i, 0] = x
        out[i, 1] = yv
    out[0, 2] = out[1, 0] * out[2, 1] - out[2, 0] * out[1, 1]
    out[1, 2] = out[2, 0] * out[0, 1] - out[0, 0] * out[2, 1]
    out[2, 2] = out[0, 0] * out[1, 1] - out[1, 0] * out[0, 1]


@hot
def attitude_error(body: np.ndarray, command: np.ndarray, r: np.ndarray):
    """Rotation vector (body axes) taking the body frame onto the command frame: the
    autopilot's attitude errors (roll, pitch, yaw), exact for any angle (``r`` is 3x3
    scratch)."""
    # R = body^T command, the command frame seen from the body.
    for i in range(3):
        for j in range(3):
            r[i, j] = body[0, i] * command[0, j] + body[1, i] * command[1, j] + (
                body[2, i] * command[2, j])
    cos_angle = min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    angle = np.arccos(cos_angle)
    vx = r[2, 1] - r[1, 2]
    vy = r[0, 2] - r[2, 0]
    vz = r[1, 0] - r[0, 1]
    sin_angle = np.sin(angle)
    scale = 0.5 if sin_angle < 1e-9 else 0.5 * angle / sin_angle
    return scale * vx, scale * vy, scale * vz


@hot
def evaluate_6dof(earth: Earth, atmosphere: Atmosphere, wind: Wind, propulsion: Propulsion,
                  aero: Aero, mass_properties: MassProperties, loop: PitchLoop,
                  rigid: RigidBody, frame: np.ndarray, layout: StateLayout, phase: PhaseModel,
                  t: float, y: np.ndarray, ps: np.ndarray, dy: np.ndarray, aux: np.ndarray,
                  work: np.ndarray, full: bool):
    """Derivative of the 6DOF state in a closed-loop phase; ``work[W_HELD]`` holds the
    gimbal commands of the flight computer's ZOH (or the analog forward filters' inputs)."""
    tmp = work[W_TMP]
    held_pitch = work[W_HELD, 0]
    held_yaw = work[W_HELD, 1]
    sl, cl, so, co, h, airspeed, has_air, pressure, density, mach, qbar = air_data(
        earth, atmosphere, wind, frame, t, y, work)
    mass, propellant, thrust = mass_and_thrust(propulsion, phase.stack, t, y,
                                               layout.propellant, ps, PS_IGNITION, pressure, dy)
    n = y.shape[0]
    for i in range(layout.pitch, n):
        dy[i] = 0.0
    q0i = layout.quaternion
    w0 = layout.body_rates
    act = layout.actuator
    qa, qb, qc, qd = y[q0i], y[q0i + 1], y[q0i + 2], y[q0i + 3]
    wx, wy, wz = y[w0], y[w0 + 1], y[w0 + 2]
    body = work[W_SPARE:W_SPARE + 3]
    quaternion_to_dcm(qa, qb, qc, qd, body)
    axis = work[W_AXIS]
    for i in range(3):
        axis[i] = body[i, 0]

    # Mass properties of the current propellant load.
    x_cg, i_yy, i_xx, i_zz = mass_properties_at(mass_properties, propellant)

    # Aerodynamics in body axes.
    aero_set = phase.aero_set
    ca, cna = aero_coefficients(aero, aero_set, mach, phase.powered)
    sets = aero.sets
    qs = qbar * sets[aero_set, AE_SREF]
    ub = work[W_BODY_AIR]  # air-relative direction in body axes
    for j in range(3):
        ub[j] = body[0, j] * tmp[0] + body[1, j] * tmp[1] + body[2, j] * tmp[2]
    fa_x = -ca * qs
    # normal force C_N_alpha q S (x (x.u) - u): body components (0, -u_y, -u_z)
    fa_y = -cna * qs * ub[1] if has_air else 0.0
    fa_z = -cna * qs * ub[2] if has_air else 0.0
    x_cp = center_of_pressure(aero, aero_set, mach)
    l_alpha = x_cg - x_cp
    # moment of the normal force at l_alpha ahead of the cg: (l, 0, 0) x (0, fy, fz)
    m_x = 0.0
    m_y = -l_alpha * fa_z
    m_z = l_alpha * fa_y
    if has_air:
        span = sets[aero_set, AE_SPAN]
        chord = sets[aero_set, AE_LREF]
        damp = qs / (2.0 * airspeed)
        m_x += damp * span * span * sets[aero_set, AE_CLP] * wx
        m_y += damp * chord * chord * sets[aero_set, AE_CMQ] * wy
        m_z += damp * span * span * sets[aero_set, AE_CNR] * wz

    # Thrust through the gimbal.
    ideal = rigid.ideal_actuator
    limit = loop.gimbal_limit_rad
    if ideal:
        d_p = min(limit, max(-limit, held_pitch))
        d_y = min(limit, max(-limit, held_yaw))
    else:
        d_p = y[act]
        d_y = y[act + 2]
    l_c = loop.gimbal_from_nose_m - x_cg
    ft_x = thrust * np.cos(d_p) * np.cos(d_y)
    ft_y = -thrust * np.cos(d_p) * np.sin(d_y)
    ft_z = thrust * np.sin(d_p)
    m_y += l_c * ft_z
    m_z -= l_c * ft_y

    # Attitude errors against the commanded attitude.
    e_roll = e_pitch = e_yaw = 0.0
    theta_cmd = 0.0
    if rigid.has_command:
        history = rigid.command
        n_cmd = history.shape[1]
        lo, hi, w = bracket(t, history, 0, n_cmd)
        theta_cmd = value_at(history, CMD_PITCH, lo, hi, w)
        psi_cmd = value_at(history, CMD_YAW, lo, hi, w)
        cframe = work[W_SPARE + 3:W_SPARE + 6]  # rows 14-16
        command_frame(theta_cmd, psi_cmd, frame, cframe)
        e_roll, e_pitch, e_yaw = attitude_error(body, cframe,
                                                work[W_RELATIVE:W_RELATIVE + 3])
    if rigid.autopilot:
        m_x += i_xx * (rigid.roll_kp * e_roll - rigid.roll_kd * wx)

    # Rotational dynamics (diagonal inertia, moments about the moving cg).
    dwx = (m_x - (i_zz - i_yy) * wy * wz) / i_xx
    dwy = (m_y - (i_xx - i_zz) * wz * wx) / i_yy
    dwz = (m_z - (i_yy - i_xx) * wx * wy) / i_zz
    dy[w0] = dwx
    dy[w0 + 1] = dwy
    dy[w0 + 2] = dwz
    dy[q0i] = 0.5 * (-qb * wx - qc * wy - qd * wz)
    dy[q0i + 1] = 0.5 * (qa * wx + qc * wz - qd * wy)
    dy[q0i + 2] = 0.5 * (qa * wy - qb * wz + qd * wx)
    dy[q0i + 3] = 0.5 * (qa * wz + qb * wy - qc * wx)

    # Translational motion.
    fx = ft_x + fa_x
    fy = ft_y + fa_y
    fz = ft_z + fa_z
    gravity = work[W_GRAVITY]
    gravity_of(earth, y, gravity)
    for i in range(3):
        dy[i] = y[3 + i]
        dy[3 + i] = (body[i, 0] * fx + body[i, 1] * fy + body[i, 2] * fz) / mass + gravity[i]

    # Accelerometer l_s ahead of the cg: specific force + w' x r + w x (w x r), r = (l_s,0,0)
    l_s = x_cg - loop.sensor_from_nose_m
    acc_y = fy / mass + dwz * l_s + wx * wy * l_s
    acc_z = fz / mass - dwy * l_s + wx * wz * l_s
    acc_pitch = -acc_z  # positive for the lift of a positive angle of attack
    acc_yaw = acc_y

    # Actuator and analog filters.
    if rigid.autopilot:
        wn = rigid.natural_frequency_rad_s
        zeta = rigid.damping
        if not ideal:
            dy[act] = y[act + 1]
            dy[act + 1] = wn * wn * (min(limit, max(-limit, held_pitch)) - y[act]) - (
                2.0 * zeta * wn * y[act + 1])
            dy[act + 2] = y[act + 3]
            dy[act + 3] = wn * wn * (min(limit, max(-limit, held_yaw)) - y[act + 2]) - (
                2.0 * zeta * wn * y[act + 3])
        n_cont = rigid.filters_per_channel
        table = rigid.blocks
        flat = rigid.matrices
        for channel in range(2):
            inputs_att = e_pitch if channel == 0 else e_yaw
            inputs_rate = wy if channel == 0 else wz
            inputs_acc = acc_pitch if channel == 0 else acc_yaw
            for b in range(N_SENSOR_BLOCKS):
                if table[b, BK_KIND] != BLOCK_KIND_S or table[b, BK_ORDER] == 0:
                    continue  # digital or stateless
                offset = table[b, BK_STATE] + channel * n_cont
                if b == 0:
                    u = inputs_att
                elif b == 1:
                    u = inputs_rate
                else:
                    u = inputs_acc
                block_derivative(table, flat, b, y, offset, u, dy, offset)

    if not full:
        return
    common_aux(y, work, axis, frame, ps[PS_PSI], has_air, sl, cl, so, co, h, airspeed, density,
               pressure, mach, qbar, thrust, mass, theta_cmd, aux)
    guidance_aux(False, t, ps, work[W_SPARE + 3], aux)  # the command frame's x axis
    aux[AX_GIMBAL] = d_p
    aux[AX_YAW_GIMBAL] = d_y
    aux[AX_PITCH_RATE] = wy
    aux[AX_YAW_RATE] = wz
    aux[AX_ROLL_RATE] = wx
    aux[AX_NORMAL_ACCEL] = acc_pitch
    aux[AX_ACC_YAW] = acc_yaw
    aux[AX_ERR_PITCH] = e_pitch
    aux[AX_ERR_YAW] = e_yaw
    aux[AX_ERR_ROLL] = e_roll
    aux[AX_MU_ALPHA] = cna * qs * l_alpha / i_yy
    aux[AX_MU_C] = thrust * l_c / i_yy
    aux[AX_N_ALPHA_PER_MASS] = cna * qs / mass
    aux[AX_L_ALPHA] = l_alpha
    aux[AX_L_C] = l_c
    if not rigid.has_command:
        theta_body, _ = angles_from_axis(axis, frame, ps[PS_PSI])
        aux[AX_PITCH_COMMAND] = theta_body


@hot
def sensor_signals(aux: np.ndarray, channel: int):
    """(attitude error, body rate, accelerometer) of a channel from a full evaluation."""
    if channel == 0:
        return aux[AX_ERR_PITCH], aux[AX_PITCH_RATE], aux[AX_NORMAL_ACCEL]
    return aux[AX_ERR_YAW], aux[AX_YAW_RATE], aux[AX_ACC_YAW]


@hot
def autopilot_sample(rigid: RigidBody, loop: PitchLoop, t: float, y: np.ndarray,
                     aux: np.ndarray, dstate: np.ndarray, scratch: np.ndarray):
    """One flight-computer cycle at sample time ``t``: sample the sensors (analog filter
    outputs), run the digital blocks, push the gimbal command through the delay line and
    return the commands the ZOH holds from now (pitch, yaw); ``scratch`` has 16 values."""
    table = rigid.blocks
    flat = rigid.matrices
    n_cont = rigid.filters_per_channel
    n_disc = rigid.discrete_per_channel
    delay = rigid.delay_samples
    # The schedule's coefficients g_i(t) (LASS window included); the blocks apply their
    # whole H_i (a block with no DC gain, a washout, still acts).
    g1, g2, g3, g4 = scheduled_coefficients(loop, t)
    held_pitch = 0.0
    held_yaw = 0.0
    outputs = scratch[12:12 + N_SENSOR_BLOCKS]
    line0 = DS_HEADER + 2 * n_disc
    for channel in range(2):
        signals = sensor_signals(aux, channel)
        for b in range(N_SENSOR_BLOCKS):
            if table[b, BK_KIND] == BLOCK_KIND_S:
                offset = table[b, BK_STATE] + channel * n_cont
                outputs[b] = block_output(table, flat, b, y, offset, signals[b])
            else:
                offset = table[b, BK_STATE] + channel * n_disc
                outputs[b] = block_step(table, flat, b, dstate, offset, signals[b], scratch)
        u = g1 * outputs[0] - g2 * outputs[1] - g3 * outputs[2]
        offset = table[3, BK_STATE] + channel * n_disc
        command = g4 * block_step(table, flat, 3, dstate, offset, u, scratch)
        # delay line: slot 0 is the newest
        line = line0 + channel * (delay + 1)
        for i in range(delay, 0, -1):
            dstate[line + i] = dstate[line + i - 1]
        dstate[line] = command
        if channel == 0:
            held_pitch = dstate[line + delay]
        else:
            held_yaw = dstate[line + delay]
    return held_pitch, held_yaw

"""Closed-loop upper-stage guidance: an iterative linear-tangent law of the Powered Explicit
Guidance family (compiled; equations and references in docs/guidance.md).

Every guidance cycle :func:`peg_cycle` takes the measured position, velocity, mass, thrust
and mass flow, and re-solves the thrust-direction law

    u(t) = unit(lambda + lambda_dot (t - t_lambda))

and the time to go ``T`` so that the predicted cutoff state meets the target: radius (from
the target's geodetic altitude), speed (circular, given, or from the orbit's energy),
flight-path angle, and the plane (the engagement plane, or the target's inclination and
RAAN). The unknown is the velocity to be gained ``v_go``; each pass predicts the cutoff
state with the thrust integrals of the rocket equation and a gravity term, and corrects
``v_go`` by the predicted velocity miss (predictor-corrector). A fixed number of passes per
cycle keeps the solution a smooth function of the state (the optimiser differentiates
through it); the convergence flag reports whether the last miss was within tolerance.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from launchtool.environment.earth import Earth, geodetic_trig, gravity_of
from launchtool.guidance.phase_start import (
    PS_G_CONVERGED,
    PS_G_LAMBDA,
    PS_G_LAMBDA_DOT,
    PS_G_MISS_ALTITUDE,
    PS_G_MISS_FPA,
    PS_G_MISS_PLANE,
    PS_G_MISS_SPEED,
    PS_G_T_CUT,
    PS_G_T_LAMBDA,
)
from launchtool.numerics import dot3, hot, norm3

SPEED_CIRCULAR = 0  # cut off at the local circular speed of the target radius
SPEED_GIVEN = 1
SPEED_ENERGY = 2  # the speed the target orbit's energy gives at the target radius
PLANE_ENGAGEMENT = 0  # hold the plane of the state at engagement
PLANE_INCLINATION = 1  # the plane of the target inclination through the current position
PLANE_FIXED = 2  # inclination and RAAN given

ENGAGE_PASSES = 20  # pre-convergence on the first cycle (flight software does it before)
CYCLE_PASSES = 1  # every later cycle: the solution carries over, one pass tracks it
# v_go takes this fraction of the predicted velocity miss per pass: a full correction
# overshoots (a longer burn also loses more to gravity), so the passes would oscillate.
CORRECTION_GAIN = 0.7
# A cycle is converged when its last pass's predicted velocity miss is below
# CONVERGED_MPS + CONVERGED_FRACTION |v_go| (the miss shrinks with the burn left).
CONVERGED_MPS = 0.05
CONVERGED_FRACTION = 1e-3

# Rows of the stage table a cycle reads: the burn still to fly, stage by stage
ST_DURATION = 0  # s: burn time left (the current stage) or its whole burn; inf: the last
ST_VE = 1  # m/s: exhaust speed F / m_dot
ST_TAU = 2  # s: mass / m_dot at the stage's start (now, for the current stage)
ST_SIZE = 3
MAX_STAGES = 4  # stages one guided flight may span

# Guidance memory between cycles (the propagator's ``gs`` vector)
GS_VGO = 0  # 3 values: velocity to be gained (m/s, ECI)
GS_RP = 3  # 3 values: predicted cutoff position (m, ECI)
GS_PLANE = 6  # 3 values: unit normal of the engagement plane
GS_TGO = 9
GS_ENGAGED = 10
GS_V_LAST = 11  # 3 values: velocity at the last cycle (m/s, ECI)
GS_G_LAST = 14  # 3 values: gravity there (m/s^2)
GS_T_LAST = 17
GS_W2 = 18  # |lambda_dot|^2 of the last pass (1/s^2)
GS_RADIUS = 19  # target radius at the predicted cutoff position (m)
GS_LAM_LDOT = 20  # lambda . lambda_dot of the last pass (1/s)
GS_SIZE = 21

# Rows of the scratch array ``gw`` (3-vectors; nothing is allocated in the hot path)
G_R, G_V, G_LAM, G_G0, G_GM, G_GP, G_IH, G_IR, G_IZ, G_RGO, G_LDOT, G_RP, G_VP, G_VD = range(14)
GW_ROWS = 14

# Gauss-Legendre nodes and weights on [-1, 1] for the thrust integrals (8 nodes: the
# integrands are smooth, the acceleration's pole lies beyond the burn's end).
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


class GuidanceTarget(NamedTuple):
    """The cutoff state the guidance aims at (SI units, radians)."""

    altitude_m: float  # geodetic, above the ellipsoid
    speed_mode: int  # SPEED_*
    speed_mps: float
    energy_J_kg: float
    flight_path_angle_rad: float
    plane_mode: int  # PLANE_*
    inclination_rad: float
    raan_rad: float


class NoGuidance(NamedTuple):
    """What a mission that guides no phase carries instead of a :class:`GuidanceTarget`.
    Being another type, it lets the propagator leave the guided integrator and this
    module's cycle uncompiled for it (a third of a first 3DOF run's compile time); a
    mission with a guided phase is another specialisation of the propagator."""

    guided_phases: int  # 0: the marker carries nothing


def no_guidance_target() -> NoGuidance:
    """The record of a mission that guides no phase."""
    return NoGuidance(0)


@hot
def _unit_into(out: np.ndarray, row: int, x: float, y: float, z: float) -> float:
    n = np.sqrt(x * x + y * y + z * z)
    if n > 0.0:
        out[row, 0], out[row, 1], out[row, 2] = x / n, y / n, z / n
    return n


@hot
def norm3_sum(a: np.ndarray, b: np.ndarray) -> float:
    """``|a + b|`` of two 3-vectors."""
    x, y, z = a[0] + b[0], a[1] + b[1], a[2] + b[2]
    return np.sqrt(x * x + y * y + z * z)


@hot
def _cross_into(out: np.ndarray, row: int, a: np.ndarray, b: np.ndarray):
    out[row, 0] = a[1] * b[2] - a[2] * b[1]
    out[row, 1] = a[2] * b[0] - a[0] * b[2]
    out[row, 2] = a[0] * b[1] - a[1] * b[0]


@hot
def geodetic_altitude(earth: Earth, r: np.ndarray) -> float:
    """Height above the ellipsoid of an ECI position (it depends only on the distance from
    the axis and z, so the Earth's rotation angle does not enter)."""
    rho = np.sqrt(r[0] * r[0] + r[1] * r[1])
    return geodetic_trig(rho, 0.0, r[2], earth.radius_m, earth.flattening)[4]


@hot
def target_speed(earth: Earth, target: GuidanceTarget, radius_m: float) -> float:
    """Cutoff speed the target asks for at a radius."""
    if target.speed_mode == SPEED_GIVEN:
        return target.speed_mps
    if target.speed_mode == SPEED_ENERGY:
        return np.sqrt(max(0.0, 2.0 * (target.energy_J_kg + earth.mu_m3_s2 / radius_m)))
    return np.sqrt(earth.mu_m3_s2 / radius_m)


@hot
def target_plane(target: GuidanceTarget, gs: np.ndarray, gw: np.ndarray):
    """Unit normal of the target plane into ``gw[G_IH]`` (angular-momentum sense), from the
    position ``gw[G_R]`` and velocity ``gw[G_V]``."""
    if target.plane_mode == PLANE_FIXED:
        si = np.sin(target.inclination_rad)
        gw[G_IH, 0] = si * np.sin(target.raan_rad)
        gw[G_IH, 1] = -si * np.cos(target.raan_rad)
        gw[G_IH, 2] = np.cos(target.inclination_rad)
        return
    if target.plane_mode == PLANE_ENGAGEMENT:
        for i in range(3):
            gw[G_IH, i] = gs[GS_PLANE + i]
        return
    # Inclination only: of the two planes of that inclination through the current position,
    # the one whose heading has the sign of the current northward velocity.
    r = gw[G_R]
    v = gw[G_V]
    rn = norm3(r)
    east_n = _unit_into(gw, G_IR, -r[1], r[0], 0.0)  # z x r
    if east_n < 1e-9 * rn:  # over a pole: any heading is due "east"
        gw[G_IR, 0], gw[G_IR, 1], gw[G_IR, 2] = 1.0, 0.0, 0.0
    east = gw[G_IR]
    # north = r_hat x east
    gw[G_IZ, 0] = (r[1] * east[2] - r[2] * east[1]) / rn
    gw[G_IZ, 1] = (r[2] * east[0] - r[0] * east[2]) / rn
    gw[G_IZ, 2] = (r[0] * east[1] - r[1] * east[0]) / rn
    north = gw[G_IZ]
    cos_lat = np.sqrt(r[0] * r[0] + r[1] * r[1]) / rn
    sin_az = min(1.0, max(-1.0, np.cos(target.inclination_rad) / max(cos_lat, 1e-12)))
    cos_az = np.sqrt(1.0 - sin_az * sin_az)
    if dot3(v, north) < 0.0:
        cos_az = -cos_az
    # heading d = cos_az north + sin_az east; normal = r_hat x d
    hx = cos_az * north[0] + sin_az * east[0]
    hy = cos_az * north[1] + sin_az * east[1]
    hz = cos_az * north[2] + sin_az * east[2]
    _unit_into(gw, G_IH, r[1] * hz - r[2] * hy, r[2] * hx - r[0] * hz, r[0] * hy - r[1] * hx)


@hot
def _in_plane_axes(gw: np.ndarray, position_row: int):
    """Radial ``gw[G_IR]`` (the position projected into the target plane) and downrange
    ``gw[G_IZ] = i_h x i_r``."""
    p = gw[position_row]
    ih = gw[G_IH]
    out_of_plane = dot3(p, ih)
    _unit_into(gw, G_IR, p[0] - out_of_plane * ih[0], p[1] - out_of_plane * ih[1],
               p[2] - out_of_plane * ih[2])
    _cross_into(gw, G_IZ, ih, gw[G_IR])


@hot
def _desired_velocity(earth: Earth, target: GuidanceTarget, radius_m: float, gw: np.ndarray
                      ) -> float:
    """Target velocity at the axes of :func:`_in_plane_axes` into ``gw[G_VD]``; returns its
    magnitude."""
    speed = target_speed(earth, target, radius_m)
    sg = np.sin(target.flight_path_angle_rad)
    cg = np.cos(target.flight_path_angle_rad)
    for i in range(3):
        gw[G_VD, i] = speed * (sg * gw[G_IR, i] + cg * gw[G_IZ, i])
    return speed


@hot
def engage(earth: Earth, target: GuidanceTarget, y: np.ndarray, stages: np.ndarray,
           n_stages: int, gs: np.ndarray, gw: np.ndarray, burn: np.ndarray):
    """First guess at engagement: the plane (held when the target gives none); a first
    burn time from the velocity to be gained at the current position; the cutoff position
    that far downrange in the target plane, at the target radius; ``v_go`` = the target
    velocity there less the current velocity."""
    for i in range(3):
        gw[G_R, i] = y[i]
        gw[G_V, i] = y[3 + i]
    _cross_into(gw, G_IH, gw[G_R], gw[G_V])
    n = norm3(gw[G_IH])
    for i in range(3):
        gs[GS_PLANE + i] = gw[G_IH, i] / n
    target_plane(target, gs, gw)
    _in_plane_axes(gw, G_R)
    r_norm = norm3(gw[G_R])
    radius = r_norm + target.altitude_m - geodetic_altitude(earth, gw[G_R])
    speed = _desired_velocity(earth, target, radius, gw)
    for i in range(3):
        gw[G_LAM, i] = gw[G_VD, i] - gw[G_V, i]
    burn_of(norm3(gw[G_LAM]), stages, n_stages, burn)
    t_go = 0.0
    for j in range(n_stages):
        t_go += burn[j]
    # The angle flown downrange meanwhile, at the mean of the current and target speeds.
    angle = 0.5 * (norm3(gw[G_V]) + speed) * t_go / r_norm
    ca, sa = np.cos(angle), np.sin(angle)
    for i in range(3):
        gw[G_RP, i] = radius * (ca * gw[G_IR, i] + sa * gw[G_IZ, i])
    _in_plane_axes(gw, G_RP)
    radius = radius + target.altitude_m - geodetic_altitude(earth, gw[G_RP])
    _desired_velocity(earth, target, radius, gw)
    gs[GS_RADIUS] = radius
    for i in range(3):
        gs[GS_VGO + i] = gw[G_VD, i] - gw[G_V, i]
        gs[GS_RP + i] = gw[G_RP, i]
    gs[GS_W2] = 0.0  # no turning yet
    gs[GS_LAM_LDOT] = 0.0
    gs[GS_TGO] = t_go
    gs[GS_ENGAGED] = 1.0
    gs[GS_T_LAST] = np.nan  # no previous cycle to count the velocity gained from


@hot
def burn_of(vgo: float, stages: np.ndarray, n_stages: int, burn: np.ndarray) -> float:
    """Split the velocity to be gained ``vgo`` over the stages (rows ``ST_*`` of
    ``stages``): each burns out in turn, the last burns what is left (rocket equation).
    Writes each stage's burn time into ``burn`` (0 for stages not needed); returns the
    time centroid ``k = J / L`` of the thrust acceleration over the whole burn."""
    remaining = vgo
    start = 0.0
    big_l = 0.0
    big_j = 0.0
    for j in range(n_stages):
        burn[j] = 0.0
    for j in range(n_stages):
        ve = stages[j, ST_VE]
        tau = stages[j, ST_TAU]
        duration = stages[j, ST_DURATION]
        last = j == n_stages - 1
        full = ve * np.log(tau / (tau - duration)) if duration < tau else np.inf
        if last or remaining <= full:
            t_j = tau * (1.0 - np.exp(-remaining / ve))
            l_j = remaining
        else:
            t_j = duration
            l_j = full
        big_j += l_j * tau - ve * t_j + start * l_j
        big_l += l_j
        burn[j] = t_j
        start += t_j
        remaining -= l_j
        if remaining <= 0.0:
            break
    return big_j / big_l


@hot
def thrust_integrals(stages: np.ndarray, n_stages: int, burn: np.ndarray, k: float,
                     w2: float, lam_ldot: float):
    """The thrust's velocity and displacement along ``lambda`` and ``lambda_dot`` over the
    burn ``burn`` of the stages, flying ``unit(lambda + lambda_dot s)``, ``s = t - t_lambda``
    and ``t_lambda = k`` into the burn, ``|lambda_dot|^2 = w2``, ``lambda . lambda_dot =
    lam_ldot``, acceleration ``ve / (tau - t)`` in each stage:

        v_thrust = A_v lambda + B_v lambda_dot,  A_v = int a c,  B_v = int a s c
        r_thrust = A_r lambda + B_r lambda_dot,  A_r = int (T - t) a c,  B_r = int (T - t) a s c

    with ``c = 1 / |lambda + lambda_dot s|`` and ``T`` the whole burn (exact for any
    turning, by Gauss-Legendre quadrature in each stage; with no turning and one stage
    they are the rocket equation's L, J - k L, S and Q - k S). Returns
    ``(A_v, B_v, A_r, B_r)``."""
    total = 0.0
    for j in range(n_stages):
        total += burn[j]
    a_v = b_v = a_r = b_r = 0.0
    start = 0.0
    for j in range(n_stages):
        length = burn[j]
        if length <= 0.0:
            break
        ve = stages[j, ST_VE]
        tau = stages[j, ST_TAU]
        half = 0.5 * length
        for node in range(GAUSS_NODES.shape[0]):
            local = half * (1.0 + GAUSS_NODES[node])
            t = start + local
            weight = half * GAUSS_WEIGHTS[node] * ve / (tau - local)
            s_ = t - k
            c = 1.0 / np.sqrt(1.0 + (2.0 * lam_ldot + w2 * s_) * s_)
            a_v += weight * c
            b_v += weight * s_ * c
            a_r += weight * (total - t) * c
            b_r += weight * (total - t) * s_ * c
        start += length
    return a_v, b_v, a_r, b_r


@hot
def peg_cycle(earth: Earth, target: GuidanceTarget, t: float, y: np.ndarray,
              stages: np.ndarray, n_stages: int, passes: int, gs: np.ndarray, ps: np.ndarray,
              gw: np.ndarray, burn: np.ndarray) -> float:
    """One guidance cycle at time ``t`` from state ``y`` (ECI position and velocity first):
    ``passes`` predictor-corrector passes on ``v_go``. Writes the thrust-direction law, the
    predicted cutoff time, the convergence flag and the predicted cutoff errors into ``ps``
    (the PS_G_* entries); returns the time to go (s). A pass that would leave the numbers
    non-finite is dropped: the previous solution stays, not converged.

    ``stages`` (rows ST_*) is the burn still to fly: the current stage first (its burn
    time left, exhaust speed ``ve = F / m_dot`` and ``tau = m / m_dot``, the time to burn
    the whole vehicle mass at its flow), then each later stage from its ignition; constant
    thrust and flow in each (vacuum liquid stages). ``burn`` receives each stage's burn.
    """
    for i in range(3):
        gw[G_R, i] = y[i]
        gw[G_V, i] = y[3 + i]
        gw[G_RP, i] = gs[GS_RP + i]
    r = gw[G_R]
    v = gw[G_V]
    gravity_of(earth, r, gw[G_G0])
    if np.isfinite(gs[GS_T_LAST]):
        # The velocity gained since the last cycle by everything but gravity (what an
        # accelerometer senses) is no longer to be gained.
        dt = t - gs[GS_T_LAST]
        for i in range(3):
            gs[GS_VGO + i] -= (v[i] - gs[GS_V_LAST + i]
                               - 0.5 * (gw[G_G0, i] + gs[GS_G_LAST + i]) * dt)
    gs[GS_T_LAST] = t
    for i in range(3):
        gs[GS_V_LAST + i] = v[i]
        gs[GS_G_LAST + i] = gw[G_G0, i]
    t_go = gs[GS_TGO]
    miss = np.inf
    speed_miss = altitude_miss = fpa_miss = plane_miss = np.nan
    r_norm = norm3(r)
    for _ in range(passes):
        vgo = np.sqrt(gs[GS_VGO] ** 2 + gs[GS_VGO + 1] ** 2 + gs[GS_VGO + 2] ** 2)
        if not (vgo > 0.0 and np.isfinite(vgo)):
            break
        for i in range(3):
            gw[G_LAM, i] = gs[GS_VGO + i] / vgo
        lam = gw[G_LAM]
        # Rocket-equation time to go over the stages; the thrust's time centroid k = J / L.
        k = burn_of(vgo, stages, n_stages, burn)
        trial_t_go = 0.0
        for j in range(n_stages):
            trial_t_go += burn[j]
        a_v, b_v, a_r, b_r = thrust_integrals(stages, n_stages, burn, k, gs[GS_W2],
                                              gs[GS_LAM_LDOT])
        # Gravity over the burn: Simpson's rule through now, the middle and the predicted
        # cutoff (the middle on the arc: the mean radius along the chord's midpoint).
        rp_norm = norm3(gw[G_RP])
        mid = 0.5 * (r_norm + rp_norm) / max(0.5 * norm3_sum(r, gw[G_RP]), 1.0)
        for i in range(3):
            gw[G_RGO, i] = mid * 0.5 * (r[i] + gw[G_RP, i])  # (scratch: the midpoint)
        gravity_of(earth, gw[G_RGO], gw[G_GM])
        gravity_of(earth, gw[G_RP], gw[G_GP])
        # Desired cutoff position: the target radius in the target plane; downrange free.
        target_plane(target, gs, gw)
        _in_plane_axes(gw, G_RP)
        radius = gs[GS_RADIUS]  # the target radius at the predicted cutoff (last pass)
        t2 = trial_t_go * trial_t_go
        for i in range(3):
            r_grav = t2 / 6.0 * (gw[G_G0, i] + 2.0 * gw[G_GM, i])
            gw[G_RGO, i] = radius * gw[G_IR, i] - (r[i] + v[i] * trial_t_go + r_grav)
        rgo = gw[G_RGO]
        # Downrange here and now: the turning rate is taken normal to it (below).
        _in_plane_axes(gw, G_R)
        iz = gw[G_IZ]
        # Turning rate from the displacement still to be gained by thrust, in the radial
        # and cross-range directions only: downrange is free, so its multiplier is zero
        # and the optimal thrust direction turns in the plane normal to downrange (the
        # primer vector's rate has no downrange component on a flat Earth; on a round one
        # the current downrange direction did best, docs/guidance.md 3). The integrals
        # took the last pass's rate (a fixed point over the passes).
        if not abs(b_r) > 0.0:
            break
        for i in range(3):
            rgo[i] -= a_r * lam[i]
        along = dot3(rgo, iz)
        for i in range(3):
            gw[G_LDOT, i] = (rgo[i] - along * iz[i]) / b_r
        ldot = gw[G_LDOT]
        w2 = dot3(ldot, ldot)
        lam_ldot = dot3(lam, ldot)
        for i in range(3):
            v_grav = trial_t_go / 6.0 * (gw[G_G0, i] + 4.0 * gw[G_GM, i] + gw[G_GP, i])
            r_grav = t2 / 6.0 * (gw[G_G0, i] + 2.0 * gw[G_GM, i])
            gw[G_VP, i] = v[i] + v_grav + a_v * lam[i] + b_v * ldot[i]
            gw[G_RGO, i] = r[i] + v[i] * trial_t_go + r_grav + a_r * lam[i] + b_r * ldot[i]
        # Velocity miss at the predicted cutoff against the target velocity there.
        new_rp_norm = norm3(gw[G_RGO])
        vp_norm = norm3(gw[G_VP])
        if not (np.isfinite(new_rp_norm) and np.isfinite(vp_norm) and new_rp_norm > 0.0
                and vp_norm > 0.0 and np.isfinite(w2)):
            break  # keep the previous solution
        for i in range(3):
            gw[G_RP, i] = gw[G_RGO, i]
        _in_plane_axes(gw, G_RP)
        radius = new_rp_norm + target.altitude_m - geodetic_altitude(earth, gw[G_RP])
        wanted = _desired_velocity(earth, target, radius, gw)
        miss = 0.0
        for i in range(3):
            d = gw[G_VP, i] - gw[G_VD, i]
            gs[GS_VGO + i] -= CORRECTION_GAIN * d
            gs[GS_RP + i] = gw[G_RP, i]
            miss += d * d
        miss = np.sqrt(miss)
        gs[GS_W2] = w2
        gs[GS_LAM_LDOT] = lam_ldot
        gs[GS_RADIUS] = radius
        t_go = trial_t_go
        altitude_miss = new_rp_norm - radius
        speed_miss = vp_norm - wanted
        fpa_miss = np.arcsin(min(1.0, max(-1.0, dot3(gw[G_RP], gw[G_VP])
                                           / (new_rp_norm * vp_norm)))) - (
            target.flight_path_angle_rad)
        plane_miss = np.arcsin(min(1.0, max(-1.0, dot3(gw[G_VP], gw[G_IH]) / vp_norm)))
        for i in range(3):
            ps[PS_G_LAMBDA + i] = lam[i]
            ps[PS_G_LAMBDA_DOT + i] = ldot[i]
        ps[PS_G_T_LAMBDA] = t + k
    gs[GS_TGO] = t_go
    ps[PS_G_T_CUT] = t + t_go
    vgo = np.sqrt(gs[GS_VGO] ** 2 + gs[GS_VGO + 1] ** 2 + gs[GS_VGO + 2] ** 2)
    ps[PS_G_CONVERGED] = 1.0 if miss < CONVERGED_MPS + CONVERGED_FRACTION * vgo else 0.0
    ps[PS_G_MISS_ALTITUDE] = altitude_miss
    ps[PS_G_MISS_SPEED] = speed_miss
    ps[PS_G_MISS_FPA] = fpa_miss
    ps[PS_G_MISS_PLANE] = plane_miss
    return t_go


@hot
def guided_axis(ps: np.ndarray, t: float, out: np.ndarray):
    """The guided thrust direction ``unit(lambda + lambda_dot (t - t_lambda))`` into
    ``out``."""
    s = t - ps[PS_G_T_LAMBDA]
    x = ps[PS_G_LAMBDA] + ps[PS_G_LAMBDA_DOT] * s
    y = ps[PS_G_LAMBDA + 1] + ps[PS_G_LAMBDA_DOT + 1] * s
    z = ps[PS_G_LAMBDA + 2] + ps[PS_G_LAMBDA_DOT + 2] * s
    n = np.sqrt(x * x + y * y + z * z)
    if n > 0.0:  # else not engaged yet: ``out`` keeps the previous command
        out[0], out[1], out[2] = x / n, y / n, z / n

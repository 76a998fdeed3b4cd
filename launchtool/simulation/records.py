"""Validated file models -> the kernels' records.

Each function reads one part of the mission or vehicle (pydantic models, SI after the
unit conversions written here) and calls the ``compile_*`` of the subsystem that owns the
record; the row formats stay with the kernels.
"""

from __future__ import annotations

import math

import numpy as np

from launchtool.config.mission import Mission, Phase
from launchtool.config.vehicle import G0_MPS2, Autopilot, TransferFunction, Vehicle
from launchtool.config.wind import WindProfile
from launchtool.dynamics.rigid_body import RigidBody, compile_rigid_body
from launchtool.environment.atmosphere import Atmosphere, compile_atmosphere
from launchtool.environment.earth import (
    Earth,
    compile_earth,
    ecef_from_geodetic,
    ned_basis_ecef,
)
from launchtool.environment.wind import WIND_ALTITUDE, WIND_EAST, WIND_NORTH, Wind, compile_wind
from launchtool.guidance import autopilot as ap
from launchtool.guidance import peg
from launchtool.guidance.enhanced import PitchLoop, compile_pitch_loop, no_pitch_loop
from launchtool.guidance.peg import GuidanceTarget
from launchtool.guidance.steering import LawSpec, Steering, compile_steering
from launchtool.simulation.orbit import ellipsoid
from launchtool.vehicle.aerodynamics import Aero, AeroSetSpec, compile_aero
from launchtool.vehicle.mass_properties import (
    MassProperties,
    compile_mass_properties,
    no_mass_properties,
)
from launchtool.vehicle.propulsion import ElementSpec

RIGID_BODY_MAX_STEP_S = 0.01  # 6DOF integration step bound: actuator and filters near 50-100 rad/s


def earth_record(mission: Mission) -> Earth:
    """The mission's Earth (J2 normalised to the equatorial radius whatever the surface)."""
    earth = mission.environment.earth
    sphere = earth.shape == "sphere"
    return compile_earth(
        earth.gravitational_parameter_m3_s2, earth.j2, earth.equatorial_radius_m,
        earth.sphere_radius_m if sphere else earth.equatorial_radius_m,
        0.0 if sphere else earth.flattening,
        earth.rotation_rate_rad_s if earth.rotation else 0.0, earth.gravity == "j2")


def atmosphere_record(mission: Mission) -> Atmosphere:
    """The mission's atmosphere."""
    atm = mission.environment.atmosphere
    return compile_atmosphere(atm.model, atm.density0_kg_m3, atm.scale_height_m,
                              atm.temperature_K)


def wind_record(wind: WindProfile) -> Wind:
    """A loaded wind profile."""
    return compile_wind(wind.altitude_m, wind.north_mps, wind.east_mps)


def record_wind(wind: Wind, source: str) -> WindProfile:
    """The profile a Wind record holds (:func:`wind_record`'s inverse): what a problem,
    such as a dispersed sample's, flies."""
    table = wind.table
    return WindProfile(source, table[WIND_ALTITUDE].copy(), table[WIND_NORTH].copy(),
                       table[WIND_EAST].copy())


def element_specs(vehicle: Vehicle) -> list[ElementSpec]:
    """Every element's engines as totals over its engines, flows in kg/s."""
    specs = []
    for element in vehicle.elements:
        exit_area = element.engines * element.nozzle_exit_area_m2
        if element.thrust_table is None:
            per_engine, flow = element.constant_thrust_and_flow()
            thrust = element.engines * element.throttle * per_engine
            if flow is None:  # thrust and Isp given
                assert element.isp_vac_s is not None
                mdot = thrust / (G0_MPS2 * element.isp_vac_s)
            else:
                mdot = element.engines * element.throttle * flow
            if element.kind == "solid":
                # A constant-thrust motor as a two-node curve: it burns out exactly when its
                # load is gone, like any solid, and never past it.
                burn = element.propellant_mass_kg / mdot
                specs.append(ElementSpec(
                    element.dry_mass_kg, element.propellant_mass_kg, exit_area,
                    curve_time_s=(0.0, burn), curve_thrust_vac_N=(thrust, thrust),
                    curve_mass_flow_kg_s=(mdot, mdot)))
            else:
                specs.append(ElementSpec(element.dry_mass_kg, element.propellant_mass_kg,
                                         exit_area, thrust, mdot))
            continue
        table = element.thrust_table
        # Scale the flow so the table burns exactly the loaded propellant (the schema
        # already checked they agree within 0.5 %).
        mdot = np.array(element.table_mass_flow()) * element.engines
        mdot *= element.propellant_mass_kg / element.table_propellant_kg()
        specs.append(ElementSpec(
            element.dry_mass_kg, element.propellant_mass_kg, exit_area,
            curve_time_s=tuple(table.time_s),
            curve_thrust_vac_N=tuple(element.engines * f for f in table.thrust_vac_N),
            curve_mass_flow_kg_s=tuple(float(v) for v in mdot)))
    return specs


def aero_record(vehicle: Vehicle) -> Aero:
    """Every aerodynamic set of the vehicle."""
    specs = []
    for aero in vehicle.aerodynamics:
        n = len(aero.mach)
        if aero.point_mass_form:
            assert aero.drag_coefficient is not None
            axial_on = axial_off = tuple(aero.drag_coefficient)  # rows hold C_D, C_L_alpha
            slope = tuple(aero.lift_coefficient_slope_per_rad or [0.0] * n)
        else:
            assert aero.axial_coefficient_power_on is not None
            axial_on = tuple(aero.axial_coefficient_power_on)
            axial_off = tuple(aero.axial_coefficient_power_off
                              or aero.axial_coefficient_power_on)
            slope = tuple(aero.normal_force_slope_per_rad or [0.0] * n)
        specs.append(AeroSetSpec(
            aero.reference_area_m2, aero.reference_length_m,
            aero.reference_span_m or aero.reference_length_m, aero.roll_damping_per_rad,
            aero.pitch_damping_per_rad, aero.yaw_damping_per_rad, tuple(aero.mach),
            axial_on, axial_off, slope, tuple(aero.center_of_pressure_from_nose_m or [0.0] * n),
            aero.point_mass_form))
    return compile_aero(specs)


def law_spec(phase: Phase) -> LawSpec:
    """A phase's steering law in SI units."""
    law = phase.steering
    if law.law == "pitch_over":
        return LawSpec(law.law, math.radians(law.rate_deg_s), law.ramp_coefficient)
    if law.law in ("pitch_rate", "linear_tangent"):
        yaw = None if law.yaw_deg is None else math.radians(law.yaw_deg)
        if law.law == "pitch_rate":
            return LawSpec(law.law, math.radians(law.rate_deg_s),
                           math.radians(law.yaw_rate_deg_s), yaw)
        return LawSpec(law.law, law.tan_pitch_start, law.tan_pitch_rate_per_s, yaw)
    if law.law == "guided":
        return LawSpec(law.law, law.cycle_s, law.freeze_s)
    if law.law == "attitude_table":
        return LawSpec(law.law, table_time_s=tuple(law.time_s),
                       table_pitch_rad=tuple(math.radians(v) for v in law.pitch_deg),
                       table_yaw_rad=tuple(math.radians(v) for v in law.yaw_deg or []))
    return LawSpec(law.law)


def launch_frame(latitude_deg: float, longitude_deg: float, azimuth_rad: float) -> np.ndarray:
    """Rows U0 (geodetic up), D0 (downrange along the azimuth), C0 = D0 x U0, in ECI."""
    lat, lon = math.radians(latitude_deg), math.radians(longitude_deg)
    north, east, down = np.zeros(3), np.zeros(3), np.zeros(3)
    ned_basis_ecef(lat, lon, north, east, down)
    up = -down
    d = math.cos(azimuth_rad) * north + math.sin(azimuth_rad) * east
    # D0 x U0 written out, as np.cross computes it (bit for bit) at a tenth of its cost
    # (every dispersed sample of an azimuth draw builds its frame).
    cross = [d[1] * up[2] - d[2] * up[1], d[2] * up[0] - d[0] * up[2],
             d[0] * up[1] - d[1] * up[0]]
    return np.array([up, d, cross])


def initial_conditions(mission: Mission, earth: Earth):
    """ECI position and velocity at time 0 (ECI = ECEF then), launch frame and attitude."""
    site = mission.launch_site or mission.initial_state
    assert site is not None
    lat, lon = math.radians(site.latitude_deg), math.radians(site.longitude_deg)
    r = np.zeros(3)
    ecef_from_geodetic(lat, lon, site.altitude_m, earth.radius_m, earth.flattening, r)
    north, east, down = np.zeros(3), np.zeros(3), np.zeros(3)
    ned_basis_ecef(lat, lon, north, east, down)
    frame = launch_frame(site.latitude_deg, site.longitude_deg, math.radians(site.azimuth_deg))
    omega = np.array([0.0, 0.0, earth.rotation_rate_rad_s])
    v_rel = np.zeros(3)
    if mission.initial_state is not None:
        vn, ve, vd = mission.initial_state.velocity_ned_mps
        v_rel = vn * north + ve * east + vd * down
    v = v_rel + np.cross(omega, r)
    theta0, psi0 = math.pi / 2, 0.0
    speed = float(np.linalg.norm(v_rel))
    if mission.initial_state is not None and speed > 0:
        u = v_rel / speed
        theta0 = math.asin(float(np.clip(u @ frame[0], -1, 1)))
        psi0 = math.atan2(float(u @ frame[2]), float(u @ frame[1]))
    return r, v, frame, theta0, psi0


def steering_record(mission: Mission, frame: np.ndarray, theta0: float, psi0: float
                    ) -> Steering:
    """Every phase's law, the launch frame, the liftoff attitude and the guidance target."""
    guided = any(p.steering.law == "guided" for p in mission.phases)
    return compile_steering(frame, [law_spec(p) for p in mission.phases], theta0, psi0,
                            guidance_target_record(mission) if guided else None)


def guidance_target_record(mission: Mission) -> GuidanceTarget:
    """What a guided phase aims at, from the mission's insertion target.

    Radius: the target altitude (the perigee when only the orbit is given). Speed: the
    target's, else the one its orbit's size gives there (vis-viva), else circular.
    Flight-path angle: the target's, else the one its perigee and apogee give there, else
    0. Plane: inclination (and RAAN) when given, else the plane at engagement.
    """
    target = mission.target
    assert target is not None  # a guided phase ends at insertion, which needs a target
    earth = mission.environment.earth
    mu = earth.gravitational_parameter_m3_s2
    a_ref = ellipsoid(earth)[0]
    altitude = target.altitude_m
    if altitude is None:
        altitude = target.perigee_altitude_m
    assert altitude is not None  # the target validator asks for one of them
    radius = a_ref + altitude
    sma = target.target_semi_major_axis_m(a_ref)
    if target.inertial_speed_mps is not None:
        speed_mode, speed = peg.SPEED_GIVEN, target.inertial_speed_mps
    elif sma is not None:
        speed_mode, speed = peg.SPEED_ENERGY, math.sqrt(mu * (2.0 / radius - 1.0 / sma))
    else:
        speed_mode, speed = peg.SPEED_CIRCULAR, math.sqrt(mu / radius)
    energy = -mu / (2.0 * sma) if sma is not None else 0.0
    if target.flight_path_angle_deg is not None:
        gamma = math.radians(target.flight_path_angle_deg)
    elif target.perigee_altitude_m is not None and target.apogee_altitude_m is not None:
        r_p, r_a = a_ref + target.perigee_altitude_m, a_ref + target.apogee_altitude_m
        h = math.sqrt(mu * 2.0 * r_p * r_a / (r_p + r_a))  # angular momentum of the orbit
        gamma = math.acos(min(1.0, h / (radius * speed)))
    else:
        gamma = 0.0
    plane = peg.PLANE_ENGAGEMENT
    if target.inclination_deg is not None:
        plane = peg.PLANE_FIXED if target.raan_deg is not None else peg.PLANE_INCLINATION
    return GuidanceTarget(float(altitude), speed_mode, float(speed), float(energy),
                          float(gamma), plane, math.radians(target.inclination_deg or 0.0),
                          math.radians(target.raan_deg or 0.0))


def mass_properties_record(vehicle: Vehicle) -> MassProperties:
    """The vehicle's mass-property tables (a stand-in when it gives none)."""
    mp = vehicle.mass_properties
    if mp is None:
        return no_mass_properties()
    return compile_mass_properties(
        mp.propellant_remaining_kg, mp.center_of_gravity_from_nose_m, mp.pitch_inertia_kg_m2,
        mp.roll_inertia_kg_m2 or mp.pitch_inertia_kg_m2,
        mp.yaw_inertia_kg_m2 or mp.pitch_inertia_kg_m2)


def pitch_loop_record(mission: Mission, autopilot: Autopilot | None) -> PitchLoop:
    """The autopilot's loop as the rotational models see it."""
    if autopilot is None:
        return no_pitch_loop()
    sched = autopilot.schedule
    window = autopilot.lass_window
    schedule = np.array([sched.time_s, sched.attitude, sched.rate_s, sched.lass_rad_per_mps2,
                         sched.forward or [1.0] * len(sched.time_s)], dtype=np.float64)
    rotational = mission.rotational
    return compile_pitch_loop(
        rotational.mu_alpha_in_loop, rotational.lass_enabled, rotational.thrust_side_force,
        math.radians(autopilot.gimbal_limit_deg), autopilot.lass_sensor_from_nose_m,
        autopilot.gimbal_from_nose_m, (window.close_s, window.open_s, window.ramp_s),
        (autopilot.attitude_block.bode_gain(), autopilot.rate_block.bode_gain(),
         autopilot.lass_block.bode_gain(), autopilot.forward_block.bode_gain()), schedule)


def _block(tf: TransferFunction) -> ap.Block:
    return ap.Block(tuple(tf.numerator), tuple(tf.denominator), tf.domain)


def rigid_body_record(mission: Mission, autopilot: Autopilot | None, filters_offset: int,
                      command: tuple[np.ndarray, np.ndarray, np.ndarray] | None
                      ) -> tuple[RigidBody, int]:
    """The 6DOF's flight computer; returns it and the continuous filter states per channel.

    ``filters_offset`` is where the filter states start in the state vector.
    """
    if autopilot is None:  # a free rigid body (6DOF check cases): no control at all
        free = compile_rigid_body(False, False, mission.integration.step_s, 1, 1.0, 1.0, 1.0,
                                  0.0, 0.0, 0, 0, 0,
                                  np.zeros((ap.N_BLOCKS, ap.BK_SIZE), dtype=np.int64),
                                  np.zeros(1), command)
        return free, 0
    blocks = [_block(b) for b in (autopilot.attitude_block, autopilot.rate_block,
                                  autopilot.lass_block, autopilot.forward_block)]
    period = 1.0 / autopilot.sample_rate_hz
    table, flat, n_cont, n_disc = ap.compile_blocks(blocks, period, filters_offset)
    actuator = autopilot.actuator
    record = compile_rigid_body(
        True, actuator.ideal, period, max(1, math.ceil(period / RIGID_BODY_MAX_STEP_S - 1e-9)),
        actuator.natural_frequency_rad_s, actuator.damping,
        math.radians(actuator.rate_limit_deg_s), autopilot.roll_attitude_gain,
        autopilot.roll_rate_gain_s, n_cont, n_disc,
        ap.delay_samples(autopilot.computational_delay_s, autopilot.sample_rate_hz), table,
        flat, command)
    return record, n_cont


def _euler_ned_to_eci(mission: Mission) -> np.ndarray | None:
    """Body axes (columns, ECI at time 0) of an initial state's NED Euler angles."""
    state = mission.initial_state
    if state is None or state.attitude_euler_deg is None:
        return None
    yaw, pitch, roll = (math.radians(v) for v in state.attitude_euler_deg)
    lat, lon = math.radians(state.latitude_deg), math.radians(state.longitude_deg)
    north, east, down = np.zeros(3), np.zeros(3), np.zeros(3)
    ned_basis_ecef(lat, lon, north, east, down)
    ned = np.column_stack([north, east, down])
    cy, sy, cp, sp, cr, sr = (math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch),
                              math.cos(roll), math.sin(roll))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return ned @ (rz @ ry @ rx)


def rigid_body_initial_attitude(mission: Mission, frame: np.ndarray, theta0: float,
                                psi0: float) -> tuple[np.ndarray, np.ndarray]:
    """The 6DOF's quaternion (body -> ECI) and body rates (rad/s) at time 0."""
    from launchtool.dynamics.rigid_body import command_frame, dcm_to_quaternion

    body = _euler_ned_to_eci(mission)
    if body is None:
        body = np.zeros((3, 3))
        command_frame(theta0, psi0, frame, body)
    rates = np.zeros(3)
    if mission.initial_state is not None:
        rates[:] = [math.radians(v) for v in mission.initial_state.body_rates_deg_s]
    return dcm_to_quaternion(body), rates

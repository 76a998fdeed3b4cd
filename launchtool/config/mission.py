"""Mission file schema: launch site, environment, target, phases and steering."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from launchtool.config.base import (
    MAX_COEFFICIENT,
    MAX_LENGTH_M,
    MAX_MASS_KG,
    MAX_PHASES,
    MAX_RECORD_STEPS,
    MAX_SEED,
    MAX_SPEED_MPS,
    MAX_TIME_S,
    WHOLE_FLOAT,
    Angle,
    FieldValueError,
    Length,
    Rate,
    Speed,
    TimeOfFlight,
    Whole,
)
from launchtool.config.dispersions import DispersionSet
from launchtool.config.vehicle import Strict
from launchtool.config.wind import NamedWind

# Constants of WGS-84 (NIMA TR8350.2) and the EGM96 J2, the defaults of every mission.
WGS84_EQUATORIAL_RADIUS_M = 6378137.0
WGS84_FLATTENING = 1.0 / 298.257223563
WGS84_MU_M3_S2 = 3.986004418e14
WGS84_J2 = 1.08262668e-3
WGS84_ROTATION_RATE_RAD_S = 7.2921159e-5


class EarthModel(Strict):
    """Shape, gravity and rotation. Defaults are WGS-84.

    ``shape: sphere`` is a sphere of ``sphere_radius_m`` (J2 is still normalised to the WGS-84
    equatorial radius); a sphere of another J2 radius is ``shape: ellipsoid`` with
    ``flattening: 0``.
    """

    shape: Literal["wgs84", "ellipsoid", "sphere"] = Field(
        default="wgs84",
        description="surface the geodetic altitude is measured from: the WGS-84 ellipsoid "
        "(radius and flattening fixed), an ellipsoid of equatorial_radius_m and flattening, "
        "or a sphere of sphere_radius_m")
    equatorial_radius_m: float = Field(
        default=WGS84_EQUATORIAL_RADIUS_M, ge=1, le=MAX_LENGTH_M,
        description="equatorial radius of the ellipsoid (m); also the radius J2 is "
        "normalised to, for every shape")
    flattening: float = Field(
        default=WGS84_FLATTENING, ge=0, lt=0.1,
        description="flattening f = (a - b) / a of the ellipsoid (dimensionless; not with "
        "shape sphere)")
    sphere_radius_m: float = Field(
        default=6371008.8, ge=1, le=MAX_LENGTH_M,
        description="radius of the surface when shape is sphere (m; default the mean Earth "
        "radius)")
    gravity: Literal["point_mass", "j2"] = Field(
        default="j2",
        description="gravity field: point mass mu / r^2, or point mass with the J2 zonal term")
    # The Sun's is 1.3e20; the tests' "no gravity" cases use 1e-20.
    gravitational_parameter_m3_s2: float = Field(
        default=WGS84_MU_M3_S2, gt=0, le=1e21,
        description="gravitational parameter mu = G M (m^3/s^2)")
    j2: float = Field(default=WGS84_J2, ge=0, lt=0.01,
                      description="second zonal harmonic J2 (dimensionless; gravity j2 only)")
    rotation: bool = Field(
        default=True,
        description="the Earth turns at rotation_rate_rad_s (false: a non-rotating Earth, "
        "rate 0)")
    rotation_rate_rad_s: float = Field(
        default=WGS84_ROTATION_RATE_RAD_S, ge=0, le=0.01,
        description="rotation rate of the Earth about the ECI z axis (rad/s)")

    @model_validator(mode="after")
    def _wgs84_is_fixed(self) -> EarthModel:
        if self.shape == "wgs84" and (
            self.equatorial_radius_m != WGS84_EQUATORIAL_RADIUS_M
            or self.flattening != WGS84_FLATTENING
        ):
            raise ValueError("shape wgs84 fixes the radius and flattening; use shape ellipsoid")
        if self.shape == "sphere":
            # A sphere's radius is sphere_radius_m: an equatorial_radius_m (or flattening) next
            # to it reads as the sphere's but would be ignored for the surface.
            if "equatorial_radius_m" in self.model_fields_set:
                raise FieldValueError(("equatorial_radius_m",), (
                    "shape sphere takes its radius from sphere_radius_m, not "
                    "equatorial_radius_m: give sphere_radius_m instead, or use shape ellipsoid "
                    "with flattening 0"))
            if "flattening" in self.model_fields_set:
                raise FieldValueError(("flattening",), (
                    "shape sphere has no flattening (its radius is sphere_radius_m): remove "
                    "flattening, or use shape ellipsoid"))
        return self


class AtmosphereModel(Strict):
    """U.S. Standard Atmosphere 1976, an isothermal exponential atmosphere, or none."""

    model: Literal["us76", "exponential", "none"] = Field(
        default="us76",
        description="U.S. Standard Atmosphere 1976 (to 1000 km), an isothermal exponential "
        "atmosphere rho0 exp(-h / H), or none (vacuum)")
    density0_kg_m3: float = Field(
        default=1.225, gt=0, le=1000,
        description="exponential model: density at zero altitude, rho0 (kg/m^3)")
    # exp(-h / H): a scale height of 100 m or more keeps exp(500 m / H) finite.
    scale_height_m: float = Field(
        default=7200.0, ge=100, le=MAX_LENGTH_M,
        description="exponential model: density scale height H (m)")
    temperature_K: float = Field(
        default=288.15, gt=0, le=1e4,
        description="exponential model: the constant temperature of its pressure and speed "
        "of sound; model none: the temperature of the speed of sound that keeps Mach "
        "numbers finite (K)")


class Environment(Strict):
    """Earth and atmosphere models of a mission."""

    earth: EarthModel = Field(default=EarthModel(),
                              description="shape, gravity and rotation (default WGS-84)")
    atmosphere: AtmosphereModel = Field(default=AtmosphereModel(),
                                        description="atmosphere model (default US76)")


class LaunchSite(Strict):
    """Launch from rest on the rotating Earth."""

    latitude_deg: float = Field(ge=-90, le=90,
                                description="geodetic latitude of the pad (deg, north positive)")
    longitude_deg: float = Field(ge=-180, le=360,
                                 description="longitude of the pad (deg, east positive)")
    altitude_m: float = Field(ge=-500, le=10000,
                              description="height of the pad above the ellipsoid (m)")
    azimuth_deg: float = Field(
        ge=-360, le=360,
        description="launch azimuth: the downrange axis of the launch frame, in which all "
        "steering is written (deg clockwise from north)")


class InitialState(Strict):
    """Start from a given geodetic position and Earth-relative NED velocity (unpowered cases)."""

    latitude_deg: float = Field(ge=-90, le=90,
                                description="geodetic latitude at time 0 (deg, north positive)")
    longitude_deg: float = Field(ge=-180, le=360,
                                 description="longitude at time 0 (deg, east positive)")
    altitude_m: float = Field(ge=-500, le=MAX_LENGTH_M,
                              description="height above the ellipsoid at time 0 (m)")
    # strict=False on tuples only: YAML gives a list; the items stay strict numbers.
    velocity_ned_mps: tuple[Speed, Speed, Speed] = Field(
        default=(0.0, 0.0, 0.0), strict=False,
        description="Earth-relative velocity at time 0, north, east and down components in "
        "local NED (m/s); the initial attitude points along it (vertical at rest)")
    azimuth_deg: float = Field(
        default=90.0, ge=-360, le=360,
        description="azimuth of the launch frame's downrange axis, in which steering is "
        "written (deg clockwise from north)")
    attitude_euler_deg: tuple[Angle, Angle, Angle] | None = Field(
        default=None, strict=False,
        description="6DOF: yaw, pitch, roll of the body relative to local NED at time 0 "
        "(deg; absent: the body axis along the initial velocity, vertical at rest, zero "
        "roll)")
    body_rates_deg_s: tuple[Rate, Rate, Rate] = Field(
        default=(0.0, 0.0, 0.0), strict=False,
        description="6DOF: inertial body rates p, q, r at time 0, in body axes (deg/s)")


class Tolerances(Strict):
    """How close the insertion state must come to the target to count as met (also the
    optimiser's constraint tolerances)."""

    # Tolerances divide the residuals: bounded below too.
    altitude_m: float = Field(default=1000.0, ge=1e-9, le=MAX_LENGTH_M,
                              description="allowed miss of the insertion altitude (m)")
    speed_mps: float = Field(default=1.0, ge=1e-9, le=MAX_SPEED_MPS,
                             description="allowed miss of inertial_speed_mps (m/s)")
    flight_path_angle_deg: float = Field(
        default=0.05, ge=1e-9, le=180,
        description="allowed miss of the inertial flight-path angle (deg)")
    inclination_deg: float = Field(default=0.1, ge=1e-9, le=180,
                                   description="allowed miss of the inclination (deg)")
    semi_major_axis_m: float = Field(default=1000.0, ge=1e-9, le=MAX_LENGTH_M,
                                     description="allowed miss of the semi-major axis (m)")
    perigee_altitude_m: float = Field(default=1000.0, ge=1e-9, le=MAX_LENGTH_M,
                                      description="allowed miss of the perigee altitude (m)")
    apogee_altitude_m: float = Field(default=1000.0, ge=1e-9, le=MAX_LENGTH_M,
                                     description="allowed miss of the apogee altitude (m)")
    eccentricity: float = Field(default=1e-3, ge=1e-9, le=1,
                                description="allowed miss of the eccentricity (dimensionless)")
    raan_deg: float = Field(
        default=0.1, ge=1e-9, le=360,
        description="allowed miss of the right ascension of the ascending node (deg)")
    argument_of_perigee_deg: float = Field(
        default=0.5, ge=1e-9, le=360, description="allowed miss of the argument of perigee (deg)")


class InsertionTarget(Strict):
    """Parking-orbit insertion, as insertion conditions or as orbital elements.

    The final burn is cut off on energy when the target fixes the orbit's size
    (``semi_major_axis_m``, or both ``perigee_altitude_m`` and ``apogee_altitude_m``); otherwise
    when the inertial speed reaches ``inertial_speed_mps`` or, when that is not given, the
    local circular speed. Every other field given is a constraint of the optimiser.
    Orbital elements are osculating two-body elements in ECI (aligned with ECEF at the
    launch epoch); perigee and apogee altitudes are above the equatorial radius.

    ``altitude_reference`` says what ``altitude_m`` is: the geodetic altitude of the cutoff
    point (the default), or, ``perigee_and_apogee``, the altitude of a circular orbit as
    planners quote it: ``altitude_m`` is then read as ``perigee_altitude_m`` and
    ``apogee_altitude_m`` both (above the equatorial radius, cut off on energy), with
    ``tolerances.altitude_m`` their tolerance unless those are given.
    """

    altitude_m: float | None = Field(
        default=None, gt=0, le=MAX_LENGTH_M,
        description="geodetic altitude at cutoff (m; absent: not constrained); with "
        "altitude_reference perigee_and_apogee, the perigee and apogee altitude of a "
        "circular orbit above the equatorial radius")
    altitude_reference: Literal["geodetic_at_cutoff", "perigee_and_apogee"] = Field(
        default="geodetic_at_cutoff",
        description="what altitude_m is: geodetic_at_cutoff, the geodetic altitude of the "
        "cutoff point; perigee_and_apogee, the perigee and apogee altitudes of a circular "
        "orbit above the equatorial radius")
    inertial_speed_mps: float | None = Field(
        default=None, gt=0, le=MAX_SPEED_MPS,
        description="inertial speed at which the final burn is cut off (m/s; absent: the "
        "local circular speed); when the target fixes the orbit's size the cutoff is on "
        "energy and this is a constraint")
    flight_path_angle_deg: float | None = Field(
        default=None, ge=-90, le=90,
        description="inertial flight-path angle at cutoff (deg; absent: not constrained)")
    inclination_deg: float | None = Field(
        default=None, ge=0, le=180,
        description="inclination of the orbit, from the ECI angular momentum (deg; absent: "
        "not constrained)")
    semi_major_axis_m: float | None = Field(
        default=None, gt=0, le=MAX_LENGTH_M,
        description="osculating semi-major axis (m); given, the burn is cut off on the "
        "orbit's energy (absent: not constrained)")
    perigee_altitude_m: float | None = Field(
        default=None, gt=0, le=MAX_LENGTH_M,
        description="perigee altitude above the equatorial radius (m); with "
        "apogee_altitude_m the burn is cut off on the orbit's energy (absent: not "
        "constrained)")
    apogee_altitude_m: float | None = Field(
        default=None, gt=0, le=MAX_LENGTH_M,
        description="apogee altitude above the equatorial radius (m; absent: not "
        "constrained)")
    eccentricity: float | None = Field(
        default=None, ge=0, lt=1,
        description="osculating eccentricity (dimensionless; absent: not constrained)")
    raan_deg: float | None = Field(
        default=None, ge=-360, le=360,
        description="right ascension of the ascending node, in ECI aligned with ECEF at "
        "the launch epoch (deg; absent: not constrained)")
    argument_of_perigee_deg: float | None = Field(
        default=None, ge=-360, le=360,
        description="argument of perigee (deg; absent: not constrained)")
    tolerances: Tolerances = Field(
        default=Tolerances(),
        description="how far each condition may miss and still count as met; the "
        "optimiser's constraints are scaled by them")

    @model_validator(mode="before")
    @classmethod
    def _altitude_as_perigee_and_apogee(cls, data: Any) -> Any:
        """``altitude_reference: perigee_and_apogee`` reads ``altitude_m`` as the perigee and
        apogee altitudes: the target is then the one written with those two fields (which
        is how it reads back when dumped)."""
        if not isinstance(data, dict) or data.get("altitude_reference") != "perigee_and_apogee":
            return data
        given = [name for name in ("perigee_altitude_m", "apogee_altitude_m")
                 if data.get(name) is not None]
        if data.get("altitude_m") is None:
            if len(given) == 2:  # already read (a dumped target)
                return data
            raise ValueError("altitude_reference perigee_and_apogee needs altitude_m")
        if given:
            raise ValueError(f"altitude_reference perigee_and_apogee reads altitude_m as the "
                             f"perigee and apogee altitudes: give altitude_m, not "
                             f"{' and '.join(given)}")
        data = dict(data)
        altitude = data.pop("altitude_m")
        data["perigee_altitude_m"] = data["apogee_altitude_m"] = altitude
        tolerances = data.get("tolerances")
        if isinstance(tolerances, dict) and "altitude_m" in tolerances:
            tolerances = dict(tolerances)
            for name in ("perigee_altitude_m", "apogee_altitude_m"):
                tolerances.setdefault(name, tolerances["altitude_m"])
            data["tolerances"] = tolerances
        return data

    @model_validator(mode="after")
    def _something_to_aim_at(self) -> InsertionTarget:
        if self.altitude_m is None and self.cutoff() == "speed" and (
            self.perigee_altitude_m is None and self.apogee_altitude_m is None
        ):
            raise ValueError("give altitude_m, or the orbit's size (semi_major_axis_m or "
                             "perigee_altitude_m and apogee_altitude_m)")
        if (
            self.perigee_altitude_m is not None
            and self.apogee_altitude_m is not None
            and self.apogee_altitude_m < self.perigee_altitude_m
        ):
            raise ValueError("apogee_altitude_m is below perigee_altitude_m")
        return self

    def cutoff(self) -> str:
        """``energy`` when the target fixes the semi-major axis, else ``speed``."""
        if self.semi_major_axis_m is not None or (
            self.perigee_altitude_m is not None and self.apogee_altitude_m is not None
        ):
            return "energy"
        return "speed"

    def target_semi_major_axis_m(self, equatorial_radius_m: float) -> float | None:
        """The semi-major axis the target fixes, if it fixes one."""
        if self.semi_major_axis_m is not None:
            return self.semi_major_axis_m
        if self.perigee_altitude_m is not None and self.apogee_altitude_m is not None:
            return equatorial_radius_m + 0.5 * (self.perigee_altitude_m + self.apogee_altitude_m)
        return None


class Placards(Strict):
    """Soft limits monitored on every trajectory (inequality constraints for the optimiser)."""

    # A placard also scales its residual (value - placard) / placard: bounded below too.
    max_dynamic_pressure_Pa: float | None = Field(
        default=None, ge=1e-3, le=1e9,
        description="largest dynamic pressure q over the flight's steps (Pa; absent: not "
        "monitored)")
    max_q_alpha_Pa_rad: float | None = Field(
        default=None, ge=1e-3, le=1e9,
        description="largest product of dynamic pressure and total angle of attack (Pa rad; "
        "absent: not monitored)")
    max_fairing_heating_W_m2: float | None = Field(
        default=None, ge=1e-3, le=1e9,
        description="largest free-molecular heating 0.5 rho V^3 when the fairing is "
        "jettisoned (W/m^2; absent: not monitored)")
    fairing: str = Field(
        default="fairing",
        description="name of the vehicle's jettison item whose heating at jettison "
        "max_fairing_heating_W_m2 limits")


# --- steering laws (commanded attitude in the inertial launch frame) -------------------


class HoldSteering(Strict):
    """Hold the attitude the phase starts with (vertical at liftoff)."""

    law: Literal["hold"] = Field(description="hold: keep the attitude the phase starts with")


class PitchOverSteering(Strict):
    """Pitch toward downrange with the binomial rate ``x1 (1 - k tau / L)`` (``tau`` the time
    since the phase started, ``L`` the phase's length)."""

    law: Literal["pitch_over"] = Field(
        description="pitch_over: pitch toward downrange at a rate ramping from x1")
    rate_deg_s: float = Field(
        ge=0, le=10, description="x1, the pitch-over rate at the phase start (deg/s)")
    ramp_coefficient: float = Field(
        default=1.0, ge=-2, le=2,
        description="k, the maneuver's binomial coefficient (dimensionless): 1 ramps the "
        "rate linearly to 0 at the phase end, as in Luke's paper; 0 keeps it constant")


class AlphaRampSteering(Strict):
    """Ramp the air-relative angles of attack and sideslip linearly to zero."""

    law: Literal["alpha_ramp"] = Field(
        description="alpha_ramp: the air-relative angles ramp linearly to zero over the phase")


class ZeroAlphaSteering(Strict):
    """Aerodynamic load relief of the plain 3DOF: body axis along the air-relative velocity."""

    law: Literal["zero_alpha"] = Field(
        description="zero_alpha: body axis along the air-relative velocity (load relief)")


class PitchRateSteering(Strict):
    """Constant inertial pitch rate from the attitude the phase starts with, and constant yaw
    rate from the phase's start yaw (``yaw_deg`` when given, else the previous phase's)."""

    law: Literal["pitch_rate"] = Field(description="pitch_rate: constant pitch and yaw rates")
    rate_deg_s: float = Field(
        ge=-10, le=10,
        description="inertial pitch rate (deg/s; negative pitches the nose down toward the "
        "horizontal)")
    yaw_rate_deg_s: float = Field(
        default=0.0, ge=-10, le=10,
        description="yaw rate (deg/s; positive toward the right of downrange)")
    yaw_deg: float | None = Field(
        default=None, ge=-90, le=90,
        description="yaw at the phase start, from downrange toward its right (deg; absent: "
        "the previous phase's)")


class LinearTangentSteering(Strict):
    """Linear-tangent law: ``tan(theta) = tan_pitch_start + tan_pitch_rate_per_s * tau``.

    Pitch in the inertial launch frame, absolute: the phase starts at
    ``atan(tan_pitch_start)``, not at the previous phase's attitude (the law's constants
    are the optimum's, its start among them); yaw as in ``pitch_rate`` (held, or
    ``yaw_deg``).
    """

    law: Literal["linear_tangent"] = Field(
        description="linear_tangent: the tangent of the pitch linear in time")
    tan_pitch_start: float = Field(
        ge=-20, le=20,
        description="tangent of the launch-frame pitch at the phase start (dimensionless)")
    tan_pitch_rate_per_s: float = Field(
        ge=-1, le=1, description="rate of change of the pitch's tangent (1/s)")
    yaw_deg: float | None = Field(
        default=None, ge=-90, le=90,
        description="yaw held through the phase, from downrange toward its right (deg; "
        "absent: the previous phase's)")


class AttitudeTableSteering(Strict):
    """Pitch (and yaw) attitude nodes against time since the phase started, interpolated
    linearly and held beyond the ends; the node values can be optimisation variables."""

    law: Literal["attitude_table"] = Field(
        description="attitude_table: pitch and yaw interpolated between nodes")
    time_s: list[TimeOfFlight] = Field(
        min_length=1,
        description="node times since the phase started, strictly increasing (s)")
    pitch_deg: list[Angle] = Field(
        description="launch-frame pitch at each node (deg above the horizontal plane)")
    yaw_deg: list[Angle] | None = Field(
        default=None,
        description="yaw at each node, from downrange toward its right (deg; absent: 0 at "
        "every node, along the launch azimuth)")

    @model_validator(mode="after")
    def _shape(self) -> AttitudeTableSteering:
        if any(b <= a for a, b in zip(self.time_s, self.time_s[1:], strict=False)):
            raise ValueError("time_s must be strictly increasing")
        if len(self.pitch_deg) != len(self.time_s):
            raise ValueError("pitch_deg needs one value per time_s")
        if self.yaw_deg is not None and len(self.yaw_deg) != len(self.time_s):
            raise ValueError("yaw_deg needs one value per time_s")
        return self


class GuidedSteering(Strict):
    """Closed-loop upper-stage guidance (docs/guidance.md): every ``cycle_s`` an iterative
    linear-tangent solution of the Powered Explicit Guidance family re-solves the thrust
    direction and the time to go from the measured state, so that cutoff meets the
    mission's target; the last ``freeze_s`` seconds fly the last solution unchanged. Only
    the phase that ends at insertion may be guided, and it is flown in steps of one cycle."""

    law: Literal["guided"] = Field(
        description="guided: closed-loop guidance to the mission's target")
    cycle_s: float = Field(
        default=1.0, ge=0.05, le=10,
        description="guidance cycle: the interval between re-solutions, and the phase's "
        "integration step (s)")
    freeze_s: float = Field(
        default=8.0, ge=0, le=60,
        description="time before cutoff from which the last solution is flown unchanged (s)")
    target_from: Literal["mission"] = Field(
        default="mission",
        description="what the guidance aims at: mission, the mission's target (the only "
        "choice)")


Steering = Annotated[
    HoldSteering
    | PitchOverSteering
    | AlphaRampSteering
    | ZeroAlphaSteering
    | PitchRateSteering
    | LinearTangentSteering
    | AttitudeTableSteering
    | GuidedSteering,
    Field(discriminator="law"),
]


class EndCriterion(Strict):
    """One criterion of a phase's ``first_of`` end: exactly one of the fields."""

    time_s: float | None = Field(
        default=None, ge=0, le=MAX_TIME_S,
        description="met at this time since the flight's start (s)")
    duration_s: float | None = Field(
        default=None, gt=0, le=MAX_TIME_S,
        description="met this long after the phase starts (s)")
    burnout: str | None = Field(
        default=None,
        description="met when this element, burning in the phase, has burned its "
        "propellant (an element's name)")
    heating_below_W_m2: float | None = Field(
        default=None, gt=0, le=1e9,
        description="met when the free-molecular heating 0.5 rho V^3 falls below this "
        "(W/m^2)")
    altitude_m: Length | None = Field(
        default=None,
        description="met when the geodetic altitude crosses this, in either direction (m)")

    @model_validator(mode="after")
    def _exactly_one(self) -> EndCriterion:
        given = [name for name, value in self if value is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of time_s, duration_s, burnout, heating_below_W_m2, "
                f"altitude_m (got {given or 'none'})")
        return self

    @property
    def kind(self) -> str:
        """Name of the field that is set."""
        return next(name for name, value in self if value is not None)


# The criteria whose time is known when a phase starts (the others are state events).
KNOWN_TIME_CRITERIA = ("time_s", "duration_s", "burnout")


class PhaseEnd(Strict):
    """The event that ends a phase: exactly one of the fields."""

    time_s: float | None = Field(
        default=None, ge=0, le=MAX_TIME_S,
        description="end at this time since the flight's start (s)")
    duration_s: float | None = Field(
        default=None, gt=0, le=MAX_TIME_S,
        description="end this long after the phase starts (s)")
    burnout: str | None = Field(
        default=None,
        description="end when this element, burning in the phase, has burned its propellant "
        "(an element's name)")
    heating_below_W_m2: float | None = Field(
        default=None, gt=0, le=1e9,
        description="end when the free-molecular heating 0.5 rho V^3 falls below this "
        "(W/m^2; the fairing-jettison event)")
    altitude_m: Length | None = Field(
        default=None,
        description="end when the geodetic altitude crosses this, in either direction (m)")
    insertion: Literal[True] | None = Field(
        default=None,
        description="true: end at the target's cutoff (inertial speed or orbital energy); "
        "the last phase only")
    first_of: list[EndCriterion] | None = Field(
        default=None, min_length=2, max_length=8,
        description="end at whichever of these criteria is met first (each one of time_s, "
        "duration_s, burnout, heating_below_W_m2, altitude_m; at most one of the last two): "
        "a phase that would otherwise wait for an event that may never come")

    @model_validator(mode="after")
    def _exactly_one(self) -> PhaseEnd:
        given = [name for name, value in self if value is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of time_s, duration_s, burnout, heating_below_W_m2, "
                f"altitude_m, insertion, first_of (got {given or 'none'})"
            )
        if self.first_of is not None:
            states = [k for k, c in enumerate(self.first_of)
                      if c.kind not in KNOWN_TIME_CRITERIA]
            if len(states) > 1:
                raise FieldValueError(("first_of", states[1]), (
                    "first_of takes at most one state criterion (heating_below_W_m2 or "
                    "altitude_m); the others must be time_s, duration_s or burnout"))
        return self

    @property
    def kind(self) -> str:
        """Name of the field that is set."""
        return next(name for name, value in self if value is not None)

    def criteria(self) -> list[tuple[str, float | str]]:
        """Every criterion that ends the phase as ``(field, value)``: one, or those of
        ``first_of``."""
        if self.first_of is None:
            return [(self.kind, getattr(self, self.kind))]
        return [(c.kind, getattr(c, c.kind)) for c in self.first_of]

    def known_time(self) -> bool:
        """Every criterion's time is known when the phase starts (no state event)."""
        return all(kind in KNOWN_TIME_CRITERIA for kind, _ in self.criteria())


class EventCriterion(Strict):
    """When a mission event fires: exactly one of the fields, met wherever the flight is."""

    time_s: float | None = Field(
        default=None, ge=0, le=MAX_TIME_S,
        description="at this time since the flight's start (s)")
    heating_below_W_m2: float | None = Field(
        default=None, gt=0, le=1e9,
        description="when the free-molecular heating 0.5 rho V^3 falls through this, from "
        "above (W/m^2; the fairing jettison)")
    altitude_above_m: Length | None = Field(
        default=None,
        description="when the geodetic altitude rises through this, from below (m)")
    dynamic_pressure_below_Pa: float | None = Field(
        default=None, gt=0, le=1e9,
        description="when the dynamic pressure falls through this, from above (Pa)")
    burnout: str | None = Field(
        default=None,
        description="when this element, burning, has burned its propellant (an element's "
        "name; its burn ends there)")

    @model_validator(mode="after")
    def _exactly_one(self) -> EventCriterion:
        given = [name for name, value in self if value is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of time_s, heating_below_W_m2, altitude_above_m, "
                f"dynamic_pressure_below_Pa, burnout (got {given or 'none'})")
        return self

    @property
    def kind(self) -> str:
        """Name of the field that is set."""
        return next(name for name, value in self if value is not None)


class Event(Strict):
    """A mission event: its actions happen once, when its criterion is first met, in
    whichever phase the flight is (docs/physics_3dof.md, Events)."""

    name: str = Field(min_length=1,
                      description="the event's name, unique in the mission (outputs use it)")
    when: EventCriterion = Field(description="the criterion that fires the event")
    jettison: list[str] = Field(
        default_factory=list,
        description="elements and jettison items that leave when it fires, with any "
        "propellant left in them, none that a phase jettisons (default: none)")
    ignite: list[str] = Field(
        default_factory=list,
        description="elements lit when it fires, after the jettisons, none that a phase "
        "ignites (default: none)")
    cutoff: list[str] = Field(
        default_factory=list,
        description="liquid elements whose engines shut down when it fires, for the rest "
        "of the flight (default: none)")

    @model_validator(mode="after")
    def _does_something(self) -> Event:
        if not (self.jettison or self.ignite or self.cutoff):
            raise ValueError("an event needs at least one action: jettison, ignite or cutoff")
        return self


class Phase(Strict):
    """One phase of flight: what starts at its beginning, how it steers, how it ends."""

    name: str = Field(
        min_length=1,
        description="the phase's name, unique in the mission (steering files, optimisation "
        "targets and outputs use it)")
    end: PhaseEnd = Field(description="the event that ends the phase: exactly one of its fields")
    steering: Steering = Field(description="the steering law of the phase, chosen by its law")
    ignite: list[str] = Field(
        default_factory=list,
        description="elements lit at the phase start, after the jettisons (default: none)")
    jettison: list[str] = Field(
        default_factory=list,
        description="elements and jettison items that leave at the phase start, with any "
        "propellant left in them (default: none)")
    aero: str | None = Field(
        default=None,
        description="name of the vehicle's aerodynamic set flown in this phase (absent: the "
        "vehicle's first set)")
    steps: Annotated[int, Field(ge=1, le=100000), WHOLE_FLOAT] | None = Field(
        default=None,
        description="number of equal RK4 steps over the phase (absent: its length over "
        "integration.step_s, rounded up); not for guided phases")
    max_duration_s: float = Field(
        default=1000.0, gt=0, le=MAX_TIME_S,
        description="longest a phase ending on a state event (heating, altitude, insertion) "
        "may last before the flight ends as time_limit (s)")
    closed_loop: bool = Field(
        default=False,
        description="fly this phase with the rotational model in the enhanced 3DOF and the "
        "6DOF (first-stage flight; the closed-loop phases must be the first ones)",
    )


class RotationalOptions(Strict):
    """Options of the enhanced 3DOF's rotational block (docs/enhanced_3dof.md)."""

    mu_alpha_in_loop: bool = Field(
        default=True,
        description="enhanced 3DOF: airframe theta'' = mu_alpha alpha + mu_c delta (true) or "
        "Luke's pure rigid-body block mu_c / s^2 (false)",
    )
    lass_enabled: bool = Field(
        default=True,
        description="false keeps the lateral-acceleration (LASS) loop open throughout, in "
        "the enhanced 3DOF and the 6DOF")
    thrust_side_force: bool = Field(
        default=True,
        description="enhanced 3DOF: apply the gimballed thrust's side force T sin(delta) on "
        "the translational motion (the 6DOF has it; false: thrust along the body axis, "
        "delta only steers)",
    )


class Integration(Strict):
    """Integrator settings: the step used to size phases that give no ``steps``.

    The record is sized for ``max_time_s / step_s`` steps plus every phase's ``steps``: that
    total is limited to MAX_RECORD_STEPS (checked by the mission, before anything is
    allocated).
    """

    step_s: float = Field(
        default=0.5, gt=0, le=60,
        description="nominal RK4 step: a phase without steps is flown in its length over "
        "step_s steps, rounded up (s)")
    max_time_s: float = Field(
        default=3000.0, gt=0, le=MAX_TIME_S,
        description="the flight ends as time_limit at this time since its start (s)")


class OptimizationVariable(Strict):
    """One element of the NLP vector x, a mission value; the optimiser works on
    ``x / scale``."""

    name: str = Field(min_length=1,
                      description="the variable's name in reports, unique in the mission")
    target: str = Field(
        min_length=3,
        description="the mission value it sets: PHASE.FIELD for a steering field of a phase "
        "(pitch_over.rate_deg_s), PHASE.FIELD[i] for a node of an attitude table "
        "(core2_burn.pitch_deg[2]), or launch_site.azimuth_deg")
    lower: float = Field(ge=-MAX_COEFFICIENT, le=MAX_COEFFICIENT,
                         description="lower bound, in the target's unit")
    upper: float = Field(ge=-MAX_COEFFICIENT, le=MAX_COEFFICIENT,
                         description="upper bound, in the target's unit (above lower)")
    scale: float = Field(
        default=1.0, ge=1e-9, le=MAX_COEFFICIENT,
        description="the NLP sees x / scale (the target's unit): choose it so the scaled "
        "variables are of order one")
    initial: float | None = Field(
        default=None, ge=-MAX_COEFFICIENT, le=MAX_COEFFICIENT,
        description="start value, in the target's unit, within the bounds (absent: the "
        "mission's value of the target)")
    optimize: bool = Field(
        default=True,
        description="false: the variable is fixed at its initial value (kept in the "
        "steering file and reports)")

    @model_validator(mode="after")
    def _bounds(self) -> OptimizationVariable:
        if self.upper <= self.lower:
            raise ValueError("upper must be greater than lower")
        if self.initial is not None and not self.lower <= self.initial <= self.upper:
            raise ValueError("initial must lie within [lower, upper]")
        return self


class OptimizerSettings(Strict):
    """NLP driver settings."""

    method: Literal["SLSQP", "trust-constr"] = Field(
        default="SLSQP", description="scipy.optimize method of every local solve")
    max_iterations: Whole = Field(default=100, ge=1, le=10000,
                                  description="iteration limit of each local solve")
    tolerance: float = Field(
        default=1e-7, gt=0, lt=1,
        description="stopping tolerance in scaled units: SLSQP's ftol (change of the "
        "objective and sum of the constraint violations), trust-constr's gtol and xtol")
    finite_difference_step: float = Field(
        default=1e-6, gt=0, lt=0.1,
        description="forward-difference step of the gradients in scaled units, times "
        "max(1, |x / scale|) (backward at an upper bound)")
    margin_scale_kg: float = Field(
        default=1000.0, ge=1e-6, le=MAX_MASS_KG,
        description="the objective is -margin / margin_scale_kg (kg)")
    starts: Whole = Field(
        default=1, ge=1, le=64,
        description="local solves: the first from the mission's values, each further one "
        "from one of the best points of a scan of the variables' bounds; the best converged "
        "optimum is the result (docs/optimization.md, Local optima; --starts overrides)")
    scan_samples: Whole = Field(
        default=256, ge=8, le=65536,
        description="scrambled-Sobol points of the scan the further starts are chosen from")
    scan_seed: Whole = Field(default=0, ge=0, le=MAX_SEED,
                             description="seed of the scan's scrambled-Sobol points")


class Optimization(Strict):
    """What the optimiser may change and how it runs. The objective is the propellant
    margin at insertion (``margin``), or the payload with that margin held at a reserve
    (``payload``); the constraints come from ``target`` and ``placards``."""

    variables: list[OptimizationVariable] = Field(
        min_length=1, description="the NLP's variables, in the order of the vector x")
    optimizer: OptimizerSettings = Field(default=OptimizerSettings(),
                                         description="how the NLP is solved")
    objective: Literal["margin", "payload"] = Field(
        default="margin",
        description="margin: maximise the propellant margin at insertion at the mission's "
        "payload; payload: maximise payload_mass_kg with the propellant margin at insertion "
        "held at the reserve (reserve_kg or reserve_from; docs/performance.md)")
    reserve_kg: float | None = Field(
        default=None, ge=0, le=MAX_MASS_KG,
        description="objective payload: the propellant margin held at insertion (kg; "
        "exactly one of reserve_kg and reserve_from)")
    reserve_from: str | None = Field(
        default=None, min_length=1,
        description="objective payload: path of a dispersions report.json, relative to the "
        "mission file, whose flight performance reserve (fpr_kg) is held")

    @model_validator(mode="after")
    def _unique(self) -> Optimization:
        names = [v.name for v in self.variables]
        targets = [v.target for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError(f"variable names must be unique, got {names}")
        if len(set(targets)) != len(targets):
            raise ValueError("two variables set the same target")
        given = (self.reserve_kg is not None) + (self.reserve_from is not None)
        if self.objective == "payload" and given != 1:
            raise ValueError("objective payload holds a reserve: give exactly one of "
                             "reserve_kg and reserve_from")
        if self.objective == "margin" and given:
            raise ValueError("reserve_kg and reserve_from belong to objective payload (the "
                             "margin objective maximises the margin itself)")
        return self


class Mission(Strict):
    """A mission file."""

    # A safe path component: not "." or "..", checked in _safe_name (pydantic's regex
    # engine has no look-ahead).
    name: str = Field(
        min_length=1, pattern=r"^[A-Za-z0-9_.-]+$",
        description="the mission's name: letters, digits, _ . -; the default output folder "
        "is out/<name>/")
    description: str = Field(default="", description="free text for the reader (not used)")
    vehicle: str = Field(min_length=1,
                         description="path of the vehicle file, relative to the mission file")
    wind: NamedWind | None = Field(
        default=None,
        description="path of the wind profile (CSV or YAML), relative to the mission file, "
        "or a wind model's profile {model: FILE, month: M, profile: mean | percentile, "
        "percentile: P} (absent: calm)")
    payload_mass_kg: float = Field(default=0.0, ge=0, le=MAX_MASS_KG,
                                   description="payload carried to insertion (kg)")
    launch_site: LaunchSite | None = Field(
        default=None,
        description="launch from rest on the rotating Earth (exactly one of launch_site and "
        "initial_state)")
    initial_state: InitialState | None = Field(
        default=None,
        description="start from a given position and velocity, for unpowered validation "
        "cases (exactly one of launch_site and initial_state)")
    environment: Environment = Field(default=Environment(),
                                     description="Earth and atmosphere models")
    target: InsertionTarget | None = Field(
        default=None,
        description="the insertion the last phase ends at and the optimiser aims for "
        "(absent: no insertion; optimize needs one)")
    placards: Placards = Field(
        default=Placards(),
        description="limits checked on every trajectory, inequality constraints of the "
        "optimiser (default: none)")
    integration: Integration = Field(default=Integration(),
                                     description="integrator step and time limit")
    phases: list[Phase] = Field(min_length=1, max_length=MAX_PHASES,
                                description="the phases of flight, in the order flown")
    events: list[Event] = Field(
        default_factory=list, max_length=62,
        description="actions fired by their own criteria wherever the flight is, apart from "
        "the phase order (default: none)")
    optimization: Optimization | None = Field(
        default=None,
        description="what optimize may change and how it runs (absent: the mission cannot "
        "be optimised)")
    rotational: RotationalOptions = Field(
        default=RotationalOptions(),
        description="options of the rotational models' pitch loop (docs/enhanced_3dof.md)")
    dispersions: DispersionSet | None = Field(
        default=None,
        description="the Monte Carlo set of launchtool dispersions (docs/dispersions.md; "
        "absent: give --dispersions FILE)")

    @field_validator("name")
    @classmethod
    def _safe_name(cls, name: str) -> str:
        if name in (".", ".."):
            raise ValueError("must be a folder name, not '.' or '..' (outputs go to "
                             "out/<name>/)")
        return name

    @model_validator(mode="after")
    def _consistent(self) -> Mission:
        if (self.launch_site is None) == (self.initial_state is None):
            raise ValueError("give exactly one of launch_site or initial_state")
        names = [phase.name for phase in self.phases]
        if len(set(names)) != len(names):
            raise ValueError(f"phase names must be unique, got {names}")
        for phase in self.phases[:-1]:
            if phase.end.insertion:
                raise ValueError(f"phase {phase.name!r}: only the last phase may end at insertion")
        closed = [phase.closed_loop for phase in self.phases]
        if any(closed) and closed != sorted(closed, reverse=True):
            raise ValueError("closed_loop phases must be the first phases (first-stage flight)")
        events = [event.name for event in self.events]
        if len(set(events)) != len(events):
            raise ValueError(f"event names must be unique, got {events}")
        if self.phases[-1].end.insertion and self.target is None:
            raise ValueError("the last phase ends at insertion but the mission has no target")
        self._guided_phase_ends_at_insertion()
        self._phase_end_times_increase()
        self._record_fits()
        return self

    def _phase_end_times_increase(self) -> None:
        """A phase ending at ``time_s`` must end after the time the phases before it are sure
        to have reached (their last ``time_s`` plus any ``duration_s`` since): else it would
        be a phase of no duration, flown silently."""
        reached, source = 0.0, "the start of the flight (0 s)"
        for index, phase in enumerate(self.phases):
            end = phase.end
            if end.time_s is not None:
                if end.time_s <= reached:
                    raise FieldValueError(("phases", index, "end", "time_s"), (
                        f"phase {phase.name!r} ends at {end.time_s:g} s, not after {source}: "
                        "it would last no time"))
                reached, source = end.time_s, f"the end of phase {phase.name!r} ({end.time_s:g} s)"
            elif end.duration_s is not None:
                reached += end.duration_s
                source = f"the end of phase {phase.name!r} ({reached:g} s at the earliest)"

    def _guided_phase_ends_at_insertion(self) -> None:
        """The guidance steers to the insertion: the guided phases are the last ones, up to
        the one that ends at insertion (it may span stagings on the way)."""
        guided = [phase.steering.law == "guided" for phase in self.phases]
        for index, phase in enumerate(self.phases):
            if phase.steering.law != "guided":
                continue
            where = ("phases", index, "steering", "law")
            if not all(guided[index:]) or not self.phases[-1].end.insertion:
                raise FieldValueError(where, (
                    f"phase {phase.name!r} is guided, but the guidance steers to the "
                    "insertion: every phase from the first guided one to the last, which "
                    "ends at insertion, must be guided"))
            if phase.steps is not None:
                raise FieldValueError(("phases", index, "steps"), (
                    f"phase {phase.name!r} is guided: it is flown in steps of one guidance "
                    "cycle (cycle_s), so steps does not apply; leave it out"))
            if phase.closed_loop:
                raise FieldValueError(where, (
                    f"phase {phase.name!r} is guided and closed_loop: the guidance steers "
                    "the upper stage, after first-stage (closed-loop) flight"))

    def _record_fits(self) -> None:
        """The recorded step count stays within MAX_RECORD_STEPS (run.record_capacity sizes
        the record as max_time_s / step_s plus the phases' steps)."""
        integration = self.integration
        # Compared as products: max_time_s / step_s itself may overflow for a tiny step.
        if integration.max_time_s > MAX_RECORD_STEPS * integration.step_s:
            raise FieldValueError(("integration",), (
                f"max_time_s / step_s = {integration.max_time_s / integration.step_s:.4g} "
                f"recorded steps, more than the limit of {MAX_RECORD_STEPS}: raise step_s "
                "or lower max_time_s"))
        explicit = sum(phase.steps or 0 for phase in self.phases)
        # A guided phase is flown in steps of one guidance cycle.
        explicit += sum(math.ceil(phase.max_duration_s / phase.steering.cycle_s)
                        for phase in self.phases if phase.steering.law == "guided")
        sized = integration.max_time_s / integration.step_s
        if explicit + sized > MAX_RECORD_STEPS:
            raise FieldValueError(("phases",), (
                f"the phases' steps ({explicit}) and max_time_s / step_s ({sized:.0f}) "
                f"make more than the limit of {MAX_RECORD_STEPS} recorded steps"))

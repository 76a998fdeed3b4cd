"""Insertion conditions and osculating orbital elements of a final state."""

from __future__ import annotations

import math

import numpy as np

from launchtool.config.mission import EarthModel
from launchtool.environment.earth import eci_to_ecef, geodetic_from_ecef


def ellipsoid(earth: EarthModel) -> tuple[float, float]:
    """Semi-major axis and flattening of the mission's geodetic surface."""
    if earth.shape == "sphere":
        return earth.sphere_radius_m, 0.0
    return earth.equatorial_radius_m, earth.flattening


def perigee_reference(earth: EarthModel) -> str:
    """What the perigee and apogee altitudes are measured from, in a few words."""
    a_ref, f = ellipsoid(earth)
    return (f"above the equatorial radius, {a_ref / 1e3:.3f} km" if f > 0.0
            else f"above the sphere's radius, {a_ref / 1e3:.3f} km")


def altitude_references(earth: EarthModel) -> dict[str, str]:
    """The reference of each altitude :func:`orbit_conditions` gives, by key: what a report
    states beside them (a geodetic altitude of the final state, and perigee and apogee
    altitudes that are radii less the equatorial radius)."""
    a_ref, f = ellipsoid(earth)
    surface = (f"the ellipsoid (equatorial radius {a_ref:.1f} m, flattening 1/{1.0 / f:.9g})"
               if f > 0.0 else f"the sphere of radius {a_ref:.1f} m")
    radius = "the equatorial radius" if f > 0.0 else "the sphere's radius"
    return {
        "altitude_m": f"geodetic: height of the final state (the cutoff) above {surface}",
        "perigee_altitude_m": f"osculating perigee radius less {radius} ({a_ref:.1f} m)",
        "apogee_altitude_m": f"osculating apogee radius less {radius} ({a_ref:.1f} m)",
    }


def _cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~30 us of array handling)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _norm(a: np.ndarray) -> float:
    """Euclidean length of a vector: what ``np.linalg.norm`` computes (the square root of
    ``a.dot(a)``), without its ~2 us of argument handling."""
    return math.sqrt(float(a.dot(a)))


def orbit_conditions(r: np.ndarray, v: np.ndarray, time_s: float, earth: EarthModel
                     ) -> dict[str, float]:
    """Geodetic altitude, inertial speed and flight-path angle, and the osculating two-body
    elements (ECI of the launch epoch; perigee/apogee altitudes above the equatorial radius).
    """
    mu = earth.gravitational_parameter_m3_s2
    a_ref, f = ellipsoid(earth)
    omega = earth.rotation_rate_rad_s if earth.rotation else 0.0
    ecef = np.zeros(3)
    eci_to_ecef(r, omega * time_s, ecef)
    altitude = float(geodetic_from_ecef(ecef[0], ecef[1], ecef[2], a_ref, f)[2])
    r_norm = _norm(r)
    v_norm = _norm(v)
    h_vec = _cross(r, v)
    h_norm = _norm(h_vec)
    energy = 0.5 * v_norm**2 - mu / r_norm
    sma = -mu / (2 * energy) if energy < 0 else math.inf
    ecc_vec = _cross(v, h_vec) / mu - r / r_norm
    ecc = _norm(ecc_vec)
    node = _cross([0.0, 0.0, 1.0], h_vec)
    node_norm = _norm(node)
    raan = math.degrees(math.atan2(node[1], node[0])) if node_norm > 0 else 0.0
    argp = 0.0
    if node_norm > 0 and ecc > 1e-12:
        cos_w = float(np.dot(node, ecc_vec)) / (node_norm * ecc)
        argp = math.degrees(math.acos(max(-1.0, min(1.0, cos_w))))
        if ecc_vec[2] < 0:
            argp = 360.0 - argp
    bounded = math.isfinite(sma)
    return {
        "altitude_m": altitude,
        "radius_m": r_norm,
        "speed_mps": v_norm,
        # atan2 form: exact at any angle, including a vertical flight (asin of a rounded
        # ratio just above 1 would raise).
        "flight_path_angle_deg": math.degrees(math.atan2(float(np.dot(r, v)), h_norm)),
        "inclination_deg": math.degrees(math.acos(max(-1.0, min(1.0, h_vec[2] / h_norm))))
        if h_norm > 0 else math.nan,
        "semi_major_axis_m": sma,
        "eccentricity": ecc,
        "perigee_altitude_m": sma * (1 - ecc) - a_ref if bounded else math.nan,
        "apogee_altitude_m": sma * (1 + ecc) - a_ref if bounded else math.inf,
        "raan_deg": raan,
        "argument_of_perigee_deg": argp,
        "specific_energy_J_kg": energy,
    }

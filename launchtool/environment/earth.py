"""Earth shape, gravity and rotation (compiled).

Frames: ECI is aligned with ECEF at mission time 0 and ECEF turns about the common z
axis at the rotation rate. Geodetic coordinates are over an ellipsoid of semi-major axis
``a`` and flattening ``f`` (``f = 0`` is a sphere of radius ``a``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from launchtool.numerics import hot

GRAVITY_POINT_MASS = 0
GRAVITY_J2 = 1


@njit(cache=True, inline="always")
def gravity_eci(r: np.ndarray, mu: float, j2: float, r_ref: float, kind: int, out: np.ndarray):
    """Gravitational acceleration at ECI position ``r`` (m/s^2) written into ``out``.

    Point mass, or point mass plus the zonal J2 term about the spin (z) axis.
    """
    x, y, z = r[0], r[1], r[2]
    r2 = x * x + y * y + z * z
    rn = np.sqrt(r2)
    base = -mu / (r2 * rn)
    if kind == GRAVITY_J2:
        k = 1.5 * j2 * (r_ref * r_ref) / r2
        zz = 5.0 * z * z / r2
        out[0] = base * x * (1.0 + k * (1.0 - zz))
        out[1] = base * y * (1.0 + k * (1.0 - zz))
        out[2] = base * z * (1.0 + k * (3.0 - zz))
    else:
        out[0] = base * x
        out[1] = base * y
        out[2] = base * z


@hot(from_python=True)
def eci_to_ecef(r: np.ndarray, earth_angle_rad: float, out: np.ndarray):
    """Rotate an ECI vector into ECEF, the Earth having turned ``earth_angle_rad``."""
    c = np.cos(earth_angle_rad)
    s = np.sin(earth_angle_rad)
    out[0] = c * r[0] + s * r[1]
    out[1] = -s * r[0] + c * r[1]
    out[2] = r[2]


@hot(from_python=True)
def ecef_to_eci(r: np.ndarray, earth_angle_rad: float, out: np.ndarray):
    """Rotate an ECEF vector into ECI (inverse of :func:`eci_to_ecef`)."""
    c = np.cos(earth_angle_rad)
    s = np.sin(earth_angle_rad)
    out[0] = c * r[0] - s * r[1]
    out[1] = s * r[0] + c * r[1]
    out[2] = r[2]


@njit(cache=True, inline="always")
def geodetic_trig(x: float, y: float, z: float, a: float, f: float):
    """Sines and cosines of geodetic latitude and longitude, and height (m), from ECEF.

    Bowring's iteration on the parametric latitude, written without trigonometric calls
    (every angle is carried as a normalised sine/cosine pair): two passes give
    sub-millimetre heights from the ground to well beyond low orbit.
    """
    p = np.sqrt(x * x + y * y)
    if p > 0.0:
        sin_lon, cos_lon = y / p, x / p
    else:
        sin_lon, cos_lon = 0.0, 1.0
    if f == 0.0:
        r = np.sqrt(p * p + z * z)
        return z / r, p / r, sin_lon, cos_lon, r - a
    b = a * (1.0 - f)
    e2 = f * (2.0 - f)
    ep2 = e2 / ((1.0 - f) * (1.0 - f))
    sb, cb = a * z, b * p
    norm = np.sqrt(sb * sb + cb * cb)
    sb, cb = sb / norm, cb / norm
    sl, cl = 0.0, 1.0
    for _ in range(2):
        num = z + ep2 * b * sb * sb * sb
        den = p - e2 * a * cb * cb * cb
        norm = np.sqrt(num * num + den * den)
        sl, cl = num / norm, den / norm
        sb, cb = (1.0 - f) * sl, cl
        norm = np.sqrt(sb * sb + cb * cb)
        sb, cb = sb / norm, cb / norm
    h = p * cl + z * sl - a * np.sqrt(1.0 - e2 * sl * sl)
    return sl, cl, sin_lon, cos_lon, h


@hot(from_python=True)
def geodetic_from_ecef(x: float, y: float, z: float, a: float, f: float):
    """Geodetic latitude, longitude (rad) and height (m) from ECEF coordinates."""
    sl, cl, so, co, h = geodetic_trig(x, y, z, a, f)
    return np.arctan2(sl, cl), np.arctan2(so, co), h


@hot(from_python=True)
def ecef_from_geodetic(lat: float, lon: float, h: float, a: float, f: float, out: np.ndarray):
    """ECEF position (m) of a geodetic point."""
    e2 = f * (2.0 - f)
    sl = np.sin(lat)
    n = a / np.sqrt(1.0 - e2 * sl * sl)
    out[0] = (n + h) * np.cos(lat) * np.cos(lon)
    out[1] = (n + h) * np.cos(lat) * np.sin(lon)
    out[2] = (n * (1.0 - e2) + h) * sl


@hot(from_python=True)
def ned_basis_ecef(lat: float, lon: float, north: np.ndarray, east: np.ndarray, down: np.ndarray):
    """Unit vectors of the local north-east-down frame, in ECEF."""
    ned_basis_from_trig(np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon), north, east, down)


@njit(cache=True, inline="always")
def ned_basis_from_trig(sl: float, cl: float, so: float, co: float, north: np.ndarray,
                        east: np.ndarray, down: np.ndarray):
    """North-east-down unit vectors in ECEF from the sines/cosines of latitude, longitude."""
    north[0], north[1], north[2] = -sl * co, -sl * so, cl
    east[0], east[1], east[2] = -so, co, 0.0
    down[0], down[1], down[2] = -cl * co, -cl * so, -sl


class Earth(NamedTuple):
    """The mission's Earth: gravity, the geodetic surface and the rotation rate."""

    mu_m3_s2: float
    j2: float
    j2_radius_m: float  # J2 is normalised to the equatorial radius
    radius_m: float  # semi-major axis of the geodetic surface (sphere radius when f = 0)
    flattening: float
    rotation_rate_rad_s: float  # 0 when rotation is switched off
    gravity_model: int  # GRAVITY_*


def compile_earth(mu_m3_s2: float, j2: float, j2_radius_m: float, radius_m: float,
                  flattening: float, rotation_rate_rad_s: float, j2_gravity: bool) -> Earth:
    """Record of an Earth model."""
    return Earth(float(mu_m3_s2), float(j2), float(j2_radius_m), float(radius_m),
                 float(flattening), float(rotation_rate_rad_s),
                 GRAVITY_J2 if j2_gravity else GRAVITY_POINT_MASS)


@njit(cache=True, inline="always")
def gravity_of(earth: Earth, r: np.ndarray, out: np.ndarray):
    """:func:`gravity_eci` of the mission's Earth."""
    gravity_eci(r, earth.mu_m3_s2, earth.j2, earth.j2_radius_m, earth.gravity_model, out)

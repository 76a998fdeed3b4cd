"""Atmosphere models: U.S. Standard Atmosphere 1976 and an isothermal exponential model.

All hot functions are ``numba.njit(cache=True)`` compiled, take plain floats in SI units and
return the 4-tuple ``(temperature_K, pressure_Pa, density_kg_m3, speed_of_sound_mps)``.
Altitudes are *geometric* altitudes above mean sea level in metres.

U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562 / NASA-TM-X-74335), "the document" below:

* Below 86 km: the seven geopotential layers (Table 4) with the hydrostatic layer formulas
  (eqs. 33a/33b), density from the ideal-gas law with the molecular-scale temperature T_M
  (eq. 42) and speed of sound ``sqrt(gamma R* T_M / M0)`` (eq. 50). Between 80 and 86 km the
  returned kinetic temperature is ``T_M * M/M0`` with the document's tabulated M/M0 ratio,
  the blending the document prescribes so that T is continuous at 86 km (its printed Table I
  lists T_M there instead). Pressure, density and speed of sound do not depend on the ratio.
* 86 to 1000 km: the document's four temperature segments (isothermal, elliptical, linear,
  exponential) and the number densities of N2, O, O2, Ar, He and H from its diffusion /
  hydrostatic equations with the eddy-diffusion coefficient K, molecular-diffusion constants
  a_i, b_i, thermal-diffusion factors alpha_i, the empirical flux terms Q, U, W, q, u, w, the
  86 km number densities, n_H(500 km) and the hydrogen escape flux. These are integrated once,
  at import, with vectorised numpy quadrature onto a 0.1 km grid of ``ln p``, ``ln rho`` and
  ``T``; the compiled runtime only interpolates that grid (log-linear). Species are reproduced
  to ~0.04 % of the document's number-density table, p and rho to ~0.03 % of its Table I.
* The document does not define a speed of sound above 86 km (continuum acoustics stops being
  meaningful as the mean free path grows). We return ``sqrt(gamma p / rho)``, which uses the
  local mean molecular weight and joins eq. 50 continuously at 86 km.
* Above 1000 km ``ln p`` and ``ln rho`` are extrapolated linearly with the last grid interval's
  slopes (i.e. its scale heights); temperature and speed of sound are held at their 1000 km
  values so that nothing becomes 0/0 when the extrapolated values underflow. Below -5 km the
  first-layer formula is simply extrapolated (a warmer, denser constant-lapse column).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from launchtool.numerics import interp_table

# --------------------------------------------------------------------------------------------
# Public selector constants for ``atmosphere_properties``.
# --------------------------------------------------------------------------------------------
ATMOSPHERE_NONE = 0
ATMOSPHERE_US76 = 1
ATMOSPHERE_EXPONENTIAL = 2

# --------------------------------------------------------------------------------------------
# Defining constants of the document (Table 2 and Part 1 text). The 1976 values are kept on
# purpose (not CODATA) so that the model reproduces the published tables.
# --------------------------------------------------------------------------------------------
G0 = 9.80665  # m/s^2 (and m^2 s^-2 per geopotential metre)
R0 = 6356766.0  # m, effective Earth radius used for geopotential altitude
R_STAR = 8314.32  # J/(kmol K), universal gas constant (document value)
M0 = 28.9644  # kg/kmol, sea-level mean molecular weight
GAMMA = 1.4  # ratio of specific heats of air
K_BOLTZMANN = 1.380622e-23  # J/K
N_AVOGADRO = 6.022169e26  # 1/kmol

_US76_Z_MIN_M = -5000.0  # documented lower validity limit
_US76_Z_86_M = 86000.0  # junction of the two halves of the model
_US76_Z_TOP_M = 1000000.0  # documented upper validity limit

# --------------------------------------------------------------------------------------------
# Lower atmosphere (Table 4): geopotential bases H_b [m'] and molecular-scale lapse rates
# L_M,b [K/m'] of the seven layers. Base temperatures and pressures are derived from these by
# chaining the layer formulas from sea level, exactly as the document does.
# --------------------------------------------------------------------------------------------
_H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
_LAPSE = np.array([-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020])
_GMR = G0 * M0 / R_STAR  # K/m', hydrostatic constant g0 M0 / R*


def _lower_layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """Chain the layer formulas from (288.15 K, 101325 Pa) to get each layer's base T_M, P."""
    t_base = np.empty(_H_BASE.size)
    p_base = np.empty(_H_BASE.size)
    t_base[0] = 288.15
    p_base[0] = 101325.0
    for b in range(1, _H_BASE.size):
        dh = _H_BASE[b] - _H_BASE[b - 1]
        lapse = _LAPSE[b - 1]
        t_base[b] = t_base[b - 1] + lapse * dh
        if lapse == 0.0:
            p_base[b] = p_base[b - 1] * math.exp(-_GMR * dh / t_base[b - 1])
        else:
            p_base[b] = p_base[b - 1] * (t_base[b - 1] / t_base[b]) ** (_GMR / lapse)
    return t_base, p_base


_T_BASE, _P_BASE = _lower_layer_bases()

# The document's M/M0 at 80.0, 80.5, ..., 86.0 km geometric; only kinetic T uses it.
_MW_RATIO_Z0_M = 80000.0
_MW_RATIO_DZ_M = 500.0
_MW_RATIO = np.array(
    [
        1.000000,
        0.999996,
        0.999989,
        0.999971,
        0.999941,
        0.999909,
        0.999870,
        0.999829,
        0.999786,
        0.999741,
        0.999694,
        0.999641,
        0.999579,
    ]
)

# --------------------------------------------------------------------------------------------
# Upper atmosphere constants (molecular weights: Table 3; a_i, b_i, alpha_i: Table 6; flux
# terms: Table 7; 86 km number densities: Table 9). Altitudes in km where the document's
# empirical formulas are written in km.
# --------------------------------------------------------------------------------------------
_R0_KM = R0 / 1000.0
_Z7, _Z8, _Z9, _Z10, _Z11, _Z12 = 86.0, 91.0, 110.0, 120.0, 500.0, 1000.0  # km
_T7 = 186.8673  # K, kinetic temperature 86-91 km
_T9 = 240.0  # K at 110 km
_T10 = 360.0  # K at 120 km
_T_INF = 1000.0  # K, exospheric temperature
_L9 = 12.0  # K/km, lapse rate 110-120 km
_LAMBDA = 0.01875  # 1/km, = L9 / (T_inf - T10)
_TC = 263.1905  # K, elliptical segment 91-110 km
_A_ELL = -76.3232  # K, the document's "A"
_SEMI_AXIS_ELL = -19.9429  # km, the document's "a"

_Z_MIX_TOP = 100.0  # km: mixing-term molecular weight is M0 below, the background gas's above
_Z_EDDY_BUMP = 95.0  # km: K starts decaying
_Z_EDDY_TOP = 115.0  # km: K = 0 above
_Z_O_FLUX_TOP = 97.0  # km: second O flux term (q, u, w) only below
_Z_H_BOTTOM = 150.0  # km: hydrogen is zero below
_K7 = 120.0  # m^2/s, eddy diffusion coefficient 86-95 km

# Species order used throughout: N2, O, O2, Ar, He, H.
_M_SPECIES = np.array([28.0134, 15.9994, 31.9988, 39.948, 4.0026, 1.00797])  # kg/kmol
_N7 = np.array([1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14])  # m^-3 at 86 km
_N_H_500 = 8.0e10  # m^-3, hydrogen at 500 km
_PHI_H = 7.2e11  # m^-2 s^-1, hydrogen escape flux
# Molecular-diffusion coefficients D_i = a_i / n * (T / 273.15)^b_i (Table 6), O..H.
_A_DIFF = np.array([0.0, 6.986e20, 4.863e20, 4.487e20, 1.700e21, 3.305e21])  # m^-1 s^-1
_B_DIFF = np.array([0.0, 0.750, 0.750, 0.870, 0.691, 0.500])
_ALPHA = np.array([0.0, 0.0, 0.0, 0.0, -0.40, -0.25])  # thermal-diffusion factors
# Flux terms v_i/(D_i+K) = Q (Z-U)^2 exp(-W (Z-U)^3) [+ q (u-Z)^2 exp(-w (u-Z)^3)] in 1/km
# (Table 7), O, O2, Ar, He; only O has the second term, and only below 97 km.
_Q_FLUX = np.array([0.0, -5.809644e-4, 1.366212e-4, 9.434079e-5, -2.457369e-4])
_U_FLUX = np.array([0.0, 56.90311, 86.0, 86.0, 86.0])
_W_FLUX = np.array([0.0, 2.706240e-5, 8.333333e-5, 8.333333e-5, 6.666667e-4])
_Q2_O, _U2_O, _W2_O = -3.416248e-3, 97.0, 5.008765e-4

# Integration / interpolation grid. Every segment boundary of the model (temperature segments,
# the M0 -> M_N2 switch, K regimes, the O flux cut-off, the start of H and the H anchor) falls
# on a node, so each segment is integrated with its own smooth formulas.
_GRID_DZ_KM = 0.1
_SEGMENT_BOUNDS_KM = (
    _Z7, _Z8, _Z_EDDY_BUMP, _Z_O_FLUX_TOP, _Z_MIX_TOP, _Z9, _Z_EDDY_TOP, _Z10,
    _Z_H_BOTTOM, _Z11, _Z12,
)  # fmt: skip


def _gravity(z_km: np.ndarray) -> np.ndarray:
    """Inverse-square gravity, m/s^2."""
    return G0 * (_R0_KM / (_R0_KM + z_km)) ** 2


def _upper_temperature(z_km: np.ndarray, z_mid: float) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic temperature [K] and dT/dZ [K/km] with the formula of the segment containing
    ``z_mid`` (evaluating a whole segment with one formula keeps its end nodes unambiguous)."""
    if z_mid < _Z8:
        return np.full_like(z_km, _T7), np.zeros_like(z_km)
    if z_mid < _Z9:
        x = (z_km - _Z8) / _SEMI_AXIS_ELL
        root = np.sqrt(1.0 - x * x)
        return _TC + _A_ELL * root, -_A_ELL / _SEMI_AXIS_ELL * x / root
    if z_mid < _Z10:
        return _T9 + _L9 * (z_km - _Z9), np.full_like(z_km, _L9)
    xi = (z_km - _Z10) * (_R0_KM + _Z10) / (_R0_KM + z_km)
    decay = np.exp(-_LAMBDA * xi)
    slope = _LAMBDA * (_T_INF - _T10) * ((_R0_KM + _Z10) / (_R0_KM + z_km)) ** 2 * decay
    return _T_INF - (_T_INF - _T10) * decay, slope


def _eddy_diffusion(z_km: np.ndarray, z_mid: float) -> np.ndarray:
    """Eddy-diffusion coefficient K [m^2/s] for the segment containing ``z_mid``."""
    if z_mid < _Z_EDDY_BUMP:
        return np.full_like(z_km, _K7)
    if z_mid < _Z_EDDY_TOP:
        denom = 400.0 - (z_km - _Z_EDDY_BUMP) ** 2
        with np.errstate(divide="ignore", over="ignore"):
            # denom -> 0+ at 115 km drives the exponent to -inf, i.e. K -> 0 smoothly.
            k = _K7 * np.exp(1.0 - 400.0 / np.where(denom > 0.0, denom, 0.0))
        return np.where(denom > 0.0, k, 0.0)
    return np.zeros_like(z_km)


def _cumulative_integral(f: np.ndarray, h: float) -> np.ndarray:
    """Cumulative integral of uniformly sampled ``f`` from its first node (0 there).

    Each interval uses the quadratic through three neighbouring nodes (the interval-by-interval
    form of Simpson's rule), fourth-order locally, so a 0.1 km grid integrates the model to
    ~1e-9 relative, far below the 4-5 printed digits of the tables.
    """
    seg = np.empty(f.size - 1)
    seg[:-1] = h / 12.0 * (5.0 * f[:-2] + 8.0 * f[1:-1] - f[2:])
    seg[-1] = h / 12.0 * (-f[-3] + 8.0 * f[-2] + 5.0 * f[-1])
    out = np.empty(f.size)
    out[0] = 0.0
    np.cumsum(seg, out=out[1:])
    return out


def _species_integrand(
    i: int,
    z_km: np.ndarray,
    z_mid: float,
    g: np.ndarray,
    t: np.ndarray,
    dtdz_km: np.ndarray,
    k_eddy: np.ndarray,
    n_background: np.ndarray,
    m_mix: float | np.ndarray,
) -> np.ndarray:
    """-d ln(n_i T / T7) / dZ in 1/m for O, O2, Ar or He (diffusion plus flux term)."""
    d = _A_DIFF[i] / n_background * (t / 273.15) ** _B_DIFF[i]
    dtdz = dtdz_km / 1000.0
    f = (
        (g / (R_STAR * t))
        * (d / (d + k_eddy))
        * (_M_SPECIES[i] + m_mix * k_eddy / d + _ALPHA[i] * R_STAR * dtdz / g)
    )
    dz = z_km - _U_FLUX[i]
    flux_per_km = _Q_FLUX[i] * dz**2 * np.exp(-_W_FLUX[i] * dz**3)
    if i == 1 and z_mid < _Z_O_FLUX_TOP:
        du = _U2_O - z_km
        flux_per_km = flux_per_km + _Q2_O * du**2 * np.exp(-_W2_O * du**3)
    return f + flux_per_km / 1000.0


def _build_upper_grid() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the 86-1000 km model once.

    Returns ``(z_m, temperature_K, number_density_m3[6, n], mass_density_kg_m3)`` on a uniform
    0.1 km grid. Species are solved in the document's order because each one's diffusion
    coefficient only depends on species already known: N2 alone, O and O2 against N2, Ar and He
    against N2 + O + O2, and H against the sum of the other five.
    """
    n_nodes = int(round((_Z12 - _Z7) / _GRID_DZ_KM)) + 1
    z_km = _Z7 + _GRID_DZ_KM * np.arange(n_nodes)
    h_m = _GRID_DZ_KM * 1000.0
    bounds = [int(round((zb - _Z7) / _GRID_DZ_KM)) for zb in _SEGMENT_BOUNDS_KM]

    temp = np.empty(n_nodes)
    dens = np.zeros((6, n_nodes))
    # Running value of the exponent integral for N2, O, O2, Ar, He at the segment start.
    acc = np.zeros(5)
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        zs = z_km[lo : hi + 1]
        z_mid = 0.5 * (zs[0] + zs[-1])
        g = _gravity(zs)
        t, dtdz_km = _upper_temperature(zs, z_mid)
        k_eddy = _eddy_diffusion(zs, z_mid)
        m_mix = M0 if z_mid < _Z_MIX_TOP else _M_SPECIES[0]
        t_factor = _T7 / t

        # N2: hydrostatic with M0 (fully mixed) below 100 km and its own mass above.
        integral = acc[0] + _cumulative_integral(m_mix * g / (R_STAR * t), h_m)
        dens[0, lo : hi + 1] = _N7[0] * t_factor * np.exp(-integral)
        acc[0] = integral[-1]
        for i in range(1, 5):
            # Each minor species diffuses through a background gas: N2 for O and O2, the
            # N2 + O + O2 mixture for Ar and He. Above 100 km the molecular weight in the eddy
            # term is that background's (M_N2, resp. the mixture's number-weighted mean); below
            # 100 km it is M0 as for N2. This reading of the species equation reproduces the
            # document's number-density table (Table VIII) to ~0.03 % for all four species;
            # using M_N2 for Ar and He as well leaves them 0.35 % and 0.08 % low above 115 km,
            # using the mixture mean for O leaves it 0.17 % high.
            bg = dens[: (1 if i <= 2 else 3), lo : hi + 1]
            background = bg.sum(axis=0)
            m_bg = m_mix
            if i >= 3 and z_mid >= _Z_MIX_TOP:
                m_bg = (bg * _M_SPECIES[: bg.shape[0], None]).sum(axis=0) / background
            f = _species_integrand(i, zs, z_mid, g, t, dtdz_km, k_eddy, background, m_bg)
            integral = acc[i] + _cumulative_integral(f, h_m)
            dens[i, lo : hi + 1] = _N7[i] * t_factor * np.exp(-integral)
            acc[i] = integral[-1]
        temp[lo : hi + 1] = t

    # Hydrogen, 150-1000 km, anchored at n_H(500 km). Writing y = n_H (T/T11)^(1+a) e^tau with
    # tau = int_500^Z M_H g / (R* T) dZ, the diffusion equation with constant upward flux phi
    # becomes dy/dZ = -phi/D_H (T/T11)^(1+a) e^tau, integrated downwards from the anchor.
    k150, k500 = bounds[_SEGMENT_BOUNDS_KM.index(_Z_H_BOTTOM)], bounds[-2]
    zs = z_km[k150:]
    ts = temp[k150:]
    t11 = ts[k500 - k150]
    tau = _cumulative_integral(_M_SPECIES[5] * _gravity(zs) / (R_STAR * ts), h_m)
    tau -= tau[k500 - k150]
    n_others = dens[:5, k150:].sum(axis=0)
    d_h = _A_DIFF[5] / n_others * (ts / 273.15) ** _B_DIFF[5]
    expo = 1.0 + _ALPHA[5]
    source = _cumulative_integral(_PHI_H / d_h * (ts / t11) ** expo * np.exp(tau), h_m)
    source -= source[k500 - k150]
    # The document applies the escape flux only between 150 and 500 km; above the anchor H is
    # in plain diffusive equilibrium. (Keeping the flux above 500 km would put n_H 0.3 % below
    # Table VIII at 1000 km; without it the table is matched to ~0.02 %.)
    source[k500 - k150 :] = 0.0
    dens[5, k150:] = (_N_H_500 - source) * (t11 / ts) ** expo * np.exp(-tau)

    rho = (dens * _M_SPECIES[:, None]).sum(axis=0) / N_AVOGADRO
    return z_km * 1000.0, temp, dens, rho


_UP_Z_M, _UP_T, _UP_NUMBER_DENSITY, _UP_RHO = _build_upper_grid()
# The runtime grid: T linear, ln p and ln rho log-linear in altitude.
_UP_LNP = np.log(_UP_NUMBER_DENSITY.sum(axis=0) * K_BOLTZMANN * _UP_T)
_UP_LNRHO = np.log(_UP_RHO)
_UP_DZ_M = _GRID_DZ_KM * 1000.0
_UP_N = _UP_T.size
# Extrapolation above 1000 km: slopes of the last grid interval (-1 / scale height).
_UP_DLNP_TOP = (_UP_LNP[-1] - _UP_LNP[-2]) / _UP_DZ_M
_UP_DLNRHO_TOP = (_UP_LNRHO[-1] - _UP_LNRHO[-2]) / _UP_DZ_M
_UP_A_TOP = math.sqrt(GAMMA * math.exp(_UP_LNP[-1] - _UP_LNRHO[-1]))


# --------------------------------------------------------------------------------------------
# Compiled runtime.
# --------------------------------------------------------------------------------------------
@numba.njit(cache=True)
def _us76_lower(altitude_m: float) -> tuple[float, float, float, float]:
    """Layered part of the model, -5 km (extrapolated below) to 86 km."""
    # Geopotential altitude (eq. 18); the clamp only keeps absurd inputs away from z = -r0.
    z = max(altitude_m, -0.5 * R0)
    h = R0 * z / (R0 + z)
    b = 0
    for i in range(1, _H_BASE.size):
        if h >= _H_BASE[i]:
            b = i
    lapse = _LAPSE[b]
    dh = h - _H_BASE[b]
    t_m = _T_BASE[b] + lapse * dh
    if lapse == 0.0:
        p = _P_BASE[b] * math.exp(-_GMR * dh / _T_BASE[b])
    else:
        p = _P_BASE[b] * (_T_BASE[b] / t_m) ** (_GMR / lapse)
    rho = p * M0 / (R_STAR * t_m)
    a = math.sqrt(GAMMA * R_STAR * t_m / M0)
    t = t_m
    if z > _MW_RATIO_Z0_M:
        # Kinetic temperature T = T_M * M/M0, M/M0 linear between the tabulated entries.
        s = (z - _MW_RATIO_Z0_M) / _MW_RATIO_DZ_M
        j = min(int(s), _MW_RATIO.size - 2)
        f = s - j
        t = t_m * (_MW_RATIO[j] + f * (_MW_RATIO[j + 1] - _MW_RATIO[j]))
    return t, p, rho, a


@numba.njit(cache=True)
def _us76_upper(altitude_m: float) -> tuple[float, float, float, float]:
    """Grid interpolation of the integrated 86-1000 km model (extrapolated above)."""
    if altitude_m >= _US76_Z_TOP_M:
        dz = altitude_m - _US76_Z_TOP_M
        p = math.exp(_UP_LNP[_UP_N - 1] + _UP_DLNP_TOP * dz)
        rho = math.exp(_UP_LNRHO[_UP_N - 1] + _UP_DLNRHO_TOP * dz)
        return _UP_T[_UP_N - 1], p, rho, _UP_A_TOP
    s = (altitude_m - _US76_Z_86_M) / _UP_DZ_M
    i = min(int(s), _UP_N - 2)
    f = s - i
    t = _UP_T[i] + f * (_UP_T[i + 1] - _UP_T[i])
    lnp = _UP_LNP[i] + f * (_UP_LNP[i + 1] - _UP_LNP[i])
    lnrho = _UP_LNRHO[i] + f * (_UP_LNRHO[i + 1] - _UP_LNRHO[i])
    return t, math.exp(lnp), math.exp(lnrho), math.sqrt(GAMMA * math.exp(lnp - lnrho))


@numba.njit(cache=True)
def us76(altitude_m: float) -> tuple[float, float, float, float]:
    """U.S. Standard Atmosphere 1976 at a geometric altitude.

    Args:
        altitude_m: Geometric altitude above mean sea level [m]. Valid -5 km to 1000 km;
            outside that range the model is extrapolated (see the module docstring).

    Returns:
        ``(temperature_K, pressure_Pa, density_kg_m3, speed_of_sound_mps)``. The temperature is
        the kinetic temperature. Above 86 km the speed of sound is ``sqrt(1.4 p / rho)``, an
        extension: the 1976 standard does not define one there.
    """
    if altitude_m < _US76_Z_86_M:
        return _us76_lower(altitude_m)
    return _us76_upper(altitude_m)


@numba.njit(cache=True)
def exponential_atmosphere(
    altitude_m: float, density0_kg_m3: float, scale_height_m: float, temperature_K: float
) -> tuple[float, float, float, float]:
    """Isothermal exponential atmosphere ``rho = rho0 exp(-h / H)``.

    Args:
        altitude_m: Geometric altitude [m] (negative values give rho > rho0).
        density0_kg_m3: Density at zero altitude [kg/m^3].
        scale_height_m: Density scale height H [m], must be positive.
        temperature_K: Constant temperature [K] used for pressure and speed of sound.

    Returns:
        ``(temperature_K, pressure_Pa, density_kg_m3, speed_of_sound_mps)`` with
        ``p = rho R* T / M0`` and ``a = sqrt(1.4 R* T / M0)``.
    """
    if scale_height_m <= 0.0:
        raise ValueError("exponential_atmosphere: scale_height_m must be positive")
    rho = density0_kg_m3 * math.exp(-altitude_m / scale_height_m)
    p = rho * R_STAR * temperature_K / M0
    a = math.sqrt(GAMMA * R_STAR * temperature_K / M0)
    return temperature_K, p, rho, a


@numba.njit(cache=True)
def atmosphere_properties(
    kind: int,
    altitude_m: float,
    density0_kg_m3: float,
    scale_height_m: float,
    temperature_K: float,
) -> tuple[float, float, float, float]:
    """Dispatch to an atmosphere model by integer kind (usable inside other njit code).

    Args:
        kind: ``ATMOSPHERE_NONE``, ``ATMOSPHERE_US76`` or ``ATMOSPHERE_EXPONENTIAL``.
        altitude_m: Geometric altitude [m].
        density0_kg_m3: Exponential model only: density at zero altitude [kg/m^3].
        scale_height_m: Exponential model only: scale height [m].
        temperature_K: Exponential and NONE models: temperature [K].

    Returns:
        ``(temperature_K, pressure_Pa, density_kg_m3, speed_of_sound_mps)``. ``ATMOSPHERE_NONE``
        (vacuum) returns the given temperature, zero pressure and density, and the speed of
        sound of air at that temperature (so Mach numbers stay finite).
    """
    if kind == ATMOSPHERE_US76:
        return us76(altitude_m)
    if kind == ATMOSPHERE_EXPONENTIAL:
        return exponential_atmosphere(altitude_m, density0_kg_m3, scale_height_m, temperature_K)
    if kind == ATMOSPHERE_NONE:
        return temperature_K, 0.0, 0.0, math.sqrt(GAMMA * R_STAR * temperature_K / M0)
    raise ValueError("atmosphere_properties: unknown atmosphere kind")


# --------------------------------------------------------------------------------------------
# The record the equations of motion read.
# --------------------------------------------------------------------------------------------
ATMOSPHERE_CODES = {"none": ATMOSPHERE_NONE, "us76": ATMOSPHERE_US76,
                    "exponential": ATMOSPHERE_EXPONENTIAL}


class Atmosphere(NamedTuple):
    """The mission's atmosphere: model code and the exponential model's constants."""

    model: int  # ATMOSPHERE_*
    density0_kg_m3: float
    scale_height_m: float
    temperature_K: float
    # Density multiplier against geometric altitude: rows altitude (m), multiplier; held
    # constant beyond the ends (one column: the same everywhere). Dispersions draw it.
    density_scale: np.ndarray  # (2, n)


def compile_atmosphere(model: str, density0_kg_m3: float, scale_height_m: float,
                       temperature_K: float, density_scale: np.ndarray | None = None
                       ) -> Atmosphere:
    """Record of an atmosphere by model name (``us76``, ``exponential`` or ``none``);
    ``density_scale`` is the (2, n) multiplier profile (default: 1 everywhere)."""
    scale = np.array([[0.0], [1.0]]) if density_scale is None else density_scale
    return Atmosphere(ATMOSPHERE_CODES[model], float(density0_kg_m3), float(scale_height_m),
                      float(temperature_K), np.ascontiguousarray(scale, dtype=np.float64))


@numba.njit(cache=True, inline="always")
def air_at(atmosphere: Atmosphere, altitude_m: float) -> tuple[float, float, float, float]:
    """:func:`atmosphere_properties` of the mission's atmosphere at a geometric altitude,
    the density times the multiplier profile (pressure and temperature unchanged: a
    dispersed density is a different air mass at the same state, as range-reference
    atmosphere dispersions are given)."""
    temperature, pressure, density, sound = atmosphere_properties(
        atmosphere.model, altitude_m, atmosphere.density0_kg_m3, atmosphere.scale_height_m,
        atmosphere.temperature_K)
    scale = atmosphere.density_scale
    return temperature, pressure, density * interp_table(altitude_m, scale, 1, 0,
                                                         scale.shape[1]), sound

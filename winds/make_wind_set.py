"""Generate the synthetic wind profiles under ``winds/`` (deterministic, NumPy only).

Run from anywhere::

    python winds/make_wind_set.py            # (re)write every file
    python winds/make_wind_set.py --check    # exit 1 if any file on disk differs

Written files (see ``winds/README.md`` for the format and the provenance of every number):

* ``calm.csv`` - zero wind.
* ``design_cape_winter_95.csv`` and ``.yaml`` - the stressing design profile: the [R] default
  shape of ``/work/shared/notes/guidance_physics.md`` section 5 with the 11-12 km layer
  steepened to a 25 m/s build-up and a NASA-HDBK-1001 (eq. 2.69) 1-cosine gust on the core.
* ``cape_winter_set/profile_NN.csv`` - ``N_PROFILES`` varied winter profiles for Monte Carlo
  dispersions, drawn from ``numpy.random.default_rng(SEED)``.

Wind convention (DESIGN.md 2.1): ``direction_deg`` is where the wind blows FROM, clockwise
from north; the air moves toward ``direction + 180 deg``, so the air-velocity components are
``north = -V cos(dir)`` and ``east = -V sin(dir)``. Shear is always measured on the vector
(north, east) wind, as the loader interpolates components.

Reproducibility: only ``Generator.random`` (uniform doubles from PCG64) is used - the
shuffle is written out and normal quantiles are found by bisection on ``math.erf`` - because
uniform doubles are the part of NumPy's random stream least likely to change between NumPy
versions. The committed files, not the script, are the reference; ``--check`` tells whether
a regeneration still matches them byte for byte.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SEED = 1001  # the set's seed (a nod to NASA-HDBK-1001); change it and every profile changes
N_PROFILES = 16
TOP_M = 30_000.0
SET_GRID_M = 100.0  # wind-set base grid
DESIGN_GRID_M = 50.0  # design-profile base grid (DESIGN.md 5: 25-50 m)
GUST_GRID_M = 25.0  # grid near a gust
RAMP_GRID_M = 5.0  # extra knots inside the 30 m gust ramps so the 1-cosine shape is resolved
GUST_MARGIN_M = 500.0  # half-width of the 25 m region beyond the gust ends (wind set)
GUST_AMPLITUDE_MPS = 9.0  # NASA-HDBK-1001 discrete gust amplitude (notes section 5)
GUST_RAMP_M = 30.0  # gust ramp length d (notes section 5)
SHEAR_LIMIT = 30.0  # m/s per km: "30 m/s per km is severe" (notes section 5, DESIGN.md 5)
FINE_M = 10.0  # grid for evaluating shear of the analytic background

# Design profile: [R] default table of guidance_physics.md section 5 (km -> m/s), with the
# 10 and 11 km nodes lowered (62 -> 49, 70 -> 50) to apply the "steepen 11-12 km to
# 25 m/s per km" option while keeping the speed monotone below the core.
DESIGN_NODES_KM_MPS: tuple[tuple[float, float], ...] = (
    (0.0, 5.0), (1.0, 10.0), (2.0, 15.0), (4.0, 24.0), (6.0, 35.0), (8.0, 48.0),
    (10.0, 49.0), (11.0, 50.0), (12.0, 75.0), (13.0, 75.0), (14.0, 70.0), (16.0, 50.0),
    (18.0, 35.0), (20.0, 25.0), (25.0, 20.0), (30.0, 25.0),
)  # fmt: skip
DESIGN_DIRECTION_DEG = 270.0  # westerly (notes section 5)
DESIGN_GUST_PLATEAU_M = 200.0  # plateau H (notes: 100-300 m typical)
DESIGN_GUST_CENTRE_M = 12_130.0  # on top of the 11-12 km build-up (most stressing)
DESIGN_CORE_M = (12_000.0, 13_000.0)  # 25 m grid over the whole core

CSV_HEADER = "altitude_m,speed_mps,direction_deg"
UNITS_LINES = (
    "# Units: altitude_m = m (geodetic altitude, as used by the simulator); speed_mps = m/s;",
    "#   direction_deg = deg clockwise from north that the wind blows FROM, in [0, 360).",
)

Profile = tuple[np.ndarray, np.ndarray, np.ndarray]  # altitude (m), speed (m/s), direction (deg)


# --------------------------------------------------------------------------- shared helpers


def smoothstep(x: np.ndarray | float) -> np.ndarray:
    """Cubic 0-to-1 blend ``3x^2 - 2x^3`` of ``x`` clipped to [0, 1] (zero end slopes)."""
    t = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def gust_speed(z: np.ndarray, start_m: float, plateau_m: float) -> np.ndarray:
    """NASA-HDBK-1001 eq. 2.69 discrete gust (m/s) at altitudes ``z`` (m).

    Ramp up ``(A/2)[1 - cos(pi (z - z0)/d)]`` over ``d``, plateau ``A`` over ``H``, ramp down
    ``(A/2)[1 + cos(pi (z - z0 - d - H)/d)]`` over ``d`` (the form MAPLEAF's CustomSineGust
    evaluates), zero elsewhere; ``A = GUST_AMPLITUDE_MPS``, ``d = GUST_RAMP_M``.
    """
    a, d = GUST_AMPLITUDE_MPS, GUST_RAMP_M
    s = np.asarray(z, dtype=float) - start_m
    w = np.zeros_like(s)
    up = (s >= 0.0) & (s < d)
    top = (s >= d) & (s < d + plateau_m)
    down = (s >= d + plateau_m) & (s < 2.0 * d + plateau_m)
    w[up] = 0.5 * a * (1.0 - np.cos(np.pi * s[up] / d))
    w[top] = a
    w[down] = 0.5 * a * (1.0 + np.cos(np.pi * (s[down] - d - plateau_m) / d))
    return w


def gust_ramp_knots(start_m: float, plateau_m: float) -> np.ndarray:
    """Altitudes (m) every ``RAMP_GRID_M`` across both ramps of a gust, ends included."""
    n = round(GUST_RAMP_M / RAMP_GRID_M)
    ramp = np.linspace(0.0, GUST_RAMP_M, n + 1)
    return np.concatenate([start_m + ramp, start_m + GUST_RAMP_M + plateau_m + ramp])


def make_grid(step_m: float, refine: Sequence[tuple[float, float, float]] = (),
              knots: np.ndarray | None = None) -> np.ndarray:
    """0..TOP_M every ``step_m``, plus ``(lo, hi, step)`` refinements and extra ``knots``."""
    parts = [np.arange(0.0, TOP_M + 0.5 * step_m, step_m)]
    for lo, hi, step in refine:
        parts.append(np.arange(lo, hi + 0.5 * step, step))
    if knots is not None:
        parts.append(np.asarray(knots, dtype=float))
    z = np.round(np.concatenate(parts), 6)
    return np.unique(z[(z >= 0.0) & (z <= TOP_M)])


def to_components(speed: np.ndarray, direction_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Air-velocity (north, east) in m/s from speed and meteorological FROM direction."""
    rad = np.radians(direction_deg)
    return -speed * np.cos(rad), -speed * np.sin(rad)


def from_components(north: np.ndarray, east: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and meteorological FROM direction (deg, [0, 360)) from (north, east)."""
    speed = np.hypot(north, east)
    direction = np.mod(np.degrees(np.arctan2(-east, -north)), 360.0)
    return speed, direction


def max_local_shear(z: np.ndarray, north: np.ndarray, east: np.ndarray) -> tuple[float, float]:
    """Largest point-to-point vector shear (m/s per km) and the mid-altitude (m) where it is."""
    rate = np.hypot(np.diff(north), np.diff(east)) / np.diff(z) * 1000.0
    i = int(np.argmax(rate))
    return float(rate[i]), float(0.5 * (z[i] + z[i + 1]))


def max_layer_shear(z: np.ndarray, north: np.ndarray, east: np.ndarray,
                    layer_m: float = 1000.0) -> tuple[float, float]:
    """Largest vector wind change across any ``layer_m`` layer (m/s per km) and its base (m).

    The profile is resampled every ``FINE_M`` with the loader's linear interpolation.
    """
    zf = np.arange(0.0, z[-1] - layer_m + 0.5 * FINE_M, FINE_M)
    n0, e0 = np.interp(zf, z, north), np.interp(zf, z, east)
    n1, e1 = np.interp(zf + layer_m, z, north), np.interp(zf + layer_m, z, east)
    change = np.hypot(n1 - n0, e1 - e0) * (1000.0 / layer_m)
    i = int(np.argmax(change))
    return float(change[i]), float(zf[i])


def format_csv(comments: Sequence[str], profile: Profile) -> str:
    """CSV text: ``#`` comment lines, the header row, then one row per altitude."""
    z, speed, direction = profile
    lines = [c if c.startswith("#") else f"# {c}" for c in comments]
    lines.append(CSV_HEADER)
    for zi, vi, di in zip(z, speed, direction, strict=True):
        lines.append(f"{zi:.1f},{vi:.3f},{_direction_text(di)}")
    return "\n".join(lines) + "\n"


def _direction_text(direction_deg: float) -> str:
    """Direction with two decimals, wrapped so that rounding never prints 360.00."""
    text = f"{direction_deg:.2f}"
    return "0.00" if text in ("360.00", "-0.00") else text


def profile_stats(profile: Profile) -> dict[str, float]:
    """Maximum speed and its altitude, largest local and 1 km layer vector shear."""
    z, speed, direction = profile
    north, east = to_components(speed, direction)
    i = int(np.argmax(speed))
    local, local_at = max_local_shear(z, north, east)
    layer, layer_at = max_layer_shear(z, north, east)
    return {"max_speed": float(speed[i]), "max_speed_alt": float(z[i]), "local_shear": local,
            "local_shear_alt": local_at, "layer_shear": layer, "layer_shear_base": layer_at}


# --------------------------------------------------------------------------- design profile


def design_gust_start() -> float:
    """Altitude (m) where the design gust's ramp up begins (gust centred on the core)."""
    return DESIGN_GUST_CENTRE_M - GUST_RAMP_M - 0.5 * DESIGN_GUST_PLATEAU_M


def design_background(z: np.ndarray) -> np.ndarray:
    """Design speed without the gust: the node table interpolated linearly (m/s)."""
    nodes = np.array(DESIGN_NODES_KM_MPS)
    return np.interp(z, nodes[:, 0] * 1000.0, nodes[:, 1])


def design_profile(z: np.ndarray) -> Profile:
    """The design profile (speed = linear node table + gust, direction 270 deg) at ``z``."""
    speed = design_background(z) + gust_speed(z, design_gust_start(), DESIGN_GUST_PLATEAU_M)
    return z, speed, np.full_like(z, DESIGN_DIRECTION_DEG)


def design_csv_grid() -> np.ndarray:
    """50 m grid, 25 m over the 12-13 km core, 5 m inside the gust ramps."""
    lo, hi = DESIGN_CORE_M
    knots = gust_ramp_knots(design_gust_start(), DESIGN_GUST_PLATEAU_M)
    return make_grid(DESIGN_GRID_M, [(lo, hi, GUST_GRID_M)], knots)


def design_yaml_grid() -> np.ndarray:
    """The 16 nodes plus the gust knots: the breakpoints of the CSV's piecewise-linear shape."""
    nodes = np.array(DESIGN_NODES_KM_MPS)[:, 0] * 1000.0
    start = design_gust_start()
    knots = gust_ramp_knots(start, DESIGN_GUST_PLATEAU_M)
    return np.unique(np.concatenate([nodes, knots]))


def design_description_lines() -> list[str]:
    """Plain-text description shared by the CSV header and the YAML ``description``."""
    nodes = [f"{k:g}:{v:g}" for k, v in DESIGN_NODES_KM_MPS]
    start = design_gust_start()
    end = start + 2 * GUST_RAMP_M + DESIGN_GUST_PLATEAU_M
    return [
        "Synthetic stressing design wind, Cape Canaveral winter, 95 % class: a design SHAPE,",
        "not a measured or NASA-tabulated profile.",
        "Speed table (km:m/s) = the [R] default of guidance_physics.md section 5 with the",
        "10 and 11 km nodes lowered (62->49, 70->50) so that the 11-12 km layer holds a",
        "25 m/s per km build-up to the core:",
        "  " + ", ".join(nodes[:8]) + ",",
        "  " + ", ".join(nodes[8:]) + ".",
        "Interpolated LINEARLY between nodes (PCHIP would push the local 11-12 km shear to",
        "~37 m/s per km). Direction 270 deg (from the west) at all altitudes.",
        f"Gust: NASA-HDBK-1001 eq. 2.69 1-cosine, A = {GUST_AMPLITUDE_MPS:g} m/s, ramps "
        f"d = {GUST_RAMP_M:g} m, plateau H = {DESIGN_GUST_PLATEAU_M:g} m,",
        f"from {start:.0f} to {end:.0f} m (starting at the top of the 11-12 km build-up, where",
        "it adds to the shear-induced angle of attack: the most stressing placement),",
        "added to the speed.",
        "Generated by winds/make_wind_set.py; provenance in winds/README.md.",
    ]


def design_files() -> dict[str, str]:
    """Text of ``design_cape_winter_95.csv`` and ``.yaml`` keyed by file name."""
    csv_profile = design_profile(design_csv_grid())
    stats = profile_stats(csv_profile)
    z_csv = csv_profile[0]
    bg_shear, bg_at = max_local_shear(z_csv, *to_components(
        design_background(z_csv), np.full_like(z_csv, DESIGN_DIRECTION_DEG)))
    comments = ["# launchtool wind profile: design_cape_winter_95"]
    comments += [f"# {line}" for line in design_description_lines()]
    comments += [
        "# Grid: 50 m, 25 m over 12000-13000 m, 5 m inside the 30 m gust ramps.",
        f"# Result: max speed {stats['max_speed']:.2f} m/s from {stats['max_speed_alt']:.0f} m;",
        f"#   max shear without the gust {bg_shear:.2f} m/s per km at {bg_at:.0f} m;",
        f"#   max 1 km layer vector change {stats['layer_shear']:.2f} m/s per km (layer base "
        f"{stats['layer_shear_base']:.0f} m, includes the gust).",
        *UNITS_LINES,
    ]
    z, speed, direction = design_profile(design_yaml_grid())
    yaml_lines = ["# launchtool wind profile (YAML form of design_cape_winter_95.csv)",
                  "description: >-"]
    yaml_lines += [f"  {line}" for line in design_description_lines()]
    yaml_lines += [
        "  This YAML lists only the breakpoints (the 16 table nodes and the gust-ramp knots);",
        "  with the loader's linear interpolation it is the same profile as the CSV.",
        "  Units: altitude_m in m, speed_mps in m/s, direction_deg in deg FROM, clockwise",
        "  from north.",
        "profile:",
    ]
    for zi, vi, di in zip(z, speed, direction, strict=True):
        yaml_lines.append(f"  - {{altitude_m: {zi:.1f}, speed_mps: {vi:.3f}, "
                          f"direction_deg: {_direction_text(di)}}}")
    return {
        "design_cape_winter_95.csv": format_csv(comments, csv_profile),
        "design_cape_winter_95.yaml": "\n".join(yaml_lines) + "\n",
    }


def calm_file() -> str:
    """Text of ``calm.csv``: zero wind from 0 to 30 km."""
    comments = [
        "# launchtool wind profile: calm (no wind at any altitude).",
        "# Direction is meaningless at zero speed and is written as 0.",
        *UNITS_LINES,
    ]
    zeros = np.zeros(2)
    return format_csv(comments, (np.array([0.0, TOP_M]), zeros, zeros))


# --------------------------------------------------------------------------- wind set


@dataclass(frozen=True)
class SetParams:
    """Generating parameters of one wind-set profile (altitudes m, speeds m/s, angles deg)."""

    kind: str  # "nominal", "shear" (strong shear under the core) or "gust"
    v_surface: float  # speed at 0 m
    bl_gain: float  # boundary-layer growth: speed -> v_surface (1 + bl_gain) above ~1 km
    z_jet: float  # jet-core altitude
    v_peak: float  # background speed at the core
    sigma_below: float  # Gaussian half-width of the jet below the core
    sigma_above: float  # Gaussian half-width of the jet above the core
    v_strat20: float  # stratospheric background at 20 km
    v_strat30: float  # stratospheric background at 30 km
    dir_jet: float  # direction at the core
    dir_low: float  # direction offset at the surface (negative: veering with height)
    dir_high: float  # direction offset at 30 km
    pert_amp: tuple[float, ...]  # small-scale structure: amplitudes (north modes, then east)
    pert_wavelength: tuple[float, ...]  # wavelengths of those modes
    pert_phase: tuple[float, ...]  # phases (rad)
    gust_plateau: float  # gust plateau H (0: no gust); the gust is centred on z_jet

    @property
    def gust_start(self) -> float:
        """Altitude where the gust's ramp up begins."""
        return self.z_jet - GUST_RAMP_M - 0.5 * self.gust_plateau


KINDS = ("nominal", "shear", "gust")  # profile i has kind KINDS[i % 3]
N_MODES = 3  # small-scale modes per component


V_PEAK_MEAN, V_PEAK_SD = 42.0, 15.0  # nominal/gust peak: normal truncated to [25, 80] m/s
V_PEAK_RANGE = (25.0, 80.0)
V_PEAK_SHEAR = (55.0, 80.0)  # shear profiles: uniform (strong shear needs a strong jet)
Z_JET_RANGE = (9000.0, 14000.0)
LOW_LEVEL_MAX = 12.0  # m/s: largest background speed accepted in the lowest 1000 m


def _uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """One uniform draw in [lo, hi)."""
    return lo + (hi - lo) * float(rng.random())


def _normal_cdf(x: float) -> float:
    """Standard normal cumulative distribution."""
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def _truncated_normal(q: float, mean: float, sd: float, lo: float, hi: float) -> float:
    """Quantile ``q`` in [0, 1] of a normal(mean, sd) truncated to [lo, hi] (by bisection)."""
    p_lo, p_hi = _normal_cdf((lo - mean) / sd), _normal_cdf((hi - mean) / sd)
    target = p_lo + q * (p_hi - p_lo)
    a, b = lo, hi
    for _ in range(60):
        mid = 0.5 * (a + b)
        if _normal_cdf((mid - mean) / sd) < target:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


def stratified(rng: np.random.Generator, n: int) -> list[float]:
    """``n`` numbers in [0, 1), one in each of the ``n`` equal strata, in shuffled order.

    A Latin-hypercube draw for one variable: with only a few profiles per kind, plain random
    draws can cluster (seed 1001 would put all five shear profiles at 56-60 m/s). The
    Fisher-Yates shuffle is written out so that only ``Generator.random`` is used.
    """
    order = list(range(n))
    for i in range(n - 1, 0, -1):
        j = int(rng.random() * (i + 1))
        order[i], order[j] = order[j], order[i]
    return [(k + float(rng.random())) / n for k in order]


def draw_params(rng: np.random.Generator, kind: str, q_peak: float, q_jet: float) -> SetParams:
    """Draw one profile's parameters; ``q_peak``/``q_jet`` are its stratified quantiles.

    Ranges (documented in winds/README.md): surface 2-10 m/s, boundary-layer gain 0.05-0.25,
    core 9-14 km, peak speed as above, jet half-widths 2-4.5 km below (shear kind: set from a
    22-28 m/s per km target) and 1.8-3.5 km above, stratosphere 3-15 m/s at 20 km and
    5-20 m/s at 30 km, core direction 245-295 deg, offsets -50..+20 deg at the surface and
    -25..+25 deg at 30 km, three small modes per component, gust plateau 100-300 m.
    """
    v_surface = _uniform(rng, 2.0, 10.0)
    bl_gain = _uniform(rng, 0.05, 0.25)
    z_jet = round(Z_JET_RANGE[0] + q_jet * (Z_JET_RANGE[1] - Z_JET_RANGE[0]), -1)
    if kind == "shear":
        v_peak = V_PEAK_SHEAR[0] + q_peak * (V_PEAK_SHEAR[1] - V_PEAK_SHEAR[0])
        target = _uniform(rng, 22.0, 28.0)  # m/s per km under the core
        amplitude = v_peak - v_surface * (1.0 + bl_gain)
        # the steepest slope of a Gaussian of height J and half-width s is J / (s sqrt(e))
        sigma_below = max(1000.0, 1000.0 * 0.6065 * amplitude / target)
    else:  # mean 42, sd 15: 95th percentile ~67 m/s, inside the 60-75 m/s winter envelope
        v_peak = _truncated_normal(q_peak, V_PEAK_MEAN, V_PEAK_SD, *V_PEAK_RANGE)
        sigma_below = _uniform(rng, 2000.0, 4500.0)
    sigma_above = _uniform(rng, 1800.0, 3500.0)
    v_strat20 = _uniform(rng, 3.0, 15.0)
    v_strat30 = _uniform(rng, 5.0, 20.0)
    dir_jet = _uniform(rng, 245.0, 295.0)
    dir_low = _uniform(rng, -50.0, 20.0)
    dir_high = _uniform(rng, -25.0, 25.0)
    amp = tuple(_uniform(rng, 0.2, 0.8) for _ in range(2 * N_MODES))
    wavelength = tuple(round(_uniform(rng, 1500.0, 6000.0), -1) for _ in range(2 * N_MODES))
    phase = tuple(_uniform(rng, 0.0, 2.0 * math.pi) for _ in range(2 * N_MODES))
    plateau = round(_uniform(rng, 100.0, 300.0), -1) if kind == "gust" else 0.0
    return SetParams(kind, v_surface, bl_gain, z_jet, v_peak, sigma_below, sigma_above,
                     v_strat20, v_strat30, dir_jet, dir_low, dir_high, amp, wavelength, phase,
                     plateau)


def _background_speed(p: SetParams, z: np.ndarray) -> np.ndarray:
    """Speed (m/s) without the jet: boundary layer below, stratosphere blended in over 12-20 km."""
    v_bl = p.v_surface * (1.0 + p.bl_gain * (1.0 - np.exp(-z / 300.0)))
    v_strat = p.v_strat20 + (p.v_strat30 - p.v_strat20) * np.clip((z - 20000.0) / 10000.0, 0, 1)
    blend = smoothstep((z - 12000.0) / 8000.0)
    return (1.0 - blend) * v_bl + blend * v_strat


def set_background(p: SetParams, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Background (no gust) air velocity (north, east) in m/s at altitudes ``z`` (m).

    Speed = base (boundary layer / stratosphere) + an asymmetric Gaussian jet that brings the
    speed to ``v_peak`` at ``z_jet``; direction turns smoothly from ``dir_jet + dir_low`` at the
    surface to ``dir_jet`` at the core and ``dir_jet + dir_high`` at 30 km; then a few small
    sinusoidal modes are added to each component.
    """
    v_bg = _background_speed(p, z)
    v_base_core = float(_background_speed(p, np.array([p.z_jet]))[0])
    sigma = np.where(z < p.z_jet, p.sigma_below, p.sigma_above)
    jet = (p.v_peak - v_base_core) * np.exp(-0.5 * ((z - p.z_jet) / sigma) ** 2)
    speed = v_bg + jet

    rise = smoothstep(z / p.z_jet)
    aloft = smoothstep((z - p.z_jet) / (TOP_M - p.z_jet))
    direction = p.dir_jet + p.dir_low * (1.0 - rise) + p.dir_high * aloft
    north, east = to_components(speed, direction)

    taper = 1.0 - np.exp(-z / 1500.0)  # keeps the surface wind at v_surface
    for k in range(2 * N_MODES):
        wave = p.pert_amp[k] * np.sin(2.0 * np.pi * z / p.pert_wavelength[k] + p.pert_phase[k])
        if k < N_MODES:
            north = north + taper * wave
        else:
            east = east + taper * wave
    return north, east


def set_profile(p: SetParams, z: np.ndarray) -> Profile:
    """Speed and direction at ``z``: background plus (for gust profiles) the 1-cosine gust."""
    north, east = set_background(p, z)
    speed, direction = from_components(north, east)
    if p.gust_plateau > 0.0:
        speed = speed + gust_speed(z, p.gust_start, p.gust_plateau)
    return z, speed, direction


def set_grid(p: SetParams) -> np.ndarray:
    """100 m grid; around a gust 25 m within ``GUST_MARGIN_M`` and 5 m inside the ramps."""
    if p.gust_plateau <= 0.0:
        return make_grid(SET_GRID_M)
    start = p.gust_start
    end = start + 2.0 * GUST_RAMP_M + p.gust_plateau
    lo = GUST_GRID_M * math.floor((start - GUST_MARGIN_M) / GUST_GRID_M)
    hi = GUST_GRID_M * math.ceil((end + GUST_MARGIN_M) / GUST_GRID_M)
    return make_grid(SET_GRID_M, [(lo, hi, GUST_GRID_M)], gust_ramp_knots(start, p.gust_plateau))


def accept(p: SetParams) -> bool:
    """Plausibility checks; a rejected draw is redrawn (deterministically, same stream)."""
    zf = np.arange(0.0, TOP_M + 0.5 * FINE_M, FINE_M)
    north, east = set_background(p, zf)
    if max_local_shear(zf, north, east)[0] > SHEAR_LIMIT:
        return False
    speed = np.hypot(north, east)
    if speed[zf <= 1000.0].max() > LOW_LEVEL_MAX:  # low-level winds stay light
        return False
    z, v, d = set_profile(p, set_grid(p))
    n, e = to_components(v, d)
    return max_layer_shear(z, n, e)[0] <= SHEAR_LIMIT  # the gust included


def set_comments(index: int, p: SetParams, profile: Profile) -> list[str]:
    """Header comment lines of one wind-set profile: what, how, parameters, results."""
    z = np.arange(0.0, TOP_M + 0.5 * FINE_M, FINE_M)
    bg_shear, bg_at = max_local_shear(z, *set_background(p, z))
    s = profile_stats(profile)

    def fmt(values: tuple[float, ...], spec: str) -> str:
        return " ".join(format(v, spec) for v in values)

    lines = [
        f"# launchtool wind profile: cape_winter_set/profile_{index:02d}",
        "# Synthetic winter Cape Canaveral-like profile for Monte Carlo dispersions; a plausible",
        "# SHAPE, not a measured or NASA-tabulated profile.",
        f"# Generated by winds/make_wind_set.py: seed {SEED}, profile {index} of {N_PROFILES}, "
        f"kind {p.kind}.",
        "# Model and parameter ranges: winds/README.md.",
        f"# Surface: {p.v_surface:.2f} m/s, boundary-layer gain {p.bl_gain:.3f} (e-fold 300 m).",
        f"# Jet: core {p.z_jet:.0f} m, peak {p.v_peak:.2f} m/s, Gaussian sigma below "
        f"{p.sigma_below:.0f} m, above {p.sigma_above:.0f} m.",
        f"# Stratosphere background: {p.v_strat20:.2f} m/s at 20 km, {p.v_strat30:.2f} m/s at "
        "30 km (blended in over 12-20 km).",
        f"# Direction: {p.dir_jet:.2f} deg at the core, offset {p.dir_low:+.2f} deg at 0 m, "
        f"{p.dir_high:+.2f} deg at 30 km.",
        "# Small-scale modes a sin(2 pi z / L + phi), tapered by 1 - exp(-z / 1500 m):",
        f"#   north a {fmt(p.pert_amp[:N_MODES], '.3f')} m/s, L "
        f"{fmt(p.pert_wavelength[:N_MODES], '.0f')} m, phi {fmt(p.pert_phase[:N_MODES], '.3f')};",
        f"#   east  a {fmt(p.pert_amp[N_MODES:], '.3f')} m/s, L "
        f"{fmt(p.pert_wavelength[N_MODES:], '.0f')} m, phi {fmt(p.pert_phase[N_MODES:], '.3f')}.",
    ]
    if p.gust_plateau > 0.0:
        end = p.gust_start + 2 * GUST_RAMP_M + p.gust_plateau
        lines += [
            f"# Gust: NASA-HDBK-1001 1-cosine, A {GUST_AMPLITUDE_MPS:g} m/s, ramps {GUST_RAMP_M:g}"
            f" m, plateau {p.gust_plateau:.0f} m, {p.gust_start:.0f}-{end:.0f} m;",
            "#   centred on the core, added to the speed along the local wind.",
            "# Grid: 100 m; 25 m within 500 m of the gust, 5 m inside its ramps.",
        ]
    else:
        lines.append("# Gust: none. Grid: 100 m.")
    lines += [
        f"# Result: max speed {s['max_speed']:.2f} m/s at {s['max_speed_alt']:.0f} m;",
        f"#   max background vector shear {bg_shear:.2f} m/s per km at {bg_at:.0f} m;",
        f"#   max 1 km layer vector change {s['layer_shear']:.2f} m/s per km (base "
        f"{s['layer_shear_base']:.0f} m).",
        *UNITS_LINES,
    ]
    return lines


def wind_set_files() -> dict[str, str]:
    """Text of every ``cape_winter_set/profile_NN.csv`` keyed by relative path."""
    rng = np.random.default_rng(SEED)
    kinds = [KINDS[i % len(KINDS)] for i in range(N_PROFILES)]
    q_jet = stratified(rng, N_PROFILES)
    q_peak = [0.0] * N_PROFILES
    for kind in KINDS:  # peak speed stratified within each kind
        members = [i for i, k in enumerate(kinds) if k == kind]
        for i, q in zip(members, stratified(rng, len(members)), strict=True):
            q_peak[i] = q
    files: dict[str, str] = {}
    profiles: list[Profile] = []
    for index in range(1, N_PROFILES + 1):
        kind = kinds[index - 1]
        for _ in range(1000):  # redraw the other parameters until plausible
            params = draw_params(rng, kind, q_peak[index - 1], q_jet[index - 1])
            if accept(params):
                break
        else:  # pragma: no cover - the ranges above accept most draws
            raise RuntimeError(f"profile {index}: no acceptable draw in 1000 tries")
        profile = set_profile(params, set_grid(params))
        profiles.append(profile)
        name = f"cape_winter_set/profile_{index:02d}.csv"
        files[name] = format_csv(set_comments(index, params, profile), profile)
    files["cape_winter_mean.csv"] = mean_file(profiles)
    return files


def mean_file(profiles: list[Profile]) -> str:
    """The set's mean wind (north and east components averaged on a 100 m grid): the
    planning wind the set disperses around (missions' ``dispersions.plan_wind``)."""
    z = np.arange(0.0, TOP_M + 0.5 * 100.0, 100.0)
    north = np.zeros_like(z)
    east = np.zeros_like(z)
    for altitude, speed, direction in profiles:
        n, e = to_components(speed, direction)  # components first: no direction wrap
        north += np.interp(z, altitude, n) / len(profiles)
        east += np.interp(z, altitude, e) / len(profiles)
    speed, direction = from_components(north, east)
    profile = (z, speed, direction)
    s = profile_stats(profile)
    comments = [
        "# launchtool wind profile: cape_winter_mean",
        f"# Mean of the {len(profiles)} cape_winter_set profiles (vector mean of the north and "
        "east components",
        "# on a 100 m grid): the planning wind the set disperses around. Synthetic, like the "
        "set.",
        f"# Generated by winds/make_wind_set.py (seed {SEED}). Max speed {s['max_speed']:.2f} "
        f"m/s at {s['max_speed_alt']:.0f} m.",
        *UNITS_LINES,
    ]
    return format_csv(comments, profile)


# --------------------------------------------------------------------------- command line


def all_files() -> dict[str, str]:
    """Every generated file's text keyed by its path relative to ``winds/``."""
    files = {"calm.csv": calm_file()}
    files.update(design_files())
    files.update(wind_set_files())
    return files


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the generated files; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outdir", type=Path, default=Path(__file__).resolve().parent,
                        help="directory to write into (default: the winds/ folder)")
    parser.add_argument("--check", action="store_true",
                        help="compare with the files on disk instead of writing")
    args = parser.parse_args(argv)
    stale = []
    for rel, text in all_files().items():
        path = args.outdir / rel
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(rel)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    if stale:
        print("differs from the generator: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

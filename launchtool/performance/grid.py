"""The sweep's grid: the ``--altitude-km`` and ``--inclination-deg`` options, and the launch
azimuth an inclination asks of a site.

An inclination below the site's latitude cannot be flown from it (the orbit's plane holds
the site); at the latitude the flight goes due east in inertial space, and above it the
launch azimuth follows from spherical trigonometry with the Earth's rotation taken out
(:func:`launch_azimuth_deg`). The optimiser then corrects the azimuth to the inclination
exactly: the azimuth is a variable of every point, the inclination an equality.
"""

from __future__ import annotations

import math
import re

from launchtool.errors import InputError

MAX_POINTS = 400  # orbits a sweep may hold: an hour or more of solves already
_RANGE = re.compile(r"^\s*([0-9.eE+-]+)\s*:\s*([0-9.eE+-]+)\s*:\s*([0-9.eE+-]+)\s*$")


def _number(text: str, option: str, whole: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(None, option, f"{text.strip()!r} is not a number (in {whole!r})"
                         ) from None
    if not math.isfinite(value):
        raise InputError(None, option, f"{text.strip()!r} is not a finite number")
    return value


def parse_values(text: str, option: str) -> tuple[float, ...]:
    """``START:STOP:STEP`` (both ends included when the step lands on STOP) or a comma
    list; each value once, in increasing order."""
    found = _RANGE.match(text)
    if found:
        start, stop, step = (_number(part, option, text) for part in found.groups())
        if step <= 0 or stop < start:
            raise InputError(None, option, f"START:STOP:STEP needs STOP >= START and STEP > "
                             f"0, got {text!r}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_POINTS:
            raise InputError(None, option, f"{text!r} gives {count} values, more than "
                             f"{MAX_POINTS}")
        values = [start + k * step for k in range(count)]
    else:
        values = [_number(part, option, text) for part in text.split(",") if part.strip()]
        if not values:
            raise InputError(None, option, f"give START:STOP:STEP or a list A,B,C, got "
                             f"{text!r}")
    unique = sorted({round(v, 9) for v in values})
    if len(unique) != len(values):
        raise InputError(None, option, f"a value is given twice in {text!r}")
    return tuple(unique)


def parse_altitudes_km(text: str) -> tuple[float, ...]:
    """``--altitude-km``: circular-orbit altitudes, each within 80-40000 km."""
    values = parse_values(text, "--altitude-km")
    for value in values:
        if not 80.0 <= value <= 40000.0:
            raise InputError(None, "--altitude-km", f"{value:g} km is not an orbit altitude "
                             "this tool flies to (80-40000 km)")
    return values


def parse_inclinations_deg(text: str, latitude_deg: float, source: str) -> tuple[float, ...]:
    """``--inclination-deg``: each between the site's latitude (``source`` names the mission
    file it is read from) and 180 deg."""
    values = parse_values(text, "--inclination-deg")
    least = abs(latitude_deg)
    for value in values:
        if not least <= value <= 180.0 - least:
            raise InputError(None, "--inclination-deg", f"{value:g} deg cannot be flown from "
                             f"latitude {latitude_deg:g} deg ({source}): give inclinations "
                             f"from {least:g} to {180.0 - least:g} deg")
    return values


def launch_azimuth_deg(inclination_deg: float, latitude_deg: float, orbit_speed_mps: float,
                       site_speed_mps: float) -> float:
    """The launch azimuth (deg from north, the north-going solution) whose inertial flight
    path reaches ``inclination_deg``: the inertial azimuth ``sin A_i = cos i / cos lat``,
    the site's eastward speed ``site_speed_mps`` taken out of an orbit speed
    ``orbit_speed_mps``."""
    ratio = math.cos(math.radians(inclination_deg)) / math.cos(math.radians(latitude_deg))
    inertial = math.asin(max(-1.0, min(1.0, ratio)))
    east = orbit_speed_mps * math.sin(inertial) - site_speed_mps
    north = orbit_speed_mps * math.cos(inertial)
    return math.degrees(math.atan2(east, north))

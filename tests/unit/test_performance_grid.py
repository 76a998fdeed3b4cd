"""The performance sweep's grid: the options, the launch azimuth's estimate, the order a
line is swept in (known answers, no flight)."""

from __future__ import annotations

import math

import pytest

from launchtool.errors import InputError
from launchtool.performance.grid import (
    launch_azimuth_deg,
    parse_altitudes_km,
    parse_inclinations_deg,
    parse_values,
)
from launchtool.performance.sweep import sweep_order


def test_a_range_includes_both_ends_and_a_list_is_sorted() -> None:
    assert parse_altitudes_km("150:600:50") == tuple(150.0 + 50.0 * k for k in range(10))
    assert parse_altitudes_km("300, 185,200") == (185.0, 200.0, 300.0)
    assert parse_values("1:2:0.3", "--x") == (1.0, 1.3, 1.6, 1.9)


@pytest.mark.parametrize("text", ["600:150:50", "150:600:0", "a,b", "", "185,185", "nan",
                                  "10", "150:600:-5"])
def test_bad_altitudes_are_refused(text: str) -> None:
    with pytest.raises(InputError, match="--altitude-km"):
        parse_altitudes_km(text)


def test_an_inclination_below_the_latitude_is_refused() -> None:
    assert parse_inclinations_deg("28.6,51.6", 28.562, "m.yaml") == (28.6, 51.6)
    with pytest.raises(InputError, match="28.5 deg cannot be flown from latitude 28.562"):
        parse_inclinations_deg("28.5,51.6", 28.562, "m.yaml")
    with pytest.raises(InputError, match="--inclination-deg"):
        parse_inclinations_deg("160", 28.562, "m.yaml")  # retrograde below 180 - latitude


def test_azimuth_known_answers() -> None:
    # At rest: sin A = cos i / cos lat. Polar from anywhere: due north.
    assert launch_azimuth_deg(90.0, 28.5, 7800.0, 0.0) == pytest.approx(0.0, abs=1e-9)
    # The inclination equal to the latitude: due east.
    assert launch_azimuth_deg(28.5, 28.5, 7800.0, 0.0) == pytest.approx(90.0, abs=1e-6)
    # From the equator, i = 30 deg: A = 60 deg at rest.
    assert launch_azimuth_deg(30.0, 0.0, 7800.0, 0.0) == pytest.approx(60.0, abs=1e-9)
    # The site's eastward speed taken out turns the launch north of the inertial azimuth.
    inertial = 60.0
    east = 7800.0 * math.sin(math.radians(inertial)) - 465.0
    north = 7800.0 * math.cos(math.radians(inertial))
    assert launch_azimuth_deg(30.0, 0.0, 7800.0, 465.0) == pytest.approx(
        math.degrees(math.atan2(east, north)), abs=1e-9)
    assert launch_azimuth_deg(30.0, 0.0, 7800.0, 465.0) < inertial


def test_a_line_is_swept_outward_from_the_missions_altitude() -> None:
    altitudes = (150.0, 200.0, 250.0, 300.0)
    assert sweep_order(altitudes, 185.0) == [(1, None), (2, 1), (3, 2), (0, 1)]
    assert sweep_order(altitudes, 900.0) == [(3, None), (2, 3), (1, 2), (0, 1)]

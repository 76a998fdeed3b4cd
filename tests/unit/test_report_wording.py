"""What the reports say (issue 21, part 3): an angle beside its target wrapped to it, a
cutoff short of orbit named suborbital (never inserted), the reference of each altitude,
and a target that says which altitude it means."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from launchtool.config.loading import read_yaml_mapping
from launchtool.config.mission import InsertionTarget
from launchtool.dispersions.samples import measured
from launchtool.dispersions.statistics import SuccessRule, guided_misses
from launchtool.environment.earth import compile_earth
from launchtool.outputs.hdf5 import write_trajectories
from launchtool.outputs.summary import describe, headline, residual_text
from launchtool.simulation import propagator
from launchtool.simulation.orbit import altitude_references
from launchtool.simulation.results import STATUS_NAMES, Status, cutoff_code
from launchtool.simulation.run import simulate_file
from launchtool.simulation.targets import Residual, insertion_residuals
from tests.conftest import TEST_DATA

SPHERICAL = TEST_DATA / "guidance" / "spherical.yaml"
MU = 3.986004418e14
RADIUS_M = 6378137.0
EARTH = compile_earth(MU, 0.0, RADIUS_M, RADIUS_M, 0.0, 0.0, False)


# -- angles beside their target ----------------------------------------------------------
def test_a_raan_is_printed_wrapped_to_its_target() -> None:
    """-89.9967 deg is 270.0033 deg: 0.2 deg off a 269.8 deg target, and printed so."""
    residual = Residual("raan_deg", "eq", -89.9967, 269.8, 0.1)
    assert residual.error == pytest.approx(0.2033, abs=1e-9)
    assert residual.value_near_target == pytest.approx(270.0033, abs=1e-9)
    assert residual_text(residual).startswith("raan_deg 270.003 (target 269.8,")
    # Within 180 deg of the target on either side; other quantities as they are.
    assert Residual("argument_of_perigee_deg", "eq", 359.0, 1.0, 0.5).value_near_target \
        == pytest.approx(-1.0)
    assert Residual("inclination_deg", "eq", -89.9967, 269.8, 0.1).value_near_target \
        == -89.9967


# -- a cutoff short of orbit ---------------------------------------------------------------
def _horizontal(speed_mps: float, up_mps: float = 0.0) -> np.ndarray:
    """A state 185 km above the equator, horizontal at ``speed_mps`` (+ ``up_mps`` up)."""
    return np.array([RADIUS_M + 185e3, 0.0, 0.0, up_mps, speed_mps, 0.0])


def _perigee_altitude_m(speed_mps: float) -> float:
    """Of a horizontal cutoff at 185 km below circular speed: the cutoff is the apogee."""
    r = RADIUS_M + 185e3
    nu = speed_mps**2 * r / MU
    return r * nu / (2.0 - nu) - RADIUS_M


def test_a_cutoff_whose_perigee_is_below_the_surface_is_suborbital() -> None:
    inserted = propagator.STATUS_INSERTED
    circular = math.sqrt(MU / (RADIUS_M + 185e3))
    low = 0.985 * circular
    assert -250e3 < _perigee_altitude_m(low) < -150e3  # the issue's -207 km, roughly
    assert Status.from_code(cutoff_code(inserted, _horizontal(low), EARTH)) \
        is Status.SUBORBITAL
    assert Status.from_code(cutoff_code(inserted, _horizontal(circular), EARTH)) \
        is Status.INSERTED
    # The line is the perigee at the surface: the speed of an orbit from 185 km down to it.
    r = RADIUS_M + 185e3
    edge = math.sqrt(2.0 * MU * RADIUS_M / (r * (r + RADIUS_M)))
    assert _perigee_altitude_m(edge) == pytest.approx(0.0, abs=1e-6)
    assert cutoff_code(inserted, _horizontal(edge * (1 + 1e-6)), EARTH) == inserted
    assert Status.from_code(cutoff_code(inserted, _horizontal(edge * (1 - 1e-6)), EARTH)) \
        is Status.SUBORBITAL
    # Escaping upward is not a miss; falling back from beyond escape speed is.
    fast = 1.5 * circular
    assert cutoff_code(inserted, _horizontal(0.0, fast), EARTH) == inserted
    assert Status.from_code(cutoff_code(inserted, _horizontal(0.0, -fast), EARTH)) \
        is Status.SUBORBITAL
    # Every other end is the kernel's own.
    assert cutoff_code(propagator.STATUS_IMPACT, _horizontal(low), EARTH) \
        == propagator.STATUS_IMPACT


def test_the_new_word_keeps_every_other_code() -> None:
    """suborbital comes after the codes tables already hold: old files read the same."""
    assert STATUS_NAMES[:len(propagator.STATUS_NAMES)] == propagator.STATUS_NAMES
    assert STATUS_NAMES[Status.NOT_CONVERGED.code] == "not_converged"
    assert STATUS_NAMES[Status.NO_GO.code] == "no_go"
    assert STATUS_NAMES[-1] == "suborbital"
    assert Status.SUBORBITAL.cut_off and Status.INSERTED.cut_off
    assert not Status.SUBORBITAL.reached_orbit
    assert not Status.PROPELLANT_DEPLETED.cut_off


def _short_cutoff(folder: Path) -> Path:
    """The spherical upper stage cut off at 6 km/s: far below the circular speed."""
    data = read_yaml_mapping(SPHERICAL)
    data["vehicle"] = str((SPHERICAL.parent / data["vehicle"]).resolve())
    data.pop("optimization")
    data["target"]["inertial_speed_mps"] = 6000.0
    path = folder / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_flight_cut_off_short_of_orbit_says_so_everywhere(tmp_path: Path) -> None:
    """Its status, the terminal's lines, the HDF5 attribute and a dispersion sample's row:
    suborbital, with its margin and insertion kept."""
    trajectory = simulate_file(_short_cutoff(tmp_path))
    conditions = trajectory.insertion()
    assert conditions["perigee_altitude_m"] < 0.0
    assert math.isclose(conditions["speed_mps"], 6000.0, rel_tol=1e-9)
    assert trajectory.status is Status.SUBORBITAL
    assert math.isfinite(trajectory.propellant_margin_kg)
    assert "status suborbital" in headline(trajectory)
    text = describe(trajectory)
    assert "cut off short of orbit (suborbital" in text and "target errors" in text
    write_trajectories(tmp_path / "short.h5", {"trajectory": trajectory})
    with h5py.File(tmp_path / "short.h5") as h5:
        assert h5["trajectory"].attrs["status"] == "suborbital"
    sample = measured(trajectory, trajectory.info.mission.target)
    assert sample.status is Status.SUBORBITAL and not sample.target_met
    assert sample.propellant_margin_kg == trajectory.propellant_margin_kg


def test_statistics_count_a_suborbital_sample_as_no_success_with_its_margin() -> None:
    status = np.array([Status.INSERTED.code, Status.SUBORBITAL.code,
                       Status.PROPELLANT_DEPLETED.code, Status.IMPACT.code])
    table = {"status": status, "target_met": np.array([1.0, 0.0, 0.0, 0.0]),
             "guidance_converged": np.array([1.0, 0.0, 0.0, 0.0])}
    assert list(SuccessRule("in orbit", requires_target=False).holds(table)) == [
        True, False, False, False]
    assert guided_misses(table) == {"propellant_depleted": 1,
                                    "off_target_guidance_not_converged": 1,
                                    "off_target_guidance_converged": 0,
                                    "ended_before_guidance": 1}


# -- which altitude ------------------------------------------------------------------------
def test_a_target_says_its_altitude_is_perigee_and_apogee() -> None:
    """``altitude_reference: perigee_and_apogee``: 185 km circular as planners quote it,
    the same target as perigee and apogee altitudes of 185 km (cut off on energy)."""
    quoted = InsertionTarget.model_validate(
        {"altitude_m": 185e3, "altitude_reference": "perigee_and_apogee",
         "tolerances": {"altitude_m": 500.0}})
    written = InsertionTarget.model_validate(
        {"perigee_altitude_m": 185e3, "apogee_altitude_m": 185e3,
         "altitude_reference": "perigee_and_apogee",
         "tolerances": {"perigee_altitude_m": 500.0, "apogee_altitude_m": 500.0,
                        "altitude_m": 500.0}})
    assert quoted == written  # and a dumped target reads back as itself
    assert InsertionTarget.model_validate(quoted.model_dump()) == quoted
    assert quoted.altitude_m is None and quoted.cutoff() == "energy"
    assert quoted.target_semi_major_axis_m(RADIUS_M) == RADIUS_M + 185e3
    conditions = {"perigee_altitude_m": 184.6e3, "apogee_altitude_m": 185.2e3,
                  "flight_path_angle_deg": 0.0}
    residuals = {r.name: r for r in insertion_residuals(conditions, quoted)}
    assert set(residuals) == {"perigee_altitude_m", "apogee_altitude_m"}
    assert residuals["perigee_altitude_m"].tolerance == 500.0
    assert residuals["perigee_altitude_m"].satisfied
    # The default is the geodetic altitude at cutoff, as before.
    default = InsertionTarget.model_validate({"altitude_m": 185e3})
    assert default.altitude_reference == "geodetic_at_cutoff"
    assert default.altitude_m == 185e3 and default.perigee_altitude_m is None


@pytest.mark.parametrize("target, words", [
    ({"altitude_m": 185e3, "perigee_altitude_m": 185e3,
      "altitude_reference": "perigee_and_apogee"}, "give altitude_m, not perigee_altitude_m"),
    ({"inclination_deg": 28.5, "altitude_reference": "perigee_and_apogee"},
     "needs altitude_m"),
])
def test_a_perigee_and_apogee_altitude_is_given_once(target: dict, words: str) -> None:
    with pytest.raises(ValidationError, match=words):
        InsertionTarget.model_validate(target)


def test_every_altitude_names_its_reference(tmp_path: Path) -> None:
    """The terminal names the geodetic altitude and the perigee's reference; the
    references a report states are the ones orbit_conditions measures from."""
    trajectory = simulate_file(_short_cutoff(tmp_path))
    text = describe(trajectory)
    assert "km (geodetic)" in text and "(above the sphere's radius, 6371.000 km)" in text
    earth = trajectory.info.mission.environment.earth
    references = altitude_references(earth)
    assert set(references) == {"altitude_m", "perigee_altitude_m", "apogee_altitude_m"}
    assert "the sphere of radius 6371000.0 m" in references["altitude_m"]
    conditions = trajectory.insertion()
    r_p = conditions["semi_major_axis_m"] * (1.0 - conditions["eccentricity"])
    assert conditions["perigee_altitude_m"] == pytest.approx(r_p - 6371000.0, abs=1e-6)
    write_trajectories(tmp_path / "short.h5", {"trajectory": trajectory})
    with h5py.File(tmp_path / "short.h5") as h5:
        stated = h5["trajectory"].attrs["altitude_reference"]
    assert all(f"insertion_{key}: {text}" in stated for key, text in references.items())

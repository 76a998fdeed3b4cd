"""Objective payload against the rocket equation: an idealised single stage in vacuum,
started in a circular orbit and burning along its velocity to an orbit of given energy.

With the margin held at R, the payload P and the speed gained obey Tsiolkovsky,
``dV = c ln((s + P + M) / (s + P + R))``, so ``dP/dV = E (R - M) / (c (E - 1)^2)`` with
``E = exp(dV / c)``. Two targets 20 m/s apart must give the payload difference that
derivative predicts, within 0.5 %.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from launchtool.config.files import load_mission
from launchtool.config.vehicle import G0_MPS2
from launchtool.optimize.run import run_optimize

MU = 3.986004418e14
RADIUS = 6378137.0
ALTITUDE = 500e3
DRY, PROPELLANT, ISP, RESERVE = 1000.0, 20000.0, 320.0, 500.0

VEHICLE = {
    "name": "ideal_stage", "description": "one stage, constant thrust and Isp, no drag",
    "elements": [{"name": "stage", "engines": 1, "dry_mass_kg": DRY,
                  "propellant_mass_kg": PROPELLANT, "thrust_vac_N": 2.0e6, "isp_vac_s": ISP}],
    "aerodynamics": [{"name": "none", "reference_area_m2": 1.0, "reference_length_m": 1.0,
                      "mach": [0.0], "axial_coefficient_power_on": [0.0],
                      "axial_coefficient_power_off": [0.0],
                      "normal_force_slope_per_rad": [0.0],
                      "center_of_pressure_from_nose_m": [0.5]}],
}


def mission(tmp_path: Path, speed_mps: float) -> Path:
    """The stage in a circular orbit at ALTITUDE, aimed at the orbit whose energy gives
    ``speed_mps`` at the starting radius."""
    radius = RADIUS + ALTITUDE
    circular = math.sqrt(MU / radius)
    semi_major_axis = 1.0 / (2.0 / radius - speed_mps**2 / MU)
    data = {
        "name": "ideal_stage_in_vacuum", "vehicle": "ideal_stage.yaml",
        "payload_mass_kg": 5000.0,
        "initial_state": {"latitude_deg": 0.0, "longitude_deg": 0.0, "altitude_m": ALTITUDE,
                          "velocity_ned_mps": [0.0, circular, 0.0], "azimuth_deg": 90.0},
        "environment": {"earth": {"shape": "sphere", "sphere_radius_m": RADIUS,
                                  "gravity": "point_mass",
                                  "gravitational_parameter_m3_s2": MU, "rotation": False},
                        "atmosphere": {"model": "none"}},
        "target": {"semi_major_axis_m": semi_major_axis},
        "integration": {"step_s": 0.1, "max_time_s": 600.0},
        "phases": [{"name": "burn", "ignite": ["stage"], "aero": "none",
                    "end": {"insertion": True},
                    "steering": {"law": "pitch_rate", "rate_deg_s": 0.0}}],
        "optimization": {
            "variables": [{"name": "pitch_rate", "target": "burn.rate_deg_s",
                           "lower": -1.0, "upper": 1.0, "scale": 0.01}],
            "objective": "payload", "reserve_kg": RESERVE,
            "optimizer": {"max_iterations": 200}},
    }
    (tmp_path / "ideal_stage.yaml").write_text(yaml.safe_dump(VEHICLE))
    path = tmp_path / f"ideal_{speed_mps:.0f}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.slow
def test_payload_sensitivity_to_target_speed_is_the_rocket_equations(tmp_path: Path) -> None:
    circular = math.sqrt(MU / (RADIUS + ALTITUDE))
    payloads, speeds = [], []
    for speed in (circular + 2490.0, circular + 2510.0):
        outcome = run_optimize(load_mission(mission(tmp_path, speed)), tmp_path)
        assert outcome.converged, outcome.result.message
        assert outcome.final.propellant_margin_kg == pytest.approx(RESERVE, abs=1.0)
        payloads.append(outcome.payload_kg)
        speeds.append(outcome.final.insertion()["speed_mps"])
    measured = (payloads[1] - payloads[0]) / (speeds[1] - speeds[0])
    c = G0_MPS2 * ISP
    payload = 0.5 * (payloads[0] + payloads[1])
    ratio = (DRY + payload + PROPELLANT) / (DRY + payload + RESERVE)  # E at the midpoint
    predicted = ratio * (RESERVE - PROPELLANT) / (c * (ratio - 1.0) ** 2)
    assert measured == pytest.approx(predicted, rel=0.005)

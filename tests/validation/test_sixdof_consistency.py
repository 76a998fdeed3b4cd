"""Consistency of the 6DOF with the enhanced 3DOF when the fast dynamics are made ideal."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml

from launchtool.simulation.run import attitude_command_history, fly, prepare, simulate_file
from tests.conftest import MISSIONS, WINDS

RATES_HZ = (25.0, 100.0, 400.0)


@pytest.fixture(scope="module")
def ideal_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[float, float]:
    """Worst first-stage pitch difference 6DOF - enhanced (deg) at each sample rate, with zero
    delay, unity blocks and an ideal actuator. The enhanced run is recorded at 0.01 s so the
    command history the 6DOF flies is resolved finely."""
    root = tmp_path_factory.mktemp("ideal")
    shutil.copytree(MISSIONS, root / "missions")
    shutil.copytree(WINDS, root / "winds")
    mission = root / "missions" / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["integration"]["step_s"] = 0.01
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    enhanced = simulate_file(mission, model="enhanced")
    command = attitude_command_history(enhanced)
    vehicle = root / "missions" / "vehicles" / "heavy_titan4_class.yaml"
    vehicle_data = yaml.safe_load(vehicle.read_text())
    autopilot = vehicle_data["autopilot"]
    autopilot["computational_delay_s"] = 0.0
    autopilot["actuator"]["ideal"] = True
    for block in ("attitude_block", "rate_block", "lass_block", "forward_block"):
        autopilot[block] = {"domain": "s", "numerator": [1.0], "denominator": [1.0]}
    worst = {}
    for rate in RATES_HZ:
        autopilot["sample_rate_hz"] = rate
        vehicle.write_text(yaml.safe_dump(vehicle_data, sort_keys=False))
        problem, info, _ = prepare(mission, model="6dof", command=command)
        six = fly(problem, info, model="6dof")
        assert six.status.cut_off  # the enhanced flight it follows cuts off short of orbit
        h6, he = six.history, enhanced.history
        first = (h6["phase"] <= 6) & (h6["time"] > 10.0)
        keep = np.append(np.diff(he["time"]) > 0, True)
        reference = np.interp(h6["time"][first], he["time"][keep], he["pitch_attitude"][keep])
        worst[rate] = float(np.degrees(np.max(np.abs(h6["pitch_attitude"][first] - reference))))
    return worst


def test_ideal_6dof_converges_to_enhanced(ideal_runs: dict[float, float]) -> None:
    """The sampled loop tends to the enhanced model's continuous one like the sample period
    (zero-order hold): each 4x rise in rate cuts the worst difference by at least 2.5x, and
    at 400 Hz the attitudes agree to 0.003 deg over the first stage."""
    errors = [ideal_runs[rate] for rate in RATES_HZ]
    assert errors[1] < errors[0] / 2.5
    assert errors[2] < errors[1] / 2.5
    assert errors[2] < 3e-3

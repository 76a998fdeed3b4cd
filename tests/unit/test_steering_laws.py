"""Where each open-loop steering law starts (docs/physics_3dof.md, "Steering laws"): the
relative laws from the attitude the previous phase ended with, linear_tangent from its own
tangent."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from launchtool.config.loading import read_yaml_mapping
from launchtool.simulation.run import Trajectory, simulate_file
from tests.conftest import TEST_DATA

SPHERICAL = TEST_DATA / "guidance" / "spherical.yaml"
TAN_PITCH_START = 0.3


def _two_phases(folder: Path, second: dict) -> Trajectory:
    """The guidance tests' spherical upper stage, burning 20 s on a pitch rate of
    -0.5 deg/s before the insertion phase flies ``second``."""
    data = read_yaml_mapping(SPHERICAL)
    data["vehicle"] = str((SPHERICAL.parent / data["vehicle"]).resolve())
    data.pop("optimization")
    burn = data["phases"][0]
    data["phases"] = [
        {"name": "pitch_down", "ignite": ["stage"], "end": {"duration_s": 20.0},
         "steps": 40, "steering": {"law": "pitch_rate", "rate_deg_s": -0.5}},
        {**burn, "ignite": [], "steering": second},
    ]
    path = folder / "two_phases.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return simulate_file(path)


def _pitch_across_the_boundary(trajectory: Trajectory) -> tuple[float, float]:
    """The commanded pitch at the first phase's last recorded row and the second's first."""
    phase = trajectory.history["phase"]
    command = trajectory.history["pitch_attitude_command"]
    first = int(np.flatnonzero(phase == 1)[0])
    assert trajectory.history["time"][first] == trajectory.history["time"][first - 1]
    return float(command[first - 1]), float(command[first])


def test_linear_tangent_starts_from_its_own_tangent_not_the_previous_attitude(
        tmp_path: Path) -> None:
    """linear_tangent is absolute: its first command is atan(tan_pitch_start) whatever the
    previous phase ended with (here 10 deg below where a relative start would be), and its
    phase record's start attitude is the previous phase's end."""
    trajectory = _two_phases(tmp_path, {"law": "linear_tangent",
                                        "tan_pitch_start": TAN_PITCH_START,
                                        "tan_pitch_rate_per_s": -0.003})
    ended, started = _pitch_across_the_boundary(trajectory)
    assert started == math.atan(TAN_PITCH_START)
    assert abs(ended - started) > math.radians(1.0)
    assert math.isclose(trajectory.phases[1].pitch_start_rad, ended, abs_tol=1e-12)


def test_a_relative_law_starts_from_the_previous_phase_end(tmp_path: Path) -> None:
    """pitch_rate (relative) continues the previous phase's attitude: no step."""
    trajectory = _two_phases(tmp_path, {"law": "pitch_rate", "rate_deg_s": -0.1})
    ended, started = _pitch_across_the_boundary(trajectory)
    assert math.isclose(started, ended, abs_tol=1e-12)

"""The enhanced 3DOF through the command line: rotational histories, optimisation beside
the plain 3DOF, the closed-loop phases and autopilot it needs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import MISSIONS, run_cli_in_process


def test_simulate_enhanced_writes_rotational_histories(tmp_path: Path) -> None:
    import h5py

    out = tmp_path / "e.h5"
    result = run_cli_in_process("simulate", str(MISSIONS / "heavy_185km.yaml"), "--model",
                                "enhanced", "--out", str(out))
    assert result.returncode in (0, 1), result.stderr
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        assert group.attrs["model"] == "enhanced"
        for name in ("gimbal_deflection", "pitch_rate", "normal_acceleration"):
            assert group[name].attrs["units"] in ("rad", "rad/s", "m/s^2")
            assert np.any(group[name][:] != 0.0)


@pytest.mark.slow
def test_optimize_enhanced_converges_beside_plain(tmp_path: Path) -> None:
    result = run_cli_in_process("optimize", str(MISSIONS / "heavy_185km.yaml"), "--model",
                                "enhanced", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["model"] == "enhanced" and report["converged"] is True
    assert all(c["satisfied"] for c in report["constraints"])
    assert report["plain_3dof_converged"] is True
    markdown = (tmp_path / "report.md").read_text()
    assert "Beside the plain 3DOF" in markdown
    assert f"{report['plain_3dof_propellant_margin_kg']:.1f} kg" in markdown
    assert f"{report['propellant_margin_kg']:.1f} kg" in markdown


def test_enhanced_needs_closed_loop_phases_and_autopilot(tmp_path: Path,
                                                         mission_copy: Path) -> None:
    result = run_cli_in_process("simulate", str(MISSIONS / "small_185km.yaml"), "--model",
                                "enhanced", "--out", str(tmp_path / "x.h5"))
    assert result.returncode == 2
    assert "closed_loop" in result.stderr
    vehicle = mission_copy / "vehicles" / "heavy_titan4_class.yaml"
    data = yaml.safe_load(vehicle.read_text())
    del data["autopilot"]
    vehicle.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_cli_in_process("simulate", str(mission_copy / "heavy_185km.yaml"), "--model",
                                "enhanced", "--out", str(tmp_path / "y.h5"))
    assert result.returncode == 2
    assert "autopilot" in result.stderr and str(vehicle) in result.stderr
    assert not (tmp_path / "y.h5").exists()

"""`launchtool compare` end to end on the sample mission, and `simulate --model 6dof`."""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from launchtool.outputs.plots import COLOURS
from launchtool.outputs.terminal import compile_notice
from tests.conftest import MISSIONS, REPO, colour_pixels, run_cli, run_cli_in_process
from tests.netcdf_support import assert_reads_as_netcdf

FIGURES = ("pitch_attitude.png", "alpha.png", "q_alpha.png", "gimbal.png",
           "attitude_difference.png")


@pytest.fixture(scope="module")
def compare_run(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("compare")
    result = run_cli("compare", str(MISSIONS / "heavy_185km.yaml"), "--out", str(out))
    return result, out


@pytest.mark.slow
def test_compare_writes_everything(compare_run) -> None:
    result, out = compare_run
    assert result.returncode == 0, result.stderr
    for name in ("compare.h5", "compare.json", "compare.md", *FIGURES):
        assert (out / name).is_file(), name
    # The figures show the flown models: the 3DOF's and the 6DOF's lines cover their plots
    # (the enhanced 3DOF's lie under the 6DOF's, drawn after them, where the two agree;
    # tests/unit/test_comparison_plots.py checks every line's data). The gimbal plot has no 3DOF
    # line (it has no gimbal), the difference plot no 6DOF line (it is the reference).
    drawn = {name: {model: colour_pixels(out / name, colour)
                    for model, colour in COLOURS.items()} for name in FIGURES}
    for name in ("pitch_attitude.png", "alpha.png", "q_alpha.png"):
        assert drawn[name]["3dof"] > 300 and drawn[name]["6dof"] > 300, (name, drawn[name])
    assert drawn["gimbal.png"]["3dof"] == 0 and drawn["gimbal.png"]["6dof"] > 300
    assert drawn["attitude_difference.png"]["3dof"] > 300
    assert drawn["attitude_difference.png"]["6dof"] == 0
    with h5py.File(out / "compare.h5") as h5:
        assert set(h5) >= {"3dof", "enhanced", "6dof"}
        for group in ("3dof", "enhanced", "6dof"):
            assert h5[group].attrs["status"] == "inserted"
            assert h5[group].attrs["model"] == group
            assert h5[group]["pitch_attitude"].attrs["units"] == "rad"
        assert "quaternion" in h5["6dof"] and "gimbal_deflection" in h5["6dof"]
    trajectory = {"time", "axis", "element", "event"}
    assert_reads_as_netcdf(out / "compare.h5", {"3dof": trajectory, "enhanced": trajectory,
                                                "6dof": trajectory | {"quaternion_component"}})
    document = json.loads((out / "compare.json").read_text())
    assert set(document["altitude_reference"]) == {"altitude_m", "perigee_altitude_m",
                                                   "apogee_altitude_m"}


@pytest.mark.slow
def test_compare_shows_the_progress_of_each_optimisation(compare_run) -> None:
    """As optimize does: each optimisation (the plan, then each model's upper stage) is
    announced on stderr and followed by its iteration lines."""
    result, _ = compare_run
    # Where this run compiled the 6DOF (a cold cache), the first-run notice stands among them.
    lines = [line for line in result.stderr.splitlines() if line != compile_notice(2)]
    assert lines[0].startswith("comparing heavy_185km in 3dof, enhanced and 6dof")
    steps = ["optimising the plain 3DOF (the planners' procedure)",
             "flying the first stage in 3dof, enhanced and 6dof",
             *(f"re-optimising the upper stage after the {m} first stage"
               for m in ("3dof", "enhanced", "6dof"))]
    at = [lines.index(step) for step in steps]
    assert at == sorted(at)
    ends = [*at[1:], len(lines)]
    for step, start, end in zip(steps, at, ends, strict=True):
        counted = [int(line.split()[0]) for line in lines[start + 1:end]]
        if step.startswith("flying"):
            assert counted == []
        else:  # iteration, margin, worst violation: counted from 1 by each local solve
            assert counted[:1] == [1], (step, lines[start + 1:end])
            assert all(b in (a + 1, 1) for a, b in itertools.pairwise(counted)), step


@pytest.mark.slow
def test_enhanced_is_closer_to_6dof_than_plain_3dof(compare_run) -> None:
    """The paper's claim on the stress wind: the enhanced 3DOF is at least 3x closer to the
    6DOF than the plain 3DOF in first-stage attitude RMS, alpha RMS and margin component,
    and the stress wind makes the 3DOF-to-6DOF component matter."""
    _, out = compare_run
    report = json.loads((out / "compare.json").read_text())
    first = report["first_stage"]
    component = report["margin_component_kg"]
    for key in ("attitude_rms_deg", "alpha_rms_deg"):
        assert first[key]["3dof_vs_6dof"] >= 3.0 * first[key]["enhanced_vs_6dof"], key
    assert abs(component["3dof_vs_6dof"]) >= 3.0 * abs(component["enhanced_vs_6dof"])
    assert abs(component["3dof_vs_6dof"]) > 100.0  # kg: not negligible
    assert first["attitude_rms_deg"]["3dof_vs_6dof"] > 0.1
    assert report["claim_met"] is True
    models = report["models"]
    # every model reaches the same target
    for values in models.values():
        assert abs(values["insertion"]["altitude_m"] - 185e3) < 1000.0
        assert abs(values["insertion"]["flight_path_angle_deg"]) < 0.05
    margins = {m: v["propellant_margin_kg"] for m, v in models.items()}
    assert component["3dof_vs_6dof"] == pytest.approx(margins["3dof"] - margins["6dof"])
    markdown = (out / "compare.md").read_text()
    assert f"{component['3dof_vs_6dof']:.1f}" in markdown


@pytest.mark.slow
def test_6dof_attitude_lags_and_gimbal_moves(compare_run) -> None:
    _, out = compare_run
    with h5py.File(out / "compare.h5") as h5:
        six = h5["6dof"]
        t = six["time"][:]
        first = (t > 10.0) & (t < 140.0)
        gimbal = np.degrees(six["gimbal_deflection"][:][first])
        assert np.max(np.abs(gimbal)) > 0.05
        assert np.max(np.abs(gimbal)) <= 6.0 + 1e-9  # gimbal limit
        lag = six["pitch_attitude"][:][first] - six["pitch_attitude_command"][:][first]
        assert np.degrees(np.max(np.abs(lag))) > 0.05


def test_simulate_6dof(tmp_path: Path) -> None:
    out = tmp_path / "six.h5"
    result = run_cli_in_process("simulate", str(MISSIONS / "heavy_185km.yaml"), "--model", "6dof",
                                "--out", str(out))
    assert result.returncode in (0, 1), result.stderr
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        assert group.attrs["model"] == "6dof"
        q = group["quaternion"][:]
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def test_optimize_refuses_6dof(tmp_path: Path) -> None:
    result = run_cli_in_process("optimize", str(MISSIONS / "heavy_185km.yaml"), "--model", "6dof",
                                "--out", str(tmp_path))
    assert result.returncode == 2
    assert "6dof" in result.stderr


@pytest.mark.slow
def test_readme_states_the_current_compare_margins(compare_run) -> None:
    """The README's compare example is what the code gives now (within 1 kg)."""
    _, out = compare_run
    report = json.loads((out / "compare.json").read_text())
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    for model, values in report["models"].items():
        stated = re.findall(rf"^ *{model}: inserted, propellant margin ([0-9.]+) kg", readme,
                            flags=re.M)
        assert stated, model
        assert abs(float(stated[0]) - values["propellant_margin_kg"]) < 1.0, model


@pytest.mark.slow
def test_no_verdict_from_a_non_converged_reoptimisation(tmp_path: Path,
                                                        mission_copy: Path) -> None:
    """One SLSQP iteration cannot converge the upper stage: compare must not state the
    claim on those margins (claim_met null, the reason written out, exit 1)."""
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["optimization"]["optimizer"]["max_iterations"] = 1
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    steering = tmp_path / "steering.yaml"
    steering.write_text("mission: heavy_185km\nphases: {}\n")
    out = tmp_path / "out"
    result = run_cli_in_process("compare", str(mission), "--steering", str(steering), "--out",
                                str(out), "--quiet")
    assert result.returncode == 1, result.stderr
    report = json.loads((out / "compare.json").read_text())
    assert report["claim_met"] is None
    # --quiet: the one-line result and the error line, nothing else.
    component = {k: "n/a" if v is None else f"{v:+.1f}"
                 for k, v in report["margin_component_kg"].items()}
    assert result.stdout.splitlines() == [
        f"margin component: 3dof-6dof {component['3dof_vs_6dof']} kg, enhanced-6dof "
        f"{component['enhanced_vs_6dof']} kg; paper's claim: no verdict "
        f"({report['claim_reason']})"]
    assert result.stderr.splitlines() == [f"error: {report['claim_reason']}"]
    assert "did not converge" in report["claim_reason"]
    assert not all(m["converged"] for m in report["models"].values())
    assert "no verdict" in (out / "compare.md").read_text()
    assert "error:" in result.stderr

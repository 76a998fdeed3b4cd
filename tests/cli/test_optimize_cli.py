"""`launchtool optimize` end to end on the sample mission: convergence, the report, the
replayed steering, poor initial guesses, infeasible targets and bad variables.
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from tests.conftest import MISSIONS, REPO, run_cli, run_cli_in_process
from tests.netcdf_support import assert_reads_as_netcdf
from tests.unit.test_optimize import make_nlp


@pytest.fixture(scope="module")
def heavy_optimize(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("opt")
    result = run_cli("optimize", str(MISSIONS / "heavy_185km.yaml"), "--out", str(out),
                     "--verbose")
    return result, out


def test_optimize_heavy_converges(heavy_optimize) -> None:
    result, out = heavy_optimize
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "report.json").read_text())
    for key in ("mission", "model", "converged", "optimizer", "iterations",
                "function_evaluations", "wall_s", "propellant_margin_kg",
                "initial_propellant_margin_kg", "variables", "constraints", "insertion"):
        assert key in report, key
    assert report["converged"] is True
    assert report["model"] == "3dof"
    assert all(c["satisfied"] for c in report["constraints"])
    names = {c["name"] for c in report["constraints"]}
    assert {"altitude_m", "flight_path_angle_deg", "max_dynamic_pressure_Pa"} <= names
    assert report["propellant_margin_kg"] > report["initial_propellant_margin_kg"] + 100.0
    assert abs(report["insertion"]["altitude_m"] - 185e3) < 1000.0
    assert set(report["variables"]) == {
        "x1_pitch_over_rate", "srm_late_pitch_rate", "core1_ignition_pitch_rate",
        "core1_fairing_pitch_rate", "core1_pitch_rate", "core2_pitch_rate"}
    # A converged optimum is a KKT point: the scaled Lagrangian gradient is ~0 (a stalled
    # run leaves it of the order of the objective's gradient, ~1).
    assert report["first_order_optimality"] < 1e-4
    assert {"altitude_m", "flight_path_angle_deg"} <= set(report["active_constraints"])
    markdown = (out / "report.md").read_text()
    assert "converged" in markdown and "Margin gained" in markdown
    with h5py.File(out / "trajectory.h5") as h5:
        assert h5["trajectory"].attrs["status"] == "inserted"
        assert h5["trajectory"].attrs["propellant_margin_kg"] == pytest.approx(
            report["propellant_margin_kg"], abs=1e-6)
    assert_reads_as_netcdf(out / "trajectory.h5",
                           {"trajectory": {"time", "axis", "element", "event"}})


def test_verbose_optimize_lists_constraints_and_variables(heavy_optimize) -> None:
    """--verbose: after the result line, each constraint of the report (ok or MISSED, its
    value) and each variable at the optimum; the iterations are on stderr."""
    result, out = heavy_optimize
    report = json.loads((out / "report.json").read_text())
    lines = result.stdout.splitlines()
    assert lines[0].startswith("converged: propellant margin")
    constraints = [line.split() for line in lines if line.startswith("  ok ")
                   or line.startswith("  MISSED ")]
    assert [(c[0], c[1]) for c in constraints] == [
        ("ok" if c["satisfied"] else "MISSED", c["name"]) for c in report["constraints"]]
    for words, constraint in zip(constraints, report["constraints"], strict=True):
        assert float(words[2]) == pytest.approx(constraint["value"], rel=1e-5)
    variables = {line.split()[1]: float(line.split("= ")[1]) for line in lines
                 if line.startswith("  variable ")}
    assert variables == pytest.approx(report["variables"], rel=1e-5)
    assert result.stderr.startswith("optimising heavy_185km (3dof): iteration, margin")
    counted = [int(line.split()[0]) for line in result.stderr.splitlines()
               if line.split()[:1] and line.split()[0].isdigit()]
    # One line per iteration, counted from 1 by each local solve.
    assert counted[0] == 1 and all(b in (a + 1, 1) for a, b in itertools.pairwise(counted))


def test_optimized_steering_replays(heavy_optimize, tmp_path: Path) -> None:
    _, out = heavy_optimize
    report = json.loads((out / "report.json").read_text())
    replay = tmp_path / "replay.h5"
    result = run_cli_in_process("simulate", str(MISSIONS / "heavy_185km.yaml"), "--steering",
                                str(out / "optimized_steering.yaml"), "--out", str(replay))
    assert result.returncode == 0, result.stderr
    with h5py.File(replay) as h5:
        group = h5["trajectory"]
        assert group.attrs["propellant_margin_kg"] == pytest.approx(
            report["propellant_margin_kg"], abs=1.0)
        assert group.attrs["insertion_altitude_m"] == pytest.approx(
            report["insertion"]["altitude_m"], abs=1.0)


def test_poor_initial_guess_still_converges(tmp_path: Path, mission_copy: Path) -> None:
    """Pitch-over rate at its upper bound: the initial guess does not reach orbit."""
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    variable = data["optimization"]["variables"][0]
    variable["initial"] = variable["upper"]
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_cli_in_process("optimize", str(mission), "--out", str(tmp_path), "--quiet")
    assert result.returncode == 0, result.stderr
    # --quiet: the one-line result alone, no progress.
    assert result.stderr == "" and len(result.stdout.splitlines()) == 1
    assert result.stdout.startswith("converged: propellant margin")
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["initial_status"] != "inserted"
    assert report["converged"] is True
    assert report["propellant_margin_kg"] > 5000.0


def test_optimize_needs_variables(tmp_path: Path) -> None:
    result = run_cli_in_process("optimize", str(MISSIONS / "small_185km.yaml"), "--out",
                                str(tmp_path))
    assert result.returncode == 2
    assert "optimization" in result.stderr and "no optimisation variables" in result.stderr
    assert not (tmp_path / "report.json").exists()


def test_optimize_bad_variable_target(tmp_path: Path, mission_copy: Path) -> None:
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["optimization"]["variables"][1]["target"] = "srm_late_burn.pitch_deg"
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_cli_in_process("optimize", str(mission), "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    line = result.stderr.strip()
    assert "optimization.variables[1].target" in line and "rate_deg_s" in line
    assert not (tmp_path / "o").exists()


def test_readme_states_the_current_optimum(heavy_optimize) -> None:
    """The README's optimize example is what the code gives now (within 1 kg)."""
    _, out = heavy_optimize
    report = json.loads((out / "report.json").read_text())
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    stated = [float(v) for v in re.findall(r"converged: propellant margin ([0-9.]+) kg", readme)]
    assert stated, "the README quotes no optimize result"
    for value in stated:
        assert abs(value - report["propellant_margin_kg"]) < 1.0


@pytest.mark.parametrize("method", ["SLSQP", "trust-constr"])
def test_infeasible_target_stops_early_with_the_reason(tmp_path: Path, mission_copy: Path,
                                                       method: str) -> None:
    """Due east from 28.6 deg N the orbit's inclination cannot go below the latitude, and no
    variable here turns the plane: the optimiser must say so within 30 iterations, in one
    line, with the reports written, under either method."""
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["target"]["inclination_deg"] = 20.0
    data["target"]["tolerances"]["inclination_deg"] = 0.1
    data["optimization"]["optimizer"]["method"] = method
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_cli_in_process("optimize", str(mission), "--out", str(tmp_path))
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: optimisation did not converge (infeasible from here")
    assert (tmp_path / "report.md").is_file() and (tmp_path / "optimized_steering.yaml").is_file()
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["converged"] is False
    assert report["iterations"] <= 30
    assert report["optimizer_message"].startswith("infeasible")
    assert "inclination_deg" in report["optimizer_message"]
    assert report["propellant_margin_kg"] is None  # not a result
    assert "n/a" in result.stdout
    assert "None" not in result.stdout + result.stderr


def _quadratic_misfit(k: np.ndarray, values: np.ndarray) -> float:
    """Largest deviation of ``values`` from the least-squares quadratic in ``k``."""
    fit = np.polyval(np.polyfit(k, values, 2), k)
    return float(np.max(np.abs(values - fit)))


def test_margin_and_constraints_have_no_kinks_across_the_optimum(heavy_optimize) -> None:
    """41 points per variable across the sample optimum, +-20 finite-difference steps:
    margin, altitude and flight-path angle lie on smooth curves to within the evaluation
    noise (a kink large enough to mislead the forward differences would leave ~1e-6 kg)."""
    _, out = heavy_optimize
    report = json.loads((out / "report.json").read_text())
    nlp = make_nlp(MISSIONS / "heavy_185km.yaml")
    names = [b.variable.name for b in nlp.bindings]
    x_opt = np.array([report["variables"][name] for name in names])
    settings = nlp.info.mission.optimization.optimizer
    k = np.arange(-20, 21, dtype=float)
    for j in nlp.free:
        h = settings.finite_difference_step * max(1.0, abs(x_opt[j] / nlp.scale[j])) * (
            nlp.scale[j])
        xs = np.repeat(x_opt[None], k.size, axis=0)
        xs[:, j] += k * h
        evaluations = nlp.evaluate(xs)
        assert all(e.status == "inserted" for e in evaluations)
        margin = np.array([e.margin_kg for e in evaluations])
        altitude = np.array([e.conditions["altitude_m"] for e in evaluations])
        gamma = np.array([e.conditions["flight_path_angle_deg"] for e in evaluations])
        assert _quadratic_misfit(k, margin) < 1e-6, names[j]  # kg
        assert _quadratic_misfit(k, altitude) < 1e-4, names[j]  # m
        assert _quadratic_misfit(k, gamma) < 1e-8, names[j]  # deg

"""`launchtool performance` end to end on the sample mission: the known-answer identity
with `optimize`, the curves' physics, the files and their manifest, resumption, bad input."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from launchtool.outputs.reports import fmt
from tests.conftest import MISSIONS, run_cli, run_cli_in_process

HEAVY = MISSIONS / "heavy_185km.yaml"
RESERVE_KG = 2000.0


def _report(folder: Path) -> dict:
    return json.loads((folder / "report.json").read_text())


@pytest.mark.slow
def test_the_payload_at_185_km_gives_the_reserve_back_as_margin(mission_copy: Path,
                                                                tmp_path: Path) -> None:
    """performance at 185 km gives P* with the reserve R held; the mission with payload P*
    and its margin maximised (optimize) keeps R, within 1 kg."""
    mission = mission_copy / "heavy_185km.yaml"
    sweep = run_cli_in_process("performance", str(mission), "--altitude-km", "185", "--reserve-kg",
                               str(RESERVE_KG), "--out", str(tmp_path / "performance"))
    assert sweep.returncode == 0, sweep.stderr
    (point,) = _report(tmp_path / "performance")["points"]
    assert point["converged"] and point["inclination_deg"] is None
    payload = point["payload_kg"]
    # The sample vehicle carries more than its 17.7 t at the 2 t reserve (its optimum keeps
    # 7.2 t of margin at 17.7 t).
    assert 17700.0 + 2000.0 < payload < 17700.0 + 7241.4 - RESERVE_KG + 2000.0
    data = yaml.safe_load(mission.read_text())
    data["payload_mass_kg"] = payload
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    optimum = run_cli_in_process("optimize", str(mission), "--out", str(tmp_path / "optimize"))
    assert optimum.returncode == 0, optimum.stderr
    margin = _report(tmp_path / "optimize")["propellant_margin_kg"]
    assert margin == pytest.approx(RESERVE_KG, abs=1.0)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three altitudes x two inclinations of the sample mission, two workers."""
    out = tmp_path_factory.mktemp("performance") / "sweep"
    result = run_cli("performance", str(HEAVY), "--altitude-km", "185,300,450",
                     "--inclination-deg", "28.6,51.6", "--reserve-kg", str(RESERVE_KG),
                     "--workers", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "6 of 6 points converged" in result.stdout
    return out


@pytest.mark.slow
def test_payload_falls_with_altitude_and_inclination(sweep: Path) -> None:
    document = _report(sweep)
    points = document["points"]
    grid = {(p["inclination_deg"], p["altitude_km"]): p for p in points}
    for p in points:  # every point a flight on the orbit asked, the reserve held
        assert p["converged"]
        assert p["propellant_margin_kg"] == pytest.approx(RESERVE_KG, abs=1.0)
        assert p["inclination_flown_deg"] == pytest.approx(p["inclination_deg"], abs=0.1)
        assert p["altitude_flown_km"] == pytest.approx(p["altitude_km"], abs=1.0)
        assert p["first_order_optimality"] < 1e-3
    for inclination in (28.6, 51.6):
        line = [grid[(inclination, a)]["payload_kg"] for a in (185.0, 300.0, 450.0)]
        assert line[0] > line[1] > line[2]
    for altitude in (185.0, 300.0, 450.0):
        assert grid[(28.6, altitude)]["payload_kg"] > grid[(51.6, altitude)]["payload_kg"]
        # A northeast launch: the azimuth well north of east.
        assert grid[(51.6, altitude)]["launch_azimuth_deg"] < 75.0
    # 265 km more of altitude costs the sample vehicle thousands of kilograms (a direct
    # ascent, no coast): 185 -> 450 km, 28.6 deg.
    assert 3000.0 < grid[(28.6, 185.0)]["payload_kg"] - grid[(28.6, 450.0)]["payload_kg"] \
        < 9000.0


@pytest.mark.slow
def test_the_table_in_every_form_and_the_manifest(sweep: Path) -> None:
    document = _report(sweep)
    assert document["objective"] == "payload" and document["reserve_kg"] == RESERVE_KG
    payloads = [p["payload_kg"] for p in document["points"]]
    with open(sweep / "performance.csv") as handle:
        rows = list(csv.reader(line for line in handle if not line.startswith("#")))
    header = rows[0]
    column = header.index("payload_kg [kg]")
    assert [float(r[column]) for r in rows[1:]] == payloads
    with h5py.File(sweep / "performance.h5") as h5:
        assert h5.attrs["objective"] == "payload" and h5.attrs["reserve_kg"] == RESERVE_KG
        np.testing.assert_array_equal(h5["payload_kg"][()],
                                      np.array(payloads).reshape(2, 3))
        assert list(h5["altitude_km"][()]) == [185.0, 300.0, 450.0]
        assert h5["points/payload_kg"].attrs["units"] == "kg"
    markdown = (sweep / "report.md").read_text()
    assert f"| 185 | {fmt(payloads[0], 1)} | yes |" in markdown
    manifest = json.loads((sweep / "manifest.json").read_text())
    assert manifest["complete"] and manifest["command"] == "performance"
    assert set(manifest["files"]) == {"report.json", "report.md", "performance.csv",
                                      "performance.h5", "payload.png"}
    assert not (sweep / ".chunks").exists()


@pytest.mark.slow
def test_a_resumed_sweep_flies_only_the_missing_line(tmp_path: Path) -> None:
    from launchtool.performance.sweep import (
        load_performance_inputs,
        performance_settings,
        run_performance,
    )

    inputs = load_performance_inputs(HEAVY, RESERVE_KG, None)
    settings = performance_settings(inputs, "185", "28.6,51.6", "3dof")
    first = run_performance(inputs, settings, tmp_path, workers=1)
    assert first.flown_points == 2
    kept = tmp_path / "kept"
    shutil.copytree(tmp_path / ".chunks", kept)
    (tmp_path / ".chunks" / "chunk_000001.npz").unlink()  # the second line "was not done"
    resumed = run_performance(inputs, settings, tmp_path, workers=1, resume=True)
    assert resumed.flown_points == 1
    for name, column in first.table.items():
        if name != "wall_s":
            np.testing.assert_array_equal(resumed.table[name], column, err_msg=name)


@pytest.mark.parametrize(("arguments", "message"), [
    (["--inclination-deg", "20", "--reserve-kg", "1"],
     "--inclination-deg: 20 deg cannot be flown from latitude 28.562 deg"),
    (["--altitude-km", "600:150:50", "--reserve-kg", "1"],
     "--altitude-km: START:STOP:STEP needs"),
    (["--reserve-kg", "100", "--reserve-from", "README.md"], "not both"),
    ([], "the reserve to hold"),
    (["--reserve-kg", "-5"], "--reserve-kg"),
    (["--model", "6dof", "--reserve-kg", "1"], "6dof"),
    (["--reserve-from", "README.md"], "README.md: not JSON (line 1)"),
])
def test_bad_input_is_one_line_and_exit_2(arguments: list[str], message: str) -> None:
    result = run_cli_in_process("performance", str(HEAVY), *arguments)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines


def test_a_report_without_an_established_reserve_is_refused(tmp_path: Path) -> None:
    report = tmp_path / "report.json"
    report.write_text(json.dumps({"tool_version": "0", "flight_performance_reserve_kg": {
        "established": False, "note": "200 samples, at least 1705 are needed"}}))
    result = run_cli_in_process("performance", str(HEAVY), "--reserve-from", str(report))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"error: {report}: flight_performance_reserve_kg: not established "
                           "(200 samples")


def test_the_fpr_of_a_dispersions_report_is_the_reserve(tmp_path: Path) -> None:
    from launchtool.performance.sweep import load_performance_inputs

    report = tmp_path / "report.json"
    report.write_text(json.dumps({"tool_version": "0", "flight_performance_reserve_kg": {
        "established": True, "fpr_kg": 1234.5}}))
    inputs = load_performance_inputs(HEAVY, None, report)
    assert inputs.reserve.kg == 1234.5
    assert inputs.roles()[report] == "dispersions report"


@pytest.mark.slow
def test_optimize_with_objective_payload_says_so_everywhere(mission_copy: Path,
                                                            tmp_path: Path) -> None:
    """objective: payload in the mission: report, steering file and HDF5 name the objective
    and the reserve; `simulate --steering` replays the payload found with the reserve left."""
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["optimization"].update({"objective": "payload", "reserve_kg": RESERVE_KG})
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "optimize"
    result = run_cli_in_process("optimize", str(mission), "--out", str(out))
    assert result.returncode == 0, result.stderr
    report = _report(out)
    assert report["objective"] == "payload" and report["reserve_kg"] == RESERVE_KG
    assert report["reserve_source"] == "optimization.reserve_kg"
    assert report["propellant_margin_kg"] == pytest.approx(RESERVE_KG, abs=1.0)
    payload = report["payload_mass_kg"]
    assert f"payload {payload:.1f} kg with the reserve 2000.0 kg held" in result.stdout
    assert any(c["name"] == "propellant_margin_kg" and c["satisfied"]
               for c in report["constraints"])
    steering = yaml.safe_load((out / "optimized_steering.yaml").read_text())
    assert steering["objective"] == "payload" and steering["reserve_kg"] == RESERVE_KG
    assert steering["payload_mass_kg"] == pytest.approx(payload, abs=1e-6)
    with h5py.File(out / "trajectory.h5") as h5:
        assert h5.attrs["objective"] == "payload"
        assert h5.attrs["payload_mass_kg"] == pytest.approx(payload, abs=1e-6)
    replay = run_cli_in_process("simulate", str(mission), "--steering",
                                str(out / "optimized_steering.yaml"), "--out",
                                str(tmp_path / "replay.h5"))
    assert replay.returncode == 0, replay.stderr
    margin = float(replay.stdout.split("propellant margin ")[1].split(" kg")[0])
    assert margin == pytest.approx(RESERVE_KG, abs=1.0)


@pytest.mark.parametrize(("change", "message"), [
    ({"objective": "payload"}, "give exactly one of reserve_kg and reserve_from"),
    ({"objective": "payload", "reserve_kg": 1.0, "reserve_from": "r.json"},
     "give exactly one of reserve_kg and reserve_from"),
    ({"reserve_kg": 1.0}, "reserve_kg and reserve_from belong to objective payload"),
    ({"objective": "payload", "reserve_from": "nowhere.json"},
     "optimization.reserve_from: dispersions report"),
])
def test_a_bad_objective_is_refused(change: dict, message: str, mission_copy: Path) -> None:
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["optimization"].update(change)
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    result = run_cli_in_process("optimize", str(mission), "--out",
                                str(mission_copy / "out"))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("error: ") and message in line, line


@pytest.mark.slow
def test_enhanced_states_what_the_plain_3dof_overstates(tmp_path: Path) -> None:
    """--model enhanced at 185 km: the plain 3DOF's payload exceeds the enhanced 3DOF's (each
    optimised in its own model), and its optimum, flown with the pitch loop and its upper
    stage re-optimised, keeps less than the reserve by the paper's margin component (728.5
    kg at the mission's 17.7 t in `compare`)."""
    result = run_cli_in_process("performance", str(HEAVY), "--altitude-km", "185", "--reserve-kg",
                                str(RESERVE_KG), "--model", "enhanced", "--out",
                                str(tmp_path / "p"))
    assert result.returncode == 0, result.stderr
    (point,) = _report(tmp_path / "p")["points"]
    assert point["converged"] and point["plain_converged"]
    assert point["overstated_payload_kg"] == pytest.approx(
        point["plain_payload_kg"] - point["payload_kg"])
    assert 0.0 < point["overstated_payload_kg"] < point["margin_component_kg"]
    assert 650.0 < point["margin_component_kg"] < 850.0

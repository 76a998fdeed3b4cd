"""Bad input files: one clear line naming file and field, exit status 2, no output file."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.conftest import REPO, run_cli_in_process


def run_simulate(mission: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    """`simulate` in this process (the same app; refused input never flies)."""
    return run_cli_in_process("simulate", str(mission), "--out", str(out), *extra)


def edit_yaml(path: Path, change: Callable[[dict[str, Any]], None]) -> None:
    data = yaml.safe_load(path.read_text())
    change(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def assert_input_error(
    result: subprocess.CompletedProcess[str], out: Path, *fragments: str
) -> None:
    """One line on stderr with every fragment, exit 2, and no output file left."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert not out.exists()
    assert not list(out.parent.glob("*.tmp"))


def _set(path: list[Any], value: Any) -> Callable[[dict[str, Any]], None]:
    def change(data: dict[str, Any]) -> None:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


MISSION_CASES = {
    "name_escapes_out": (_set(["name"], ".."), ["name", "not '.' or '..'"]),
    "unknown_key": (_set(["payload_mass_kgg"], 100.0), ["payload_mass_kgg", "unknown key"]),
    "wrong_type": (_set(["payload_mass_kg"], "heavy"), ["payload_mass_kg", "number"]),
    "negative_payload": (_set(["payload_mass_kg"], -5.0), ["payload_mass_kg", "greater than"]),
    "nan_azimuth": (_set(["launch_site", "azimuth_deg"], float("nan")),
                    ["launch_site.azimuth_deg", "finite"]),
    "unknown_steering_field": (
        _set(["phases", 2, "steering"], {"law": "pitch_over", "rate_deg": 1.0}),
        ["phases[2].steering", "rate_deg"],
    ),
    "unknown_law": (_set(["phases", 2, "steering"], {"law": "pitch_up"}),
                    ["phases[2].steering"]),
    "two_end_conditions": (_set(["phases", 0, "end"], {"time_s": 5.0, "duration_s": 5.0}),
                           ["phases[0].end", "exactly one"]),
    "unknown_element": (_set(["phases", 0, "ignite"], ["srm", "booster9"]),
                        ["phases[0].ignite[1]", "booster9"]),
    "unknown_aero_set": (_set(["phases", 1, "aero"], "stacked"), ["phases[1].aero", "stacked"]),
    "missing_vehicle_file": (_set(["vehicle"], "vehicles/nope.yaml"), ["vehicle", "not found"]),
    "missing_wind_file": (_set(["wind"], "../winds/nope.csv"), ["wind", "not found"]),
    "cannot_lift_off": (_set(["payload_mass_kg"], 900000.0),
                        ["phases[0].ignite", "cannot lift off"]),
    "event_also_by_a_phase": (_set(["events", 0, "jettison"], ["srm"]),
                              ["events[0].jettison[0]", "also jettisoned by a phase"]),
    "event_unknown_item": (_set(["events", 0, "jettison"], ["fairingg"]),
                           ["events[0].jettison[0]", "not an element or jettison item"]),
    "first_of_two_state_criteria": (
        _set(["phases", 7, "end"], {"first_of": [{"heating_below_W_m2": 1135.0},
                                                 {"altitude_m": 100000.0}]}),
        ["phases[7].end.first_of[1]", "at most one state criterion"]),
}


@pytest.mark.parametrize("case", sorted(MISSION_CASES))
def test_bad_mission_field(case: str, mission_copy: Path, tmp_path: Path) -> None:
    change, fragments = MISSION_CASES[case]
    mission = mission_copy / "heavy_185km.yaml"
    edit_yaml(mission, change)
    out = tmp_path / "out" / "x.h5"
    assert_input_error(run_simulate(mission, out), out, str(mission), *fragments)


VEHICLE_CASES = {
    "nan_dry_mass": (_set(["elements", 1, "dry_mass_kg"], float("nan")),
                     ["elements[1].dry_mass_kg", "finite"]),
    "negative_propellant": (_set(["elements", 2, "propellant_mass_kg"], -1.0),
                            ["elements[2].propellant_mass_kg", "greater than"]),
    "table_length_mismatch": (
        _set(["elements", 0, "thrust_table", "thrust_vac_N"], [1.0e6, 2.0e6]),
        ["elements[0].thrust_table", "thrust_vac_N has 2 values"],
    ),
    "overdetermined_constant_thrust": (
        _set(["elements", 1, "burn_time_s"], 100.0),
        ["elements[1]", "exactly two of thrust_vac_N, isp_vac_s, mass_flow_kg_s, burn_time_s"]),
    "aero_both_forms": (
        _set(["aerodynamics", 0, "drag_coefficient"], [0.3]),
        ["aerodynamics[0]", "exactly one of axial_coefficient_power_on"]),
    "thrust_and_table": (_set(["elements", 0, "thrust_vac_N"], 7.0e6),
                         ["elements[0]", "exactly one of thrust_vac_N or thrust_table"]),
    "unknown_vehicle_key": (_set(["elements", 1, "thrust_sl_N"], 1.0),
                            ["elements[1].thrust_sl_N", "unknown key"]),
}


@pytest.mark.parametrize("case", sorted(VEHICLE_CASES))
def test_bad_vehicle_field(case: str, mission_copy: Path, tmp_path: Path) -> None:
    change, fragments = VEHICLE_CASES[case]
    vehicle = mission_copy / "vehicles" / "heavy_titan4_class.yaml"
    edit_yaml(vehicle, change)
    out = tmp_path / "out" / "x.h5"
    result = run_simulate(mission_copy / "heavy_185km.yaml", out)
    assert_input_error(result, out, str(vehicle), *fragments)


def test_yaml_syntax_error(mission_copy: Path, tmp_path: Path) -> None:
    mission = mission_copy / "heavy_185km.yaml"
    mission.write_text(mission.read_text().replace("payload_mass_kg: 17700.0",
                                                   "payload_mass_kg: [17700.0"))
    out = tmp_path / "x.h5"
    assert_input_error(run_simulate(mission, out), out, str(mission), "YAML syntax error", "line")


def test_empty_mission_file(tmp_path: Path) -> None:
    mission = tmp_path / "empty.yaml"
    mission.write_text("\n# nothing here\n")
    out = tmp_path / "x.h5"
    assert_input_error(run_simulate(mission, out), out, str(mission), "empty")


def test_missing_mission_file(tmp_path: Path) -> None:
    out = tmp_path / "x.h5"
    mission = tmp_path / "nope.yaml"
    assert_input_error(run_simulate(mission, out), out, str(mission), "not found")


def test_mission_not_a_mapping(tmp_path: Path) -> None:
    mission = tmp_path / "list.yaml"
    mission.write_text("- 1\n- 2\n")
    out = tmp_path / "x.h5"
    assert_input_error(run_simulate(mission, out), out, str(mission), "mapping")


@pytest.mark.parametrize(
    ("content", "fragments"),
    [
        ("altitude_m,speed,direction_deg\n0,1,2\n", ["line 1", "header"]),
        ("altitude_m,speed_mps,direction_deg\n0,1,2\n100,abc,3\n", ["line 3", "not a number"]),
        ("altitude_m,speed_mps,direction_deg\n0,1,400\n", ["line 2", "direction_deg"]),
        ("altitude_m,speed_mps,direction_deg\n0,-1,10\n", ["line 2", "speed_mps"]),
        ("altitude_m,speed_mps,direction_deg\n100,1,10\n0,1,10\n",
         ["line 3: altitude_m", "increase"]),
        ("# only a comment\n", ["empty"]),
    ],
)
def test_bad_wind_file(content: str, fragments: list[str], mission_copy: Path,
                       tmp_path: Path) -> None:
    wind = mission_copy.parent / "winds" / "design_cape_winter_95.csv"
    wind.write_text(content)
    out = tmp_path / "x.h5"
    result = run_simulate(mission_copy / "heavy_185km.yaml", out)
    assert_input_error(result, out, str(wind), *fragments)


def test_bad_steering_file(tmp_path: Path) -> None:
    steering = tmp_path / "steer.yaml"
    steering.write_text("phases:\n  pitch_overr: {rate_deg_s: 1.0}\n")
    out = tmp_path / "x.h5"
    result = run_simulate(REPO / "missions" / "heavy_185km.yaml", out, "--steering", str(steering))
    assert_input_error(result, out, str(steering), "phases.pitch_overr", "no phase")
    steering.write_text("phases:\n  pitch_over: {rate_deg_s: 99.0}\n")
    result = run_simulate(REPO / "missions" / "heavy_185km.yaml", out, "--steering", str(steering))
    assert_input_error(result, out, str(steering), "phases.pitch_over", "rate_deg_s")


def test_unknown_model(tmp_path: Path) -> None:
    out = tmp_path / "x.h5"
    result = run_simulate(REPO / "missions" / "heavy_185km.yaml", out, "--model", "7dof")
    assert_input_error(result, out, "--model", "7dof")

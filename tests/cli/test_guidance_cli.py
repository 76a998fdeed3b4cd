"""Closed-loop upper-stage guidance through the command line: the guidance channels written,
guided dispersions, bad guided missions, refused retargets.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from tests.conftest import run_cli_in_process
from tests.unit.test_guidance import GUIDED, HEAVY, mission_variant


def test_simulate_guided_writes_the_guidance_channels(tmp_path: Path) -> None:
    out = tmp_path / "guided.h5"
    result = run_cli_in_process("simulate", str(GUIDED), "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "status inserted" in result.stdout
    units = {"time_to_go": "s", "guidance_converged": "1", "guidance_miss_altitude": "m",
             "guidance_miss_speed": "m/s", "guidance_miss_flight_path_angle": "rad",
             "guidance_miss_plane": "rad", "thrust_direction_command": "1"}
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        for name, unit in units.items():
            assert group[name].attrs["units"] == unit
        time = group["time"][:]
        t_go = group["time_to_go"][:]
        guided = np.isfinite(t_go)
        # Guided from SRM separation to cutoff; the time to go counts down to zero there.
        assert 100.0 < time[guided][0] < 200.0 and np.isnan(t_go[0])
        # (the last row is the landing on the exact cutoff, ~1e-4 s from the prediction)
        assert t_go[-1] == pytest.approx(0.0, abs=1e-2)
        direction = group["thrust_direction_command"][:]
        np.testing.assert_allclose(np.linalg.norm(direction[guided], axis=1), 1.0, atol=1e-12)


@pytest.mark.slow
def test_dispersions_guided_mode_flies_every_sample_to_the_target(tmp_path: Path) -> None:
    """The sample mission's vehicle dispersions, in its plan wind: every sample guided to the
    target. (Its January winds leave some first stages too little for any steering, 11 %
    of them: docs/guidance.md 7, the misses explained as depleted.)"""
    block = yaml.safe_load(HEAVY.read_text())["dispersions"]
    block.pop("wind")
    block.pop("flight_day")
    block["plan_wind"]["model"] = str(HEAVY.parent / block["plan_wind"]["model"])
    dispersions = tmp_path / "vehicle_only.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": block}))
    out = tmp_path / "disp"
    result = run_cli_in_process("dispersions", str(HEAVY), "--dispersions", str(dispersions),
                                "--mode", "guided", "--samples", "6", "--seed", "3", "--out",
                                str(out))
    assert result.returncode == 0, result.stderr
    report = yaml.safe_load((out / "report.json").read_text())
    assert report["procedure"] == "guided"
    assert report["samples"]["by_status"] == {"inserted": 6}
    assert report["success_probability"]["successes"] == 6
    assert set(report["guided_misses"].values()) == {0}
    assert "Guided misses: propellant depleted 0" in (out / "report.md").read_text()
    with h5py.File(out / "dispersions.h5") as h5:
        samples = h5["samples"]
        assert np.all(samples["guidance_converged"][:] == 1.0)
        assert np.all(np.abs(samples["altitude_m"][:] - 185000.0) < 1.0)
        margins = samples["propellant_margin_kg"][:]
    # The samples differ (the dispersions reach the guided flight) and all keep propellant.
    assert np.all(margins > 0.0) and np.ptp(margins) > 10.0


GUIDED_BAD = {
    "guided_not_to_the_end": (
        lambda d: d["phases"][8].update(steering={"law": "pitch_rate", "rate_deg_s": -0.1}),
        ["phases[7].steering.law", "every phase from the first guided one"]),
    "guided_with_steps": (
        lambda d: d["phases"][9].update(steps=60),
        ["phases[9].steps", "one guidance cycle"]),
    "guided_first_stage": (
        lambda d: [d["phases"][p].update(steering={"law": "guided"}) for p in range(6, 10)],
        ["phases[6].steering.law", "closed_loop"]),
    "guided_cycle_too_short": (
        lambda d: d["phases"][9]["steering"].update(cycle_s=0.001),
        ["phases[9].steering.cycle_s", "greater than or equal to 0.05"]),
}


@pytest.mark.parametrize("case", sorted(GUIDED_BAD))
def test_bad_guided_missions_are_one_line_errors(case: str, tmp_path: Path) -> None:
    change, fragments = GUIDED_BAD[case]
    mission = mission_variant(GUIDED, tmp_path, "bad", change, guided=False)
    out = tmp_path / "out.h5"
    result = run_cli_in_process("simulate", str(mission), "--out", str(out))
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert not out.exists()


def test_retarget_of_a_guided_mission_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "disp"
    result = run_cli_in_process("dispersions", str(GUIDED), "--mode", "retarget",
                                "--samples", "2", "--out", str(out))
    assert result.returncode == 2
    assert result.stderr.strip().endswith("are guided: use --mode guided")
    assert not out.exists()


def test_a_one_sample_set_reports_without_a_spread(tmp_path: Path) -> None:
    """One sample has no standard deviation: the summary says n/a, no traceback."""
    out = tmp_path / "one"
    result = run_cli_in_process("dispersions", str(GUIDED), "--mode", "guided", "--samples",
                                "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "std n/a kg" in result.stdout and (out / "report.json").is_file()

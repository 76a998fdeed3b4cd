"""`launchtool dispersions` on the sample mission with no procedure named: the flight-day
procedure (its set has a flight_day block) in the Cape January model, end to end. The
report's availability, reserve over go days, q-alpha exceedance on go days and paired gain
are the table's; 1 worker, 2 workers and Dask give the same rows bit for bit; a run killed
with SIGKILL and resumed gives the uninterrupted rows.

The plan is one optimiser start in the planning wind, given as --steering (the numbers
need a plan that flies, not the best one).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from launchtool.dispersions.statistics import exceedance, flight_performance_reserve
from launchtool.optimize.day_of_launch import VERDICTS
from launchtool.simulation.results import Status
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    WINDS,
    await_true,
    one_start_plan,
    run_cli,
    run_cli_in_process,
)
from tests.netcdf_support import assert_reads_as_netcdf

HEAVY = MISSIONS / "heavy_185km.yaml"
SAMPLES = 16  # 8 chunks (4, 3, 3, 2, 1, 1, 1, 1)
Q_ALPHA_LIMIT = 1745.0


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return one_start_plan(tmp_path_factory.mktemp("plan"))


def _arguments(plan: Path) -> list[str]:
    return [str(HEAVY), "--samples", str(SAMPLES), "--seed", "4", "--steering", str(plan)]


def _rows(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path) as h5:
        rows = {f"samples/{name}": d[:] for name, d in h5["samples"].items()}
        rows["q_alpha_envelope"] = h5["q_alpha_envelope/q_alpha"][:]
    return rows


@pytest.fixture(scope="module")
def one_worker(plan: Path, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("one")
    result = run_cli_in_process("dispersions", *_arguments(plan), "--workers", "1", "--out",
                                str(out))
    assert result.returncode == 0, result.stderr
    return result, out


@pytest.mark.slow
def test_the_default_is_the_flight_day_and_its_report_is_the_tables(one_worker) -> None:
    result, out = one_worker
    report = json.loads((out / "report.json").read_text())
    assert report["procedure"] == "flight_day"
    for name in ("margin_gain.png", "report.md", "dispersions.h5"):
        assert (out / name).is_file(), name
    with h5py.File(out / "dispersions.h5") as h5:
        table = {name: d[:] for name, d in h5["samples"].items()}
        assert h5["samples/go"].attrs["units"] == "1"
        assert h5["samples/design_margin_kg"].attrs["units"] == "kg"
        assert list(h5["samples/status"].attrs["status_names"]).count("no_go") == 1
        assert list(h5["samples/no_go_reason"].attrs["reason_names"]) == list(VERDICTS)
    assert_reads_as_netcdf(out / "dispersions.h5", {
        "samples": {"sample"}, "q_alpha_envelope": {"sample", "time"},
        "nominal": {"time", "axis", "element", "event"}})
    go = table["go"] == 1.0
    status = table["status"]
    # A day is go exactly when it was launched; the rest are no-go or not converged.
    assert np.all(np.isin(status[~go], [Status.NO_GO.code, Status.NOT_CONVERGED.code]))
    assert not np.any(np.isin(status[go], [Status.NO_GO.code, Status.NOT_CONVERGED.code]))
    block = report["availability"]
    assert block["samples"] == SAMPLES and block["go"] == int(go.sum())
    assert block["lower_bound"] <= block["availability"] <= block["upper_bound"]
    reasons = table["no_go_reason"][~go]
    assert sum(block["no_go_by_reason"].values()) + block["not_converged"] == int((~go).sum())
    for name, count in block["no_go_by_reason"].items():
        assert count == int(np.sum(reasons == VERDICTS.index(name)))
    assert np.all(table["no_go_reason"][go] == 0)
    # The reserve, the success and the placards are over the go days.
    reached = np.isin(status[go], [Status.INSERTED.code, Status.PROPELLANT_DEPLETED.code])
    margins = np.where(reached, table["propellant_margin_kg"][go], -np.inf)
    expected = flight_performance_reserve(margins, report["nominal_propellant_margin_kg"],
                                          0.99865, 0.9)
    assert report["flight_performance_reserve_kg"] == expected
    assert report["success_probability"]["samples"] == int(go.sum())
    q_alpha = report["placards"]["max_q_alpha_Pa_rad"]
    assert q_alpha == {"limit": Q_ALPHA_LIMIT, **exceedance(
        table["max_q_alpha_Pa_rad"][go], Q_ALPHA_LIMIT * (1 + 1e-9), 0.9)}
    # The paired gain: the design's margin against the plan's, same vehicle, same wind.
    gain = report["margin_gain_over_plan"]
    both = go & np.isfinite(table["propellant_margin_kg"]) & np.isfinite(table["plan_margin_kg"])
    assert gain["paired_samples"] == int(both.sum()) > 0
    assert gain["gain_kg"]["mean"] == pytest.approx(float(np.mean(
        table["propellant_margin_kg"][both] - table["plan_margin_kg"][both])), rel=1e-12)
    # The design held q-alpha at 0.9 of its limit in the measured wind.
    assert np.all(table["design_max_q_alpha_Pa_rad"][go] <= 0.9 * Q_ALPHA_LIMIT * (1 + 1e-4))
    assert report["flight_day"]["placard_limits_held"]["max_q_alpha_Pa_rad"] == pytest.approx(
        0.9 * Q_ALPHA_LIMIT)
    markdown = (out / "report.md").read_text()
    assert f"Launch availability: {block['go']} of {SAMPLES} days go" in markdown
    assert "launch availability" in result.stdout


@pytest.mark.slow
def test_two_workers_and_dask_fly_the_same_rows(plan: Path, one_worker,
                                                tmp_path: Path) -> None:
    expected = _rows(one_worker[1] / "dispersions.h5")
    for name, option in (("pool", ["--workers", "2"]), ("dask", ["--scheduler", "local:2"])):
        out = tmp_path / name
        result = run_cli("dispersions", *_arguments(plan), *option, "--out", str(out))
        assert result.returncode == 0, result.stderr
        got = _rows(out / "dispersions.h5")
        assert expected.keys() == got.keys()
        for column in expected:
            assert np.array_equal(expected[column], got[column], equal_nan=True), (name, column)


@pytest.mark.slow
def test_resume_after_kill_gives_the_uninterrupted_rows(plan: Path, one_worker,
                                                        tmp_path: Path) -> None:
    """Killed (SIGKILL) after its second chunk, at a known point (its third chunk's
    temporary file is a FIFO, on which it waits), resumed: the uninterrupted rows."""
    reference = one_worker[1]
    out = tmp_path / "killed"
    chunks = out / ".chunks"
    chunks.mkdir(parents=True)
    digest = json.loads((reference / "report.json").read_text())["input_hash"]
    (chunks / "manifest.json").write_text(json.dumps({"input_hash": digest}) + "\n")
    gate = chunks / "chunk_000002.tmp"
    os.mkfifo(gate)
    arguments = [*_arguments(plan), "--workers", "1", "--out", str(out)]
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", "dispersions",
                                *arguments, "--resume"], cwd=REPO,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    await_true((chunks / "chunk_000001.npz").exists, "the second chunk", process)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=AWAIT_S)
    assert not (out / "dispersions.h5").exists()
    gate.unlink()
    resumed = run_cli_in_process("dispersions", *arguments, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    expected, got = _rows(reference / "dispersions.h5"), _rows(out / "dispersions.h5")
    for name in expected:
        assert np.array_equal(expected[name], got[name], equal_nan=True), name


@pytest.mark.parametrize(("block", "field", "words"), [
    ({"variables": ["core2_pitch_rate"]}, "flight_day.variables", "steers the upper stage"),
    ({"variables": ["no_such_rate"]}, "flight_day.variables", "not a variable"),
    ({"lead_time_h": 4.0}, "flight_day", "a lead time needs a wind-change model"),
    ({"lead_time_h": 4.0, "change_model": "missing.h5"}, "flight_day.change_model",
     "not found"),
    ({"lead_time_h": 4.0, "change_model": str(WINDS / "calm.csv"), "month": 1},
     "flight_day.change_model", "not an HDF5 file"),
])
def test_a_bad_flight_day_block_is_one_line_and_writes_nothing(
        tmp_path: Path, block: dict, field: str, words: str) -> None:
    path = tmp_path / "set.yaml"
    path.write_text(f"wind: {{choose_from: {WINDS / 'cape_winter_set'}}}\n"
                    f"flight_day: {json.dumps(block)}\n")
    out = tmp_path / "out"
    result = run_cli_in_process("dispersions", str(HEAVY), "--dispersions", str(path),
                                "--samples", "4", "--out", str(out))
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: {field}"), lines
    assert words in lines[0]
    assert not out.exists()

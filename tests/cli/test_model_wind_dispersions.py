"""A dispersion set's ``wind: {model: FILE, month: M}`` end to end: 1 and 2 workers and a
Dask cluster give the same rows bit for bit, ``--only I`` reproduces row I's wind, every
input file (the model's too) is read once, and the table and the report name each sample's
wind and summarise it. The draws themselves: tests/unit/test_model_wind_draws.py.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from launchtool.dispersions.drawn_winds import SUMMARY_UNITS, WIND_SPAWN_KEY, WindSummary
from launchtool.dispersions.inputs import load_inputs
from launchtool.simulation.results import Status
from launchtool.winds.model import load_model
from tests.conftest import MISSIONS, REPO, files_opened, run_cli, run_cli_in_process
from tests.winds_support import CAPE_MODEL, model_set_file

HEAVY = MISSIONS / "heavy_185km.yaml"


# -- end to end -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A converged plan of the sample mission in the January mean (one optimiser start),
    as a steering file of its own."""
    from launchtool.optimize.run import run_optimize

    folder = tmp_path_factory.mktemp("model_plan")
    outcome = run_optimize(load_inputs(HEAVY, None, model_set_file(folder)).planning,
                           folder / "optimize", starts=1)
    assert outcome.converged
    steering = folder / "plan.yaml"
    shutil.copy(outcome.steering_path, steering)
    return steering


def _rows(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path) as h5:
        rows = {f"samples/{name}": d[:] for name, d in h5["samples"].items()}
        rows["q_alpha_envelope"] = h5["q_alpha_envelope/q_alpha"][:]
    return rows


def _same_rows(expected: dict[str, np.ndarray], got: dict[str, np.ndarray]) -> None:
    assert expected.keys() == got.keys()
    for name in expected:
        assert expected[name].dtype == got[name].dtype, name
        assert np.array_equal(expected[name], got[name], equal_nan=True), name


def _arguments(dispersions: Path, plan: Path, samples: int = 24) -> list[str]:
    return [str(HEAVY), "--dispersions", str(dispersions), "--steering", str(plan),
            "--samples", str(samples), "--seed", "3", "--mode", "open_loop"]


@pytest.fixture(scope="module")
def serial(plan: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The reference set, flown serially in this process: its dispersion file and its
    output folder."""
    folder = tmp_path_factory.mktemp("model_serial")
    dispersions = model_set_file(folder)
    result = run_cli_in_process("dispersions", *_arguments(dispersions, plan), "--workers",
                                "1", "--out", str(folder / "out"))
    assert result.returncode == 0, result.stderr
    return dispersions, folder / "out"


@pytest.mark.slow
def test_the_table_and_the_report_name_each_samples_wind(serial) -> None:
    dispersions, out = serial
    rows = _rows(out / "dispersions.h5")
    assert np.array_equal(rows["samples/wind_draw"], np.arange(24))
    with h5py.File(out / "dispersions.h5") as h5:
        draw = dict(h5["samples/wind_draw"].attrs)
        tailwind = dict(h5["samples/wind_tailwind_mps"].attrs)
        units = {name: h5[f"samples/{name}"].attrs["units"] for name in SUMMARY_UNITS}
    assert draw["model_file"] == CAPE_MODEL.name and draw["month"] == 1
    assert draw["seed"] == 3 and draw["spawn_key"] == "(index, 1)"
    assert draw["model_sha256"] == hashlib.sha256(CAPE_MODEL.read_bytes()).hexdigest()
    assert draw["source_file"] == "T1cap19.txt" and draw["target"] == "wind.draw"
    assert tailwind["azimuth_deg"] == 90.0 and 5000.0 < tailwind["top_m"] < 15000.0
    assert units == SUMMARY_UNITS
    # Each row's summary is the summary of the model's draw of that sample.
    model = load_model(CAPE_MODEL, 1)
    summary = WindSummary(tailwind["azimuth_deg"], tailwind["top_m"])
    for k in (0, 9, 23):
        expected = summary.of(model.profile(k, 3, WIND_SPAWN_KEY))
        for name, value in expected.items():
            assert rows[f"samples/{name}"][k] == value, (k, name)
    report = json.loads((out / "report.json").read_text())
    winds = report["winds"]
    assert winds["samples"]["draws"]["model_file"] == CAPE_MODEL.name
    assert "RRA Table I T1cap19.txt" in winds["samples"]["about"]
    assert winds["plan_wind"] == {"file": CAPE_MODEL.name, "what": "the January mean of the "
                                  "wind model", "about": winds["plan_wind"]["about"]}
    assert "RRA Table I T1cap19.txt" in winds["plan_wind"]["about"]
    assert winds["succeeded"]["samples"] + winds["failed"]["samples"] == 24
    failed = [row["index"] for row in winds["failed_samples"]]
    status = rows["samples/status"]
    assert failed == [int(k) for k in np.flatnonzero(status != Status.INSERTED.code)][:20]
    names = [row["name"] for row in report["sensitivity"]]
    assert "wind_tailwind_mps" in names and "wind_draw" not in names
    markdown = (out / "report.md").read_text()
    assert "## Winds" in markdown and "January model of `cape_canaveral_rra2019.h5`" in markdown


@pytest.mark.slow
def test_two_workers_and_only_give_the_serial_rows(plan, serial, tmp_path: Path) -> None:
    """2 worker processes give the serial rows bit for bit; --only I flies row I's wind
    again (its draw, its summary and what it came to)."""
    dispersions, out = serial
    expected = _rows(out / "dispersions.h5")
    result = run_cli("dispersions", *_arguments(dispersions, plan), "--workers", "2",
                     "--out", str(tmp_path / "two"))
    assert result.returncode == 0, result.stderr
    _same_rows(expected, _rows(tmp_path / "two" / "dispersions.h5"))
    result = run_cli_in_process("dispersions", *_arguments(dispersions, plan), "--only", "13",
                                "--out", str(tmp_path / "only"))
    assert result.returncode == 0, result.stderr
    values = {line.split(" = ")[0].strip(): float(line.split(" = ")[1])
              for line in result.stdout.splitlines() if " = " in line}
    for name in ("wind_draw", *SUMMARY_UNITS, "propellant_margin_kg", "max_q_alpha_Pa_rad",
                 "payload"):
        assert np.array_equal(values[name], expected[f"samples/{name}"][13],
                              equal_nan=True), name


@pytest.mark.slow
def test_dask_gives_the_serial_rows(plan, serial, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    dispersions, out = serial
    result = run_cli("dispersions", *_arguments(dispersions, plan), "--scheduler", "local:2",
                     "--out", str(tmp_path / "dask"))
    assert result.returncode == 0, result.stderr
    _same_rows(_rows(out / "dispersions.h5"), _rows(tmp_path / "dask" / "dispersions.h5"))


@pytest.mark.slow
def test_a_model_set_reads_each_input_file_once(plan, tmp_path: Path) -> None:
    """Mission, vehicle, wind, dispersion file, steering and the wind model (named twice:
    the draws and the plan wind) are each opened once by a whole run."""
    from launchtool.config.files import load_mission

    dispersions = model_set_file(tmp_path)
    loaded = load_mission(HEAVY)
    assert loaded.wind_path is not None
    inputs = {os.path.realpath(path) for path in (HEAVY, loaded.vehicle_path,
                                                  loaded.wind_path, dispersions, plan,
                                                  CAPE_MODEL)}
    assert len(inputs) == 6
    result, opened = files_opened(lambda: run_cli_in_process(
        "dispersions", *_arguments(dispersions, plan, 10), "--workers", "1", "--out",
        str(tmp_path / "out")))
    assert result.returncode == 0, result.stderr
    assert {path: opened[path] for path in inputs} == dict.fromkeys(inputs, 1)
    others = [path for path in opened if path not in inputs and path.startswith(
        (str(REPO / "missions"), str(REPO / "winds"), str(plan.parent)))]
    assert others == []

"""`launchtool availability` end to end on the sample mission: every draw's verdict is the
day's designer's on that draw, called directly; 2 workers and a Dask cluster give the
serial file bit for bit; a run killed (SIGKILL) and resumed gives the uninterrupted files;
Ctrl-C stops cleanly; bad input is one line, exit 2, nothing written.

The plan is one optimiser start in the set's plan wind (the January mean), made once for
the module and given as --steering: the numbers need a plan that flies, not the best one.
The arithmetic of the statistics: tests/unit/test_availability.py.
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
import yaml

from launchtool.dispersions.availability import CHUNK_SIZE, REASONS
from launchtool.dispersions.drawn_winds import WIND_SPAWN_KEY
from launchtool.dispersions.executor import split
from launchtool.dispersions.inputs import load_inputs
from launchtool.dispersions.worker import one_blas_thread
from launchtool.optimize.day_of_launch import DayDesign, DayOfLaunchDesigner, DesignSettings
from launchtool.winds.model import load_model, write_models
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
from tests.winds_support import CAPE_MODEL, refused

HEAVY = MISSIONS / "heavy_185km.yaml"
SEED = 3  # its January draw 6 is a q-alpha no-go day (checked below): both kinds of row
SAMPLES = 8  # a month: 16 draws, several chunks (split: 4, 3, 3, 2, 1, 1, 1, 1)


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A converged plan of the sample mission in its plan wind (one start), as a steering
    file of its own."""
    return one_start_plan(tmp_path_factory.mktemp("availability_plan"))


def _arguments(plan: Path, seed: int = SEED) -> list[str]:
    return ["availability", str(HEAVY), "--months", "1,7", "--samples", str(SAMPLES),
            "--seed", str(seed), "--steering", str(plan)]


def _contents(folder: Path) -> tuple[dict[str, object], dict[str, object]]:
    """Every dataset and attribute of availability.h5, and report.json without its timing
    (``run``: wall time, draws flown by this run)."""
    found: dict[str, object] = {}
    with h5py.File(folder / "availability.h5") as h5:
        def visit(name: str, item: object) -> None:
            if isinstance(item, h5py.Dataset):
                found[name] = item[:]
            # Dimension-scale bookkeeping holds object references, not figures.
            found.update({f"{name}@{key}": value for key, value in item.attrs.items()
                          if key not in ("DIMENSION_LIST", "REFERENCE_LIST")})
        h5.visititems(visit)
        found.update({f"@{key}": value for key, value in h5.attrs.items()})
    report = json.loads((folder / "report.json").read_text())
    report.pop("run")
    return found, report


def _same(expected: tuple[dict, dict], got: tuple[dict, dict]) -> None:
    assert expected[0].keys() == got[0].keys()
    for name, value in expected[0].items():
        assert np.array_equal(np.asarray(value), np.asarray(got[0][name]),
                              equal_nan=np.asarray(value).dtype.kind == "f"), name
    assert expected[1] == got[1]


@pytest.fixture(scope="module")
def serial(plan: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference run: one worker, in this process."""
    out = tmp_path_factory.mktemp("availability_serial") / "out"
    result = run_cli_in_process(*_arguments(plan), "--workers", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    return out


@pytest.mark.slow
def test_each_verdict_is_the_designers(plan: Path, serial: Path) -> None:
    """Each row (month m, index i) is DayOfLaunchDesigner.design of the Cape model's draw
    i of month m at the seed, on the dispersions' wind stream: the verdict, the reason, the
    margin and the cost, bit for bit. The report's counts are the rows'."""
    inputs = load_inputs(HEAVY, plan, None)
    designer = DayOfLaunchDesigner(inputs.planning,
                                   DesignSettings.of(inputs.dispersion.flight_day))
    with h5py.File(serial / "availability.h5") as h5:
        rows = {name: dataset[:] for name, dataset in h5["draws"].items()}
        assert list(h5["draws/reason"].attrs["reason_names"]) == list(REASONS)
        assert all("units" in dataset.attrs for group in ("draws", "months")
                   for dataset in h5[group].values())
    sizes = assert_reads_as_netcdf(serial / "availability.h5",
                                   {"draws": {"draw"}, "months": {"month"}})
    assert sizes == {"draws": {"draw": 2 * SAMPLES}, "months": {"month": 2}}
    assert list(rows["month"]) == [1] * SAMPLES + [7] * SAMPLES
    assert list(rows["index"]) == [*range(SAMPLES)] * 2
    with one_blas_thread():
        for k in range(2 * SAMPLES):
            month, index = int(rows["month"][k]), int(rows["index"][k])
            result = designer.design(load_model(CAPE_MODEL, month).profile(index, SEED,
                                                                          WIND_SPAWN_KEY))
            assert rows["go"][k] == int(result.go), (month, index)
            expected = 0 if result.go else REASONS.index(result.reason.value)
            assert rows["reason"][k] == expected, (month, index)
            margin = result.margin_kg if isinstance(result, DayDesign) else np.nan
            assert np.array_equal(rows["propellant_margin_kg"][k], margin, equal_nan=True)
            assert rows["trajectories"][k] == result.trajectories
            assert rows["max_q_alpha_Pa_rad"][k] == result.placards["max_q_alpha_Pa_rad"]
    # The seed holds both kinds of day: the equality covers go and no-go rows.
    assert 0 < np.sum(rows["go"]) < 2 * SAMPLES
    assert REASONS.index("max_q_alpha_Pa_rad") in rows["reason"][:SAMPLES]
    report = json.loads((serial / "report.json").read_text())
    for block, month in zip(report["by_month"], (1, 7), strict=True):
        mine = rows["month"] == month
        assert block["go"] == int(np.sum(rows["go"][mine]))
        assert block["no_go"] + block["not_converged"] + block["go"] == SAMPLES
        assert block["availability"] == block["go"] / SAMPLES
    assert not (serial / ".chunks").exists()
    manifest = json.loads((serial / "manifest.json").read_text())
    assert set(manifest["files"]) == {"availability.h5", "availability.png", "report.json",
                                      "report.md"}
    assert manifest["input_hash"] == report["input_hash"]


@pytest.mark.slow
def test_two_workers_and_dask_give_the_serial_files(plan: Path, serial: Path,
                                                    tmp_path: Path) -> None:
    reference = _contents(serial)
    for parallel in (["--workers", "2"], ["--scheduler", "local:2"]):
        out = tmp_path / parallel[0].strip("-")
        result = run_cli(*_arguments(plan), *parallel, "--out", str(out))
        assert result.returncode == 0, result.stderr
        _same(reference, _contents(out))


@pytest.mark.slow
def test_resume_after_kill_gives_the_uninterrupted_files(plan: Path, serial: Path,
                                                         tmp_path: Path) -> None:
    """A run killed (SIGKILL) between its chunks, resumed, gives the uninterrupted run's
    files; a changed input is refused. The kill lands at a known point: the killed run
    starts as a resume of a run that committed nothing (the uninterrupted run's input
    hash), whose second chunk's temporary file is a FIFO, so it commits the first chunk and
    then waits until it is killed."""
    out = tmp_path / "killed"
    chunks = out / ".chunks"
    chunks.mkdir(parents=True)
    digest = json.loads((serial / "report.json").read_text())["input_hash"]
    (chunks / "manifest.json").write_text(json.dumps({"input_hash": digest}) + "\n")
    gate = chunks / "chunk_000001.tmp"
    os.mkfifo(gate)
    arguments = [*_arguments(plan), "--workers", "1", "--out", str(out)]
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", *arguments,
                                "--resume"], cwd=REPO, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    await_true((chunks / "chunk_000000.npz").exists, "the first chunk", process)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=AWAIT_S)
    assert sorted(p.name for p in chunks.glob("chunk_*.npz")) == ["chunk_000000.npz"]
    assert not (out / "availability.h5").exists() and not (out / "report.json").exists()
    gate.unlink()
    gate.write_bytes(b"PK\x03\x04" + bytes(64))  # what a kill during a commit leaves
    changed = run_cli_in_process(*_arguments(plan, seed=SEED + 1), "--workers", "1",
                                 "--out", str(out), "--resume")
    assert changed.returncode == 2 and "input hash" in changed.stderr
    resumed = run_cli_in_process(*arguments, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    _same(_contents(serial), _contents(out))
    report = json.loads((out / "report.json").read_text())
    first = split(SAMPLES * 2, CHUNK_SIZE)[0]
    assert report["run"]["flown_draws"] == SAMPLES * 2 - len(first)  # all but the first


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_keeps_the_chunks_and_resume_finishes(plan: Path, tmp_path: Path,
                                                    signum: int) -> None:
    """Ctrl-C or SIGTERM: exit 130, one line, the committed chunks kept, nothing under a
    final name; --resume finishes."""
    out = tmp_path / "interrupted"
    arguments = ["availability", str(HEAVY), "--months", "1", "--samples", "30", "--seed",
                 str(SEED), "--steering", str(plan), "--workers", "1", "--out", str(out)]
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", *arguments],
                               cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    await_true(lambda: any((out / ".chunks").glob("chunk_*.npz")), "a committed chunk",
               process)
    process.send_signal(signum)
    _, err = process.communicate(timeout=AWAIT_S)
    assert process.returncode == 130, err
    lines = [line for line in err.strip().splitlines() if line.startswith("error")]
    assert "Traceback" not in err and len(lines) == 1 and "--resume" in lines[0], err
    assert not (out / "report.json").exists() and not (out / "manifest.json").exists()
    kept = [int(p.stem.split("_")[1]) for p in (out / ".chunks").glob("chunk_*.npz")]
    assert 1 <= len(kept) < 3
    resumed = run_cli_in_process(*arguments, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["by_month"][0]["samples"] == 30
    chunks = split(30, CHUNK_SIZE)
    assert report["run"]["flown_draws"] == 30 - sum(len(chunks[k]) for k in kept)


# -- bad input: refused before anything is read, flown or written -----------------------------
@pytest.mark.parametrize("months", ["0", "13", "7-6", "summer"])
def test_bad_months(months: str, tmp_path: Path) -> None:
    refused("availability", str(HEAVY), "--months", months, "--out", str(tmp_path / "o"),
            out=tmp_path / "o", message="--months: months 1-12")


def test_a_wind_file_that_is_not_a_model(tmp_path: Path) -> None:
    refused("availability", str(HEAVY), "--wind", str(WINDS / "calm.csv"), "--out",
            str(tmp_path / "o"), out=tmp_path / "o",
            message=f"{WINDS / 'calm.csv'}: not an HDF5 file")
    change = WINDS / "cape_canaveral_change" / "cape_canaveral_wind_change.h5"
    refused("availability", str(HEAVY), "--wind", str(change), "--out", str(tmp_path / "o"),
            out=tmp_path / "o", message=f"{change}: format: not a wind model")


def test_a_model_without_the_month(tmp_path: Path) -> None:
    january = tmp_path / "january.h5"
    write_models(january, [load_model(CAPE_MODEL, 1)], "the Cape's January alone")
    refused("availability", str(HEAVY), "--wind", str(january), "--months", "1,7", "--out",
            str(tmp_path / "o"), out=tmp_path / "o",
            message=f"{january}: holds no July model (it has 01)")


def test_a_set_without_a_model(tmp_path: Path) -> None:
    block = yaml.safe_load(HEAVY.read_text())["dispersions"]
    del block["wind"]
    block["plan_wind"] = str(WINDS / "cape_winter_mean.csv")
    block["flight_day"] = {"placard_fraction": 0.9}
    dispersions = tmp_path / "no_model.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": block}))
    refused("availability", str(HEAVY), "--dispersions", str(dispersions), "--out",
            str(tmp_path / "o"), out=tmp_path / "o",
            message=f"{dispersions}: wind.model: availability draws measured winds")


def test_workers_with_a_scheduler(tmp_path: Path) -> None:
    refused("availability", str(HEAVY), "--scheduler", "local:2", "--workers", "2", "--out",
            str(tmp_path / "o"), out=tmp_path / "o", message="--workers: sizes the local pool")

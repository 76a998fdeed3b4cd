"""`launchtool dispersions`: draws, per-sample seeds, resumption, failures, bad files, and the
sample mission end to end."""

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
from scipy.stats import truncnorm

from launchtool.config.dispersions import DispersionSet
from launchtool.dispersions.inputs import load_inputs
from launchtool.dispersions.procedures import OpenLoop
from launchtool.dispersions.sampling import (
    choice,
    correlate,
    perturbation,
    unit_draws,
)
from launchtool.dispersions.statistics import minimum_samples
from launchtool.simulation.results import Status
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    await_true,
    files_opened,
    run_cli,
    run_cli_in_process,
)
from tests.netcdf_support import assert_reads_as_netcdf

HEAVY = MISSIONS / "heavy_185km.yaml"
CAPE_MODEL = REPO / "winds" / "cape_canaveral" / "cape_canaveral_rra2019.h5"  # its plan wind
N_DRAWS = 100_000


def _set(entries: list[dict], **extra) -> DispersionSet:
    return DispersionSet.model_validate({"entries": entries, **extra})


# -- draws ----------------------------------------------------------------------------------
@pytest.mark.parametrize("sampling", ["random", "lhs", "sobol"])
def test_distributions_have_their_moments(sampling: str) -> None:
    dispersion = _set([
        {"target": "payload_mass_kg", "name": "n", "perturbation": "additive",
         "three_sigma": 30.0, "mean": 5.0},
        {"target": "payload_mass_kg", "name": "t", "perturbation": "additive",
         "distribution": "truncated_normal", "sigma": 2.0, "lower": -1.0, "upper": 4.0},
        {"target": "payload_mass_kg", "name": "u", "perturbation": "additive",
         "distribution": "uniform", "lower": -3.0, "upper": 1.0},
    ])
    units = unit_draws(3, sampling, 11, np.arange(N_DRAWS), N_DRAWS)
    n, t, u = (perturbation(e, units[:, j]) for j, e in enumerate(dispersion.entries))
    se = 4.0 / np.sqrt(N_DRAWS)  # four standard errors of a mean, in sigmas
    assert abs(n.mean() - 5.0) < se * 10.0 and abs(n.std() - 10.0) < 0.1
    exact = truncnorm((-1.0) / 2.0, 4.0 / 2.0, loc=0.0, scale=2.0)
    assert abs(t.mean() - exact.mean()) < se * exact.std() and t.min() >= -1.0 and t.max() <= 4.0
    assert abs(t.std() - exact.std()) < 0.01 * exact.std()
    assert abs(u.mean() + 1.0) < se * 4.0 / np.sqrt(12) and abs(u.var() - 16.0 / 12) < 0.02


def test_correlation_matrix_is_reproduced() -> None:
    matrix = [[1.0, 0.8, -0.3], [0.8, 1.0, 0.1], [-0.3, 0.1, 1.0]]
    names = ["a", "b", "c"]
    dispersion = _set([{"target": "payload_mass_kg", "name": k, "perturbation": "additive",
                        "sigma": 1.0} for k in names],
                      correlations=[{"entries": names, "matrix": matrix}])
    units = correlate(unit_draws(3, "random", 3, np.arange(N_DRAWS), N_DRAWS), names, dispersion)
    values = np.array([perturbation(e, units[:, j]) for j, e in enumerate(dispersion.entries)])
    assert np.allclose(np.corrcoef(values), matrix, atol=0.01)
    assert np.allclose(values.std(axis=1), 1.0, atol=0.01)


def test_weighted_choice_frequencies() -> None:
    weights = np.array([1.0, 0.0, 3.0])
    picks = choice(weights, unit_draws(1, "random", 5, np.arange(N_DRAWS), N_DRAWS)[:, 0])
    frequencies = np.bincount(picks, minlength=3) / N_DRAWS
    assert frequencies[1] == 0.0 and abs(frequencies[2] - 0.75) < 0.005


def test_random_draws_depend_on_the_sample_alone() -> None:
    """Sample i's draw is the same whoever draws it, alone or in any set."""
    full = unit_draws(4, "random", 7, np.arange(100), 100)
    alone = unit_draws(4, "random", 7, [42], 5)
    assert np.array_equal(full[42], alone[0])


def test_time_major_copy_reads_back_every_block(tmp_path: Path, monkeypatch) -> None:
    """Chunks of any size, across the copy's buffer, read back a block of time points at a
    time as the (samples x times) array they make; a copy missing samples is refused."""
    from launchtool.dispersions.executor import TimeMajorCopy

    monkeypatch.setattr(TimeMajorCopy, "SLAB", 7)
    rng = np.random.default_rng(2)
    chunks = [rng.normal(size=(k, 13)) for k in (10, 3, 1, 10, 6)]
    whole = np.concatenate(chunks)
    copy = TimeMajorCopy(tmp_path / "q", 30, 13)
    for chunk in chunks:
        copy.write(chunk)
    copy.finish()
    for columns in (slice(0, 13), slice(0, 1), slice(4, 9), slice(12, 13)):
        assert np.array_equal(copy.read(columns), whole[:, columns])
    short = TimeMajorCopy(tmp_path / "short", 31, 13)
    for chunk in chunks:
        short.write(chunk)
    with pytest.raises(ValueError, match="30 of 31 samples"):
        short.finish()


def test_a_sample_worker_imports_no_solver_and_no_statistics() -> None:
    """What a dispersion worker imports to fly its procedures (the worker and every
    procedure class) leaves out scipy.optimize and scipy.stats: a re-plan imports the solver
    when it solves, the statistics are the parent's; each costs a worker's start-up."""
    script = ("import sys, launchtool.dispersions.worker, launchtool.dispersions.procedures\n"
              "print(sorted(m for m in sys.modules if m.startswith(('scipy.optimize',"
              " 'scipy.stats'))))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=REPO, timeout=600)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


# -- the sample mission -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def sample_run(tmp_path_factory: pytest.TempPathFactory):
    """200 retarget samples, seed 7, plan optimised first."""
    out = tmp_path_factory.mktemp("dispersions")
    result = run_cli("dispersions", str(HEAVY), "--samples", "200", "--seed", "7",
                     "--procedure", "retarget", "--out", str(out))
    return result, out


@pytest.mark.slow
def test_sample_mission_end_to_end(sample_run) -> None:
    result, out = sample_run
    assert result.returncode == 0, result.stderr
    for name in ("dispersions.h5", "report.json", "report.md", "margin_distribution.png",
                 "q_alpha_envelope.png", "sensitivity.png", "plan/optimized_steering.yaml"):
        assert (out / name).is_file(), name
    assert not (out / ".chunks").exists()
    report = json.loads((out / "report.json").read_text())
    assert report["procedure"] == "retarget" and report["seed"] == 7
    samples = report["samples"]
    assert samples["requested"] == samples["completed"] == 200
    assert sum(samples["by_status"].values()) == 200
    assert samples["by_status"].get("inserted", 0) > 100
    margin = report["propellant_margin_kg"]
    assert margin["std"] > 10.0
    assert margin["min"] <= margin["percentiles"]["50"] <= margin["max"]
    fpr = report["flight_performance_reserve_kg"]
    # 200 samples cannot establish the 0.99865 / 90 % bound: the report says how many can.
    assert fpr["established"] is False and fpr["fpr_kg"] is None
    assert fpr["minimum_samples"] == minimum_samples(0.99865, 0.90)
    assert fpr["gaussian_fpr_kg"] == pytest.approx(3.0 * margin["std"], rel=1e-9)
    success = report["success_probability"]
    assert 0.0 < success["lower_bound"] < success["estimate"] <= 1.0
    assert set(report["placards"]) == {"max_dynamic_pressure_Pa", "max_q_alpha_Pa_rad",
                                       "fairing_heating_W_m2"}
    names = [row["name"] for row in report["sensitivity"]]
    assert "wind_tailwind_mps" in names and "core2_isp" in names  # the model's winds
    shares = [row["variance_share"] for row in report["sensitivity"]]
    assert shares == sorted(shares, reverse=True)
    with h5py.File(out / "dispersions.h5") as h5:
        assert h5.attrs["seed"] == 7 and h5.attrs["input_hash"] == report["input_hash"]
        group = h5["samples"]
        for name, dataset in group.items():
            assert "units" in dataset.attrs, name
            assert dataset.shape[0] == 200
        assert np.array_equal(group["index"][:], np.arange(200))
        assert group["srm_thrust"].attrs["units"] == "1"
        assert "status" in h5["nominal"].attrs and h5["nominal"].attrs["status"] == "inserted"
        inserted = group["status"][:] == Status.INSERTED.code
        assert np.all(np.isfinite(group["propellant_margin_kg"][inserted]))
    assert "propellant margin" in result.stdout and "samples/s" in result.stdout
    sizes = assert_reads_as_netcdf(out / "dispersions.h5", {
        "samples": {"sample"}, "q_alpha_envelope": {"sample", "time"},
        "nominal": {"time", "axis", "element", "event"}})
    assert sizes["samples"]["sample"] == 200
    assert report["altitude_reference"]["altitude_m"].startswith("geodetic")


@pytest.mark.slow
def test_a_dispersion_set_loads_into_pandas_as_the_readme_says(sample_run) -> None:
    """The README's three lines: the /samples table as a pandas DataFrame, one row per
    sample, indexed by the sample's number."""
    import xarray as xr

    _, out = sample_run
    samples = xr.open_dataset(out / "dispersions.h5", engine="h5netcdf", group="samples")
    table = samples.to_dataframe()
    samples.close()
    assert list(table.index) == list(range(200)) and table.index.name == "sample"
    with h5py.File(out / "dispersions.h5") as h5:
        margin = h5["samples/propellant_margin_kg"][:]
    assert np.array_equal(table["propellant_margin_kg"].to_numpy(), margin, equal_nan=True)


def _steering(sample_run) -> Path:
    return sample_run[1] / "plan" / "optimized_steering.yaml"


def _rows(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path) as h5:
        return {name: dataset[:] for name, dataset in h5["samples"].items()}


@pytest.mark.slow
def test_serial_and_two_workers_give_identical_rows(sample_run, tmp_path: Path) -> None:
    tables = []
    for workers in ("1", "2"):
        out = tmp_path / workers
        # One worker in this process; two in a process of their own (a pool forks only a
        # process that runs no other thread, as pytest-xdist's worker does).
        run = run_cli_in_process if workers == "1" else run_cli
        result = run("dispersions", str(HEAVY), "--samples", "30", "--seed", "3",
                         "--mode", "retarget", "--steering", str(_steering(sample_run)),
                         "--workers", workers, "--out", str(out),
                         *(["--verbose"] if workers == "1" else []))
        assert result.returncode == 0, result.stderr
        tables.append(_rows(out / "dispersions.h5"))
        if workers == "1":  # --verbose: every placard and the three largest drivers
            report = json.loads((out / "report.json").read_text())
            placards = [line.split()[1].rstrip(":") for line in result.stdout.splitlines()
                        if line.startswith("  placard ")]
            drivers = [line.split()[1].rstrip(":") for line in result.stdout.splitlines()
                       if line.startswith("  driver ")]
            assert placards == list(report["placards"])
            assert drivers == [row["name"] for row in report["sensitivity"][:3]]
    serial, parallel = tables
    assert serial.keys() == parallel.keys()
    for name in serial:
        assert np.array_equal(serial[name], parallel[name], equal_nan=True), name
    # --only re-flies one sample alone to the same bits, and writes its history.
    out = tmp_path / "1"
    result = run_cli_in_process("dispersions", str(HEAVY), "--samples", "30", "--seed", "3",
                                "--procedure", "retarget", "--steering", str(_steering(sample_run)),
                                "--only", "17", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert (out / "sample_17.h5").is_file()
    line = [s for s in result.stdout.splitlines() if s.strip().startswith("max_q_alpha")][0]
    assert float(line.split("=")[1]) == serial["max_q_alpha_Pa_rad"][17]
    margin_line = [s for s in result.stdout.splitlines()
                   if s.strip().startswith("propellant_margin_kg")][0]
    assert np.array_equal(float(margin_line.split("=")[1]), serial["propellant_margin_kg"][17],
                          equal_nan=True)


@pytest.mark.slow
def test_resume_after_kill_gives_the_uninterrupted_rows(sample_run, tmp_path: Path) -> None:
    """A run killed (SIGKILL) in the middle, resumed, gives the uninterrupted run's rows bit
    for bit; a changed input is refused. The kill lands at a known point: the killed run
    starts as a resume of a run that committed nothing (the uninterrupted run's input
    hash), whose fourth chunk's temporary file is a FIFO, so it commits three chunks and
    then waits (to fly the fourth, or for a reader of the FIFO) until it is killed."""
    arguments = [str(HEAVY), "--samples", "600", "--seed", "5", "--mode", "open_loop",
                 "--steering", str(_steering(sample_run)), "--workers", "1"]
    reference = tmp_path / "reference"
    result = run_cli_in_process("dispersions", *arguments, "--out", str(reference))
    assert result.returncode == 0, result.stderr
    out = tmp_path / "killed"
    chunks = out / ".chunks"
    chunks.mkdir(parents=True)
    digest = json.loads((reference / "report.json").read_text())["input_hash"]
    (chunks / "manifest.json").write_text(json.dumps({"input_hash": digest}) + "\n")
    gate = chunks / "chunk_000003.tmp"
    os.mkfifo(gate)
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", "dispersions",
                                *arguments, "--out", str(out), "--resume"], cwd=REPO,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    await_true((chunks / "chunk_000002.npz").exists, "the third chunk", process)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=AWAIT_S)
    assert sorted(p.name for p in chunks.glob("chunk_*.npz")) == [
        f"chunk_{k:06d}.npz" for k in range(3)]
    assert not (out / "dispersions.h5").exists()  # nothing under a final name
    # What a kill during a commit leaves: the chunk's torn temporary file.
    gate.unlink()
    gate.write_bytes(b"PK\x03\x04" + bytes(64))
    # A changed input is refused.
    changed = run_cli_in_process("dispersions", *arguments[:-2], "--workers", "1", "--seed", "6",
                                 "--out", str(out), "--resume")
    assert changed.returncode == 2 and "input hash" in changed.stderr
    resumed = run_cli_in_process("dispersions", *arguments, "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    expected, got = _rows(reference / "dispersions.h5"), _rows(out / "dispersions.h5")
    for name in expected:
        assert np.array_equal(expected[name], got[name], equal_nan=True), name


@pytest.mark.slow
def test_wind_choice_reaches_the_flight(sample_run, tmp_path: Path) -> None:
    """Two samples differing only in the wind profile differ in max q-alpha."""
    from tests.conftest import WINDS

    block = yaml.safe_load(HEAVY.read_text(encoding="utf-8"))["dispersions"]
    block["wind"] = {"choose_from": str(WINDS / "cape_winter_set")}
    block["plan_wind"] = {**block["plan_wind"], "model": str(CAPE_MODEL)}
    block.pop("flight_day")
    dispersions = tmp_path / "set.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": block}), encoding="utf-8")
    inputs = load_inputs(HEAVY, _steering(sample_run), dispersions)
    procedure = OpenLoop(inputs.planning, "3dof", inputs, 0)
    values = np.array([i.nominal if i.entry is not None else 0.0 for i in procedure.inputs])
    wind = [i.column for i in procedure.inputs].index("wind_profile")
    q_alpha = []
    for profile in (0.0, 5.0):
        values[wind] = profile
        q_alpha.append(procedure.fly(values).result.placards.max_q_alpha_Pa_rad)
    assert abs(q_alpha[0] - q_alpha[1]) > 10.0


@pytest.mark.slow
def test_failed_samples_are_rows(sample_run, tmp_path: Path) -> None:
    """Payloads up to 60 t more than the vehicle lifts: failures are flagged rows."""
    dispersions = tmp_path / "heavy_payload.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": {"entries": [
        {"target": "payload_mass_kg", "perturbation": "additive", "distribution": "uniform",
         "lower": 0.0, "upper": 60000.0}],
        "plan_wind": {"model": str(CAPE_MODEL), "month": 1, "profile": "mean"}}}))
    result = run_cli_in_process("dispersions", str(HEAVY), "--dispersions", str(dispersions),
                                "--samples", "20", "--mode", "open_loop", "--steering",
                                str(_steering(sample_run)), "--workers", "1", "--out",
                                str(tmp_path / "o"), "--quiet")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["samples"]["completed"] == 20
    # --quiet: no progress bar, one line with the counts and the margin statistics.
    assert result.stderr == "" and len(result.stdout.splitlines()) == 1
    assert result.stdout.startswith("20 samples (open_loop, 3dof): ")
    assert f"std {report['propellant_margin_kg']['std']:.1f} kg" in result.stdout
    failed = sum(v for k, v in report["samples"]["by_status"].items() if k != "inserted")
    assert failed >= 5
    rows = _rows(tmp_path / "o" / "dispersions.h5")
    assert len(rows["status"]) == 20


@pytest.mark.parametrize(("block", "where", "words"), [
    ({"entries": [{"target": "elements.srm.thrust", "perturbation": "multiplicative",
                   "sigma": 0.01}]}, "entries[0].target", "element fields"),
    ({"entries": [{"target": "payload_mass_kg", "perturbation": "additive", "sigma": 1.0,
                   "three_sigma": 3.0}]}, "entries[0]", "exactly one of sigma"),
    ({"entries": [{"target": "payload_mass_kg", "name": "a", "perturbation": "additive",
                   "sigma": 1.0},
                  {"target": "elements.core1.dry_mass_kg", "name": "b",
                   "perturbation": "additive", "sigma": 1.0}],
      "correlations": [{"entries": ["a", "b"], "matrix": [[1.0, 1.2], [1.2, 1.0]]}]},
     "correlations[0]", "[-1, 1]"),
    ({"wind": {"choose_from": "no_such_folder/"}}, "wind.choose_from", "not found"),
    ({"entries": [{"target": "payload_mass_kg", "perturbation": "percent", "sigma": 1.0}]},
     "perturbation", "multiplicative"),
])
def test_bad_dispersion_files_are_one_line_errors(tmp_path: Path, block: dict, where: str,
                                                  words: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"dispersions": block}))
    out = tmp_path / "out"
    result = run_cli_in_process("dispersions", str(HEAVY), "--dispersions", str(path), "--samples",
                                "5", "--out", str(out))
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert str(path) in line and where in line and words in line, line
    assert not out.exists()


@pytest.mark.slow
def test_rotational_targets_reach_the_enhanced_model(sample_run, tmp_path: Path) -> None:
    """A cg offset and the pitch-loop gains change the enhanced 3DOF's flight; the plain
    3DOF refuses them (it has no pitch loop)."""
    dispersions = tmp_path / "rotational.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": {
        "plan_wind": str(REPO / "winds" / "cape_winter_mean.csv"),
        "entries": [
            {"target": "mass_properties.cg_offset_m", "perturbation": "additive",
             "three_sigma": 0.3},
            {"target": "autopilot.rate_gain_scale", "perturbation": "multiplicative",
             "three_sigma": 0.1}]}}))
    inputs = load_inputs(HEAVY, _steering(sample_run), dispersions)
    procedure = OpenLoop(inputs.planning, "enhanced", inputs, 0)
    q_alpha = [procedure.fly(np.array(values)).result.placards.max_q_alpha_Pa_rad
               for values in ([0.0, 1.0], [0.5, 1.0], [0.0, 1.3])]
    assert q_alpha[0] != q_alpha[1] and q_alpha[0] != q_alpha[2]
    result = run_cli_in_process("dispersions", str(HEAVY), "--dispersions", str(dispersions),
                                "--samples", "3", "--out", str(tmp_path / "o"))
    assert result.returncode == 2 and "use --model enhanced" in result.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_readme_states_the_current_dispersion_figures(sample_run) -> None:
    """The README's dispersions example is this fixture's command: its figures match the
    code's (within 1 kg and 1 sample; the README prints 0.1 kg)."""
    result, _ = sample_run
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    command = ("$ launchtool dispersions missions/heavy_185km.yaml --procedure retarget "
               "--samples 200 --seed 7")
    readme = readme[readme.index(command):]  # its output, after the default command's
    pattern = (r"propellant margin: nominal ([0-9.]+) kg, mean ([0-9.]+) kg, std ([0-9.]+) kg")
    import re

    stated = re.search(pattern, readme)
    measured = re.search(pattern, result.stdout)
    assert stated and measured, "the README quotes no dispersions result"
    for a, b in zip(stated.groups(), measured.groups(), strict=True):
        assert abs(float(a) - float(b)) < 1.0
    counts = r"200 samples \(retarget, 3dof\): inserted (\d+)"
    assert abs(int(re.search(counts, readme)[1]) - int(re.search(counts, result.stdout)[1])) <= 1


@pytest.mark.slow
def test_a_run_reads_each_input_file_once(tmp_path: Path) -> None:
    """Mission, vehicle, wind, dispersion file, every wind-set profile, plan wind and
    change model are each opened once by a whole run (in this process, one worker): what was
    read travels as objects, and the input hash is taken over the same bytes."""

    from launchtool.config.files import load_mission
    from tests.conftest import WINDS, run_cli_in_process

    block = yaml.safe_load(HEAVY.read_text(encoding="utf-8"))["dispersions"]
    block["wind"] = {"choose_from": str(WINDS / "cape_winter_set")}
    block["plan_wind"] = str(WINDS / "cape_winter_mean.csv")
    change = HEAVY.parent / block["flight_day"]["change_model"]
    block["flight_day"] = {**block["flight_day"], "change_model": str(change), "month": 1}
    dispersions = tmp_path / "set.yaml"  # the mission's set, in a file of its own
    dispersions.write_text(yaml.safe_dump({"dispersions": block}), encoding="utf-8")
    # The run plans in the set's own plan wind (the sample run's plan, made in the model's
    # January mean, cuts off short of orbit in this winter mean: a suborbital nominal).
    loaded = load_mission(HEAVY)
    assert loaded.wind_path is not None
    inputs = {HEAVY, loaded.vehicle_path, loaded.wind_path, dispersions,
              WINDS / "cape_winter_mean.csv", *(WINDS / "cape_winter_set").glob("*.csv"),
              change}
    inputs = {os.path.realpath(path) for path in inputs}
    assert len(inputs) == 22
    result, opened = files_opened(lambda: run_cli_in_process(
        "dispersions", str(HEAVY), "--dispersions", str(dispersions),
        "--samples", "20", "--mode", "open_loop", "--workers", "1", "--out",
        str(tmp_path / "out")))
    assert result.returncode == 0, result.stderr
    assert {path: opened[path] for path in inputs} == dict.fromkeys(inputs, 1)
    others = [path for path in opened if path not in inputs and path.startswith(
        (str(REPO / "missions"), str(REPO / "winds")))]
    assert others == []  # and no other file of the missions or the winds


@pytest.mark.slow
def test_a_procedure_is_one_class(sample_run, tmp_path: Path, monkeypatch) -> None:
    """A new procedure is one class, registered: the command flies it as a mode, and its
    success rule, description, own column and own block reach the files, with no change
    elsewhere."""
    from dataclasses import dataclass

    from launchtool.dispersions.procedures import (
        PROCEDURES,
        OpenLoop,
        ProcedureMarkdown,
        SampleFlight,
    )
    from launchtool.dispersions.samples import SampleResult
    from launchtool.dispersions.statistics import SuccessRule
    from tests.conftest import run_cli_in_process

    @dataclass(frozen=True)
    class LoadsResult(SampleResult):
        q_alpha_share: float = 0.0  # of the placard

        def row(self) -> dict[str, float]:
            return {**super().row(), "q_alpha_share": self.q_alpha_share}

    class PeakLoads(OpenLoop):
        name = "peak_loads"
        description = "the plan flown open loop, its peak q-alpha reported"
        success = SuccessRule("inserted, whatever is left", requires_target=False)
        columns = {"q_alpha_share": "1"}

        def fly(self, values, index=None, record=True):
            flown = super().fly(values, index, record)
            share = (flown.result.placards.max_q_alpha_Pa_rad
                     / self.info.mission.placards.max_q_alpha_Pa_rad)
            return SampleFlight(LoadsResult(**vars(flown.result), q_alpha_share=share),
                                flown.flight)

        def report_blocks(self, table):
            return {"median_q_alpha_share": float(np.median(table["q_alpha_share"]))}

        def markdown(self, document):
            return ProcedureMarkdown(after_counts=[
                f"Median peak q-alpha {document['median_q_alpha_share']:.3f} of the placard.",
                ""])

    monkeypatch.setitem(PROCEDURES, PeakLoads.name, PeakLoads)
    out = tmp_path / "out"
    result = run_cli_in_process("dispersions", str(HEAVY), "--mode", "peak_loads",
                                "--samples", "10", "--steering", str(_steering(sample_run)),
                                "--workers", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("10 samples (peak_loads, 3dof): ")
    report = json.loads((out / "report.json").read_text())
    rows = _rows(out / "dispersions.h5")
    with h5py.File(out / "dispersions.h5") as h5:
        assert h5["samples/q_alpha_share"].attrs["units"] == "1"
    limit = report["placards"]["max_q_alpha_Pa_rad"]["limit"]
    assert np.array_equal(rows["q_alpha_share"], rows["max_q_alpha_Pa_rad"] / limit)
    assert report["procedure_description"] == PeakLoads.description
    assert report["success_probability"]["definition"] == "inserted, whatever is left"
    median = float(np.median(rows["q_alpha_share"]))
    assert report["median_q_alpha_share"] == median
    assert f"Median peak q-alpha {median:.3f} of the placard." in (out / "report.md").read_text()


@pytest.mark.slow
def test_only_reuses_the_finished_plan(sample_run) -> None:
    """--only in a finished run's folder flies its plan again (read from plan/, not
    optimised anew) and gives that run's row to the bit."""
    _, out = sample_run
    result = run_cli_in_process("dispersions", str(HEAVY), "--samples", "200", "--seed", "7",
                                "--procedure", "retarget", "--only", "5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "optimising" not in result.stderr
    expected = _rows(out / "dispersions.h5")
    values = {line.split(" = ")[0].strip(): float(line.split(" = ")[1])
              for line in result.stdout.splitlines() if " = " in line}
    for name in ("propellant_margin_kg", "max_q_alpha_Pa_rad", "payload", "wind_draw"):
        assert np.array_equal(values[name], expected[name][5], equal_nan=True), name

"""Outputs never destroy anything, write failures are one line and exit status 3, and a run's
output folder stays consistent through a crash (manifest.json written last, checked by
readers). Every test runs the command line and looks at the disk after: in a process of its
own where the process is part of what is tested (the optimisation that makes the folder, a
file-size limit, a kill, the exit status 3 of a failed write, a writer's temporaries named
by its pid), in this process otherwise (``run_cli_in_process``: the same app, exit codes
and streams, without an interpreter start per run)."""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import h5py
import pytest
import yaml

from launchtool.outputs.safety import run_files
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    WINDS,
    LineWatch,
    iteration_line,
    run_cli,
    run_cli_in_process,
)

ROOT = os.geteuid() == 0


def _copy_missions(folder: Path) -> Path:
    """missions/ and winds/ copied as in the repository; returns the heavy mission."""
    shutil.copytree(MISSIONS, folder / "missions")
    shutil.copytree(WINDS, folder / "winds")
    return folder / "missions" / "heavy_185km.yaml"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _snapshot(folder: Path) -> dict[str, str]:
    """Every regular file under ``folder`` with its hash (links and special files by kind)."""
    state = {}
    for path in sorted(folder.rglob("*")):
        mode = os.lstat(path).st_mode
        if stat.S_ISLNK(mode):
            state[str(path)] = "link -> " + os.readlink(path)
        elif stat.S_ISREG(mode):
            state[str(path)] = _digest(path)
        elif not stat.S_ISDIR(mode):
            state[str(path)] = "special"
    return state


def _refused(result: subprocess.CompletedProcess[str], status: int, path: Path,
             *words: str) -> str:
    """The run ended with ``status`` and one ``error: PATH: ...`` line, no traceback."""
    assert result.returncode == status, (result.returncode, result.stderr[-3000:])
    assert "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("error")]
    assert len(errors) == 1, result.stderr[-3000:]
    line = errors[0]
    assert line == result.stderr.strip().splitlines()[-1]
    assert line.startswith(f"error: {path}: "), line
    for word in words:
        assert word in line, line
    return line


def _temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


def _dead_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def _limited_cli(max_file_bytes: int, *args: str) -> subprocess.CompletedProcess[str]:
    """run_cli under a file-size limit (``ulimit -f``): a write past it fails with EFBIG
    as on a full disk, whoever runs the tests (root included; chmod does not stop root)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (max_file_bytes, max_file_bytes))

    return subprocess.run([sys.executable, "-m", "launchtool.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=1200, preexec_fn=limit)


@pytest.fixture(scope="module")
def optimized(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A finished optimisation of a copy of the heavy mission: (mission, output folder).
    It also warms the compiled-code cache, which a size-limited run could not write."""
    base = tmp_path_factory.mktemp("optimized")
    mission = _copy_missions(base)
    out = base / "opt"
    result = run_cli("optimize", str(mission), "--out", str(out))
    assert result.returncode == 0, result.stderr[-3000:]
    warm = run_cli("simulate", str(mission), "--out", str(base / "warm.h5"))
    assert warm.returncode == 0, warm.stderr
    return mission, out


# -- 1. --out never destroys anything ----------------------------------------------------------
@pytest.mark.parametrize("command, target", [
    ("simulate", "missions/heavy_185km.yaml"),
    ("simulate", "missions/vehicles/heavy_titan4_class.yaml"),
    ("simulate", "missions/../winds/design_cape_winter_95.csv"),
    ("optimize", "missions/heavy_185km.yaml"),
    ("compare", "missions/vehicles/heavy_titan4_class.yaml"),
    ("dispersions", "winds/cape_canaveral/cape_canaveral_rra2019.h5"),  # the set's wind model
])
def test_out_never_replaces_an_input(tmp_path: Path, command: str, target: str) -> None:
    mission = _copy_missions(tmp_path)
    before = _snapshot(tmp_path)
    out = tmp_path / target
    result = run_cli_in_process(command, str(mission), "--out", str(out))
    _refused(result, 2, out, "is this run's", "input")
    assert result.stdout == ""
    assert _snapshot(tmp_path) == before


@pytest.mark.slow
def test_out_never_replaces_the_steering_or_dispersion_file(optimized, tmp_path: Path) -> None:
    mission, done = optimized
    # compare --steering out/steering_3dof.yaml --out out: the run writes that name.
    out = tmp_path / "cmp"
    out.mkdir()
    steering = out / "steering_3dof.yaml"
    shutil.copy(done / "optimized_steering.yaml", steering)
    before = _snapshot(tmp_path)
    result = run_cli_in_process("compare", str(mission), "--steering", str(steering), "--out",
                                str(out))
    _refused(result, 2, steering, "is this run's steering file")
    # dispersions --dispersions FILE --out FILE (the folder form names the file itself).
    dispersions = tmp_path / "set.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": {"entries": [
        {"target": "payload_mass_kg", "perturbation": "additive", "sigma": 10.0}]}}))
    before = _snapshot(tmp_path)
    result = run_cli_in_process("dispersions", str(mission), "--dispersions", str(dispersions),
                                "--steering", str(done / "optimized_steering.yaml"), "--out",
                                str(dispersions), "--force")
    _refused(result, 2, dispersions, "is this run's dispersion file")
    assert _snapshot(tmp_path) == before


@pytest.mark.slow
def test_out_never_replaces_a_link_or_a_special_file(optimized, tmp_path: Path) -> None:
    mission, done = optimized
    target = tmp_path / "earlier.h5"
    shutil.copy(done / "trajectory.h5", target)
    link = tmp_path / "link.h5"
    link.symlink_to(target)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    before = _snapshot(tmp_path)
    for out in (link, fifo, Path("/dev/null")):
        result = run_cli_in_process("simulate", str(mission), "--out", str(out), "--force")
        _refused(result, 2, out, "not replaced" if out != link else "symbolic link")
    assert _snapshot(tmp_path) == before
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    # Folder form: the folder itself a link, or a file the run writes inside it a link.
    linked_folder = tmp_path / "linked"
    linked_folder.symlink_to(done)
    result = run_cli_in_process("optimize", str(mission), "--out", str(linked_folder))
    _refused(result, 2, linked_folder, "symbolic link")
    out = tmp_path / "opt"
    out.mkdir()
    (out / "report.json").symlink_to(mission)
    before = _snapshot(tmp_path)
    result = run_cli_in_process("optimize", str(mission), "--out", str(out), "--force")
    _refused(result, 2, out / "report.json")
    assert _snapshot(tmp_path) == before and os.path.islink(out / "report.json")


@pytest.mark.slow
def test_a_file_not_ours_is_replaced_only_with_force(optimized, tmp_path: Path) -> None:
    mission, _ = optimized
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes\n")
    result = run_cli_in_process("simulate", str(mission), "--out", str(notes))
    _refused(result, 2, notes, "not a launchtool output", "--force")
    assert notes.read_text() == "my notes\n"
    forced = run_cli_in_process("simulate", str(mission), "--out", str(notes), "--force")
    assert forced.returncode == 0, forced.stderr
    with h5py.File(notes) as h5:
        assert "tool_version" in h5.attrs
    again = run_cli_in_process("simulate", str(mission), "--out", str(notes))  # ours now: replaced
    assert again.returncode == 0, again.stderr
    # Ours, but another kind: an optimised steering never becomes an HDF5 file.
    steering = tmp_path / "optimized_steering.yaml"
    shutil.copy(optimized[1] / "optimized_steering.yaml", steering)
    result = run_cli_in_process("simulate", str(mission), "--out", str(steering))
    _refused(result, 2, steering, "yaml output", "--force")
    assert steering.read_bytes() == (optimized[1] / "optimized_steering.yaml").read_bytes()
    # Folder form: a file of a name the run writes, in a folder that is not a run's.
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("# my report\n")
    result = run_cli_in_process("optimize", str(mission), "--out", str(out))
    _refused(result, 2, out / "report.md", "--force")
    assert [p.name for p in out.iterdir()] == ["report.md"]
    assert (out / "report.md").read_text() == "# my report\n"


def test_simulate_out_an_existing_folder_writes_simulate_h5(optimized, tmp_path: Path) -> None:
    mission, _ = optimized
    result = run_cli_in_process("simulate", str(mission), "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert f"wrote {tmp_path / 'simulate.h5'}" in result.stdout
    with h5py.File(tmp_path / "simulate.h5") as h5:
        assert h5.attrs["tool_version"] and h5["trajectory"].attrs["status"] == "inserted"


# -- 2. write failures -------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["simulate", "optimize", "compare", "dispersions"])
def test_an_unwritable_output_fails_before_the_work(optimized, tmp_path: Path,
                                                    command: str) -> None:
    mission, done = optimized
    blocker = tmp_path / "somefile"
    blocker.write_text("a file, not a folder\n")
    out = blocker / ("x.h5" if command == "simulate" else "out")
    extra = ["--steering", str(done / "optimized_steering.yaml")] if command == "compare" else []
    result = run_cli(command, str(mission), *extra, "--out", str(out))
    _refused(result, 3, out, "somefile is not a folder")
    # Before the work: no result, no iteration of an optimisation, no compile of the core
    # (an optimisation's heading may come first).
    lines = result.stderr.splitlines()
    assert result.stdout == "" and not any(map(iteration_line(1), lines))
    assert not any(line.startswith("compiling the numerical core") for line in lines)
    assert blocker.read_text() == "a file, not a folder\n"


@pytest.mark.skipif(ROOT, reason="chmod does not stop root; the file-as-folder and the "
                    "size-limit tests cover the failure then")
def test_a_read_only_folder_fails_before_the_work(optimized, tmp_path: Path) -> None:
    mission, _ = optimized
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        for command, out in (("simulate", folder / "x.h5"), ("optimize", folder / "o")):
            result = run_cli(command, str(mission), "--out", str(out))
            _refused(result, 3, out, "Permission denied")
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o755)


@pytest.mark.slow
def test_a_failed_hdf5_write_loses_only_the_hdf5(optimized, tmp_path: Path) -> None:
    """A disk that fills while optimize writes: the steering and the reports are written
    first and kept (listed in a manifest marked incomplete), the HDF5 is absent (not the
    previous run's, which would contradict them), no temporary file stays; exit 3."""
    mission, done = optimized
    out = tmp_path / "opt"
    shutil.copytree(done, out)  # a previous, finished run in the folder
    assert (out / "trajectory.h5").stat().st_size > 60_000
    result = _limited_cli(60_000, "optimize", str(mission), "--out", str(out))
    _refused(result, 3, out / "trajectory.h5", "could not be written", "File too large",
             "manifest.json")
    assert not (out / "trajectory.h5").exists() and _temporaries(out) == []
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False and manifest["failed"] == "trajectory.h5"
    assert set(manifest["files"]) == {"initial_steering.yaml", "optimized_steering.yaml",
                                      "report.json", "report.md"}
    for name, digest in manifest["files"].items():
        assert _digest(out / name) == digest, name
    report = json.loads((out / "report.json").read_text())
    assert report["converged"] is True
    assert report["steering_sha256"] == _digest(out / "optimized_steering.yaml")
    replay = run_cli_in_process("simulate", str(mission), "--steering",
                                str(out / "optimized_steering.yaml"), "--out",
                                str(tmp_path / "replay.h5"))
    assert replay.returncode == 0, replay.stderr
    # simulate: the summary is printed, the file is not written, nothing is left behind.
    path = tmp_path / "sim" / "simulate.h5"
    result = _limited_cli(60_000, "simulate", str(mission), "--out", str(path))
    _refused(result, 3, path, "File too large")
    assert "propellant margin" in result.stdout
    assert list((tmp_path / "sim").iterdir()) == []


# -- 3. consistent output folders --------------------------------------------------------------
def test_the_manifest_names_every_file_of_the_run_and_comes_last(optimized) -> None:
    mission, out = optimized
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["command"] == "optimize"
    assert manifest["tool_version"] and len(manifest["input_hash"]) == 64
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert set(manifest["files"]) == on_disk - {"manifest.json"}
    assert set(manifest["files"]) <= set(run_files("optimize"))
    for name, digest in manifest["files"].items():
        assert _digest(out / name) == digest, name
    last = max((out / name).stat().st_mtime_ns for name in manifest["files"])
    assert (out / "manifest.json").stat().st_mtime_ns >= last
    assert str(mission) in manifest["inputs"]


@pytest.mark.slow
def test_a_steering_file_the_folder_does_not_vouch_for_is_refused(optimized,
                                                                  tmp_path: Path) -> None:
    mission, done = optimized
    out = tmp_path / "opt"
    shutil.copytree(done, out)
    steering = out / "optimized_steering.yaml"
    ok = run_cli_in_process("simulate", str(mission), "--steering", str(steering), "--out",
                            str(tmp_path / "ok.h5"))
    assert ok.returncode == 0, ok.stderr
    # Edited after the run: its bytes differ from the manifest's.
    steering.write_text(steering.read_text() + "# edited\n")
    for command in ("simulate", "compare", "dispersions"):
        result = run_cli_in_process(command, str(mission), "--steering", str(steering), "--out",
                                    str(tmp_path / command))
        _refused(result, 2, steering, "manifest.json")
        assert not (tmp_path / command).exists()
    # An interrupted run: the report is there, the manifest is not.
    shutil.copy(done / "optimized_steering.yaml", steering)
    (out / "manifest.json").unlink()
    result = run_cli_in_process("simulate", str(mission), "--steering", str(steering), "--out",
                                str(tmp_path / "no.h5"))
    _refused(result, 2, steering, "did not finish")
    assert not (tmp_path / "no.h5").exists()


@pytest.mark.slow
def test_a_killed_run_leaves_no_manifest_and_the_next_run_cleans_up(optimized,
                                                                    tmp_path: Path) -> None:
    mission, done = optimized
    out = tmp_path / "opt"
    shutil.copytree(done, out)  # the previous run said converged
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", "optimize",
                                str(mission), "--starts", "4", "--out", str(out)], cwd=REPO,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert process.stderr is not None
    stderr = LineWatch(process.stderr)
    stderr.await_line(iteration_line(3), "the line of iteration 3")
    process.kill()
    process.wait(timeout=AWAIT_S)
    stderr.text()
    # Fresh files may sit beside the stale report, but no manifest vouches for them.
    assert not (out / "manifest.json").exists()
    assert json.loads((out / "report.json").read_text())["converged"] is True  # stale
    result = run_cli_in_process("simulate", str(mission), "--steering",
                                str(out / "initial_steering.yaml"), "--out", str(tmp_path / "x.h5"))
    _refused(result, 2, out / "initial_steering.yaml", "did not finish")
    # What a killed writer leaves: temporaries named by its PID.
    dead = out / f".report.json.{_dead_pid()}.tmp"
    alive = out / f".report.md.{os.getpid()}.tmp"  # this test's process: alive
    dead.write_text("{")
    alive.write_text("#")
    again = run_cli("optimize", str(mission), "--out", str(out))
    assert again.returncode == 0, again.stderr[-3000:]
    assert not dead.exists() and alive.exists()
    alive.unlink()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True
    assert all(_digest(out / name) == digest for name, digest in manifest["files"].items())


@pytest.mark.slow
def test_compare_and_dispersions_folders_have_manifests(optimized, tmp_path: Path) -> None:
    mission, done = optimized
    steering = done / "optimized_steering.yaml"
    out = tmp_path / "cmp"
    result = run_cli_in_process("compare", str(mission), "--steering", str(steering), "--out",
                                str(out))
    assert result.returncode == 0, result.stderr[-3000:]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["command"] == "compare"
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert set(manifest["files"]) == on_disk - {"manifest.json"}
    assert set(manifest["files"]) <= set(run_files("compare", steering_given=True))
    replay = run_cli_in_process("simulate", str(mission), "--steering",
                                str(out / "steering_3dof.yaml"), "--out",
                                str(tmp_path / "three.h5"))
    assert replay.returncode == 0, replay.stderr
    # dispersions: the samples' input hash, and the chunks gone.
    dispersions = tmp_path / "set.yaml"
    dispersions.write_text(yaml.safe_dump({"dispersions": {"entries": [
        {"target": "payload_mass_kg", "perturbation": "additive", "sigma": 50.0}]}}))
    out = tmp_path / "disp"
    result = run_cli_in_process("dispersions", str(mission), "--dispersions", str(dispersions),
                                "--samples", "10", "--mode", "open_loop", "--workers", "1",
                                "--steering", str(steering), "--out", str(out))
    assert result.returncode == 0, result.stderr[-3000:]
    manifest = json.loads((out / "manifest.json").read_text())
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert set(manifest["files"]) == on_disk - {"manifest.json"}
    assert set(manifest["files"]) <= set(run_files("dispersions", steering_given=True))
    assert {"dispersions.h5", "report.json", "report.md"} <= set(manifest["files"])
    with h5py.File(out / "dispersions.h5") as h5:
        assert manifest["input_hash"] == h5.attrs["input_hash"]
    assert str(dispersions) in manifest["inputs"] and not (out / ".chunks").exists()


@pytest.mark.slow
def test_a_run_refused_for_bad_input_leaves_the_previous_folder_as_it_was(
        optimized, tmp_path: Path) -> None:
    """The input error comes after the run started (a variable's target is checked against
    the compiled mission): the previous run's files and manifest stay, the probe's folder
    does not."""
    mission, done = optimized
    data = yaml.safe_load(mission.read_text())
    data["optimization"]["variables"][1]["target"] = "srm_late_burn.pitch_deg"
    bad = mission.with_name("bad_target.yaml")
    bad.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "opt"
    shutil.copytree(done, out)
    before = _snapshot(tmp_path)
    result = run_cli_in_process("optimize", str(bad), "--out", str(out))
    _refused(result, 2, bad, "optimization.variables[1].target")
    assert _snapshot(tmp_path) == before
    fresh = tmp_path / "new" / "opt"
    result = run_cli_in_process("optimize", str(bad), "--out", str(fresh))
    _refused(result, 2, bad)
    assert not (tmp_path / "new").exists()

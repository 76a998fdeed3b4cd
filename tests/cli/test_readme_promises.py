"""The README's promises, its section "Conventions", each stated once and each held by tests.

- the exit-status table lists exactly the codes the tool uses, and a command here produces
  each one (with the one-line error the section promises);
- the limits the section states are the code's;
- every subsection (promise) names the tests that check its statements, and they exist;
- outside the section the README restates none of them.
"""

from __future__ import annotations

import importlib
import os
import re
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from launchtool.config.base import MAX_PHASES, MAX_RECORD_STEPS
from launchtool.config.loading import DEFAULT_MAX_FILE_BYTES, MAX_DEPTH
from launchtool.errors import ExitStatus
from launchtool.outputs.atomic import TEMPORARY
from launchtool.winds.text import DEFAULT_MAX_DATA_BYTES, MAX_DATA_BYTES_VARIABLE, MAX_LINE_BYTES
from tests.conftest import REPO, run_cli_in_process

README = (REPO / "README.md").read_text(encoding="utf-8")
HEADING = "## Conventions: exit status, errors, input, outputs"


def _section() -> str:
    start = README.index(HEADING)
    end = README.find("\n## ", start + len(HEADING))
    return README[start:end if end >= 0 else len(README)]


def _subsections() -> dict[str, str]:
    parts = _section().split("\n### ")[1:]
    return {part.splitlines()[0].strip(): part for part in parts}


def _exit_table() -> dict[int, str]:
    rows = re.findall(r"^\| (\d+) \| (.+) \|$", _subsections()["Exit status"], flags=re.M)
    return {int(code): meaning for code, meaning in rows}


# The tests that hold each promise (module::function), besides the checks of this file.
PROMISE_TESTS = {
    "Exit status": [
        "tests.cli.test_readme_promises::test_each_exit_status_is_produced",
        "tests.cli.test_cli_simulate::test_missed_target_exits_1_and_names_the_conditions",
        "tests.cli.test_optimize_cli::test_infeasible_target_stops_early_with_the_reason",
        "tests.cli.test_compare::test_no_verdict_from_a_non_converged_reoptimisation",
        "tests.cli.test_interruption::test_compare_whose_plan_cannot_converge_exits_1_and_writes_"
        "the_report",
        "tests.cli.test_interruption::test_optimize_stops_cleanly_and_keeps_the_best_point",
        "tests.cli.test_interruption::test_interrupt_outside_the_optimiser_is_one_line",
    ],
    "Errors are one line": [
        "tests.cli.test_readme_promises::test_each_exit_status_is_produced",
        "tests.cli.test_bad_input::test_bad_mission_field",
        "tests.cli.test_bad_input::test_bad_vehicle_field",
        "tests.cli.test_bad_input::test_bad_wind_file",
        "tests.cli.test_cli_conventions::test_a_usage_error_is_one_line",
    ],
    "Input is strict": [
        "tests.cli.test_readme_promises::test_the_stated_limits_are_the_code_s",
        "tests.cli.test_strict_input::test_duplicate_top_level_key_names_key_and_line",
        "tests.cli.test_strict_input::test_booleans_and_strings_are_not_numbers",
        "tests.cli.test_strict_input::test_exponent_floats_load_as_numbers",
        "tests.cli.test_strict_input::test_file_over_default_limit_is_refused_before_parsing",
        "tests.cli.test_strict_input::test_file_limit_is_configurable",
        "tests.cli.test_strict_input::test_nesting_limit",
        "tests.cli.test_strict_input::test_mission_bounds",
        "tests.cli.test_strict_input::test_the_sixdof_record_is_bounded",
        "tests.cli.test_strict_input::test_wrong_kind_of_file_given_on_the_command_line",
        "tests.cli.test_strict_input::test_wrong_kind_of_file_named_in_the_mission",
        "tests.cli.test_strict_input::test_a_path_in_a_dispersion_set_is_what_it_must_be",
        "tests.cli.test_winds_hostile::test_a_file_over_the_size_limit_is_refused_before_"
        "reading",
        "tests.cli.test_winds_hostile::test_binary_empty_and_endless_files",
        "tests.cli.test_bad_input::test_bad_mission_field",
    ],
    "One writer per folder, resources checked first": [
        "tests.cli.test_folder_lock::test_a_second_run_into_a_running_folder_is_refused",
        "tests.cli.test_folder_lock::test_a_killed_runs_lock_is_taken_over_and_said_so",
        "tests.cli.test_folder_lock::test_the_lock_is_reentrant_in_a_process_and_cleared_on_"
        "release",
        "tests.cli.test_run_resources::test_a_sample_count_no_disk_holds_is_refused_before_work",
        "tests.cli.test_run_resources::test_a_long_run_says_its_estimate_first",
    ],
    "Outputs never destroy anything": [
        "tests.cli.test_output_safety::test_out_never_replaces_an_input",
        "tests.cli.test_output_safety::test_out_never_replaces_the_steering_or_dispersion_file",
        "tests.cli.test_output_safety::test_out_never_replaces_a_link_or_a_special_file",
        "tests.cli.test_output_safety::test_a_file_not_ours_is_replaced_only_with_force",
        "tests.cli.test_output_safety::test_an_unwritable_output_fails_before_the_work",
        "tests.cli.test_output_safety::test_a_read_only_folder_fails_before_the_work",
        "tests.cli.test_output_safety::test_a_failed_hdf5_write_loses_only_the_hdf5",
    ],
    "Outputs are atomic": [
        "tests.cli.test_readme_promises::test_outputs_are_renamed_from_a_temporary_beside_them",
        "tests.cli.test_output_safety::test_the_manifest_names_every_file_of_the_run_and_comes_last",
        "tests.cli.test_output_safety::test_a_steering_file_the_folder_does_not_vouch_for_is_"
        "refused",
        "tests.cli.test_output_safety::test_a_killed_run_leaves_no_manifest_and_the_next_run_"
        "cleans_up",
        "tests.cli.test_output_safety::test_compare_and_dispersions_folders_have_manifests",
        "tests.cli.test_output_safety::test_a_failed_hdf5_write_loses_only_the_hdf5",
    ],
    "Quiet, verbose and the first run": [
        "tests.cli.test_cli_conventions::test_simulate_prints_at_each_verbosity",
        "tests.cli.test_cli_conventions::test_compiling_shows_the_notice_once",
        "tests.cli.test_cli_conventions::test_a_terminal_sees_a_spinner",
        "tests.cli.test_cli_conventions::test_a_command_shows_the_notice_while_it_compiles",
        "tests.cli.test_optimize_cli::test_verbose_optimize_lists_constraints_and_variables",
        "tests.cli.test_optimize_cli::test_poor_initial_guess_still_converges",
        "tests.cli.test_compare::test_compare_shows_the_progress_of_each_optimisation",
        "tests.cli.test_compare::test_no_verdict_from_a_non_converged_reoptimisation",
        "tests.cli.test_dispersions::test_failed_samples_are_rows",
        "tests.cli.test_dispersions::test_serial_and_two_workers_give_identical_rows",
    ],
}


def test_every_promise_names_tests_that_exist() -> None:
    assert set(_subsections()) == set(PROMISE_TESTS)
    for names in PROMISE_TESTS.values():
        for name in names:
            module, function = name.split("::")
            assert callable(getattr(importlib.import_module(module), function, None)), name


def test_the_promises_are_stated_once() -> None:
    """Outside the section no exit status is stated, nor the temporary-name rule or a
    limit; inside, each appears once."""
    section = _section()
    outside = README.replace(section, "")
    assert re.search(r"exit(s| status| code)?\s*(with\s*)?(status\s*)?[0-9]", outside,
                     flags=re.I) is None
    for phrase in (".NAME.PID.tmp", "10 MB", "64 levels", "1000 phases", "2,000,000",
                   "| 130 |", "ends by writing `manifest.json`"):
        assert phrase not in outside, phrase
        assert section.count(phrase) == 1, phrase


def test_the_exit_status_table_is_the_codes_the_tool_uses() -> None:
    assert sorted(_exit_table()) == sorted(int(status) for status in ExitStatus)


def test_the_stated_limits_are_the_code_s() -> None:
    text = " ".join(_subsections()["Input is strict"].split())
    megabytes = re.search(r"at most (\d+) MB", text)
    depth = re.search(r"(\d+) levels deep", text)
    phases = re.search(r"at most (\d+) phases", text)
    steps = re.search(r"([\d,]+) recorded steps", text)
    assert megabytes and depth and phases and steps, text
    assert int(megabytes[1]) * 1_000_000 == DEFAULT_MAX_FILE_BYTES
    assert int(depth[1]) == MAX_DEPTH
    assert int(phases[1]) == MAX_PHASES
    assert int(steps[1].replace(",", "")) == MAX_RECORD_STEPS
    data = re.search(r"at most (\d+) GB of text once decompressed \(`(\w+)`", text)
    line = re.search(r"no line longer than (\d+) kB", text)
    assert data and line, text
    assert int(data[1]) * 10**9 == DEFAULT_MAX_DATA_BYTES
    assert data[2] == MAX_DATA_BYTES_VARIABLE
    assert int(line[1]) * 1024 == MAX_LINE_BYTES


# -- a command for each exit status ------------------------------------------------------------
Producer = Callable[[Path, Path, pytest.MonkeyPatch], subprocess.CompletedProcess[str]]


def _success(tmp_path: Path, missions: Path, _: pytest.MonkeyPatch):
    return run_cli_in_process("validate", str(missions / "heavy_185km.yaml"))


def _no_result(tmp_path: Path, missions: Path, _: pytest.MonkeyPatch):
    """The flight inserts 115 km below a 300 km target."""
    mission = missions / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["target"]["altitude_m"] = 300000.0
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    return run_cli_in_process("simulate", str(mission), "--out", str(tmp_path / "x.h5"))


def _bad_input(tmp_path: Path, missions: Path, _: pytest.MonkeyPatch):
    return run_cli_in_process("validate", str(tmp_path / "no_such_mission.yaml"))


def _write_failed(tmp_path: Path, missions: Path, _: pytest.MonkeyPatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    return run_cli_in_process("schema", "--out", str(blocker / "schema"))


def _interrupted(tmp_path: Path, missions: Path, monkeypatch: pytest.MonkeyPatch):
    """SIGINT arrives while `simulate` flies, through the handler `main` installs."""
    import launchtool.interruption as interruption
    import launchtool.simulation.run as run

    def fly_interrupted(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        raise AssertionError("the signal did not stop the flight")

    monkeypatch.setattr(run, "fly", fly_interrupted)
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    interruption.install()
    try:
        return run_cli_in_process("simulate", str(missions / "heavy_185km.yaml"), "--out",
                                  str(tmp_path / "x.h5"))
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)


PRODUCERS: dict[int, Producer] = {0: _success, 1: _no_result, 2: _bad_input,
                                  3: _write_failed, 130: _interrupted}
ERROR_WORDS = {1: "target was missed: altitude_m", 2: "no_such_mission.yaml: file not found",
               3: "its folder cannot be created", 130: "error: interrupted (SIGINT)"}


@pytest.mark.parametrize("status", sorted(_exit_table()))
def test_each_exit_status_is_produced(status: int, tmp_path: Path, mission_copy: Path,
                                      monkeypatch: pytest.MonkeyPatch,
                                      compiled_core: None) -> None:
    """Each status of the table comes from a command; a failure says so in one line
    (``error: ...``), with no traceback, and leaves no temporary file."""
    assert status in PRODUCERS, f"no command here produces exit status {status}"
    result = PRODUCERS[status](tmp_path, mission_copy, monkeypatch)
    assert result.returncode == status, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    if status == ExitStatus.OK:
        assert result.stderr == ""
    else:
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
        assert ERROR_WORDS[status] in lines[0], lines[0]
    assert not [p for p in tmp_path.rglob("*") if TEMPORARY.match(p.name)]


def test_outputs_are_renamed_from_a_temporary_beside_them(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    """Every output is written as ``.NAME.PID.tmp`` beside NAME, renamed when complete."""
    import launchtool.outputs.atomic as atomic

    renames: list[tuple[Path, Path, bool]] = []
    replace = os.replace

    def recording_replace(source: str | os.PathLike, target: str | os.PathLike) -> None:
        renames.append((Path(source), Path(target), Path(target).exists()))
        replace(source, target)

    monkeypatch.setattr(atomic.os, "replace", recording_replace)
    result = run_cli_in_process("schema", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert sorted(target.name for _, target, _ in renames) == sorted(
        p.name for p in tmp_path.iterdir())
    for source, target, existed in renames:
        assert source.parent == target.parent and not existed
        match = TEMPORARY.match(source.name)
        assert match and match["name"] == target.name and int(match["pid"]) == os.getpid()
        assert not source.exists() and target.stat().st_size > 0


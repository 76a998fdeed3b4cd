"""What a new user tries first: --version, -h, the choices named in the help, a usage line
without placeholders, --quiet and --verbose, and the first-run notice while numba compiles.

All but --version run the app in this process (``run_cli_in_process``): the same app, exit
codes and streams, without an interpreter start per case.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

import pytest
import typer
from numba import njit
from rich.console import Console

from launchtool import __version__
from launchtool.cli import app
from launchtool.outputs.terminal import Verbosity, compile_notice, terminal
from tests.conftest import MISSIONS, run_cli, run_cli_in_process

HEAVY = MISSIONS / "heavy_185km.yaml"


def _commands(group: Any, prefix: str = "") -> list[str]:
    """Every command, those of sub-command groups (``winds import``) by their full name."""
    names = []
    for name, command in group.commands.items():
        if hasattr(command, "commands"):  # a group (typer's own click)
            names += _commands(command, f"{prefix}{name} ")
        else:
            names.append(f"{prefix}{name}")
    return sorted(names)


COMMANDS = _commands(typer.main.get_command(app))
# The arguments' metavars a usage line may end with.
ARGUMENTS = {"winds import": "SOUNDINGS", "winds fit": "SOURCE", "winds sample": "MODEL.h5",
             "winds stats": "SET|MODEL.h5", "winds fit-change": "SOUNDINGS"}


def test_version() -> None:
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"launchtool {__version__}"


@pytest.mark.parametrize(("command", "choices"), [
    ("simulate", "3dof|enhanced|6dof"), ("optimize", "3dof|enhanced"),
    ("compare", ""), ("dispersions", "flight_day|guided|retarget|open_loop"), ("validate", "")])
def test_short_help_names_the_choices(command: str, choices: str) -> None:
    result = run_cli_in_process(command, "-h")
    assert result.returncode == 0, result.stderr
    assert "Usage: launchtool" in result.stdout and "MISSION" in result.stdout
    assert choices in result.stdout
    assert "<bool>" not in result.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_usage_and_help_have_no_placeholders(command: str) -> None:
    """``Usage: launchtool simulate [OPTIONS] MISSION.yaml``: metavars, not typer's
    ``{MISSION}``, ``<path>`` or ``<int range>``; and every command has -q and -v."""
    result = run_cli_in_process(*command.split(), "-h")
    assert result.returncode == 0, result.stderr
    usage = result.stdout.splitlines()[0]
    wanted = f"Usage: launchtool {command} [OPTIONS]"
    argument = ARGUMENTS.get(command, "MISSION.yaml")
    assert usage in (wanted, f"{wanted} {argument}"), usage
    ranges = re.sub(r"\[(\d+<=)?x(<=\d+|>=\d+)?\]", "", result.stdout)  # [1<=x<=64]: a bound
    assert re.search(r"[{}<>]", ranges) is None, result.stdout
    assert "-q, --quiet" in result.stdout and "-v, --verbose" in result.stdout
    # Every option that takes a value names it (FILE, DIR, N...), never a bare type.
    for line in result.stdout.splitlines():
        match = re.match(r"^  (--[a-z-]+) (\S+)", line)
        if match:
            assert match[2].isupper() or "|" in match[2] or "." in match[2], line


def test_a_usage_error_is_one_line() -> None:
    result = run_cli_in_process("simulate")
    assert result.returncode == 2
    assert result.stderr.strip() == ("error: Missing argument 'MISSION.yaml'. "
                                     "(see launchtool simulate -h)")
    result = run_cli_in_process("--bogus")
    assert result.returncode == 2
    assert result.stderr.strip() == "error: No such option: --bogus (see launchtool -h)"
    bare = run_cli_in_process()  # no arguments at all: the help, not an error
    assert bare.stderr.startswith("Usage: launchtool [OPTIONS] COMMAND")


def test_quiet_and_verbose_together_are_refused(tmp_path: Path) -> None:
    result = run_cli_in_process("validate", str(HEAVY), "--quiet", "--verbose")
    assert result.returncode == 2
    assert result.stderr.strip() == "error: --quiet/--verbose: give one of them, not both"
    assert result.stdout == ""


def test_simulate_prints_at_each_verbosity(tmp_path: Path, compiled_core: None) -> None:
    """Quiet: the one-line result alone (with the margin); default: the summary and the
    file; verbose: that and one line per phase flown."""
    runs = {}
    for name, flags in (("quiet", ["--quiet"]), ("normal", []), ("verbose", ["--verbose"])):
        out = tmp_path / f"{name}.h5"
        result = run_cli_in_process("simulate", str(HEAVY), "--out", str(out), *flags)
        assert result.returncode == 0, result.stderr
        assert result.stderr == "" and out.is_file()
        runs[name] = result.stdout.splitlines()
    quiet, normal, verbose = runs["quiet"], runs["normal"], runs["verbose"]
    margin = next(line.split("margin ")[1] for line in normal if "propellant margin" in line)
    assert quiet == [f"{normal[0]}, propellant margin {margin}"]
    assert normal[-1] == f"  wrote {tmp_path / 'normal.h5'}"
    phases = [line for line in verbose if line.startswith("  phase ")]
    assert [line for line in verbose if line not in phases] == normal[:-1] + [
        f"  wrote {tmp_path / 'verbose.h5'}"]
    names = [line.split()[1].rstrip(":") for line in phases]
    assert names[0] == "vertical_rise" and names[-1] == "core2_burn" and len(names) == 10


# -- the first-run notice ---------------------------------------------------------------------
def _compile_a_function(module: str = "launchtool.simulation.probe") -> None:
    """Make numba compile a new function (never cached) that counts as one of ``module``:
    by default of the numerical core, whose compiles are announced."""

    def add_one(x: float) -> float:
        return x + 1.0

    add_one.__module__ = module
    njit(cache=False)(add_one)(1.0)


@pytest.mark.parametrize(("verbosity", "shown"), [
    (Verbosity.NORMAL, True), (Verbosity.VERBOSE, True), (Verbosity.QUIET, False)])
def test_compiling_shows_the_notice_once(verbosity: Verbosity, shown: bool,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    terminal.begin(verbosity)
    try:
        terminal.watch_compilation(cores=2)
        _compile_a_function()
        _compile_a_function()
    finally:
        terminal.end()
    captured = capsys.readouterr()
    assert captured.out == ""
    expected = ["compiling the numerical core (first run only, about 2 minutes)"]
    assert captured.err.splitlines() == (expected if shown else [])


def test_no_compile_of_the_core_no_notice(capsys: pytest.CaptureFixture[str]) -> None:
    """Already compiled (a cache hit is no compile), or a compile outside the core (the
    kernels the records are built with, before any input check ends): no notice."""

    def twice(x: float) -> float:
        return 2.0 * x

    twice.__module__ = "launchtool.simulation.probe"
    twice = njit(cache=False)(twice)
    twice(1.0)  # compiled before the watch starts
    terminal.begin(Verbosity.NORMAL)
    try:
        terminal.watch_compilation(cores=1)
        twice(2.0)
        _compile_a_function("launchtool.environment.probe")
    finally:
        terminal.end()
    assert capsys.readouterr().err == ""
    assert compile_notice(1) == "compiling the numerical core (first run only, about 1 minute)"


def test_a_terminal_sees_a_spinner(monkeypatch: pytest.MonkeyPatch) -> None:
    """On a terminal the notice is a rich status (spinner), gone once compiled."""
    screen = io.StringIO()
    monkeypatch.setattr(terminal, "console", Console(file=screen, force_terminal=True))
    terminal.begin(Verbosity.NORMAL)
    try:
        terminal.watch_compilation(cores=1)
        watcher = terminal._watcher
        _compile_a_function()
        assert watcher.spinner is None and watcher.told
    finally:
        terminal.end()
    assert compile_notice(1) in screen.getvalue()
    assert "\x1b[" in screen.getvalue()  # drawn and cleared with control sequences


def test_a_command_shows_the_notice_while_it_compiles(tmp_path: Path, compiled_core: None,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """`simulate` watches numba: a compile during its flight prints the notice (not with
    --quiet); the notice is gone once the command ends."""
    import launchtool.simulation.run as run

    real_fly = run.fly

    def fly_after_compiling(*args, **kwargs):
        _compile_a_function()
        return real_fly(*args, **kwargs)

    monkeypatch.setattr(run, "fly", fly_after_compiling)
    shown = run_cli_in_process("simulate", str(HEAVY), "--out", str(tmp_path / "a.h5"))
    quiet = run_cli_in_process("simulate", str(HEAVY), "--out", str(tmp_path / "b.h5"), "-q")
    assert shown.returncode == quiet.returncode == 0
    assert shown.stderr.splitlines() == [compile_notice(1)]
    assert quiet.stderr == ""
    assert terminal._watcher is None

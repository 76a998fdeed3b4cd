"""What a new user tries first: --version, -h, the choices named in the help."""

from __future__ import annotations

import pytest

from launchtool import __version__
from tests.conftest import run_cli


def test_version() -> None:
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"launchtool {__version__}"


@pytest.mark.parametrize(("command", "choices"), [
    ("simulate", "3dof|enhanced|6dof"), ("optimize", "3dof|enhanced"),
    ("compare", ""), ("dispersions", "open_loop|retarget|guided"), ("validate", "")])
def test_short_help_names_the_choices(command: str, choices: str) -> None:
    result = run_cli(command, "-h")
    assert result.returncode == 0, result.stderr
    assert "Usage: launchtool" in result.stdout and "MISSION" in result.stdout
    assert choices in result.stdout
    assert "<bool>" not in result.stdout

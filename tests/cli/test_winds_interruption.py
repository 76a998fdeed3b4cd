"""Ctrl-C and SIGTERM during `winds sample` and `winds import` (issue 23): exit 130, and
never part of a set under the final names. A signal while the set is written waits for
the set and its manifest to be whole; one before leaves no folder at all."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import AWAIT_S, REPO, await_true
from tests.winds_support import CAPE_MODEL, edmonton

COUNT = 20_000  # profiles: writing them takes a second or two


def _start(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "launchtool.cli", *args], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has installed a handler for ``signum`` (Linux: its SigCgt
    mask), which the command line does before it reads anything."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    return False


def _whole(folder: Path, count: int) -> None:
    """The folder holds a complete set: its manifest lists exactly its profiles."""
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["complete"] is True
    profiles = sorted(p.name for p in folder.glob("*.csv"))
    assert len(profiles) == count and sorted(manifest["files"]) == profiles
    assert not list(folder.glob(".*.tmp"))


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_the_set_is_written_leaves_it_whole(tmp_path: Path,
                                                           signum: int) -> None:
    out = tmp_path / "set"
    process = _start("winds", "sample", str(CAPE_MODEL), "--month", "1", "--count",
                     str(COUNT), "--seed", "1", "--out", str(out))
    await_true(lambda: out.is_dir() and any(out.glob(".*.tmp")), "the first profile written",
               process)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=AWAIT_S)
    assert process.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1].startswith("error: interrupted")
    _whole(out, COUNT)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_before_the_set_is_written_leaves_nothing(tmp_path: Path,
                                                           signum: int) -> None:
    """Early in the import of 20 years of Edmonton soundings (it reads them for seconds
    before it writes a file)."""
    source = edmonton()
    out = tmp_path / "set"
    process = _start("winds", "import", str(source), "--month", "1", "--out", str(out),
                     "--verbose")
    # SIGTERM's handler is the command line's own (Python catches SIGINT from the start).
    await_true(lambda: _catches(process.pid, signal.SIGTERM), "its signal handlers", process)
    process.send_signal(signum)  # it is reading the file: seconds before it writes
    _, stderr = process.communicate(timeout=AWAIT_S)
    assert process.returncode == 130, stderr
    assert not out.exists()

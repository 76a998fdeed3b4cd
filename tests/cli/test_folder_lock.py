"""One writer per output folder (outputs/folder_lock.py): a second run into a folder a run
is writing is refused at once, whatever its command, with the holder's pid and command
line, exit 2, and writes nothing; a lock left by a killed run is taken over, and the run
says so; a run that ended releases it.

The first run is held at a known point: a resume whose next chunk's temporary file is a
FIFO waits there, holding its lock, until it is killed (as in test_dispersions.py).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from launchtool.outputs.folder_lock import folder_lock, lock_path
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    await_true,
    one_start_plan,
    run_cli_in_process,
)

HEAVY = MISSIONS / "heavy_185km.yaml"


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return one_start_plan(tmp_path_factory.mktemp("plan"))


def _arguments(plan: Path, out: Path, seed: int = 5) -> list[str]:
    return [str(HEAVY), "--samples", "200", "--seed", str(seed), "--procedure", "open_loop",
            "--steering", str(plan), "--workers", "1", "--out", str(out)]


@pytest.fixture(scope="module")
def input_hash(plan: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    """The input hash of the runs of :func:`_arguments` (seed 5), from a finished run."""
    reference = tmp_path_factory.mktemp("reference") / "out"
    result = run_cli_in_process("dispersions", *_arguments(plan, reference))
    assert result.returncode == 0, result.stderr
    return json.loads((reference / "report.json").read_text())["input_hash"]


@pytest.fixture
def held(plan: Path, input_hash: str, tmp_path: Path):
    """A dispersions run into tmp_path/out, waiting on its second chunk: (process, out)."""
    out = tmp_path / "out"
    chunks = out / ".chunks"
    chunks.mkdir(parents=True)
    (chunks / "manifest.json").write_text(json.dumps({"input_hash": input_hash}) + "\n")
    os.mkfifo(chunks / "chunk_000001.tmp")
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", "dispersions",
                                *_arguments(plan, out), "--resume"], cwd=REPO,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    await_true((chunks / "chunk_000000.npz").exists, "the first chunk", process)
    yield process, out
    if process.poll() is None:
        process.kill()
    process.communicate(timeout=AWAIT_S)


@pytest.mark.slow
def test_a_second_run_into_a_running_folder_is_refused(held, plan: Path) -> None:
    process, out = held
    before = sorted(p.name for p in (out / ".chunks").iterdir())
    for command in (["dispersions", *_arguments(plan, out, seed=6)],
                    ["dispersions", *_arguments(plan, out, seed=6)[:-2], "--samples", "50",
                     "--out", str(out)],
                    ["optimize", str(HEAVY), "--out", str(out)]):
        result = run_cli_in_process(*command)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith(f"error: --out: {out} is being written by pid "
                                   f"{process.pid} (`launchtool dispersions "), lines[0]
        assert "--resume" in lines[0]  # the holder's own command line
    assert sorted(p.name for p in (out / ".chunks").iterdir()) == before
    assert process.poll() is None  # the first run goes on


@pytest.mark.slow
def test_a_killed_runs_lock_is_taken_over_and_said_so(held, plan: Path) -> None:
    process, out = held
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=AWAIT_S)
    (out / ".chunks" / "chunk_000001.tmp").unlink()
    result = run_cli_in_process("dispersions", *_arguments(plan, out), "--resume")
    assert result.returncode == 0, result.stderr
    assert (f"took over the stale lock of {out}: pid {process.pid} (`launchtool dispersions"
            in result.stderr)
    assert "is no longer running" in result.stderr
    # Released at the end: the next run takes it without a word about a stale lock.
    again = run_cli_in_process("dispersions", *_arguments(plan, out), "--force")
    assert again.returncode == 0, again.stderr
    assert "stale" not in again.stderr


def test_the_lock_is_reentrant_in_a_process_and_cleared_on_release(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    with folder_lock(folder, "optimize"), folder_lock(folder, "optimize"):
        record = json.loads(lock_path(folder).read_text())
        assert record["pid"] == os.getpid() and record["command"] == "optimize"
    assert lock_path(folder).read_text() == ""
    assert not folder.exists()  # the lock lives outside the folder


# A process that holds the lock of sys.argv[1], forks a child that outlives it (as a local
# pool's worker might), prints the child's pid and waits to be killed.
FORKING_HOLDER = """
import os, sys, time
from pathlib import Path
from launchtool.outputs.folder_lock import folder_lock
with folder_lock(Path(sys.argv[1]), "dispersions"):
    started, start = os.pipe()
    child = os.fork()
    if child == 0:  # the after-fork hooks have run once os.fork returns here
        os.write(start, b"1")
        time.sleep(60)
        os._exit(0)
    os.read(started, 1)  # the child runs: killing this process now cannot outrun its hook
    print(child, flush=True)
    time.sleep(60)
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this system")
def test_a_forked_child_does_not_keep_its_killed_parents_lock(tmp_path: Path) -> None:
    """A process forked from a run (a local pool's worker) holds no copy of the run's
    lock: once the run is killed, the folder is free although the child still lives."""
    folder = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", FORKING_HOLDER, str(folder)], cwd=REPO,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None
        child = int(holder.stdout.readline())
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(timeout=AWAIT_S)
        os.kill(child, 0)  # the child lives on
        with folder_lock(folder, "optimize"):
            assert json.loads(lock_path(folder).read_text())["pid"] == os.getpid()
    finally:
        holder.kill()
        with contextlib.suppress(ProcessLookupError, NameError):
            os.kill(child, signal.SIGKILL)

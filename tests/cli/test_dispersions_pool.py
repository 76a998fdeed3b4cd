"""The local pool's workers start once, warm: a run given its plan forks its workers from
the prepared job, so none of them imports, unpickles or warms anything; a run that makes
its plan starts them before the plan, and each warms once.

Each test runs the command line in a fresh interpreter whose flyers log, to a file, the pid
of every process that warms one, unpickles one or flies a chunk (a forked worker inherits
the logging; a spawned one would log nothing and fly every chunk unseen).
"""

from __future__ import annotations

import multiprocessing
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from launchtool.dispersions.executor import fork_is_safe, split
from tests.conftest import MISSIONS, REPO, one_start_plan

HEAVY = MISSIONS / "heavy_185km.yaml"

# The command line (sys.argv[2:]) with every warm-up, unpickle and chunk logged to
# sys.argv[1] as "event pid", and the number of pool processes alive when the plan starts.
LOGGED_RUN = """
import multiprocessing, os, sys
import launchtool.cli, launchtool.optimize.run as optimize_run
from launchtool.dispersions import flight, worker

log = sys.argv[1]

def note(event):
    with open(log, "a") as handle:
        handle.write(f"{event} {os.getpid()}\\n")

def logged(event, function):
    def call(*args, **kwargs):
        note(event)
        return function(*args, **kwargs)
    return call

flight.SampleFlyer.warm = logged("warm", flight.SampleFlyer.warm)
flight.PlanningWarmUp.warm = logged("warm_up", flight.PlanningWarmUp.warm)
flight.SampleFlyer.fly_chunk = logged("chunk", flight.SampleFlyer.fly_chunk)
worker.prepared = logged("unpickle", worker.prepared)
plan = optimize_run.run_optimize
def planned(*args, **kwargs):
    note(f"plan_with_{len(multiprocessing.active_children())}_workers")
    return plan(*args, **kwargs)
optimize_run.run_optimize = planned
sys.argv = ["launchtool", *sys.argv[2:]]
launchtool.cli.main()
"""

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods(),
    reason="the pool forks on Linux only (elsewhere it spawns)")


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return one_start_plan(tmp_path_factory.mktemp("plan"))


def _logged_run(tmp_path: Path, *args: str) -> tuple[list[tuple[str, int]], int]:
    """The events of a logged run (event, pid) and the run's own pid."""
    log = tmp_path / "events.log"
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-c", LOGGED_RUN, str(log), "dispersions",
                                str(HEAVY), "--seed", "2", "--workers", "2", "--out", str(out),
                                *args], cwd=REPO, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    stdout, stderr = process.communicate(timeout=1200)
    assert process.returncode == 0, stderr
    events = [(line.split()[0], int(line.split()[1])) for line in log.read_text().splitlines()]
    return events, process.pid


@pytest.mark.slow
def test_workers_given_the_plan_are_forked_warm(plan: Path, tmp_path: Path) -> None:
    """With --steering, the run warms the job once, in its own process, and its workers fly
    every chunk without warming or unpickling anything: they were forked from the warm job,
    so there is no start-up for the run to fly through, and it only commits the chunks."""
    events, parent = _logged_run(tmp_path, "--samples", "600", "--procedure", "open_loop",
                                 "--steering", str(plan))
    assert [e for e in events if e[0] != "chunk"] == [("warm", parent)]
    flown_by = Counter(pid for event, pid in events if event == "chunk")
    assert sum(flown_by.values()) == len(split(600, 50))  # each chunk flown once
    assert flown_by and parent not in flown_by


@pytest.mark.slow
def test_workers_start_before_the_plan_and_warm_once(tmp_path: Path) -> None:
    """A run that optimises its plan forks its workers before the optimisation; each warms
    the planning mission's procedure once while the plan is made, then unpickles and warms
    the job once, whatever the number of chunks it flies."""
    events, parent = _logged_run(tmp_path, "--samples", "300", "--procedure", "open_loop")
    assert ("plan_with_2_workers", parent) in events
    workers = {pid for event, pid in events if event == "warm_up"}
    assert len(workers) == 2 and parent not in workers
    counts = Counter(events)
    for pid in workers:
        assert counts["warm_up", pid] == 1
        assert counts["unpickle", pid] <= 1 and counts["warm", pid] <= 1
    assert counts["warm", parent] == 1 and counts["unpickle", parent] == 0


def test_a_single_threaded_process_may_fork_and_a_threaded_one_not() -> None:
    """The pool forks only while its process runs no other thread (a fresh interpreter
    runs none; this one, under pytest-xdist, may run its own)."""
    import threading

    script = ("from launchtool.dispersions.executor import fork_is_safe, split\n"
              "print(fork_is_safe())")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=REPO, timeout=600)
    assert result.stdout.strip() == "True", result.stderr
    release = threading.Event()
    thread = threading.Thread(target=release.wait)
    thread.start()
    try:
        assert not fork_is_safe()
    finally:
        release.set()
        thread.join()

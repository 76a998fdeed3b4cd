"""`launchtool dispersions --scheduler`: the Dask path gives the serial rows bit for bit, on
`local:2`, with a worker killed mid-run and after the client dies; workers need no input
file; --histories.

One LocalCluster of 2 single-threaded worker processes serves the kill tests; the plan is
one optimiser start in the planning wind (the numbers need a plan that flies, not the best).
The kill tests act from inside the scheduler (a scheduler plugin, :class:`ChunkWatch`), at
an exact state of the run: a poll of the scheduler or of the disk would race the workers.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path

import dask
import h5py
import numpy as np
import pytest
from distributed import Client, LocalCluster, Scheduler, SchedulerPlugin

from launchtool.dispersions.executor import SerialExecutor, split
from launchtool.dispersions.histories import HISTORY_CHANNELS, HISTORY_DTYPE
from launchtool.dispersions.inputs import load_inputs
from launchtool.dispersions.run import prepare_job, run_settings
from launchtool.dispersions.worker import payload_of, prepared
from launchtool.simulation.results import Status
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    await_true,
    one_start_plan,
    run_cli,
    run_cli_in_process,
)

HEAVY = MISSIONS / "heavy_185km.yaml"
SAMPLES = 60  # retarget: 13 chunks (10, 10, 10, 8, ... 1), so both workers fly and a kill
# lands mid-run


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A converged plan of the sample mission in its planning wind (one start)."""
    return one_start_plan(tmp_path_factory.mktemp("plan"))


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes of one thread each, and a client of them (for the test). A
    worker holds one chunk at a time (the rest wait on the scheduler): a chunk is handed
    out exactly when a worker is free, and a killed worker loses exactly that chunk."""
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}), \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                         dashboard_address=None) as local, Client(local) as client:
        yield local, client


def _arguments(plan: Path) -> list[str]:
    return [str(HEAVY), "--samples", str(SAMPLES), "--seed", "11", "--mode", "retarget",
            "--steering", str(plan), "--histories"]


def _rows(path: Path) -> dict[str, np.ndarray]:
    """Every per-sample dataset of a dispersions.h5: /samples, the envelope, histories."""
    with h5py.File(path) as h5:
        rows = {f"samples/{name}": d[:] for name, d in h5["samples"].items()}
        rows["q_alpha_envelope"] = h5["q_alpha_envelope/q_alpha"][:]
        rows.update({f"histories/{name}": d[:] for name, d in h5["histories"].items()})
    return rows


def _assert_same_rows(expected: dict[str, np.ndarray], got: dict[str, np.ndarray]) -> None:
    assert expected.keys() == got.keys()
    for name in expected:
        assert expected[name].dtype == got[name].dtype, name
        assert np.array_equal(expected[name], got[name], equal_nan=True), name


@pytest.fixture(scope="module")
def serial(plan: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The reference: the same set flown serially in this process."""
    out = tmp_path_factory.mktemp("serial")
    result = run_cli_in_process("dispersions", *_arguments(plan), "--workers", "1",
                                "--out", str(out))
    assert result.returncode == 0, result.stderr
    return _rows(out / "dispersions.h5")


@pytest.mark.slow
def test_dask_rows_are_the_serial_rows(plan, serial, tmp_path: Path) -> None:
    """A LocalCluster of 2 worker processes, as the user starts it."""
    out = tmp_path / "dask"
    result = run_cli("dispersions", *_arguments(plan), "--scheduler", "local:2", "--out",
                     str(out))
    assert result.returncode == 0, result.stderr
    assert ": 2 workers; each gets the job's models" in result.stderr
    assert "Dask dashboard: http://" in result.stderr
    _assert_same_rows(serial, _rows(out / "dispersions.h5"))
    held = serial["samples/replan_placards_held"]
    # Rows worth comparing: since retarget's continuation every sample of this set converges,
    # so the equality covers re-plans of both kinds, within the placards and beyond them.
    assert len(held) == SAMPLES and 0 < np.sum(held == 0.0) < SAMPLES
    inserted = serial["samples/status"] == Status.INSERTED.code
    assert np.unique(serial["samples/propellant_margin_kg"][inserted]).size == np.sum(inserted)


class ChunkWatch(SchedulerPlugin):
    """Sees each chunk task change state on the scheduler, in the scheduler's event loop
    and in step with its bookkeeping: counts each chunk's hand-outs to a worker and the
    chunks finished (with the worker holding each one's table until the client fetches
    it), and calls ``act(watch, key, state, worker)`` at each change: a test's action taken
    at an exact state of the run (``worker``: the address a chunk is handed to, or that
    holds its table). The scheduler logs and drops an exception raised here: ``act``
    records, never asserts."""

    def __init__(self, scheduler: Scheduler,
                 act: Callable[[ChunkWatch, str, str, str | None], None]):
        self.scheduler = scheduler
        self.act = act
        self.handouts: Counter[str] = Counter()
        self.finished_on: dict[str, set[str]] = {}  # worker address -> chunks
        self.finished = 0

    def transition(self, key, start, finish, *args, **kwargs) -> None:
        if "-chunk-" not in str(key):
            return
        key, worker = str(key), None
        task = self.scheduler.tasks[key]
        if finish == "processing":
            self.handouts[key] += 1
            worker = task.processing_on.address
        elif finish == "memory":
            self.finished += 1
            worker = next(iter(task.who_has)).address
            self.finished_on.setdefault(worker, set()).add(key)
        self.act(self, key, finish, worker)


@contextlib.contextmanager
def watching(local: LocalCluster, act: Callable[[ChunkWatch, str, str, str | None], None]
             ) -> Iterator[ChunkWatch]:
    """A :class:`ChunkWatch` on ``local``'s scheduler while the block runs."""
    watch = ChunkWatch(local.scheduler, act)

    async def attach() -> None:  # in the scheduler's loop, as its own plugins are
        local.scheduler.add_plugin(watch, name="test-chunk-watch")

    async def detach() -> None:
        local.scheduler.remove_plugin("test-chunk-watch")

    local.sync(attach)
    try:
        yield watch
    finally:
        local.sync(detach)


def _committed(out: Path) -> int:
    return len(list((out / ".chunks").glob("chunk_*.npz")))


def _start(plan: Path, out: Path, scheduler: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "launchtool.cli", "dispersions",
                             *_arguments(plan), "--scheduler", scheduler, "--out", str(out)],
                            cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)


def _worker_pids(client: Client) -> dict[str, int]:
    """Worker address -> process id, once both workers are up (a killed one restarted)."""
    client.wait_for_workers(2, timeout=AWAIT_S)
    return client.run(os.getpid)


@pytest.mark.slow
def test_a_killed_worker_loses_only_its_chunk(plan, cluster, serial, tmp_path: Path) -> None:
    """kill -9 of a worker process as a chunk is handed to it, after the first chunk
    finished: Dask flies that chunk again (on the other worker, or the one the nanny
    restarts), and a finished chunk whose table was still on the killed worker (the client
    had not fetched it yet), no other; the rows do not change."""
    local, client = cluster
    pids = _worker_pids(client)
    killed: list[tuple[str, str, int]] = []  # (chunk, worker address, chunks finished)

    def kill_on_handout(watch: ChunkWatch, key: str, state: str, worker: str | None) -> None:
        if state == "processing" and watch.finished >= 1 and not killed and worker in pids:
            killed.append((key, worker, watch.finished))
            os.kill(pids[worker], signal.SIGKILL)

    out = tmp_path / "killed"
    with watching(local, kill_on_handout) as watch:
        process = _start(plan, out, local.scheduler_address)
        _, stderr = process.communicate(timeout=AWAIT_S)
    assert process.returncode == 0, stderr
    assert len(killed) == 1, "no chunk was handed out after the first one finished"
    chunk, victim, finished = killed[0]
    assert finished < SAMPLES // 10  # mid-run
    assert pids[victim] not in _worker_pids(client).values()  # it was killed, and replaced
    # What it held (the chunk handed to it, the tables it kept) was flown again, no more.
    held = {chunk} | watch.finished_on.get(victim, set())
    flown_twice = {key for key, count in watch.handouts.items() if count > 1}
    assert chunk in flown_twice and flown_twice <= held, (flown_twice, held)
    _assert_same_rows(serial, _rows(out / "dispersions.h5"))


def _hold(scheduler: Scheduler, status: str) -> None:
    """Mark every worker ``paused`` (no chunk is handed out to it; it keeps serving the
    tables it holds) or ``running`` again, as a worker's own report of its state does."""
    for worker in list(scheduler.workers.values()):
        scheduler.handle_worker_status_change(status, worker, stimulus_id=f"test-{status}")


@pytest.mark.slow
def test_a_run_whose_client_dies_resumes(plan, cluster, serial, tmp_path: Path) -> None:
    """kill -9 of the command (the client) once it committed a chunk; --resume on the same
    cluster gives the serial rows. As the first chunk finishes, the scheduler stops handing
    out chunks, so that only the other worker's can finish after it: the kill lands with
    chunks still to fly. The workers are released once the client is dead."""
    local, client = cluster
    _worker_pids(client)
    held: list[int] = []  # chunks finished when the scheduler stopped handing them out

    def hold_on_first_finish(watch: ChunkWatch, key: str, state: str,
                             worker: str | None) -> None:
        if state == "memory" and not held:
            _hold(watch.scheduler, "paused")
            held.append(watch.finished)

    async def release() -> None:
        _hold(local.scheduler, "running")

    out = tmp_path / "client"
    try:
        with watching(local, hold_on_first_finish):
            process = _start(plan, out, local.scheduler_address)
            await_true(lambda: _committed(out) >= 1, "a committed chunk", process)
            process.kill()
            process.communicate(timeout=AWAIT_S)
    finally:
        local.sync(release)
    assert held == [1]
    assert 1 <= _committed(out) <= 2
    assert not (out / "dispersions.h5").exists()
    resumed = run_cli_in_process("dispersions", *_arguments(plan), "--scheduler",
                                 local.scheduler_address, "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    _assert_same_rows(serial, _rows(out / "dispersions.h5"))


def _worker_state() -> dict:
    """What a worker process holds of launchtool (run on each worker; imports nothing): its
    modules, the compiled flight's signatures and how each came (numba's cache hits and
    misses), and the numba cache folder it reads."""
    propagator = sys.modules.get("launchtool.simulation.propagator")
    propagate = getattr(propagator, "propagate", None)
    return {"modules": sorted(name for name in sys.modules if name.startswith("launchtool")),
            "signatures": [] if propagate is None else sorted(map(str, propagate.overloads)),
            "cache_hits": {} if propagate is None else {
                str(k): n for k, n in propagate._cache_hits.items()},
            "cache_misses": {} if propagate is None else {
                str(k): n for k, n in propagate._cache_misses.items()},
            "numba_cache": os.environ.get("NUMBA_CACHE_DIR")}


@pytest.mark.slow
def test_a_preloaded_worker_loads_the_flight_as_it_starts(plan, tmp_path: Path) -> None:
    """Workers started with launchtool's preload hold the compiled flight, loaded from this
    machine's numba cache, before any run; a run then imports, loads and compiles nothing
    on them (its plugin only unpickles the job and flies its undispersed sample), and they
    read the machine's cache where they stand, not a copy of it."""
    from launchtool.dispersions.cluster import PRELOAD

    arguments = [str(HEAVY), "--samples", "100", "--procedure", "open_loop", "--steering",
                 str(plan)]
    serial = run_cli_in_process("dispersions", *arguments, "--workers", "1", "--out",
                                str(tmp_path / "serial"))  # this flight in the cache
    assert serial.returncode == 0, serial.stderr
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", preload=[PRELOAD]) as local, \
            Client(local) as client:
        before = client.run(_worker_state)
        result = run_cli("dispersions", *arguments, "--scheduler", local.scheduler_address,
                         "--out", str(tmp_path / "dask"))
        assert result.returncode == 0, result.stderr
        after = client.run(_worker_state)
    assert len(before) == 2 and before.keys() == after.keys()
    for address, state in before.items():
        assert state["signatures"], "the preload loaded no compiled flight"
        assert set(state["cache_hits"]) == set(state["signatures"])  # loaded, not compiled
        assert not state["cache_misses"]
        assert after[address] == state  # the run added no module, no signature, no load
        assert state["numba_cache"] == os.environ["NUMBA_CACHE_DIR"]
    assert _same_columns(tmp_path / "serial" / "dispersions.h5",
                         tmp_path / "dask" / "dispersions.h5")


def _same_columns(first: Path, second: Path) -> bool:
    with h5py.File(first) as a, h5py.File(second) as b:
        return a["samples"].keys() == b["samples"].keys() and all(
            np.array_equal(a["samples"][name][:], b["samples"][name][:], equal_nan=True)
            for name in a["samples"])


def test_workers_need_no_input_file(plan, mission_copy: Path, tmp_path: Path) -> None:
    """The shipped flyer flies from its own bytes once the input files are gone."""
    inputs = load_inputs(mission_copy / "heavy_185km.yaml", plan, None)
    settings = run_settings(inputs, samples=20, seed=3, procedure="open_loop", histories=True)
    flyer = prepare_job(inputs, settings, tmp_path).flyer
    payload, digest = payload_of(flyer)
    chunks = split(20, 10)
    expected = dict(SerialExecutor().run(flyer, chunks))
    shutil.rmtree(mission_copy.parent / "missions")
    shutil.rmtree(mission_copy.parent / "winds")
    again = prepared(payload, digest)
    assert again is not flyer and prepared(payload, digest) is again  # once per process
    for k, indices in chunks.items():
        table = again.fly_chunk(indices)
        assert table.keys() == expected[k].keys()
        for name in table:
            assert np.array_equal(table[name], expected[k][name], equal_nan=True), name


@pytest.mark.slow
def test_histories_are_the_decimated_flight(plan, serial, tmp_path: Path) -> None:
    """Sample 7's decimated history is its full recorded flight (--only) on the grid."""
    out = tmp_path / "only"
    result = run_cli_in_process("dispersions", *_arguments(plan), "--workers", "1", "--only",
                                "7", "--out", str(out))
    assert result.returncode == 0, result.stderr
    with h5py.File(out / "sample_7.h5") as h5:
        flight = {name: h5["trajectory"][name][:] for name in ("time", *HISTORY_CHANNELS)}
    grid = serial["histories/time"]
    assert grid[0] == 0.0 and np.all(np.diff(grid) == 5.0) and grid[-1] > flight["time"][-1]
    flown = grid <= flight["time"][-1]
    keep = np.concatenate([np.diff(flight["time"]) > 0.0, [True]])  # an event's repeat row
    for name in HISTORY_CHANNELS:
        row = serial[f"histories/{name}"][7]
        assert row.dtype == HISTORY_DTYPE
        expected = np.interp(grid[flown], flight["time"][keep], flight[name][keep])
        assert np.array_equal(row[flown], expected.astype(HISTORY_DTYPE)), name
        assert np.all(np.isnan(row[~flown])), name


def test_a_worker_with_another_launchtool_is_refused() -> None:
    from launchtool.dispersions.cluster import FlyerPlugin
    from launchtool.errors import InputError

    plugin = FlyerPlugin(b"", "0" * 64)
    plugin.check_source()  # this process: the client's own source
    plugin.source = "0123456789abcdef"  # as if the client ran another version
    with pytest.raises(InputError, match="a Dask worker runs another launchtool"):
        plugin.check_source()


@pytest.mark.parametrize(("arguments", "words"), [
    (["--scheduler", "local:0"], "local:0: a local cluster has 1 to"),
    (["--scheduler", "local:two"], "neither a Dask scheduler address"),
    (["--scheduler", "http://host/x"], "neither a Dask scheduler address"),
    (["--scheduler", "local:2", "--workers", "2"], "with --scheduler the cluster's workers"),
])
def test_bad_scheduler_options_are_one_line_errors(arguments: list[str], words: str,
                                                   tmp_path: Path) -> None:
    result = run_cli_in_process("dispersions", str(HEAVY), *arguments, "--out",
                                str(tmp_path / "o"))
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and words in line, result.stderr
    assert not (tmp_path / "o").exists()


def test_without_dask_the_scheduler_says_how_to_install_it(monkeypatch, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    result = run_cli_in_process("dispersions", str(HEAVY), "--scheduler", "local:2", "--out",
                                str(tmp_path / "o"))
    assert result.returncode == 2
    assert result.stderr.strip() == ("error: --scheduler: needs Dask's distributed scheduler, "
                                     "which is not installed: pip install 'launchtool[cluster]'")
    assert not (tmp_path / "o").exists()

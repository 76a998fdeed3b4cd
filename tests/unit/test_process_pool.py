"""The local pool's fixed costs outside the chunks' time: a run's chunks are in before its
idle processes have ended (their exit is waited for by ``close``, after the run's timing),
and every chunk's table is the one its indices give, whoever flew it."""

from __future__ import annotations

import multiprocessing
import multiprocessing.util
import os
import time

import numpy as np

from launchtool.dispersions.executor import ProcessExecutor, split

EXIT_S = 3.0  # how long a pool process that flew takes to end: far longer than a run's end
_SLOW_EXIT: list[bool] = []


class ExitingSlowly:
    """A flyer whose table is its indices and the flying process's id; a pool process that
    flew a chunk takes EXIT_S to end (a finaliser run as it exits)."""

    def warm(self) -> None:
        return None

    def fly_chunk(self, indices: np.ndarray) -> dict[str, np.ndarray]:
        if multiprocessing.parent_process() is not None and not _SLOW_EXIT:
            multiprocessing.util.Finalize(None, time.sleep, args=(EXIT_S,), exitpriority=10)
            _SLOW_EXIT.append(True)
        indices = np.asarray(indices, dtype=np.int64)
        return {"index": indices, "pid": np.full(len(indices), os.getpid())}


def test_a_pool_run_ends_before_its_processes_do() -> None:
    """The last chunk's table is handed back without waiting for the pool's processes to
    end; ``close`` waits for them. Forked or spawned (under pytest-xdist a thread runs, so
    the pool spawns), each chunk comes back once, with its own indices."""
    flyer = ExitingSlowly()
    chunks = split(60, 5)
    executor = ProcessExecutor(2, flyer=flyer)
    try:
        tables = dict(executor.run(flyer, chunks))
        alive = {process.pid for process in multiprocessing.active_children()}
        assert tables.keys() == chunks.keys()
        for k, table in tables.items():
            assert np.array_equal(table["index"], chunks[k])
        workers = {int(pid) for table in tables.values() for pid in table["pid"]} - {
            os.getpid()}
        assert workers, "no pool process flew"
        assert workers <= alive  # still ending: the run did not wait for them
    finally:
        executor.close()
    assert not workers & {process.pid for process in multiprocessing.active_children()}

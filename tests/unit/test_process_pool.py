"""The local pool's fixed costs outside the chunks' time: a run's chunks are in before its
idle processes have ended (their exit is waited for by ``close``, after the run's timing),
and every chunk's table is the one its indices give, whoever flew it."""

from __future__ import annotations

import multiprocessing
import multiprocessing.util
import os
import time
from pathlib import Path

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


# Run in a fresh interpreter, which has no thread (under pytest-xdist one runs: no fork).
FORKED_RUN = """
import os, sys, time
from pathlib import Path
import numpy as np
from threadpoolctl import threadpool_info
from launchtool.dispersions.executor import ProcessExecutor, fork_is_safe, split

marks = Path(sys.argv[1])

class Marking:
    def warm(self):
        return None

    def fly_chunk(self, indices):
        blas = [pool["num_threads"] for pool in threadpool_info()
                if pool["user_api"] == "blas"]
        (marks / f"{indices[0]}.flown").write_text("")
        return {"index": np.asarray(indices), "blas_threads": np.full(len(indices),
                                                                      max(blas, default=1))}

assert fork_is_safe()
flyer = Marking()
chunks = split(40, 5)
executor = ProcessExecutor(2, flyer=flyer)
try:
    tables = executor.run(flyer, chunks)  # not iterated: the pool is given every chunk
    deadline = time.monotonic() + 120
    while len(list(marks.glob("*.flown"))) < len(chunks):
        assert time.monotonic() < deadline, "the chunks were not flown before iterating"
        time.sleep(0.01)
    got = dict(tables)
finally:
    executor.close()
assert got.keys() == chunks.keys()
print(sorted({int(n) for table in got.values() for n in table["blas_threads"]}))
"""


def test_a_forked_pool_is_given_every_chunk_before_its_tables_are_asked_for(tmp_path) -> None:
    """A pool forked with the job flies every chunk from the run's call itself, before the
    caller iterates (and starts its progress display), and its processes compute with the
    parent's one BLAS thread, inherited at the fork rather than looked up again."""
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-c", FORKED_RUN, str(tmp_path)],
                            capture_output=True, text=True, timeout=900,
                            cwd=Path(__file__).resolve().parents[2])
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[1]"


def test_the_split_covers_every_sample_once_and_shrinks_its_last_chunks() -> None:
    """Consecutive chunks cover 0..n-1 once; full chunks until the end, where each takes
    about a quarter of what is left (at least a tenth of a full chunk): the workers end
    within a small chunk of each other."""
    for samples, size in ((2000, 50), (200, 10), (400, 4), (7, 50), (1, 10), (60, 5)):
        chunks = split(samples, size)
        assert list(chunks) == list(range(len(chunks)))
        joined = np.concatenate(list(chunks.values()))
        assert np.array_equal(joined, np.arange(samples))
        sizes = [len(indices) for indices in chunks.values()]
        assert max(sizes) <= size and min(sizes) >= 1
        assert sizes == sorted(sizes, reverse=True)  # never grows toward the end
    sizes = [len(indices) for indices in split(2000, 50).values()]
    assert sizes[:37] == [50] * 37  # the first 1850 samples in full chunks
    assert sizes[-1] <= 5 and sum(size < 50 for size in sizes) == 11

"""What a worker process of any executor does first: unpickle the job's flyer, warm it.

The client builds one flyer (a :class:`ChunkFlyer`: a dispersion set's
:class:`~launchtool.dispersions.flight.SampleFlyer`, or the launch availability's
:class:`~launchtool.dispersions.availability.AvailabilityFlyer`) from the inputs it read
once (the draws, and the procedure with its validated models, compiled problem records and
the wind set's profiles) and ships it pickled (:func:`payload_of`). A worker never reads the
input files: it unpickles that payload once per process and warms it (flies the undispersed
sample once, which loads, or compiles, every numba function the procedure uses) before its
first chunk, whatever the number of tasks.

Every process that flies samples computes with one BLAS thread (:func:`one_blas_thread`):
the retarget's NLP solves call LAPACK, whose multi-threaded kernels round differently with
the thread count, so the rows would otherwise depend on the machine's cores, and a Dask
worker (whose nanny sets ``OPENBLAS_NUM_THREADS=1``) would not reproduce a serial run.

This module imports nothing of the compiled core at import time: a spawned pool process
imports it first, and should start at once (see the pool's part below).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import multiprocessing
import os
import pickle
import signal
import sys
import threading
from collections.abc import Iterator
from typing import TYPE_CHECKING, Protocol

from threadpoolctl import threadpool_limits

if TYPE_CHECKING:
    import numpy as np


class ChunkFlyer(Protocol):
    """What every executor ships to its workers: picklable, warmed once per process, then
    asked for one chunk of sample indices at a time (the same table whoever flies it)."""

    def warm(self) -> object:
        """Load (or compile) every compiled function the chunks use, in this process."""
        ...

    def fly_chunk(self, indices: np.ndarray) -> dict[str, np.ndarray]:
        """The table (columns, one row per index, ``index`` among them) of ``indices``."""
        ...


_PREPARED: dict[str, ChunkFlyer] = {}  # payload digest -> this process's warm flyer
_LOCK = threading.Lock()  # a plugin's set-up thread and a task thread may ask at once


def payload_of(flyer: ChunkFlyer) -> tuple[bytes, str]:
    """The flyer pickled for the workers, and the SHA-256 of those bytes (its key)."""
    payload = pickle.dumps(flyer, protocol=pickle.HIGHEST_PROTOCOL)
    return payload, hashlib.sha256(payload).hexdigest()


def prepared(payload: bytes, digest: str) -> ChunkFlyer:
    """This process's flyer of ``payload``: unpickled and warmed on the first call only."""
    with _LOCK:
        flyer = _PREPARED.get(digest)
        if flyer is None:
            flyer = pickle.loads(payload)  # imports numpy, scipy: their BLAS is loaded
            threadpool_limits(limits=1, user_api="blas")  # for good: a worker process
            flyer.warm()  # the compiled core, loaded once, before any chunk
            _PREPARED[digest] = flyer
        return flyer


def forget(digest: str) -> None:
    """Drop a finished job's flyer (a long-lived worker serves many jobs)."""
    with _LOCK:
        _PREPARED.pop(digest, None)


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Within this block (or the function it decorates) the BLAS libraries loaded so far
    use one thread, as in every worker: the processes are the parallelism."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# -- the local pool's worker processes ------------------------------------------------------
# Here, not beside the pool: a spawned process unpickles its initializer before it reads
# the payload that follows it down the pipe, and the parent, its write blocked, spawns the
# next worker only then; a module this light keeps the workers starting side by side.
_POOL_FLYER: dict[str, ChunkFlyer] = {}  # the job's flyer, once a chunk brought it
_STARTED_WITH: list[ChunkFlyer] = []  # the flyer this process was started with, if any
PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent ends


def start_pool_worker(warm_up: bytes | None, digest: str | None,
                      inherited: ChunkFlyer | None, warm: bool) -> None:
    """A pool process's initializer. Spawned: the pickled flyer ``warm_up`` (the job's, or
    one the process warms while the parent prepares the job), unpickled and warmed.
    Forked: the parent's flyer ``inherited`` itself, warmed here if ``warm`` (else the
    parent warmed it before the fork: its compiled core is this process's already), and
    the parent's one BLAS thread (the pool forks within :func:`one_blas_thread`)."""
    # Ctrl-C reaches the whole process group: the parent alone stops the run (between
    # chunks, keeping the committed ones), without a traceback from every worker.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    end_with_parent()
    if inherited is not None:
        one_numba_thread_after_fork()
        if warm:
            inherited.warm()
        _STARTED_WITH.append(inherited)
    elif warm_up is not None and digest is not None:
        _STARTED_WITH.append(prepared(warm_up, digest))


def end_with_parent() -> None:
    """On Linux, this process is killed when its parent ends, however it ends: a killed
    run leaves no worker waiting for chunks (a worker holds its own end of the pool's
    queue, so it would never see the parent go)."""
    if not sys.platform.startswith("linux"):
        return
    parent = multiprocessing.parent_process()
    ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if parent is not None and os.getppid() != parent.pid:  # it ended before the call
        os._exit(1)


def one_numba_thread_after_fork() -> None:
    """One numba thread in a forked process, as NUMBA_NUM_THREADS=1 gives a spawned one:
    numba read its thread count when the parent imported it, and starts its threading
    layer (a threaded batch) with the count it holds then, so the count is set before."""
    os.environ["NUMBA_NUM_THREADS"] = "1"  # what a reload of numba's settings reads
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.NUMBA_NUM_THREADS = 1
    parallel = sys.modules.get("numba.np.ufunc.parallel")
    if parallel is not None and not parallel._is_initialized:
        parallel.NUM_THREADS = 1


def pool_ready() -> None:
    """A pool process's first task when the pool starts ahead of its job: it only makes
    the pool start its processes now (the initializer warms them)."""


def fly_inherited_chunk(indices: np.ndarray) -> dict[str, np.ndarray]:
    """A pool process's task: one chunk of the job whose flyer the process was started
    with (forked with it, or unpickled once by its initializer)."""
    return _STARTED_WITH[-1].fly_chunk(indices)


def fly_pool_chunk(payload_path: str, digest: str, indices: np.ndarray
                   ) -> dict[str, np.ndarray]:
    """A pool process's task: one chunk of the job whose pickled flyer is in
    ``payload_path`` (read, unpickled and warmed by the process's first chunk only)."""
    flyer = _POOL_FLYER.get(digest)
    if flyer is None:
        with open(payload_path, "rb") as handle:
            flyer = prepared(handle.read(), digest)
        _POOL_FLYER.clear()
        _POOL_FLYER[digest] = flyer
    return flyer.fly_chunk(indices)

"""Executors fly chunks of sample indices and hand back tables; a chunk store commits them.

One interface (:class:`Executor`: a flyer and chunks in, ``(chunk id, table)`` out as they
complete) for the serial loop, the local process pool and the Dask cluster
(``launchtool.dispersions.cluster``): every worker gets the same flyer (inherited by a
forked local worker, else pickled: ``launchtool.dispersions.worker``) and flies the same
chunks with ``fly_chunk``. The store
writes each finished chunk to its own file (temporary name, fsync, rename), so a run killed
at any moment loses at most the chunks in flight, and ``--resume`` flies only the rest.
:func:`fly_and_commit` is that loop, for every command that flies chunks (``dispersions``,
``availability``): a flyer is anything :class:`~launchtool.dispersions.worker.ChunkFlyer`
describes.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import multiprocessing
import os
import shutil
import sys
import tempfile
import threading
import zipfile
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Protocol

import numpy as np

import launchtool.interruption as interruption
from launchtool.config.loading import InputFiles
from launchtool.dispersions.worker import (
    ChunkFlyer,
    fly_inherited_chunk,
    fly_pool_chunk,
    one_blas_thread,
    payload_of,
    pool_ready,
    start_pool_worker,
)
from launchtool.errors import InputError
from launchtool.outputs.atomic import OutputError, reason


class Executor(Protocol):
    """Flies chunks of sample indices with ``flyer`` (or a copy of it in each worker);
    yields each chunk's table as it completes."""

    def run(self, flyer: ChunkFlyer, chunks: dict[int, np.ndarray]
            ) -> Iterator[tuple[int, dict[str, np.ndarray]]]: ...


class SerialExecutor:
    """In this process, chunk after chunk."""

    def run(self, flyer: ChunkFlyer, chunks: dict[int, np.ndarray]
            ) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        for k, indices in chunks.items():
            yield k, flyer.fly_chunk(indices)


class ProcessExecutor:
    """``workers`` processes, each with a copy of the flyer and one numba thread (the
    processes are the parallelism). They share this machine's numba cache, which must be
    warm before: the caller flies one sample first, so no worker compiles (they only read
    it: no compile races).

    On Linux, when this process runs no other thread yet (:func:`fork_is_safe`), the
    processes are forked from it: each starts with this process's imports, its loaded
    compiled core and the flyer it was started with, none of it imported, loaded or
    unpickled again. Elsewhere, or once a thread runs (a progress bar, a threaded batch),
    they are spawned: fresh interpreters that import launchtool and unpickle the flyer.

    Started with the job's ``flyer`` (warm in this process: the undispersed sample flown),
    the processes fly it from the start. Started with a ``warm_up`` instead (a flyer of the
    same compiled types as the job's, such as the planning mission's), they start at once
    and warm it while the caller makes the plan and prepares the job; the job's flyer then
    reaches them with their first chunk (a pickle in a temporary file, read once per
    process). :meth:`close` ends a pool that never ran.

    A pool forked with the job's flyer flies from its first instant: every chunk is queued
    at once, and this process only commits them. Otherwise, until the first chunk comes
    back from the pool (spawned processes still importing and warming, or forked ones
    unpickling the job), this process, warm from preparing the job, flies chunks itself,
    the next in order (the set's small last chunks stay last: :func:`split`); the pool is
    given QUEUED_PER_WORKER chunks a process until then, the rest once it flies. A chunk's
    table is the same whoever flies it.

    Once every chunk is in, the processes are told to end and :meth:`run` returns without
    waiting for them (their exit is not the chunks' time); :meth:`close` waits."""

    QUEUED_PER_WORKER = 2

    def __init__(self, workers: int, warm_up: ChunkFlyer | None = None,
                 flyer: ChunkFlyer | None = None):
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        # The pools told to end and not waited for: their manager threads, each of which
        # joins its pool's processes as they exit.
        self._ending: list[threading.Thread] = []
        self._flyer: ChunkFlyer | None = None  # what the pool's processes hold already
        self._forked = False  # the pool's processes are forks of this one
        if flyer is not None:
            self._pool = self._start(flyer, warm=False)
            self._flyer = flyer
        elif warm_up is not None:
            self._pool = self._start(warm_up, warm=True)

    def _start(self, flyer: ChunkFlyer | None, warm: bool) -> ProcessPoolExecutor:
        """The pool, its processes started (one no-op task each), holding ``flyer``
        (``warm``: to warm in each process; else warm in this one, which a forked process
        inherits)."""
        if flyer is not None and fork_is_safe():
            sys.stdout.flush()  # nothing buffered is written twice (a child flushes at exit)
            sys.stderr.flush()
            context = multiprocessing.get_context("fork")
            initargs: tuple = (None, None, flyer, warm)  # inherited, never pickled
            self._forked = True
        else:
            context = multiprocessing.get_context("spawn")
            initargs = (*payload_of(flyer), None, True) if flyer is not None else (
                None, None, None, False)
        # Forked, each process inherits this one BLAS thread (set here, it does not look its
        # BLAS libraries up again as it starts: 4-27 ms measured, in the samples' time).
        blas = one_blas_thread() if self._forked else contextlib.nullcontext()
        with _one_numba_thread(), blas:
            pool = ProcessPoolExecutor(self.workers, mp_context=context,
                                       initializer=start_pool_worker, initargs=initargs)
            for _ in range(self.workers):  # forks every process at once, before any thread
                pool.submit(pool_ready)
        return pool

    def close(self) -> None:
        """End the pool's processes (a pool started ahead of a job that did not run), or
        wait for those of a finished run to end."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        for manager in self._ending:  # it alone waits for the processes: a second waiter
            manager.join()  # could reap one first and leave it counted as running
        self._ending = []

    def run(self, flyer: ChunkFlyer, chunks: dict[int, np.ndarray]
            ) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        """As :meth:`Executor.run`. A pool forked with the job is given every chunk by this
        call itself, before the caller asks for the first table (and starts its progress
        display, say: 20-50 ms measured, in the samples' time)."""
        pool = self._pool or self._start(None, warm=False)
        self._pool = pool  # until its tables are in: close() ends it if they never are
        queue = deque(chunks.items())
        pending: dict[Future, int] = {}
        payload_path: str | None = None
        if flyer is self._flyer:  # the processes hold it: a chunk is its indices alone
            task: Callable[..., dict[str, np.ndarray]] = fly_inherited_chunk
            arguments: tuple = ()
        else:
            payload, digest = payload_of(flyer)
            handle, payload_path = tempfile.mkstemp(prefix="launchtool-flyer-",
                                                    suffix=".pickle")
            with os.fdopen(handle, "wb") as file:
                file.write(payload)
            task, arguments = fly_pool_chunk, (payload_path, digest)

        def submit(queued: int) -> None:
            with _one_numba_thread():  # a process the pool still starts reads it
                while queue and len(pending) < queued:
                    k, indices = queue.popleft()
                    pending[pool.submit(task, *arguments, indices)] = k

        starting = not (self._forked and task is fly_inherited_chunk)  # the pool may still
        if not starting:  # start; else it flies from its first instant
            submit(len(chunks))
        return self._tables(pool, flyer, queue, pending, submit, starting, payload_path)

    def _tables(self, pool: ProcessPoolExecutor, flyer: ChunkFlyer,
                queue: deque[tuple[int, np.ndarray]], pending: dict[Future, int],
                submit: Callable[[int], None], starting: bool, payload_path: str | None
                ) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        """The chunks' tables as they come in (:meth:`run`); while the pool still starts
        (``starting``), this process flies chunks too."""
        self._pool = None
        finished = False
        try:
            if starting:
                submit(self.QUEUED_PER_WORKER * self.workers)
                while queue and not any(future.done() for future in pending):
                    # The pool still starts: this process flies the next chunk meanwhile.
                    k, indices = queue.popleft()
                    yield k, flyer.fly_chunk(indices)
            submit(len(queue) + len(pending))  # the pool flies: every chunk left, at once
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield pending.pop(future), future.result()
            finished = True
        finally:
            if finished:  # every chunk in: the idle processes end on their own
                # (the pool forgets its manager thread as it is shut down: kept to wait for)
                manager = pool._executor_manager_thread
                pool.shutdown(wait=False)
                if manager is not None:
                    self._ending.append(manager)
            else:  # interrupted or failed: drop the queued chunks instead of flying them all
                pool.shutdown(wait=True, cancel_futures=True)
            if payload_path is not None:  # every process that flew has read it
                os.unlink(payload_path)


def fork_is_safe() -> bool:
    """Whether a pool may fork this process now: on Linux, while no other Python thread
    runs and numba's threading layer has not started (a forked copy of a process holds
    none of its threads, only the locks they may hold: a child could wait on them for
    ever). macOS and Windows spawn (fork is unsafe or absent there)."""
    if not sys.platform.startswith("linux"):
        return False
    if "fork" not in multiprocessing.get_all_start_methods():
        return False
    if threading.active_count() > 1:
        return False
    parallel = sys.modules.get("numba.np.ufunc.parallel")
    return not getattr(parallel, "_is_initialized", False)


@contextlib.contextmanager
def _one_numba_thread() -> Iterator[None]:
    """NUMBA_NUM_THREADS=1 for the processes spawned within (their interpreters read it)."""
    previous = os.environ.get("NUMBA_NUM_THREADS")
    os.environ["NUMBA_NUM_THREADS"] = "1"
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("NUMBA_NUM_THREADS", None)
        else:
            os.environ["NUMBA_NUM_THREADS"] = previous


def local_executor(workers: int, warm_up: ChunkFlyer | None = None,
                   flyer: ChunkFlyer | None = None) -> Executor:
    """Serial for one worker, processes for more (started now when ``flyer``, the job's,
    or ``warm_up`` is given: see :class:`ProcessExecutor`)."""
    return SerialExecutor() if workers <= 1 else ProcessExecutor(workers, warm_up, flyer)


def check_executor(scheduler: str | None, workers: int | None) -> None:
    """Refuse ``--scheduler`` with ``--workers``, or a malformed ``--scheduler`` (exit 2,
    before anything is read or written)."""
    if scheduler is None:
        return
    if workers is not None:
        raise InputError(None, "--workers", "sizes the local pool; with --scheduler the "
                         "cluster's workers fly (--scheduler local:N for N of them)")
    from launchtool.dispersions.scheduler import check_scheduler

    check_scheduler(scheduler)


def local_workers(workers: int | None, chunks: int) -> int:
    """The local pool's size: ``workers`` (default: every core), never more than the
    ``chunks`` to fly."""
    return min(workers or os.cpu_count() or 1, max(1, chunks))


def executor_for(scheduler: str | None, workers: int | None, chunks: int,
                 log: Callable[[str], None] | None = None,
                 flyer: ChunkFlyer | None = None) -> Executor:
    """The Dask cluster ``scheduler`` names, else the local pool of ``workers`` processes
    (default: every core; never more than the ``chunks`` to fly), started now with the
    job's ``flyer`` when it is given (warm in this process: forked processes inherit it).
    """
    if scheduler is not None:
        from launchtool.dispersions.cluster import DaskExecutor  # Dask's import: not flying

        return DaskExecutor(scheduler, log)
    return local_executor(local_workers(workers, chunks), flyer=flyer)


def open_store(out_dir: Path, digest: str, resume: bool) -> ChunkStore:
    """The run's chunk store, ``out_dir/.chunks`` (kept on resume, else emptied)."""
    try:
        return ChunkStore(out_dir / ".chunks", digest, resume)
    except OSError as error:
        raise OutputError(out_dir / ".chunks", f"could not be created: {reason(error)}") from None


def fly_and_commit(flyer: ChunkFlyer, executor: Executor, store: ChunkStore,
                   chunks: dict[int, np.ndarray], todo: dict[int, np.ndarray],
                   progress: Callable[[int, int, int], None] | None = None) -> int:
    """Fly the chunks ``todo`` (of the run's ``chunks``) and commit each as it lands; the
    samples flown. ``progress(done, total, flown_now)`` follows the samples. Ctrl-C stops
    between samples and keeps the committed chunks."""
    total = sum(len(indices) for indices in chunks.values())
    finished = total - sum(len(indices) for indices in todo.values())
    flown = 0
    tables = executor.run(flyer, todo)  # a forked pool is given every chunk here
    if progress is not None:
        progress(finished, total, 0)
    with interruption.graceful():
        for k, table in tables:
            try:
                store.save(k, table)
            except OSError as error:  # the chunks committed so far stay: --resume goes on
                raise OutputError(store.folder, f"a chunk could not be written: "
                                  f"{reason(error)}; --resume flies the rest") from None
            finished += len(chunks[k])
            flown += len(chunks[k])
            if progress is not None:
                progress(finished, total, flown)
            interruption.check()
    return flown


TAIL_SHARE = 4  # a chunk of the run's end takes this fraction (1/4) of the samples left
TAIL_SMALLEST = 10  # ... and never fewer than a tenth of a full chunk


def split(samples: int, chunk_size: int) -> dict[int, np.ndarray]:
    """Chunk id -> sample indices (consecutive): ``chunk_size`` a chunk, except at the end,
    where each chunk takes a quarter of the samples left (at least a tenth of
    ``chunk_size``, one sample at least). The workers fly chunks in id order, each taking
    the next as it finishes one, so the last full chunk would keep one worker flying while
    the others wait (half a chunk on average, ~30 ms of a 2-worker open-loop run's
    ~1.3 s); the shrinking chunks end the workers within a small one of each other. The
    split depends on the set alone (never on the workers): a resumed run finds the same
    chunks."""
    smallest = max(1, chunk_size // TAIL_SMALLEST)
    chunks: dict[int, np.ndarray] = {}
    start = 0
    while start < samples:
        left = samples - start
        size = min(chunk_size, max(smallest, -(-left // TAIL_SHARE)), left)
        chunks[len(chunks)] = np.arange(start, start + size)
        start += size
    return chunks


def input_hash(files: InputFiles, settings: dict) -> str:
    """SHA-256 over the bytes of every input file (by name), as the run read them once,
    and the run's settings."""
    digest = hashlib.sha256()
    for path in sorted(files.paths, key=str):
        digest.update(str(path).encode())
        digest.update(files.data(path))
    digest.update(json.dumps(settings, sort_keys=True, default=str).encode())
    return digest.hexdigest()


class ChunkStore:
    """Finished chunks of one run under ``folder`` with a manifest of its input hash."""

    def __init__(self, folder: Path, digest: str, resume: bool):
        self.folder = folder
        manifest = folder / "manifest.json"
        if resume:
            if not manifest.is_file():
                raise InputError(str(folder), "--resume", "no interrupted run to resume here")
            recorded = json.loads(manifest.read_text()).get("input_hash")
            if recorded != digest:
                raise InputError(str(folder), "--resume", "the inputs changed since this run "
                                 "began (input hash differs): start afresh without --resume")
        else:
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir(parents=True)
            tmp = manifest.with_suffix(".tmp")
            tmp.write_text(json.dumps({"input_hash": digest}) + "\n")
            os.replace(tmp, manifest)

    def _path(self, chunk: int) -> Path:
        return self.folder / f"chunk_{chunk:06d}.npz"

    def done(self) -> set[int]:
        """Ids of the committed chunks."""
        return {int(p.stem.split("_")[1]) for p in self.folder.glob("chunk_*.npz")}

    def save(self, chunk: int, table: dict[str, np.ndarray]) -> None:
        """Commit a chunk: temporary file, fsync, rename."""
        final = self._path(chunk)
        tmp = final.with_suffix(".tmp")
        with open(tmp, "wb") as handle:
            np.savez(handle, **table)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, final)

    def tables(self) -> Iterator[dict[str, np.ndarray]]:
        """The committed chunks' tables, one at a time, in chunk order (consecutive sample
        ranges, see :func:`split`): what streams into dispersions.h5."""
        for chunk in sorted(self.done()):
            with np.load(self._path(chunk)) as data:
                yield {name: data[name] for name in data.files}

    def time_major(self, name: str, samples: int, times: int) -> TimeMajorCopy:
        """An empty time-major copy of the per-sample array ``name`` (``samples`` x
        ``times``), a scratch file of the store, to fill as the chunks stream by."""
        return TimeMajorCopy(self.folder / f"{name}.time_major", samples, times)

    def scalars(self) -> dict[str, np.ndarray]:
        """The columns of one value per sample (index, inputs, outputs) of every committed
        chunk, concatenated in sample order: what the statistics need. The per-sample
        arrays (q-alpha envelope, histories) stay on disk, so memory grows by a few hundred
        bytes per sample, not by their kilobytes."""
        parts = []
        for chunk in sorted(self.done()):
            with np.load(self._path(chunk)) as data:
                parts.append({name: data[name] for name in data.files
                              if _ndim(data.zip, name) == 1})
        table = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
        order = np.argsort(table["index"], kind="stable")
        return {name: column[order] for name, column in table.items()}

    def remove(self) -> None:
        """Drop the chunks once the results are written."""
        shutil.rmtree(self.folder, ignore_errors=True)


class TimeMajorCopy:
    """A per-sample (N samples x T times) array copied time-major to a scratch file: the N
    values of one time point are contiguous, so a block of time points is one read of just
    that block, at any N (the band of an envelope needs every sample at a time point; the
    chunks hold every time point of a few samples).

    Filled in sample order (:meth:`write`, a buffer of SLAB samples at a time), then read
    a block of time points at a time (:meth:`read`)."""

    SLAB = 1024  # samples buffered before their values go to the file, a time point a run

    def __init__(self, path: Path, samples: int, times: int):
        self.path = path
        self.samples = samples
        self.times = times
        self._slab = np.empty((times, min(self.SLAB, samples)))
        self._written = 0  # samples in the file
        self._buffered = 0  # samples in the slab, after those
        with open(path, "wb") as handle:
            handle.truncate(samples * times * self._slab.itemsize)

    def write(self, values: np.ndarray) -> None:
        """The next samples' rows (k x T), after those written before."""
        start = 0
        while start < len(values):
            take = min(self._slab.shape[1] - self._buffered, len(values) - start)
            self._slab[:, self._buffered:self._buffered + take] = values[start:start + take].T
            self._buffered += take
            start += take
            if self._buffered == self._slab.shape[1]:
                self._flush()

    def _flush(self) -> None:
        size = self._slab.itemsize
        with open(self.path, "r+b") as handle:
            for t in range(self.times):
                handle.seek((t * self.samples + self._written) * size)
                handle.write(self._slab[t, :self._buffered].tobytes())
        self._written += self._buffered
        self._buffered = 0

    def finish(self) -> None:
        """Write what is buffered; every sample must be in."""
        if self._buffered:
            self._flush()
        if self._written != self.samples:
            raise ValueError(f"{self.path} holds {self._written} of {self.samples} samples")

    def read(self, columns: slice) -> np.ndarray:
        """The time points ``columns`` of every sample: an (N, k) array."""
        count = columns.stop - columns.start
        block = np.fromfile(self.path, dtype=self._slab.dtype, count=count * self.samples,
                            offset=columns.start * self.samples * self._slab.itemsize)
        return block.reshape(count, self.samples).T


def _ndim(archive: zipfile.ZipFile, name: str) -> int:
    """Dimensions of a member of an ``.npz`` file, from its header alone."""
    with archive.open(f"{name}.npy") as member:
        version = np.lib.format.read_magic(member)
        header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                  else np.lib.format.read_array_header_2_0)
        return len(header(member)[0])

"""The Dask executor (``--scheduler``): the local pool's chunks, flown on a Dask cluster.

What ships to the workers is one worker plugin holding the pickled flyer
(``launchtool.dispersions.worker``): the validated models, the compiled problem records and
the wind set's profiles; the workers read no input file. A worker started with launchtool's
preload (``launchtool.dispersions.preload``, as ``local:N`` starts its workers and as the
docs tell a user to start theirs) has imported the flyer's modules and loaded the compiled
flight from the machine's numba cache before any run; one started without it does that when
the plugin is set up (at registration, or when a restarted worker joins). Either way the
worker then unpickles the flyer and warms it once. The workers share the machine's numba
cache with every other launchtool process: its writers may run at once
(``launchtool.numerics``), so a cold host's workers compile into it side by side. Each task
is then ``fly_chunk`` of one chunk of sample indices, the same call as in the local pool,
and its table comes back to the client, which commits it (``ChunkStore``) as for every
executor. A worker killed mid-run loses the chunk it was flying; the scheduler runs that
chunk again elsewhere, and the numbers do not change (sample i depends on i alone).
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import logging
import signal
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import numpy as np
from distributed import Client, KilledWorker, LocalCluster, WorkerPlugin, as_completed, get_worker

from launchtool import source_digest
from launchtool.dispersions.preload import prepare_worker_process
from launchtool.dispersions.scheduler import local_workers
from launchtool.dispersions.worker import forget, payload_of, prepared
from launchtool.errors import InputError, ResultError
from launchtool.outputs.atomic import reason

if TYPE_CHECKING:
    from launchtool.dispersions.worker import ChunkFlyer

CONNECT_TIMEOUT_S = 20  # a scheduler that does not answer within this is not there
PRELOAD = "launchtool.dispersions.preload"  # what a worker runs as it starts (see above)


class FlyerPlugin(WorkerPlugin):
    """Prepares a worker for one job: the flyer unpickled and warm (and, on a worker started
    without the preload, the preload's work first)."""

    def __init__(self, payload: bytes, digest: str):
        self.payload = payload
        self.digest = digest
        self.source = source_digest()  # the client's launchtool
        self.name = f"launchtool-flyer-{digest[:16]}"

    def check_source(self) -> None:
        """Refuse to fly on a worker whose launchtool is not the client's: the pickled
        flyer would meet other code, and the numbers could differ."""
        if source_digest() != self.source:
            raise InputError(None, "--scheduler", f"a Dask worker runs another launchtool "
                             f"(source {source_digest()}, the client's {self.source}): "
                             "install the client's version on every worker")

    async def setup(self, worker) -> None:
        """Run by each worker before its first task (also by one that joins later)."""
        self.check_source()
        # Off the event loop: a cold host compiles for a minute, and the worker must keep
        # answering the scheduler meanwhile.
        await asyncio.get_running_loop().run_in_executor(None, self._prepare)

    def _prepare(self) -> None:
        prepare_worker_process()  # done already on a worker started with the preload
        prepared(self.payload, self.digest)

    def teardown(self, worker) -> None:
        """The job is over: drop its flyer from this (possibly long-lived) worker."""
        forget(self.digest)


class QuietLocalWorker(WorkerPlugin):
    """For the workers of a ``local:N`` cluster, which share the terminal's process group:
    Ctrl-C is the client's to handle (it stops between chunks and closes the cluster)."""

    name = "launchtool-local-worker"

    def setup(self, worker) -> None:
        """Ignore SIGINT (set-up runs in the worker process's main thread)."""
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def fly_on_worker(plugin_name: str, indices: np.ndarray) -> dict[str, np.ndarray]:
    """The task: one chunk flown by this worker's flyer."""
    plugin = get_worker().plugins[plugin_name]
    plugin.check_source()  # a worker whose set-up failed must not fly either
    return prepared(plugin.payload, plugin.digest).fly_chunk(indices)


@contextlib.contextmanager
def connect(scheduler: str) -> Iterator[Client]:
    """A client of the scheduler at ``scheduler``, or of a new ``local:N`` cluster (closed
    on exit, with its workers)."""
    n = local_workers(scheduler)
    with contextlib.ExitStack() as opened:  # closed in reverse: the client, then the cluster
        try:
            if n is not None:
                # Its workers' warnings (a task cancelled on Ctrl-C, a worker restarted) are
                # Dask's business: the command says what matters in its own lines.
                cluster = opened.enter_context(LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                    silence_logs=logging.ERROR, preload=[PRELOAD]))
                client = opened.enter_context(Client(cluster))
                client.register_plugin(QuietLocalWorker())
            else:
                client = opened.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT_S))
        except (OSError, TimeoutError) as error:
            raise InputError(None, "--scheduler", f"no Dask scheduler answered at "
                             f"{scheduler} within {CONNECT_TIMEOUT_S} s: {reason(error)}"
                             ) from None
        yield client


class DaskExecutor:
    """Chunks as Dask tasks, one per chunk, on the cluster ``scheduler`` names."""

    def __init__(self, scheduler: str, log: Callable[[str], None] | None = None):
        self.scheduler = scheduler
        self.log = log

    def run(self, flyer: ChunkFlyer, chunks: dict[int, np.ndarray]
            ) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        """Yield each chunk's table as its future completes."""
        if not chunks:
            return
        with connect(self.scheduler) as client:
            plugin = FlyerPlugin(*payload_of(flyer))
            self._describe(client, len(plugin.payload))
            pending: dict = {}
            try:
                client.register_plugin(plugin, name=plugin.name)  # once every worker is ready
                order = list(chunks)
                futures = client.map(fly_on_worker, [plugin.name] * len(order),
                                     [chunks[k] for k in order],
                                     key=[f"{plugin.name}-chunk-{chunks[k][0]}-"
                                          f"{len(chunks[k])}" for k in order])
                pending = dict(zip(futures, order, strict=True))
                for future, table in as_completed(futures, with_results=True):
                    yield pending.pop(future), table
                    future.release()  # the client holds the table: the worker may drop it
            except KilledWorker as error:
                raise ResultError(f"a chunk killed one Dask worker after another ({error}): "
                                  "the chunks committed so far are kept; --resume flies the "
                                  "rest") from None
            finally:
                client.cancel(list(pending))  # interrupted or failed: drop the queued chunks
                with contextlib.suppress(Exception):  # the cluster may be gone already
                    client.unregister_worker_plugin(plugin.name)

    def _describe(self, client: Client, payload_bytes: int) -> None:
        if self.log is None:
            return
        info = client.scheduler_info()
        workers = len(info.get("workers", {}))
        self.log(f"Dask scheduler {info.get('address', self.scheduler)}: {workers} workers"
                 + ("" if workers else " (none yet: the chunks wait for them)")
                 + f"; each gets the job's models ({payload_bytes / 1e3:.0f} kB) and "
                 "warms its compiled core once")
        if "dashboard" in info.get("services", {}):
            # A local cluster's scheduler is this process: its dashboard needs bokeh here.
            bare = local_workers(self.scheduler) is not None and not importlib.util.find_spec(
                "bokeh")
            self.log(f"Dask dashboard: {client.dashboard_link}"
                     + (" (pip install bokeh to see it)" if bare else ""))

"""A Dask worker's start-up for launchtool: ``dask worker --preload
launchtool.dispersions.preload`` (or ``LocalCluster(preload=[...])``).

Dask runs :func:`dask_setup` as the worker process starts, before it takes any task. The
worker then sets itself up as the local pool's processes are (one numba thread, one BLAS
thread: the processes are the parallelism), imports what a job's flyer is made of, and
loads the compiled flight's machine code from this machine's numba cache. A job's plugin
(``launchtool.dispersions.cluster``) then finds all of that done: it only unpickles the
flyer and flies its undispersed sample once, with nothing left to import or load.

A cluster is started before the runs it serves, so this is paid once per worker process,
not per run. Without the preload a worker does the same when the first job's plugin
reaches it, inside that run.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numba.core.dispatcher import Dispatcher

# What a job's plugin and its flyer unpickle into (every procedure: their modules register
# them), and the compiled flight's entry points, called from Python by every flight.
FLYER_MODULES = ("launchtool.dispersions.cluster", "launchtool.dispersions.flight",
                 "launchtool.dispersions.procedures", "launchtool.dispersions.flight_day",
                 "launchtool.dispersions.availability")
ENTRY_POINTS = (("launchtool.simulation.propagator", "propagate"),
                ("launchtool.environment.earth", "eci_to_ecef"),
                ("launchtool.environment.earth", "geodetic_from_ecef"))
_DONE: list[int] = []  # the compiled signatures loaded by this process's preload, once run


def worker_settings() -> None:
    """One numba thread per worker process unless the worker's environment says otherwise
    (numba reads it when it starts its threading layer), one BLAS thread for good."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    if "numba" in sys.modules:  # imported already: re-read the environment
        import numba.core.config

        numba.core.config.reload_config()
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


def load_cached_entry_points() -> int:
    """Load into this process every signature of the flight's entry points that this
    machine's numba cache holds for this launchtool (none is compiled here: a signature
    not cached is left to the job's warm-up); the number loaded."""
    loaded = 0
    for module, name in ENTRY_POINTS:
        dispatcher = getattr(importlib.import_module(module), name)
        for signature in cached_signatures(dispatcher):
            dispatcher.compile(signature)  # in the cache: loaded, not compiled
            loaded += 1
    return loaded


def cached_signatures(dispatcher: Dispatcher) -> list[tuple]:
    """The argument types of every overload of ``dispatcher`` in this machine's numba cache
    that this process would load (this machine's target, this source of the function)."""
    cache = dispatcher._cache  # numba's FunctionCache (launchtool's made on first use)
    codegen = dispatcher.targetctx.codegen()
    try:
        index = cache._cache_file._load_index()  # {(signature, target, source): file}
    except OSError:
        return []
    return [key[0] for key in index if key == cache._index_key(key[0], codegen)]


def prepare_worker_process() -> int:
    """Everything a job's flyer needs that does not depend on the job, done once per
    process; the number of compiled signatures loaded."""
    if not _DONE:
        worker_settings()
        for module in FLYER_MODULES:
            importlib.import_module(module)
        _DONE.append(load_cached_entry_points())
    return _DONE[0]


def dask_setup(worker: object) -> None:
    """Dask's preload hook: prepare the worker process as it starts."""
    prepare_worker_process()

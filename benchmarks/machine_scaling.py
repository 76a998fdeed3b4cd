"""What this machine gives two processes at the moment: the 2-process speedup of the
dispersions' own work with none of a dispersion run's machinery (no pool, chunks, commits
or progress display).

One process flies the sample mission's 3DOF trajectory (unrecorded, numba cache warm)
FLIGHTS times; then two processes forked from it fly it FLIGHTS times each, side by side.
The speedup is twice the one process's time over the slower child's (each timed from
its own first flight: the forks are not in it). On a dedicated 2-core machine
it is ~2; on a shared host (a virtual machine whose cores' physical siblings other guests
use) it drifts with their load, and no code on the machine can do better than it at that
time: `run_benchmarks.py` measures it beside each pair of 1- and 2-worker dispersion runs
(``machine_2_process_speedup``), the bound of their speedup.

Prints the speedup. Run from the repository (imports launchtool); started as a process of
its own, so that it forks before any thread runs.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

FLIGHTS = 1500  # ~0.8 s of one process's flights


def _fly_many(problem, info, count: int) -> float:
    """Wall time (s) of ``count`` unrecorded flights of ``problem``."""
    from launchtool.simulation.run import fly

    start = time.perf_counter()
    for _ in range(count):
        fly(problem, info, record=False)
    return time.perf_counter() - start


def machine_speedup(mission: Path) -> float:
    """Two forked processes' flights against one's (see the module's docstring)."""
    from launchtool.simulation.run import fly, prepare

    problem, info, _ = prepare(mission)
    fly(problem, info, record=False)  # the compiled core loaded
    one = _fly_many(problem, info, FLIGHTS)
    read_end, write_end = os.pipe()
    children = []
    for _ in range(2):
        pid = os.fork()
        if pid == 0:  # a child: fly, say its time, end without the parent's clean-up
            try:  # (whatever happens: a child never runs on as the parent)
                os.close(read_end)
                os.write(write_end, f"{_fly_many(problem, info, FLIGHTS):.6f}\n".encode())
            finally:
                os._exit(0)
        children.append(pid)
    os.close(write_end)
    for pid in children:
        os.waitpid(pid, 0)
    with os.fdopen(read_end) as said:
        times = [float(line) for line in said.read().split()]
    if len(times) != 2:
        raise RuntimeError(f"{2 - len(times)} of the two flying processes failed")
    two = max(times)  # the slower child's
    return 2.0 * one / two


if __name__ == "__main__":
    print(f"{machine_speedup(Path(sys.argv[1])):.4f}")

"""Resources checked before work: a run that cannot fit on the disk or in memory is refused
before it flies, with its estimate and what is free (exit 2).

The estimates are upper bounds from the run's own grids (what each sample keeps, times the
samples), not guesses from past runs: a refusal is never of a run that would have fitted
by the estimate's own account. Free disk is the file system's figure for unprivileged
users at the nearest existing folder of the output; available memory is the kernel's
``MemAvailable`` (``/proc/meminfo``), where the system gives one.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from launchtool.errors import InputError


def human_bytes(count: float) -> str:
    """``1.2 GB``: decimal units, three significant figures."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if abs(count) < 1000.0 or unit == "EB":
            return f"{count:.3g} {unit}"
        count /= 1000.0
    raise AssertionError("unreachable")


def free_disk_bytes(folder: Path) -> int:
    """Bytes free to this user on the file system that ``folder`` is (or will be) on."""
    probe = Path(os.path.abspath(folder))
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return shutil.disk_usage(probe).free


def available_memory_bytes() -> int | None:
    """The memory a new allocation can have without swapping (None where unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_fits(what: str, folder: Path, disk_bytes: float, memory_bytes: float,
               option: str = "--samples") -> None:
    """Refuse (InputError at ``option``) a run whose estimate does not fit: ``disk_bytes``
    in ``folder``'s file system, ``memory_bytes`` in the available memory."""
    free = free_disk_bytes(folder)
    if disk_bytes > free:
        raise InputError(None, option, f"{what} needs up to {human_bytes(disk_bytes)} of disk "
                         f"in {folder}, and {human_bytes(free)} is free: give fewer samples "
                         "or another --out")
    memory = available_memory_bytes()
    if memory is not None and memory_bytes > memory:
        raise InputError(None, option, f"{what} needs up to {human_bytes(memory_bytes)} of "
                         f"memory, and {human_bytes(memory)} is available: give fewer "
                         "samples")

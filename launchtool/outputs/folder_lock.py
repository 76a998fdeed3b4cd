"""One writer per output folder: an advisory lock a folder command holds while it runs.

A run takes the lock of its output folder before it reads its previous state or writes
anything (:func:`folder_lock`). A second run into the same folder, of any command, is
refused at once with the pid and the command line of the run that holds it (exit 2). The
lock is an ``flock`` on a small file named by a digest of the folder's real path, kept
outside the folder (in ``LAUNCHTOOL_LOCK_DIR``, else ``<tmp>/launchtool-locks-<uid>/``), so
a refused or failed run leaves nothing in the folder. The system releases an ``flock``
when its process dies, however it dies (a process forked from it, a pool's worker, drops
its copy of the lock): a lock whose holder was killed is free, and the next run, finding
the dead holder's record, takes it over and says so. A run releases the
lock when it ends and clears its record.

The lock is per machine: two machines writing one network folder are not kept apart.
Within one process the lock is re-entrant (a command's library layers take it again).
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from launchtool.errors import InputError
from launchtool.outputs.safety import process_alive

try:
    import fcntl
except ImportError:  # pragma: no cover - not a POSIX system: no lock
    fcntl = None  # type: ignore[assignment]

_HELD: dict[str, list[int]] = {}  # lock key -> [descriptor, depth] held by this process


def lock_directory() -> Path:
    """Where the lock files live."""
    given = os.environ.get("LAUNCHTOOL_LOCK_DIR")
    if given:
        return Path(given)
    user = os.getuid() if hasattr(os, "getuid") else 0
    return Path(tempfile.gettempdir()) / f"launchtool-locks-{user}"


def lock_path(folder: Path) -> Path:
    """The lock file of ``folder``: named by a digest of its real path (a folder that does
    not exist yet resolves through its nearest existing parent)."""
    real = os.path.realpath(os.path.abspath(folder))
    return lock_directory() / f"{hashlib.sha256(real.encode()).hexdigest()[:32]}.lock"


def _holder(descriptor: int) -> dict[str, object]:
    """The record in a lock file (empty when free or unreadable)."""
    os.lseek(descriptor, 0, os.SEEK_SET)
    text = os.read(descriptor, 65536).decode("utf-8", "replace").strip()
    try:
        record = json.loads(text) if text else {}
    except ValueError:
        return {}
    return record if isinstance(record, dict) else {}


def _describe(record: dict[str, object]) -> str:
    return (f"pid {record.get('pid', '?')} (`{record.get('command_line', '?')}`, started "
            f"{record.get('started', '?')})")


def _forget_in_forked_child() -> None:
    """A forked process (a local pool's worker) holds none of its parent's locks: it closes
    its copies of their descriptors, without unlocking (an ``flock`` lasts while any copy
    is open: a worker outliving its killed run would otherwise keep the folder locked)."""
    for descriptor, _ in _HELD.values():
        with contextlib.suppress(OSError):
            os.close(descriptor)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_in_forked_child)


@contextlib.contextmanager
def folder_lock(folder: Path, command: str,
                notice: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold the lock of output ``folder`` for ``command`` while the block runs.

    Another process holding it: InputError at ``--out`` naming its pid and command line.
    A record left by a process that died: taken over, ``notice`` told so."""
    if fcntl is None:
        yield
        return
    path = lock_path(folder)
    key = str(path)
    if key in _HELD:  # this process holds it already
        _HELD[key][1] += 1
        try:
            yield
        finally:
            _HELD[key][1] -= 1
        return
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    except OSError as error:
        raise InputError(None, "--out", f"cannot take the lock of {folder} ({path}: "
                         f"{error.strerror or error}); set LAUNCHTOOL_LOCK_DIR to a "
                         "writable folder") from None
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        record = _holder(descriptor)
        os.close(descriptor)
        raise InputError(None, "--out", f"{folder} is being written by {_describe(record)}: "
                         "one run per output folder; wait for it to end, or give another "
                         "--out") from None
    try:
        previous = _holder(descriptor)
        if previous.get("pid") not in (None, os.getpid()) and notice is not None:
            # The flock is free, so its holder has ended; its record says it did not end
            # cleanly (a clean end clears it): killed, or the machine went down.
            state = ("is no longer running" if not process_alive(previous.get("pid"))
                     else "ended (its pid is now another process's)")
            notice(f"took over the stale lock of {folder}: {_describe(previous)} {state} "
                   "without releasing it; its run did not finish")
        record = {"pid": os.getpid(), "command": command,
                  "command_line": " ".join(["launchtool", *sys.argv[1:]]) if sys.argv
                  else f"launchtool {command}", "folder": str(folder),
                  "started": datetime.datetime.now().isoformat(timespec="seconds")}
        os.ftruncate(descriptor, 0)
        os.lseek(descriptor, 0, os.SEEK_SET)
        os.write(descriptor, (json.dumps(record) + "\n").encode())
    except BaseException:
        os.close(descriptor)
        raise
    _HELD[key] = [descriptor, 1]
    try:
        yield
    finally:
        del _HELD[key]
        with contextlib.suppress(OSError):
            os.ftruncate(descriptor, 0)  # released: no record for the next run to report
        os.close(descriptor)  # closing releases the flock

"""Numba's on-disk cache, made safe for several processes that write it at once.

Numba keeps, per compiled function, one index file (signature -> data file name) and one
data file per signature, named by a counter: a writer reads the index, takes the first
unused number, writes the index back and then the data. Two processes that compile two
signatures of one function at the same time (the dispersion workers on a first run, the
test suite's workers, commands started side by side) both take the same number: one's
data file replaces the other's and the index then pairs a signature with another
signature's machine code, or one's index replaces the other's and an entry is lost.

Here a data file is named by a digest of its own key, so no two signatures can share one,
and it is written whole before the index names it; the index's read-add-write runs under
an exclusive lock on a file beside it, so no writer drops another's entry. Loading is
numba's own: the index, then the file it names.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator

from numba.core.caching import IndexDataCacheFile

try:
    import fcntl
except ImportError:  # not POSIX: the index update is not locked (an entry may be lost, and
    fcntl = None     # compiled again later; never paired with another's code)


@contextlib.contextmanager
def exclusive(lock_path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold an exclusive advisory lock on the file ``lock_path`` (created if need be) while
    the block runs: another process's block under the same file waits for it."""
    if fcntl is None:
        yield
        return
    with open(lock_path, "a+b") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)


def data_file_name(cache_file: IndexDataCacheFile, key: object) -> str:
    """The data file of ``key``: the index's base name and 20 hex digits of the key's
    pickle (the key holds the signature, the target machine and the function's bytecode)."""
    digest = hashlib.sha256(cache_file._dump(key)).hexdigest()[:20]
    return f"{cache_file._index_name.removesuffix('.nbi')}.{digest}.nbc"


def _save(cache_file: IndexDataCacheFile, key: object, data: object) -> None:
    data_name = data_file_name(cache_file, key)
    cache_file._save_data(data_name, data)  # whole (written aside, renamed) before it is named
    with exclusive(cache_file._index_path + ".lock"):
        overloads = cache_file._load_index()  # another writer's entries of this moment
        overloads[key] = data_name
        cache_file._save_index(overloads)


IndexDataCacheFile.save = _save  # type: ignore[method-assign]

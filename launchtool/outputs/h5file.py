"""An HDF5 file written atomically: built in memory (or, for a file too large for memory,
on disk through a guard against failed writes) and renamed into place when complete; and
the named dimensions netCDF readers see in it.

It imports nothing of the simulation, so every room that writes HDF5 (outputs, winds) uses
this one writer; every file it writes carries the tool's version at its root.

Named dimensions are HDF5 dimension scales as netCDF-4 lays them out: a one-dimensional
coordinate dataset named as its dimension (``time``, ``sample``, ``axis``, ...), marked a
scale, and attached to each axis of the datasets beside it. xarray
(``open_dataset(path, engine="h5netcdf", group=...)``) then names every axis, instead of
``phony_dim_*``; plain h5py readers see one more dataset per dimension.
"""

from __future__ import annotations

import contextlib
import itertools
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import BinaryIO

import h5py
import numpy as np

from launchtool import __version__
from launchtool.outputs.atomic import atomic_path


class _WriteGuard:
    """The file HDF5 writes through (h5py's file-object driver) that never reports a failed
    write to the library, which on a full disk floods stderr with ignored exceptions and
    can crash: the first OSError is kept in ``error`` and every later write is dropped (the
    temporary file is removed anyway)."""

    def __init__(self, handle: BinaryIO):
        self.handle = handle
        self.error: OSError | None = None

    def _guarded(self, operation, *args):
        if self.error is None:
            try:
                operation(*args)
            except OSError as error:
                self.error = error

    def write(self, data) -> int:
        """Write ``data``, or drop it once a write failed."""
        self._guarded(self.handle.write, data)
        return memoryview(data).nbytes

    def truncate(self, size: int | None = None) -> int:
        """Set the file's length (HDF5 does at close)."""
        self._guarded(self.handle.truncate, size)
        return self.handle.tell() if size is None else size

    def flush(self) -> None:
        """Flush the buffered bytes."""
        self._guarded(self.handle.flush)

    def read(self, size: int = -1) -> bytes:
        """Read back what was written."""
        return self.handle.read(size)

    def readinto(self, buffer) -> int:
        """Read back into ``buffer``."""
        return self.handle.readinto(buffer)

    def seek(self, offset: int, whence: int = 0) -> int:
        """Move to ``offset``."""
        return self.handle.seek(offset, whence)

    def tell(self) -> int:
        """The position."""
        return self.handle.tell()


# Per dataset: holds the partly written compressed chunks while rows arrive in smaller
# slabs (a dispersion chunk of 10-50 samples), so none is compressed twice.
CHUNK_CACHE_BYTES = 8 * 2**20
_in_memory = itertools.count()  # HDF5 wants a distinct name for each open in-memory file


@contextlib.contextmanager
def atomic_h5(path: Path, on_disk: bool = False) -> Iterator[h5py.File]:
    """An HDF5 file to fill, written to ``path`` atomically when the block succeeds; its root
    ``tool_version`` attribute marks it as this tool's output.

    The file is built in memory and its image written by plain file I/O: a failing disk
    (full, read-only, a size limit) is then an ordinary OSError (OutputError, exit status 3)
    and the HDF5 library never holds a half-flushed file, which h5py reports in a flood of
    ignored exceptions and can crash on at exit.

    ``on_disk``: for a file that may not fit in memory (a dispersion set of 10^5 samples
    streamed in chunks), the library writes the temporary file through
    :class:`_WriteGuard`, which keeps it from ever seeing a failed write: the first
    OSError is raised once the library has closed the file, the same OutputError.
    """
    if on_disk:
        with atomic_path(path) as tmp, open(tmp, "w+b") as handle:
            guard = _WriteGuard(handle)
            h5 = h5py.File(guard, "w", rdcc_nbytes=CHUNK_CACHE_BYTES)
            try:
                h5.attrs["tool_version"] = __version__
                yield h5
            finally:
                h5.close()
                guard.flush()
            if guard.error is not None:
                raise guard.error
        return
    h5 = h5py.File(f"{path.name}.{os.getpid()}.{next(_in_memory)}", "w", driver="core",
                   backing_store=False)
    try:
        h5.attrs["tool_version"] = __version__
        yield h5
        h5.flush()
        image = h5.id.get_file_image()
    finally:
        h5.close()
    with atomic_path(path) as tmp:
        tmp.write_bytes(image)


def dimension(group: h5py.Group, name: str, values: Sequence | np.ndarray | None = None,
              description: str = "", units: str = "1") -> h5py.Dataset:
    """The dimension ``name`` of ``group``: its coordinate dataset of that name (written
    from ``values``, or the group's existing dataset when ``values`` is None), marked a
    dimension scale. A written coordinate carries ``units`` and ``description``."""
    if values is not None:
        data = np.asarray(values)
        if data.dtype.kind in "OU":
            data = np.asarray([str(value) for value in data], dtype=h5py.string_dtype())
        coordinate = group.create_dataset(name, data=data)
        coordinate.attrs["units"] = units
        if description:
            coordinate.attrs["description"] = description
    else:
        coordinate = group[name]
    coordinate.make_scale(name)
    return coordinate


def attach_dimensions(dataset: h5py.Dataset, *names: str) -> None:
    """Name each axis of ``dataset`` by a dimension (:func:`dimension`) of its group, in
    order; a dataset's own dimension is left alone (a scale names itself)."""
    if dataset.is_scale:
        return
    if len(names) != dataset.ndim:
        raise ValueError(f"{dataset.name}: {dataset.ndim} axes, dimensions {names}")
    group = dataset.parent
    for axis, name in enumerate(names):
        scale = group[name]
        if scale.shape[0] != dataset.shape[axis]:
            raise ValueError(f"{dataset.name}: axis {axis} has {dataset.shape[axis]} values, "
                             f"dimension {name} {scale.shape[0]}")
        dataset.dims[axis].attach_scale(scale)


def attach_along(group: h5py.Group, first: str) -> None:
    """Every dataset of ``group`` (not a scale) one-dimensional along the dimension
    ``first``: a table of one value per row (a sample, a draw, a month)."""
    for dataset in group.values():
        if isinstance(dataset, h5py.Dataset):
            attach_dimensions(dataset, first)

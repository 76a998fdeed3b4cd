"""The check that an output reads as netCDF: xarray through h5netcdf (dev dependencies)
opens every group with named dimensions, never ``phony_dim_*``, each variable with units."""

from __future__ import annotations

import warnings
from pathlib import Path

import h5py


def groups_of(path: Path) -> list[str]:
    """Every group of an HDF5 file that holds datasets, by path ("/" for the root)."""
    found: list[str] = []
    with h5py.File(path) as h5:
        def visit(name: str, item: object) -> None:
            if isinstance(item, h5py.Group) and any(
                    isinstance(child, h5py.Dataset) for child in item.values()):
                found.append(name)
        h5.visititems(visit)
    return found


def assert_reads_as_netcdf(path: Path, dimensions: dict[str, set[str]]) -> dict[str, dict]:
    """Open ``path`` and each of its groups with xarray; every group of the file holding
    datasets is in ``dimensions`` with the dimension names it must have. Returns each
    group's sizes."""
    import xarray as xr

    assert set(groups_of(path)) == set(dimensions), (groups_of(path), set(dimensions))
    sizes = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. a decoding xarray would warn about
        with xr.open_dataset(path, engine="h5netcdf") as root:
            assert root.attrs["tool_version"]
        for group, wanted in dimensions.items():
            with xr.open_dataset(path, engine="h5netcdf", group=group) as dataset:
                names = set(dataset.sizes)
                assert names == wanted, (group, names)
                assert not any(name.startswith("phony_dim") for name in names)
                for name, variable in dataset.variables.items():
                    assert variable.attrs.get("units"), (group, name)
                sizes[group] = dict(dataset.sizes)
    return sizes

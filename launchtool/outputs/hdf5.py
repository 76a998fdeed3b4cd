"""HDF5 time histories: one group per trajectory, one dataset per quantity, with units."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np

from launchtool import __version__
from launchtool.outputs.h5file import atomic_h5, attach_dimensions, dimension
from launchtool.simulation.orbit import altitude_references
from launchtool.simulation.results import CHANNEL_DESCRIPTIONS, CHANNEL_UNITS, Trajectory

__all__ = ["atomic_h5", "write_group", "write_trajectories"]
UNITS = CHANNEL_UNITS  # of every history channel, by name
DESCRIPTIONS = CHANNEL_DESCRIPTIONS
# The second axis of a two-dimensional channel: its columns' dimension (3-vectors: axis).
COLUMN_DIMENSIONS = {"propellant_remaining": "element", "quaternion": "quaternion_component"}
AXIS_DESCRIPTION = ("component of a 3-vector, in the frame its variable's description names "
                    "(x, y, z of ECI; north, east, down; roll, pitch, yaw of body rates)")


def write_group(group: h5py.Group, trajectory: Trajectory) -> None:
    """Fill one HDF5 group with a trajectory's datasets, events and attributes."""
    info = trajectory.info
    for name, values in trajectory.history.items():
        dataset = group.create_dataset(name, data=np.asarray(values))
        dataset.attrs["units"] = UNITS[name]
        dataset.attrs["description"] = DESCRIPTIONS[name]
    group["propellant_remaining"].attrs["elements"] = info.element_names
    group["phase"].attrs["phase_names"] = info.phase_names
    events = np.array(
        [(name.encode(), time) for name, time in trajectory.events],
        dtype=[("name", h5py.string_dtype()), ("time", "f8")],
    )
    group.create_dataset("events", data=events).attrs["units"] = "s"
    _name_dimensions(group, info.element_names)
    group.attrs["status"] = str(trajectory.status)
    group.attrs["model"] = trajectory.model
    group.attrs["mission"] = info.mission.name
    group.attrs["tool_version"] = __version__
    margin = trajectory.propellant_margin_kg
    group.attrs["propellant_margin_kg"] = margin
    group.attrs["final_time_s"] = trajectory.time_s
    group.attrs["max_dynamic_pressure_Pa"] = trajectory.placards.max_dynamic_pressure_Pa
    group.attrs["max_q_alpha_Pa_rad"] = trajectory.placards.max_q_alpha_Pa_rad
    for key, value in trajectory.insertion().items():
        group.attrs[f"insertion_{key}"] = value if math.isfinite(value) else np.nan
    group.attrs["altitude_reference"] = "; ".join(
        f"insertion_{key}: {text}"
        for key, text in altitude_references(info.mission.environment.earth).items())


def _name_dimensions(group: h5py.Group, element_names: list[str]) -> None:
    """The trajectory group's dimensions: ``time`` (its time channel), ``axis``,
    ``element`` (the element names), ``quaternion_component`` and ``event``, each attached
    to the axes it labels (netCDF readers, xarray, name them so)."""
    dimension(group, "time")
    columns = {COLUMN_DIMENSIONS.get(name, "axis") for name, dataset in group.items()
               if dataset.ndim == 2}
    if "axis" in columns:
        dimension(group, "axis", np.arange(3), AXIS_DESCRIPTION)
    if "element" in columns:
        dimension(group, "element", element_names, "element of the vehicle (column of "
                  "propellant_remaining)")
    if "quaternion_component" in columns:
        dimension(group, "quaternion_component", ["w", "x", "y", "z"],
                  "component of the attitude quaternion")
    dimension(group, "event", np.arange(group["events"].shape[0]),
              "row of the events table")
    for name, dataset in list(group.items()):
        if name == "events":
            attach_dimensions(dataset, "event")
        elif dataset.ndim == 2:
            attach_dimensions(dataset, "time", COLUMN_DIMENSIONS.get(name, "axis"))
        elif not dataset.is_scale:
            attach_dimensions(dataset, "time")


def write_trajectories(path: Path, groups: dict[str, Trajectory],
                       attributes: dict[str, object] | None = None) -> None:
    """Write one file with a group per trajectory, atomically; ``attributes`` go on the
    root (what the run solved, say)."""
    with atomic_h5(path) as h5:
        h5.attrs.update(attributes or {})
        for name, trajectory in groups.items():
            write_group(h5.create_group(name), trajectory)

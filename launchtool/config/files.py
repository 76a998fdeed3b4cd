"""Load a mission with everything it names: vehicle, wind and an optional steering file.

Paths inside a file are relative to that file. A wind named as a model's profile
(:class:`~launchtool.config.wind.ModelWind`) is read by the ``models`` reader the caller
hands in (``launchtool.winds.references.read_model_profile``): the model file's format
belongs to the wind-model room, which sits above this package.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError

from launchtool.config.base import MAX_MASS_KG, Strict
from launchtool.config.loading import (
    InputFiles,
    check_named_path,
    describe_error,
    format_location,
    load_model,
    read_yaml_mapping,
    validate_mapping,
)
from launchtool.config.mission import Mission
from launchtool.config.vehicle import Vehicle
from launchtool.config.wind import (
    ModelProfileReader,
    ModelWind,
    WindProfile,
    load_wind_profile,
)
from launchtool.errors import InputError


class SteeringFile(Strict):
    """Steering overrides: per phase name, fields of that phase's steering law."""

    mission: str | None = Field(
        default=None,
        description="name of the mission the steering is for, checked when given")
    launch_azimuth_deg: float | None = Field(
        default=None, ge=-360, le=360,
        description="replaces the mission's launch_site.azimuth_deg (deg clockwise from "
        "north; absent: the mission's)")
    phases: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="per phase name, fields of that phase's steering law and their new "
        "values (default: none)")
    payload_mass_kg: float | None = Field(
        default=None, ge=0, le=MAX_MASS_KG,
        description="replaces the mission's payload_mass_kg (kg; written by an optimisation "
        "of objective payload: the payload it found; absent: the mission's)")
    objective: Literal["margin", "payload"] | None = Field(
        default=None,
        description="the objective the optimisation that wrote the file solved (not applied)")
    reserve_kg: float | None = Field(
        default=None, ge=0, le=MAX_MASS_KG,
        description="objective payload: the propellant margin it held at insertion (kg; not "
        "applied)")


@dataclass
class LoadedMission:
    """A validated mission and the files it refers to."""

    mission: Mission
    vehicle: Vehicle
    wind: WindProfile
    mission_path: Path
    vehicle_path: Path
    wind_path: Path | None  # the profile file or wind model file (None: calm)


def resolve(base_file: Path, relative: str) -> Path:
    """A path named inside ``base_file``, relative to that file's folder."""
    path = Path(relative)
    # normpath, not resolve(): keep the user's spelling, only fold "a/../b".
    return path if path.is_absolute() else Path(os.path.normpath(base_file.parent / path))


def load_steering(steering_path: Path, files: InputFiles | None = None) -> SteeringFile:
    """Read (through ``files`` when given) and validate a steering file."""
    return validate_mapping(SteeringFile, read_yaml_mapping(steering_path, files),
                            steering_path)


def apply_steering(mission: Mission, steering: SteeringFile, steering_path: Path) -> Mission:
    """Overlay a steering file's values onto the mission's phases (validated again as a
    whole; errors name ``steering_path``, where the values come from)."""
    if steering.mission is not None and steering.mission != mission.name:
        raise InputError(
            str(steering_path), "mission",
            f"steering is for mission {steering.mission!r}, not {mission.name!r}",
        )
    # exclude_unset: validated again as the files gave it (defaults would count as "given").
    data = mission.model_dump(mode="python", exclude_unset=True)
    if steering.launch_azimuth_deg is not None:
        if data.get("launch_site") is None:
            raise InputError(str(steering_path), "launch_azimuth_deg",
                             "the mission starts from initial_state, not a launch site")
        data["launch_site"]["azimuth_deg"] = steering.launch_azimuth_deg
    if steering.payload_mass_kg is not None:
        data["payload_mass_kg"] = steering.payload_mass_kg
    by_name = {phase["name"]: phase for phase in data["phases"]}
    for name, fields in steering.phases.items():
        if name not in by_name:
            raise InputError(str(steering_path), f"phases.{name}", "no phase of that name")
        by_name[name]["steering"] = {**by_name[name]["steering"], **fields}
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:  # report in the steering file's terms
        location, message = describe_error(exc.errors()[0], Mission)
        where = "phases"
        if len(location) >= 2 and location[0] == "phases" and isinstance(location[1], int):
            # phases[i].steering.FIELD of the mission is phases.NAME.FIELD of the file.
            rest = location[3:] if location[2:3] == ("steering",) else location[2:]
            where = format_location(("phases", data["phases"][location[1]]["name"], *rest))
        raise InputError(str(steering_path), where, message) from None


@dataclass(frozen=True)
class LoadedWind:
    """A wind a file names, read: its profile, the file it came from and the value it was
    named by, its path made absolute (what a mission flown in it holds in ``wind``)."""

    profile: WindProfile
    path: Path
    value: str | ModelWind


def load_named_wind(source: Path, field: str, value: str | ModelWind,
                    files: InputFiles | None = None,
                    models: ModelProfileReader | None = None) -> LoadedWind:
    """The wind that ``field`` of the file ``source`` names: a profile file (CSV or YAML)
    or a wind model's profile, read by ``models``; every failure an InputError naming the
    file that is wrong and where."""
    if isinstance(value, str):
        path = resolve(source, value)
        check_named_path(source, field, "wind file", path)
        return LoadedWind(load_wind_profile(path, files), path, os.path.abspath(path))
    path = resolve(source, value.model)
    check_named_path(source, f"{field}.model", "wind model file", path)
    if models is None:
        raise InputError(str(source), f"{field}.model", "names a wind model, which this "
                         "caller of the loader cannot read (the command line reads them)")
    absolute = value.model_copy(update={"model": os.path.abspath(path)})
    return LoadedWind(models(source, field, value, files), path, absolute)


def load_mission(mission_path: Path, steering_path: Path | None = None,
                 files: InputFiles | None = None,
                 models: ModelProfileReader | None = None) -> LoadedMission:
    """Read and validate a mission file, its vehicle and wind, and apply steering (every
    file read through ``files`` when given: once per run). A wind named as a model's
    profile is read by ``models``."""
    mission = load_model(Mission, mission_path, files)
    if steering_path is not None:
        mission = apply_steering(mission, load_steering(steering_path, files), steering_path)
    vehicle_path = resolve(mission_path, mission.vehicle)
    check_named_path(mission_path, "vehicle", "vehicle file", vehicle_path)
    vehicle = load_model(Vehicle, vehicle_path, files)
    if mission.wind is None:
        return LoadedMission(mission, vehicle, WindProfile.calm(), mission_path, vehicle_path,
                             None)
    wind = load_named_wind(mission_path, "wind", mission.wind, files, models)
    return LoadedMission(mission, vehicle, wind.profile, mission_path, vehicle_path, wind.path)


def with_wind(loaded: LoadedMission, wind: LoadedWind) -> LoadedMission:
    """The mission flown in another wind, in memory: its profile and its ``wind`` field
    replaced (the vehicle, the steering and every other value as loaded)."""
    # Absolute: the field is read against the mission file, the path is the caller's.
    mission = loaded.mission.model_copy(update={"wind": wind.value})
    return replace(loaded, mission=mission, wind=wind.profile, wind_path=wind.path)

"""Load a mission with everything it names: vehicle, wind and an optional steering file.

Paths inside a file are relative to that file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from launchtool.config.loading import load_model, read_yaml_mapping, validate_mapping
from launchtool.config.mission import Mission
from launchtool.config.vehicle import Vehicle
from launchtool.config.wind import WindProfile, load_wind_profile
from launchtool.errors import InputError


class SteeringFile(BaseModel):
    """Steering overrides: per phase name, fields of that phase's steering law."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    mission: str | None = None
    launch_azimuth_deg: float | None = Field(default=None, ge=-360, le=360)
    phases: dict[str, dict[str, Any]] = Field(default_factory=dict)


@dataclass
class LoadedMission:
    """A validated mission and the files it refers to."""

    mission: Mission
    vehicle: Vehicle
    wind: WindProfile
    mission_path: Path
    vehicle_path: Path
    wind_path: Path | None


def resolve(base_file: Path, relative: str) -> Path:
    """A path named inside ``base_file``, relative to that file's folder."""
    path = Path(relative)
    # normpath, not resolve(): keep the user's spelling, only fold "a/../b".
    return path if path.is_absolute() else Path(os.path.normpath(base_file.parent / path))


def apply_steering(mission: Mission, steering_path: Path, mission_path: Path) -> Mission:
    """Overlay a steering file onto the mission's phases (validated again as a whole)."""
    steering = validate_mapping(SteeringFile, read_yaml_mapping(steering_path), steering_path)
    if steering.mission is not None and steering.mission != mission.name:
        raise InputError(
            str(steering_path), "mission",
            f"steering is for mission {steering.mission!r}, not {mission.name!r}",
        )
    data = mission.model_dump(mode="python")
    if steering.launch_azimuth_deg is not None:
        if data.get("launch_site") is None:
            raise InputError(str(steering_path), "launch_azimuth_deg",
                             "the mission starts from initial_state, not a launch site")
        data["launch_site"]["azimuth_deg"] = steering.launch_azimuth_deg
    by_name = {phase["name"]: phase for phase in data["phases"]}
    for name, fields in steering.phases.items():
        if name not in by_name:
            raise InputError(str(steering_path), f"phases.{name}", "no phase of that name")
        by_name[name]["steering"] = {**by_name[name]["steering"], **fields}
    try:
        return Mission.model_validate(data)
    except Exception as exc:  # pydantic ValidationError: report in the steering file's terms
        errors = getattr(exc, "errors", None)
        if not errors:
            raise
        first = errors()[0]
        loc = first["loc"]
        where = "phases"
        if len(loc) >= 2 and loc[0] == "phases" and isinstance(loc[1], int):
            where = f"phases.{data['phases'][loc[1]]['name']}." + ".".join(
                str(x) for x in loc[3:]
            )
        raise InputError(str(steering_path), where.rstrip("."), first["msg"]) from None


def load_mission(mission_path: Path, steering_path: Path | None = None) -> LoadedMission:
    """Read and validate a mission file, its vehicle and wind, and apply steering."""
    mission = load_model(Mission, mission_path)
    if steering_path is not None:
        mission = apply_steering(mission, steering_path, mission_path)
    vehicle_path = resolve(mission_path, mission.vehicle)
    if not vehicle_path.is_file():
        raise InputError(str(mission_path), "vehicle", f"vehicle file {vehicle_path} not found")
    vehicle = load_model(Vehicle, vehicle_path)
    wind_path = None
    wind = WindProfile.calm()
    if mission.wind is not None:
        wind_path = resolve(mission_path, mission.wind)
        if not wind_path.is_file():
            raise InputError(str(mission_path), "wind", f"wind file {wind_path} not found")
        wind = load_wind_profile(wind_path)
    return LoadedMission(mission, vehicle, wind, mission_path, vehicle_path, wind_path)

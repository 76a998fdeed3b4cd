"""The inputs of a dispersion run, read once, and the set bound to a compiled mission.

:func:`load_inputs` reads every file a run needs (mission, vehicle, wind, steering, the
dispersion file, the wind set's profiles or the wind model, the plan wind) exactly once,
through one
:class:`~launchtool.config.loading.InputFiles`, into validated objects that travel: the
planning, the procedures and the workers take these, never a path to read again, and the
run's input hash is taken over the bytes that were parsed. A procedure that needs more
inputs (a sounding, a wind model) loads them here, through the same ``files``.

:func:`resolve_inputs` binds the set to a compiled mission: one :class:`DispersedInput`
per column of the draws.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from launchtool.config.dispersions import DispersionEntry, DispersionSet
from launchtool.config.files import (
    LoadedMission,
    LoadedWind,
    load_mission,
    load_named_wind,
    resolve,
    with_wind,
)
from launchtool.config.loading import (
    InputFiles,
    check_named_path,
    read_yaml_mapping,
    validate_mapping,
)
from launchtool.config.wind import ModelWind, WindProfile, load_wind_set
from launchtool.dispersions.drawn_winds import ModelWindDraws
from launchtool.errors import InputError
from launchtool.simulation.bindings import (
    ROTATIONAL_PATHS,
    WIND_KINDS,
    Binding,
    apply,
    bind,
    bind_wind_choice,
    bind_wind_draw,
)
from launchtool.simulation.problem import Problem, ProblemInfo, compile_mission
from launchtool.simulation.records import record_wind, wind_record
from launchtool.winds.model import MONTH_GROUPS, MONTH_LABELS, WindModel
from launchtool.winds.references import (
    model_month,
    model_origin,
    month_number,
    read_model_profile,
)

if TYPE_CHECKING:  # its module imports scipy.optimize (the fit): not for every worker
    from launchtool.winds.change import WindChangeModel


@dataclass(frozen=True)
class WindSet:
    """The profiles of a wind set folder, sorted by file name, and their weights in the
    choice of one per sample."""

    folder: Path
    profiles: tuple[WindProfile, ...]
    weights: np.ndarray

    @property
    def labels(self) -> tuple[str, ...]:
        """The profiles' file names (the HDF5 column's ``profiles``)."""
        return tuple(Path(p.source).name for p in self.profiles)


@dataclass(frozen=True)
class WindModelMonth:
    """The month of a wind model file that the set's samples draw from."""

    path: Path  # the model file, as the set names it (resolved against its file)
    sha256: str  # of its bytes
    model: WindModel


@dataclass(frozen=True)
class WindChangeMonth:
    """The month of a wind-change model file that the flight-day procedure draws the
    change until launch from."""

    path: Path  # the file, as the set names it (resolved against its file)
    sha256: str  # of its bytes
    model: WindChangeModel


@dataclass(frozen=True)
class DispersionInputs:
    """Every input of a dispersion run, read once and validated."""

    loaded: LoadedMission  # the mission (with the user's --steering), vehicle and wind
    steering_path: Path | None  # the user's steering (the plan), or None: optimise
    dispersion: DispersionSet
    source: Path  # the file holding the set: its relative paths are read against it
    dispersions_path: Path | None  # a separate dispersion file, or None: the mission's
    wind_set: WindSet | None  # wind: {choose_from: ...}
    wind_model: WindModelMonth | None  # wind: {model: ..., month: ...}
    plan_wind: LoadedWind | None
    files: InputFiles  # every byte read: the input hash, the manifest's inputs
    wind_change: WindChangeMonth | None = None  # flight_day.change_model's month

    @property
    def mission_path(self) -> Path:
        """The mission file."""
        return self.loaded.mission_path

    @property
    def planning(self) -> LoadedMission:
        """The mission the plan is made and flown in: in the set's plan wind, if it has one
        (a binding in memory, not a file)."""
        if self.plan_wind is None:
            return self.loaded
        return with_wind(self.loaded, self.plan_wind)

    @property
    def prefix(self) -> str:
        """Where the set sits in its file: field paths of errors start with it."""
        return "dispersions." if self.dispersions_path is None else ""

    def roles(self) -> dict[Path, str]:
        """Each input file by its role (what an output folder must never replace)."""
        loaded = self.loaded
        roles = {path: "input file" for path in self.files.paths}
        roles.update({loaded.mission_path: "mission file", loaded.vehicle_path: "vehicle file"})
        if loaded.wind_path is not None:
            roles[loaded.wind_path] = "wind file"
        if self.wind_model is not None:
            roles[self.wind_model.path] = "wind model file"
        if self.wind_change is not None:
            roles[self.wind_change.path] = "wind-change model file"
        if self.steering_path is not None:
            roles[self.steering_path] = "steering file"
        if self.dispersions_path is not None:
            roles[self.dispersions_path] = "dispersion file"
        return roles


def load_inputs(mission_path: Path, steering_path: Path | None,
                dispersions_path: Path | None) -> DispersionInputs:
    """Read and validate every input of a dispersion run, each file once."""
    files = InputFiles()
    loaded = load_mission(mission_path, steering_path, files, read_model_profile)
    dispersion, source = load_dispersion_set(loaded.mission.dispersions, mission_path,
                                             dispersions_path, files)
    prefix = "dispersions." if dispersions_path is None else ""
    wind_set = wind_model = None
    wind = dispersion.wind
    if wind is not None and wind.choose_from is not None:
        folder = resolve(source, wind.choose_from)  # a folder: checked
        profiles = tuple(load_wind_set(folder, files))
        wind_set = WindSet(folder, profiles,
                           _wind_weights(wind.weights, profiles, source, f"{prefix}wind.weights"))
    elif wind is not None and wind.model is not None:
        assert wind.month is not None
        path = resolve(source, wind.model)  # a file: checked
        model = model_month(source, f"{prefix}wind", path, wind.month, files)
        wind_model = WindModelMonth(path, hashlib.sha256(files.data(path)).hexdigest(), model)
    plan_wind = None
    if dispersion.plan_wind is not None:
        plan_wind = load_named_wind(source, f"{prefix}plan_wind", dispersion.plan_wind, files,
                                    read_model_profile)
    wind_change = None
    flight_day = dispersion.flight_day
    if flight_day is not None and flight_day.change_model is not None:
        wind_change = _change_month(source, f"{prefix}flight_day", flight_day.change_model,
                                    flight_day.month if flight_day.month is not None
                                    else (wind.month if wind is not None else None), files)
        try:
            wind_change.model.scales(flight_day.lead_time_h)
        except InputError as error:
            raise InputError(str(source), f"{prefix}flight_day.lead_time_h",
                             error.problem) from None
    return DispersionInputs(loaded, steering_path, dispersion, source, dispersions_path,
                            wind_set, wind_model, plan_wind, files, wind_change)


def _change_month(source: Path, field: str, name: str, month: int | str | None,
                  files: InputFiles) -> WindChangeMonth:
    """The month of the wind-change model that ``field`` of ``source`` names (None: the
    file's only month)."""
    from launchtool.winds.change import read_change_models

    path = resolve(source, name)  # a file: checked
    try:
        models = read_change_models(path, files)
    except InputError as error:
        raise InputError(str(source), f"{field}.change_model", f"wind-change model file "
                         f"{error.one_line()}") from None
    held = ", ".join(MONTH_GROUPS[m] for m in models.months)
    number = None if month is None else month_number(month)
    if number is None and len(models.months) > 1:
        raise InputError(str(source), f"{field}.month", f"the wind-change model {path} holds "
                         f"months {held}: name one")
    if number is not None and number not in models.months:
        raise InputError(str(source), f"{field}.month", f"the wind-change model {path} holds "
                         f"no {MONTH_LABELS[number]} model (its months: {held})")
    change = models.month(number)
    return WindChangeMonth(path, hashlib.sha256(files.data(path)).hexdigest(), change)


def _wind_weights(given: dict[str, float] | None, profiles: tuple[WindProfile, ...],
                  source: Path, where: str) -> np.ndarray:
    """Each profile's weight (uniform unless the set weighs them, by file name or stem)."""
    if given is None:
        return np.ones(len(profiles))
    paths = [Path(p.source) for p in profiles]
    index = {p.stem: j for j, p in enumerate(paths)} | {p.name: j for j, p in enumerate(paths)}
    weights = np.zeros(len(profiles))
    for name, weight in given.items():
        if name not in index:
            raise InputError(str(source), f"{where}.{name}",
                             f"no profile {name!r} in {paths[0].parent}")
        if weight < 0:
            raise InputError(str(source), f"{where}.{name}", "weights must not be negative")
        weights[index[name]] = weight
    if weights.sum() <= 0:
        raise InputError(str(source), where, "all weights are zero")
    return weights


def load_dispersion_set(mission_dispersions: DispersionSet | None, mission_path: Path,
                        file: Path | None, files: InputFiles | None = None
                        ) -> tuple[DispersionSet, Path]:
    """The set to run (a separate file, read through ``files``, wins over the mission's
    block) and the file its relative paths are read against."""
    if file is not None:
        data = read_yaml_mapping(file, files)
        if set(data) == {"dispersions"} and isinstance(data["dispersions"], dict):
            data = data["dispersions"]
        dispersion, source = validate_mapping(DispersionSet, data, file), file
    elif mission_dispersions is None:
        raise InputError(str(mission_path), "dispersions", "the mission has no dispersions "
                         "block; add one or give --dispersions FILE")
    else:
        dispersion, source = mission_dispersions, mission_path
    # The paths it names are what they must be, before anything is read or flown.
    prefix = "dispersions." if file is None else ""
    wind = dispersion.wind
    if wind is not None and wind.choose_from is not None:
        check_named_path(source, f"{prefix}wind.choose_from", "wind set folder",
                         resolve(source, wind.choose_from), folder=True)
    if wind is not None and wind.model is not None:
        check_named_path(source, f"{prefix}wind.model", "wind model file",
                         resolve(source, wind.model))
    flight_day = dispersion.flight_day
    if flight_day is not None and flight_day.change_model is not None:
        check_named_path(source, f"{prefix}flight_day.change_model", "wind-change model file",
                         resolve(source, flight_day.change_model))
    plan = dispersion.plan_wind
    if isinstance(plan, ModelWind):
        check_named_path(source, f"{prefix}plan_wind.model", "wind model file",
                         resolve(source, plan.model))
    elif plan is not None:
        check_named_path(source, f"{prefix}plan_wind", "wind file", resolve(source, plan))
    return dispersion, source


@dataclass(frozen=True)
class DispersedInput:
    """One column of the draws: what it perturbs and how."""

    column: str
    unit: str
    binding: Binding
    nominal: float  # the mission's value (file unit)
    entry: DispersionEntry | None  # None: the wind (a choice or a model's draw)
    weights: np.ndarray | None = None  # wind choice: per profile
    labels: tuple[str, ...] = ()  # wind choice: profile file names
    draws: ModelWindDraws | None = None  # a model's draws: the value is the draw's number
    about: str = ""  # the wind's source in its own words (a synthetic set says so)

    @property
    def drawn_alone(self) -> bool:
        """Its value is not a point of the unit cube: a model's draw, from the sample's own
        stream (its number is the sample's index)."""
        return self.draws is not None


def _unit(path: str) -> str:
    for suffix, unit in (("_kg", "kg"), ("_deg", "deg"), ("_m", "m"), ("_scale", "1")):
        if path.endswith(suffix):
            return unit
    return "1"


def resolve_inputs(inputs: DispersionInputs, problem: Problem, info: ProblemInfo,
                   seed: int) -> list[DispersedInput]:
    """Bind every entry (and the wind: a choice, or a model's draws of ``seed``) to the
    problem's records; bad paths are input errors of the set's file at the entry's
    place."""
    dispersion, file, prefix = inputs.dispersion, str(inputs.source), inputs.prefix
    bound = []
    for k, entry in enumerate(dispersion.entries):
        where = f"{prefix}entries[{k}].target"
        binding = bind(info.mission, problem, info, entry.target, file, where)
        if binding.kind in ("law", "table"):
            raise InputError(file, where, "steering is not dispersed: it is the plan (the "
                             "modes retarget it)")
        if entry.profile is not None:
            binding = replace(binding, profile=np.array([entry.profile.altitude_m,
                                                         entry.profile.weight], dtype=float))
        if entry.perturbation == "multiplicative" and binding.current == 0.0:
            raise InputError(file, f"{prefix}entries[{k}].perturbation",
                             f"{entry.target} is 0 in the mission: a multiplicative "
                             "perturbation cannot move it; use additive")
        bound.append(DispersedInput(entry.column, _unit(entry.target), binding,
                                    binding.current, entry))
    if inputs.wind_set is not None:
        assert dispersion.wind is not None
        binding = bind_wind_choice([wind_record(p) for p in inputs.wind_set.profiles])
        about = "; ".join(sorted({p.headline for p in inputs.wind_set.profiles if p.headline}))
        bound.append(DispersedInput(dispersion.wind.column, "index", binding, -1.0, None,
                                    inputs.wind_set.weights, inputs.wind_set.labels,
                                    about=about))
    if inputs.wind_model is not None:
        assert dispersion.wind is not None
        month = inputs.wind_model
        draws = ModelWindDraws(month.model, month.path, month.sha256, seed)
        bound.append(DispersedInput(dispersion.wind.column, "index", bind_wind_draw(draws),
                                    -1.0, None, draws=draws,
                                    about=f"draws of the wind model of "
                                    f"{model_origin(month.model)}"))
    return bound


def apply_inputs(problem: Problem, info: ProblemInfo, inputs: list[DispersedInput],
                 values: np.ndarray) -> Problem:
    """The problem with one sample's flown values (one per input, file units)."""
    return apply(problem, info, [i.binding for i in inputs], values)


def disperses_wind(inputs: list[DispersedInput]) -> bool:
    """Whether the samples' winds differ: a set's profile, a model's draw or a speed
    scale."""
    return any(item.binding.kind in WIND_KINDS for item in inputs)


def flown_wind(problem: Problem, info: ProblemInfo, inputs: list[DispersedInput],
               values: np.ndarray) -> WindProfile:
    """The wind a sample of ``values`` flies (only the wind's bindings applied)."""
    wind = [(item.binding, value) for item, value in zip(inputs, values, strict=True)
            if item.binding.kind in WIND_KINDS]
    case = apply(problem, info, [b for b, _ in wind], np.array([v for _, v in wind]))
    return record_wind(case.wind, "the sample's wind")


def check_set(inputs: DispersionInputs) -> list[DispersedInput]:
    """What ``validate`` checks of a set beyond its files: every entry bound to the
    planning mission, compiled (in the enhanced 3DOF when the set disperses the pitch
    loop, which only the rotational models fly)."""
    rotational = any(entry.target in ROTATIONAL_PATHS for entry in inputs.dispersion.entries)
    problem, info = compile_mission(inputs.planning, "enhanced" if rotational else "3dof")
    return resolve_inputs(inputs, problem, info, inputs.dispersion.seed or 0)

"""`launchtool availability`: launch availability by month, the day's design in each of a
month's measured winds (docs/flight_day.md, "Launch availability").

One way through, as the dispersions go:

- the inputs, read once (:func:`load_availability_inputs`: the dispersion inputs of
  :func:`~launchtool.dispersions.inputs.load_inputs`, and the wind model's months through
  the same files, so the input hash covers the bytes parsed);
- the plan (:func:`~launchtool.dispersions.run.make_plan`: the user's steering, or the
  mission optimised in the set's plan wind, kept in ``OUT/plan/``);
- the day's designer prepared from it (:class:`~launchtool.optimize.day_of_launch.
  DayOfLaunchDesigner` with the set's ``flight_day:`` settings; the plan is its warm start);
- the draws, indexed month-major over the run, flown in chunks by an executor of the
  dispersions (serial, process pool, Dask) and committed to the chunk store
  (:func:`run_availability`);
- the statistics of each month (``statistics.launch_availability``,
  :func:`seasonal_shape`), which
  ``launchtool.dispersions.availability_report`` renders and writes.

Draw i of month m is ``model_m.profile(i, seed, WIND_SPAWN_KEY)``: the measured wind of
sample i of a flight-day dispersion set that draws from month m at that seed
(:class:`~launchtool.dispersions.drawn_winds.ModelWindDraws`), so availability's verdict on
(m, i) is that sample's go or no-go. The design is of the undispersed vehicle, in the wind
as drawn (no speed scale). A draw is ``go`` when the day has a design, else ``no_go`` with
the :class:`~launchtool.optimize.day_of_launch.NoGoReason`: a placard or ``propellant`` (a
verdict on the day), or ``not_converged`` (the optimiser's failure, no verdict), which is
kept apart in every count.
"""

from __future__ import annotations

import hashlib
import math
import re
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

import launchtool.interruption as interruption
from launchtool.config.wind import WindProfile
from launchtool.dispersions.drawn_winds import SUMMARY_UNITS, WIND_SPAWN_KEY, WindSummary
from launchtool.dispersions.executor import (
    ChunkStore,
    check_executor,
    executor_for,
    fly_and_commit,
    input_hash,
    open_store,
    split,
)
from launchtool.dispersions.inputs import DispersionInputs, load_inputs
from launchtool.dispersions.run import make_plan
from launchtool.dispersions.statistics import (
    Table,
    clopper_pearson_lower,
    clopper_pearson_upper,
    launch_availability,
)
from launchtool.dispersions.worker import one_blas_thread
from launchtool.errors import InputError
from launchtool.optimize.day_of_launch import (
    PHYSICAL_REASONS,
    VERDICTS,
    DayDesign,
    DayOfLaunchDesigner,
    DayResult,
    DesignSettings,
    NoGoReason,
    verdict_code,
)
from launchtool.outputs.resources import check_fits
from launchtool.simulation.results import Status
from launchtool.simulation.run import Trajectory, fly
from launchtool.winds.model import MONTH_LABELS, WindModel, read_models

DEFAULT_SAMPLES = 200  # measured winds a month: 2400 designs for a year, minutes on 2 cores
CHUNK_SIZE = 10  # draws per committed chunk: about a second of designs
REASONS = VERDICTS  # a draw's verdict by its code (the ``reason`` column): 0 is a go day
NOT_CONVERGED = NoGoReason.NOT_CONVERGED.value
#: The placards whose peaks each draw keeps: the design's flight, or the closest approach.
PEAKS = ("max_dynamic_pressure_Pa", "max_q_alpha_Pa_rad", "max_fairing_heating_W_m2")
#: The columns of one draw (name -> unit); the chunk table's ``index`` is the run's own
#: (month-major), ``draw`` the draw's number within its month.
DRAW_UNITS = {
    "month": "1",
    "draw": "1",
    "go": "1",
    "reason": "code",
    "propellant_margin_kg": "kg",
    "iterations": "1",
    "trajectories": "1",
    "max_dynamic_pressure_Pa": "Pa",
    "max_q_alpha_Pa_rad": "Pa rad",
    "max_fairing_heating_W_m2": "W/m^2",
    **SUMMARY_UNITS,
}
_MONTHS = re.compile(r"^\s*(\d{1,2})\s*(?:-\s*(\d{1,2})\s*)?$")


# -- the options and the inputs ---------------------------------------------------------------
def parse_months(text: str) -> tuple[int, ...]:
    """``--months``: months 1-12 and ranges A-B (A <= B), separated by commas (``1-12``,
    ``1,7``, ``6-8``, ``1,6-8``), in calendar order, each once."""
    months: set[int] = set()
    for item in text.split(","):
        found = _MONTHS.match(item)
        first = int(found[1]) if found else 0
        last = int(found[2] or found[1]) if found else 0
        if not (found and 1 <= first <= last <= 12):
            raise InputError(None, "--months", f"months 1-12 and ranges A-B (A <= B), "
                             f"separated by commas (1-12, 1,7, 6-8), got {text!r}")
        months.update(range(first, last + 1))
    return tuple(sorted(months))


@dataclass(frozen=True)
class AvailabilityInputs:
    """Every input of an availability run, read once: the dispersion inputs (mission,
    vehicle, winds, steering, the set with its ``flight_day:`` settings) and the months of
    the wind model the measured winds are drawn from."""

    dispersion: DispersionInputs
    model_path: Path  # the wind model file (--wind, else the set's wind.model)
    model_sha256: str  # of its bytes
    models: dict[int, WindModel]  # the months drawn from, in calendar order

    @property
    def months(self) -> tuple[int, ...]:
        """The months drawn from."""
        return tuple(self.models)

    def roles(self) -> dict[Path, str]:
        """Each input file by its role (what an output folder must never replace)."""
        return {**self.dispersion.roles(), self.model_path: "wind model file"}


def load_availability_inputs(mission_path: Path, steering_path: Path | None,
                             dispersions_path: Path | None, wind_path: Path | None,
                             months: tuple[int, ...]) -> AvailabilityInputs:
    """Read and validate every input, each file once: the dispersion inputs, then the wind
    model (``wind_path``, else the set's ``wind.model``) through the same files. A missing
    model, a file that is not one, or a month it lacks is one InputError."""
    inputs = load_inputs(mission_path, steering_path, dispersions_path)
    if wind_path is None:
        if inputs.wind_model is None:
            raise InputError(str(inputs.source), f"{inputs.prefix}wind.model", "availability "
                             "draws measured winds from a monthly wind model: give --wind "
                             "MODEL.h5, or wind: {model: FILE, month: M} in the set")
        wind_path = inputs.wind_model.path
    model_file = read_models(wind_path, inputs.files)  # one InputError naming the file
    models = {month: model_file.month(month) for month in months}  # ... or the month
    return AvailabilityInputs(inputs, wind_path,
                              hashlib.sha256(inputs.files.data(wind_path)).hexdigest(), models)


@dataclass(frozen=True)
class AvailabilitySettings:
    """What a run draws beside its input files (hashed with their bytes)."""

    months: tuple[int, ...]
    samples: int  # draws a month
    seed: int
    model_file: str  # where the model was named: --wind, or the set's
    steering_given: bool

    @property
    def draws(self) -> int:
        """Draws of the whole run."""
        return len(self.months) * self.samples


def availability_settings(inputs: AvailabilityInputs, *, samples: int | None = None,
                          seed: int | None = None) -> AvailabilitySettings:
    """The run's settings: the options given, else the set's seed (else 0) and
    :data:`DEFAULT_SAMPLES` draws a month."""
    dispersion = inputs.dispersion
    seed = dispersion.dispersion.seed if seed is None else seed
    return AvailabilitySettings(inputs.months, samples or DEFAULT_SAMPLES,
                                0 if seed is None else seed, str(inputs.model_path),
                                dispersion.steering_path is not None)


def availability_hash(inputs: AvailabilityInputs, settings: AvailabilitySettings) -> str:
    """The run's input hash: the bytes of every input file as read, and the settings
    (--resume refuses a run whose hash changed)."""
    return input_hash(inputs.dispersion.files, {"command": "availability", **asdict(settings)})


# -- the draws --------------------------------------------------------------------------------
class AvailabilityFlyer:
    """The run as every worker holds it (pickled once): the designer, the months' models,
    and how a draw's wind is summarised. Run index g is draw ``g % samples`` of the run's
    month ``g // samples`` (month-major)."""

    def __init__(self, designer: DayOfLaunchDesigner, models: dict[int, WindModel],
                 samples: int, seed: int, plan_wind: WindProfile, wind_summary: WindSummary
                 ) -> None:
        self.designer = designer
        self.models = models
        self.months = tuple(models)
        self.samples = samples
        self.seed = seed
        self.plan_wind = plan_wind
        self.wind_summary = wind_summary

    def warm(self) -> DayResult:
        """The day's design in the plan's own wind: every compiled function a design uses
        loaded (or compiled) in this process."""
        return self.designer.design(self.plan_wind)

    def draw(self, index: int) -> tuple[int, int, WindProfile]:
        """Run index ``index``: its month, its draw number in that month, the wind."""
        month = self.months[index // self.samples]
        number = index % self.samples
        return month, number, self.models[month].profile(number, self.seed, WIND_SPAWN_KEY)

    def fly_chunk(self, indices: np.ndarray) -> Table:
        """Design the draws ``indices``: their table (:data:`DRAW_UNITS`, and ``index``)."""
        indices = np.asarray(indices, dtype=np.int64)
        rows: list[dict[str, float]] = []
        winds = []
        for index in indices:
            interruption.check()  # a signal stops between draws (the chunk is dropped)
            month, number, wind = self.draw(int(index))
            rows.append({"month": month, "draw": number, **draw_row(self.designer.design(wind))})
            winds.append(wind)
        # A signal during the last design may have cut its solve short: dropped too.
        interruption.check()
        table: Table = {"index": indices}
        for name in DRAW_UNITS:
            if name not in SUMMARY_UNITS:
                table[name] = np.array([row[name] for row in rows],
                                       dtype=np.float64 if name in _FLOAT_COLUMNS else np.int64)
        table.update(self.wind_summary.of_many(winds))
        return table


_FLOAT_COLUMNS = ("propellant_margin_kg", *PEAKS)


def draw_row(result: DayResult) -> dict[str, float]:
    """A design's or a no-go's columns: the verdict, the margin of a go day (NaN on a
    no-go day), the solver's cost, the placards' peaks (the design's flight, or the closest
    approach of a no-go)."""
    verdict = {"go": int(result.go), "reason": verdict_code(result),
               "propellant_margin_kg": result.margin_kg if isinstance(result, DayDesign)
               else math.nan}
    return {**verdict, "iterations": result.iterations, "trajectories": result.trajectories,
            **{name: result.placards.get(name, math.nan) for name in PEAKS}}


# -- the run ----------------------------------------------------------------------------------
@dataclass
class AvailabilityRun:
    """What a run produced (before the reports are written)."""

    inputs: AvailabilityInputs
    settings: AvailabilitySettings
    flyer: AvailabilityFlyer
    plan_source: str
    nominal: Trajectory  # the plan flown in its wind, upper stage guided, recorded
    plan_wind_design: DayResult  # the day's design in the plan's own wind
    table: Table  # one row per draw, month-major
    input_hash: str
    wall_s: float
    flown_s: float  # wall time of the designs alone (this run's share)
    flown_draws: int  # draws designed by this run (fewer on a resume)
    store: ChunkStore  # the committed chunks: removed once the results are written

    @property
    def designer(self) -> DayOfLaunchDesigner:
        """The day's designer every draw was designed by."""
        return self.flyer.designer

    @property
    def confidence(self) -> float:
        """The set's confidence: of the availability's bounds."""
        return self.inputs.dispersion.dispersion.confidence


@one_blas_thread()  # the same numbers as the workers', on any machine
def run_availability(inputs: AvailabilityInputs, settings: AvailabilitySettings,
                     out_dir: Path, *, workers: int | None = None, resume: bool = False,
                     scheduler: str | None = None,
                     progress: Callable[[int, int, int], None] | None = None,
                     log: Callable[[str], None] | None = None) -> AvailabilityRun:
    """Design every draw of every month. ``progress(done, total, flown_now)`` follows the
    draws; ``scheduler``: a Dask scheduler's address or ``local:N`` (else the local pool of
    ``workers`` processes)."""
    begin = time.perf_counter()
    check_executor(scheduler, workers)
    # Resources before work: every draw's row (8 bytes a column, with the run's index and
    # seed) kept twice (the chunks, then availability.h5), the table held 4 times.
    columns = len(DRAW_UNITS) + 2
    check_fits(f"{settings.draws} draws", out_dir, 2.0 * 8 * columns * settings.draws,
               4.0 * 8 * columns * settings.draws)
    dispersion = inputs.dispersion
    design = DesignSettings.of(dispersion.dispersion.flight_day)
    plan = make_plan(dispersion, "3dof", out_dir,
                     lambda planning: DayOfLaunchDesigner(planning, design), resume, log)
    designer = DayOfLaunchDesigner(plan.mission, design)
    nominal = fly(designer.problem, designer.info, record=True)
    if nominal.status != Status.INSERTED:
        raise InputError(str(dispersion.mission_path), "steering", f"the plan, its upper "
                         f"stage guided, does not reach insertion in its own wind "
                         f"({nominal.status}): no warm start to design from")
    flyer = AvailabilityFlyer(designer, inputs.models, settings.samples, settings.seed,
                              plan.mission.wind, wind_summary(designer, nominal))
    plan_wind_design = flyer.warm()  # and the numba cache warm before any worker starts
    digest = availability_hash(inputs, settings)
    store = open_store(out_dir, digest, resume)
    chunks = split(settings.draws, CHUNK_SIZE)
    done = store.done()  # once: a folder listing
    todo = {k: v for k, v in chunks.items() if k not in done}
    executor = executor_for(scheduler, workers, len(todo), log, flyer)  # warm: forked
    start = time.perf_counter()  # fan-out: the workers' start (or set-up) is counted
    flown = fly_and_commit(flyer, executor, store, chunks, todo, progress)
    flown_s = time.perf_counter() - start
    return AvailabilityRun(inputs, settings, flyer, plan.source, nominal, plan_wind_design,
                           store.scalars(), digest, time.perf_counter() - begin, flown_s,
                           flown, store)


def wind_summary(designer: DayOfLaunchDesigner, nominal: Trajectory) -> WindSummary:
    """How each draw's wind is summarised: along the launch azimuth, up to the plan's
    altitude of maximum dynamic pressure (as a dispersion set's winds are)."""
    site = designer.info.mission.launch_site
    h = nominal.history
    return WindSummary(site.azimuth_deg if site is not None else 0.0,
                       float(h["altitude"][np.argmax(h["dynamic_pressure"])]))


# -- the statistics ---------------------------------------------------------------------------
def by_month(run: AvailabilityRun) -> list[dict[str, Any]]:
    """Each month's ``statistics.launch_availability``, with its number and name, and the
    mean cost of its designs."""
    table = run.table
    blocks = []
    for month in run.settings.months:
        rows = table["month"] == month
        blocks.append({"month": month, "month_name": MONTH_LABELS[month],
                       **launch_availability(table["reason"][rows],
                                            table["propellant_margin_kg"][rows],
                                            run.confidence),
                       "trajectories_per_design": float(np.mean(table["trajectories"][rows]))})
    return blocks


def _percent(value: float) -> str:
    return f"{100.0 * value:.1f} %"


def _names(blocks: list[dict[str, Any]]) -> str:
    names = [block["month_name"] for block in blocks]
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


def seasonal_shape(blocks: list[dict[str, Any]]) -> dict[str, Any]:
    """The lowest and highest months and one sentence on the seasonal shape: which months,
    their availability, the lowest's main no-go reason, whether the bounds tell them apart,
    and the not_converged draws apart."""
    values = [block["availability"] for block in blocks]
    low, high = min(values), max(values)
    lowest = [block for block in blocks if block["availability"] == low]
    highest = [block for block in blocks if block["availability"] == high]
    unsolved = sum(block["not_converged"] for block in blocks)
    if len(blocks) == 1:
        sentence = (f"One month drawn ({blocks[0]['month_name']}, {_percent(low)}): no "
                    "seasonal shape.")
    elif low == high:
        sentence = f"Availability is the same in every month drawn ({_percent(low)})."
    else:
        reasons = sorted({block["main_no_go_reason"] for block in lowest
                          if block["main_no_go_reason"] is not None})
        why = (f"; main no-go reason {' and '.join(reasons)}" if reasons else "; no physical "
               "no-go, only draws that did not converge")
        sentence = (f"Availability is lowest in {_names(lowest)} ({_percent(low)}{why}) and "
                    f"highest in {_names(highest)} ({_percent(high)}).")
        if max(block["upper_bound"] for block in lowest) >= min(
                block["lower_bound"] for block in highest):
            sentence += (" Their bounds overlap: at this many draws a month the samples do "
                         "not tell them apart.")
    if unsolved:
        sentence += (f" {unsolved} draw{'s' if unsolved > 1 else ''} did not converge "
                     "(numerical, no verdict on the wind): counted as not available, and as "
                     "possible go days in the upper bounds.")
    return {"lowest": [block["month"] for block in lowest],
            "highest": [block["month"] for block in highest],
            "not_converged": unsolved, "sentence": sentence}


def pooled(blocks: list[dict[str, Any]], confidence: float) -> dict[str, Any]:
    """Every month's draws together (the months weigh alike: each has N draws)."""
    n = sum(block["samples"] for block in blocks)
    go = sum(block["go"] for block in blocks)
    unsolved = sum(block["not_converged"] for block in blocks)
    by_reason = {name: sum(block["no_go_by_reason"][name] for block in blocks)
                 for name in PHYSICAL_REASONS}
    return {"samples": n, "go": go, "no_go": sum(by_reason.values()),
            "not_converged": unsolved, "availability": go / n,
            "lower_bound": clopper_pearson_lower(go, n, confidence),
            "upper_bound": clopper_pearson_upper(go + unsolved, n, confidence),
            "no_go_by_reason": by_reason}

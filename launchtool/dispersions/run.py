"""`launchtool dispersions`: plan, fly every sample in chunks, hand back the table.

One way through: the inputs, read once (:func:`~launchtool.dispersions.inputs.
load_inputs`), and the run's settings (:func:`run_settings`) -> the plan, made in the
planning mission in memory (:func:`make_plan`) -> the procedure prepared from it and the
nominal flown (:func:`prepare_job`) -> the samples flown in chunks by an executor and
committed to the chunk store (:func:`run_dispersions`) -> a :class:`DispersionRun`, whose
table the statistics and the reports take from there (``statistics``, ``report``,
``writer``).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

import launchtool.dispersions.flight_day  # noqa: F401  (registers --procedure flight_day)
from launchtool.config.files import LoadedMission, SteeringFile, apply_steering, load_steering
from launchtool.config.loading import InputFiles, validate_mapping
from launchtool.config.wind import WindProfile
from launchtool.dispersions.drawn_winds import SUMMARY_UNITS, WindSummary
from launchtool.dispersions.executor import (
    ChunkStore,
    check_executor,
    executor_for,
    fly_and_commit,
    fork_is_safe,
    input_hash,
    local_executor,
    local_workers,
    open_store,
    split,
)
from launchtool.dispersions.flight import PlanningWarmUp, SampleFlyer
from launchtool.dispersions.histories import history_end_s
from launchtool.dispersions.inputs import DispersionInputs, disperses_wind
from launchtool.dispersions.procedures import PROCEDURES, Procedure
from launchtool.dispersions.sampling import SAMPLINGS, SampleDraws
from launchtool.dispersions.statistics import StatisticsSettings, Table
from launchtool.dispersions.worker import one_blas_thread
from launchtool.errors import InputError, ResultError
from launchtool.simulation.results import Status
from launchtool.simulation.run import Trajectory, fly

DEFAULT_SAMPLES = 2000
PLAN_STARTS = 4  # the nominal plan is optimised with a multi-start (docs/optimization.md)


@dataclass(frozen=True)
class RunSettings:
    """What a run flies beside its input files (hashed with their bytes)."""

    samples: int
    seed: int
    model: str
    procedure: str
    sampling: str
    steering_given: bool
    histories: bool


def check_options(procedure: str | None, sampling: str, model: str,
                  scheduler: str | None = None, workers: int | None = None) -> None:
    """Refuse what this version cannot run (exit 2, before anything is read or written);
    ``procedure`` None: the default, chosen once the mission is read."""
    if procedure is not None and procedure not in PROCEDURES:
        raise InputError(None, "--procedure", f"unknown procedure {procedure!r} (procedures: "
                         f"{', '.join(PROCEDURES)})")
    if sampling not in SAMPLINGS:
        raise InputError(None, "--sampling", f"unknown sampling {sampling!r} "
                         f"(available: {', '.join(SAMPLINGS)})")
    if model not in ("3dof", "enhanced"):
        raise InputError(None, "--model", f"dispersions fly 3dof or enhanced, not {model!r}")
    check_executor(scheduler, workers)


def default_procedure(inputs: DispersionInputs) -> str:
    """The procedure a run flies when none is asked for (README, docs/dispersions.md):
    ``flight_day`` when the set has a ``flight_day:`` block (the first stage designed in
    each sample's measured wind, the upper stages guided); else ``guided`` when the
    mission's upper stages can be guided (it has a target and its last phase ends at
    insertion); else ``open_loop``."""
    mission = inputs.loaded.mission
    guidable = mission.target is not None and mission.phases[-1].end.insertion
    if guidable and inputs.dispersion.flight_day is not None and mission.optimization:
        return "flight_day"
    return "guided" if guidable else "open_loop"


def run_settings(inputs: DispersionInputs, *, samples: int | None = None,
                 seed: int | None = None, model: str = "3dof", procedure: str | None = None,
                 sampling: str = "random", histories: bool = False) -> RunSettings:
    """The run's settings: the options given, else the dispersion file's, else the
    defaults (the procedure: :func:`default_procedure`)."""
    dispersion = inputs.dispersion
    seed = dispersion.seed if seed is None else seed
    return RunSettings(samples or dispersion.samples or DEFAULT_SAMPLES,
                       0 if seed is None else seed, model,
                       procedure or default_procedure(inputs), sampling,
                       inputs.steering_path is not None, histories)


def run_hash(inputs: DispersionInputs, settings: RunSettings) -> str:
    """The run's input hash: the bytes of every input file as read, and the settings
    (--resume refuses a run whose hash changed)."""
    return input_hash(inputs.files, asdict(settings))


# -- the plan -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Plan:
    """The mission every sample starts from: the planning mission with the plan's
    steering, and where that steering came from."""

    mission: LoadedMission
    source: str


def make_plan(inputs: DispersionInputs, model: str, out_dir: Path,
              check: Callable[[LoadedMission], object], resume: bool,
              log: Callable[[str], None] | None) -> Plan:
    """The user's steering, or the mission optimised (in ``model``) in its planning wind
    (kept in ``out_dir/plan/``; a resumed run reuses a finished one). ``check`` prepares
    what flies the plan from the planning mission, so that every input is checked against
    the compiled mission before the optimisation runs."""
    planning = inputs.planning
    if inputs.steering_path is not None:  # applied as the mission was loaded
        return Plan(planning, str(inputs.steering_path))
    if planning.mission.optimization is None:
        return Plan(planning, "the mission's own steering (it declares no optimisation "
                    "variables)")
    check(planning)
    plan_dir = out_dir / "plan"
    plan = plan_dir / "optimized_steering.yaml"
    finished = _finished_plan(plan_dir) if resume else None
    if finished is not None:
        return Plan(_steered(planning, finished, plan),
                    f"{plan} (optimised by the interrupted run)")
    from launchtool.optimize.report import write_reports
    from launchtool.optimize.run import run_optimize

    if log is not None:
        log(f"optimising {planning.mission.name} ({model}) for the nominal plan")
    outcome = run_optimize(planning, plan_dir, model=model, starts=PLAN_STARTS)
    if outcome.result.interrupted:
        raise KeyboardInterrupt("the plan's optimisation was interrupted")
    # The plan's reports, converged or not: the evidence when it failed, the proof of a
    # finished plan for --resume (_finished_plan), never an earlier run's beside this plan.
    write_reports(outcome, plan_dir)
    if not outcome.converged:
        raise ResultError(f"the nominal optimisation did not converge "
                          f"({outcome.result.message}): no plan to disperse; see "
                          f"{plan_dir / 'report.md'}, or give --steering")
    steering = validate_mapping(SteeringFile, outcome.steering, outcome.steering_path)
    return Plan(_steered(planning, steering, outcome.steering_path),
                f"{plan} (optimised: {outcome.final.propellant_margin_kg:.1f} kg)")


def _steered(planning: LoadedMission, steering: SteeringFile, path: Path) -> LoadedMission:
    """The planning mission flying ``steering`` (the values of the file ``path``)."""
    return replace(planning, mission=apply_steering(planning.mission, steering, path))


def _finished_plan(plan_dir: Path) -> SteeringFile | None:
    """The plan in ``plan_dir`` if some run finished it: its report says converged and
    names the steering file's bytes (an interrupted or killed optimisation leaves a steering
    file beside an earlier run's report); the file is read once."""
    path = plan_dir / "optimized_steering.yaml"
    files = InputFiles()
    try:
        report = json.loads((plan_dir / "report.json").read_text(encoding="utf-8"))
        digest = hashlib.sha256(files.data(path)).hexdigest()
    except (OSError, ValueError, InputError):
        return None
    if report.get("converged") is not True or report.get("steering_sha256") != digest:
        return None
    return load_steering(path, files)


# -- the job --------------------------------------------------------------------------------
@dataclass
class DispersionJob:
    """A prepared run: the flyer every worker gets, and the nominal flight."""

    settings: RunSettings
    flyer: SampleFlyer
    nominal: Trajectory  # the undispersed plan, recorded
    nominal_margin_kg: float  # of the undispersed sample, as the procedure measures it
    plan_source: str
    plan_wind: WindProfile  # the wind the plan was made and the nominal flown in
    warm_s: float = 0.0  # the undispersed sample, as the procedure flies it (s)

    @property
    def procedure(self) -> Procedure:
        """How each sample is flown."""
        return self.flyer.procedure


def prepare_job(inputs: DispersionInputs, settings: RunSettings, out_dir: Path, *,
                resume: bool = False, log: Callable[[str], None] | None = None
                ) -> DispersionJob:
    """The plan, the procedure prepared from it, the nominal flown; the undispersed sample
    flown once, which loads every compiled function into this process (and the numba
    cache) before any worker starts."""
    procedure_class = PROCEDURES[settings.procedure]
    plan = make_plan(inputs, settings.model, out_dir,
                     lambda planning: procedure_class(planning, settings.model, inputs,
                                                      settings.seed), resume, log)
    procedure = procedure_class(plan.mission, settings.model, inputs, settings.seed)
    nominal = fly(procedure.problem, procedure.info, record=True, model=settings.model)
    if nominal.status != Status.INSERTED:
        raise InputError(str(inputs.mission_path), "steering", f"the undispersed plan does "
                         f"not reach insertion ({nominal.status}): nothing to disperse")
    draws = SampleDraws(tuple(procedure.inputs), inputs.dispersion, settings.sampling,
                        settings.seed, settings.samples)
    flyer = SampleFlyer(draws, procedure, envelope_end_s(nominal),
                        history_end_s(nominal.time_s) if settings.histories else 0.0,
                        wind_summary(procedure, nominal))
    start = time.perf_counter()
    warm = flyer.warm()
    return DispersionJob(settings, flyer, nominal, warm.propellant_margin_kg, plan.source,
                         plan.mission.wind, time.perf_counter() - start)


def wind_summary(procedure: Procedure, nominal: Trajectory) -> WindSummary | None:
    """How each sample's wind is summarised, when the samples' winds differ: along the
    flown launch azimuth, up to the nominal's altitude of maximum dynamic pressure."""
    if not disperses_wind(procedure.inputs):
        return None
    site = procedure.info.mission.launch_site
    h = nominal.history
    return WindSummary(site.azimuth_deg if site is not None else 0.0,
                       float(h["altitude"][np.argmax(h["dynamic_pressure"])]))


def envelope_end_s(nominal: Trajectory) -> float:
    """Where the q-alpha envelope ends: 20 % past the nominal's last second above 1 % of its
    maximum dynamic pressure."""
    h = nominal.history
    q = h["dynamic_pressure"]
    above = np.flatnonzero(q > 0.01 * np.max(q))
    end = float(h["time"][above[-1]]) if above.size else float(h["time"][-1])
    return float(np.ceil(min(1.2 * end, h["time"][-1])))


# -- the run --------------------------------------------------------------------------------
@dataclass
class DispersionRun:
    """What a run produced (before the report is written)."""

    job: DispersionJob
    statistics_settings: StatisticsSettings
    table: Table  # one value per sample; the per-sample arrays are in store
    input_hash: str
    wall_s: float
    flown_s: float  # wall time of the sample flights alone (this run's share)
    flown_samples: int  # samples flown by this run (fewer on a resume)
    only_flight: Trajectory | None = None  # --only: the sample's recorded flight
    store: ChunkStore | None = None  # the committed chunks (every column), not with --only

    @property
    def settings(self) -> RunSettings:
        """What was flown."""
        return self.job.settings

    @property
    def procedure(self) -> Procedure:
        """How each sample was flown."""
        return self.job.procedure

    @property
    def flyer(self) -> SampleFlyer:
        """The job's flyer: its draws and grids."""
        return self.job.flyer


def statistics_settings(inputs: DispersionInputs, job: DispersionJob) -> StatisticsSettings:
    """What the statistics need beside the table: the set's FPR pair, the placards, the
    procedure's success rule, which inputs are continuous. A model's draw has a number,
    not an order or a category: its wind enters the sensitivity by the summaries of each
    sample's wind, regressed on with the other continuous inputs."""
    placards = job.procedure.info.mission.placards
    limits = {"max_dynamic_pressure_Pa": placards.max_dynamic_pressure_Pa,
              "max_q_alpha_Pa_rad": placards.max_q_alpha_Pa_rad,
              "fairing_heating_W_m2": placards.max_fairing_heating_W_m2}
    bound = job.procedure.inputs
    return StatisticsSettings(
        job.nominal_margin_kg, inputs.dispersion.probability, inputs.dispersion.confidence,
        {name: limit for name, limit in limits.items() if limit is not None},
        job.procedure.success,
        tuple(i.column for i in bound if i.entry is not None)
        + (tuple(SUMMARY_UNITS) if any(i.drawn_alone for i in bound) else ()),
        tuple(i.column for i in bound if i.entry is None and not i.drawn_alone),
        tuple(job.flyer.wind_columns), job.procedure.launched_column)


# The memory a run holds per scalar value of its table: the table, its launched copy and
# the statistics' and the writer's working copies (an upper bound, measured: 3 copies).
TABLE_COPIES = 4


def check_resources(settings: RunSettings, out_dir: Path, flyer: SampleFlyer | None = None,
                    inputs: DispersionInputs | None = None) -> tuple[float, float]:
    """Refuse a run that cannot fit (outputs/resources.py); its disk and memory estimate.

    With the job's ``flyer``: every sample's row as the run keeps it, twice (the committed
    chunks, then dispersions.h5 beside them until the report is written). Before the plan
    (``inputs``): its scalar columns alone, a lower bound that refuses an absurd count
    before any optimisation."""
    from launchtool.dispersions.samples import OUTPUT_UNITS
    from launchtool.outputs.resources import check_fits

    n = settings.samples
    if flyer is not None:
        per_sample, scalars = flyer.bytes_per_sample(), flyer.scalar_columns
    else:
        assert inputs is not None
        dispersion = inputs.dispersion
        scalars = (2 + len(dispersion.entries) + (dispersion.wind is not None)
                   + len(OUTPUT_UNITS) + len(PROCEDURES[settings.procedure].columns))
        per_sample = 8 * scalars
    disk = 2.0 * n * per_sample
    memory = float(TABLE_COPIES * 8 * scalars * n)
    check_fits(f"{n} samples", out_dir, disk, memory)
    return disk, memory


@one_blas_thread()  # the same numbers as the workers', on any machine
def run_dispersions(inputs: DispersionInputs, settings: RunSettings, out_dir: Path, *,
                    workers: int | None = None, resume: bool = False, only: int | None = None,
                    scheduler: str | None = None,
                    progress: Callable[[int, int, int], None] | None = None,
                    log: Callable[[str], None] | None = None) -> DispersionRun:
    """Fly a dispersion set (or, with ``only``, that one sample alone, recorded).
    ``progress(done, total, flown_now)`` follows the samples. ``scheduler``: a Dask
    scheduler's address or ``local:N`` (else the local pool of ``workers`` processes)."""
    begin = time.perf_counter()
    check_options(settings.procedure, settings.sampling, settings.model, scheduler, workers)
    if only is not None and not 0 <= only < settings.samples:
        raise InputError(None, "--only", f"sample {only} is not in 0..{settings.samples - 1}")
    if only is None:
        check_resources(settings, out_dir, inputs=inputs)
    # The local pool starts now: its processes warm up while the plan is made.
    executor = _early_pool(inputs, settings, workers) if (
        only is None and scheduler is None) else None
    try:
        job = prepare_job(inputs, settings, out_dir, resume=resume or only is not None,
                          log=log)
        digest = run_hash(inputs, settings)
        statistics = statistics_settings(inputs, job)
        if only is not None:
            table, flight = job.flyer.fly_one(only)
            table = {name: column for name, column in table.items()
                     if column.ndim == 1}  # its arrays are in the recorded flight
            return DispersionRun(job, statistics, table, digest, time.perf_counter() - begin,
                                 0.0, 1, flight)
        store = open_store(out_dir, digest, resume)
        chunks = split(settings.samples, job.procedure.chunk_size)
        done = store.done()  # once: a folder listing
        todo = {k: v for k, v in chunks.items() if k not in done}
        disk, _ = check_resources(settings, out_dir, job.flyer)
        executor = executor or executor_for(scheduler, workers, len(todo), log, job.flyer)
        if log is not None and todo:
            pool = 1 if scheduler is not None else local_workers(workers, len(todo))
            _log_estimate(log, sum(len(v) for v in todo.values()), job, pool, disk,
                          scheduler is not None)
        # The samples' time: fan-out to the last chunk committed. A spawned pool's start and
        # a Dask worker's set-up are in it; a forked pool started above, and the pool's
        # processes end after it (close).
        start = time.perf_counter()
        flown = fly_and_commit(job.flyer, executor, store, chunks, todo, progress)
        flown_s = time.perf_counter() - start
    finally:
        close = getattr(executor, "close", None)
        if close is not None:  # the pool's processes ended (or a pool that did not fly)
            close()
    return DispersionRun(job, statistics, store.scalars(), digest,
                         time.perf_counter() - begin, flown_s, flown, store=store)


def _early_pool(inputs: DispersionInputs, settings: RunSettings, workers: int | None):
    """The local pool of several processes, started now, each warming the procedure
    prepared from the planning mission (the plan changes the steering's values, not the
    compiled types) while this process makes the plan and prepares the job; None when
    one process flies (this one), or when no plan is to be made and the pool can fork:
    it then forks once the job is prepared, each process holding the warm job from the
    start (``ProcessExecutor``)."""
    procedure_class = PROCEDURES[settings.procedure]
    pool = local_workers(workers, len(split(settings.samples, procedure_class.chunk_size)))
    if pool <= 1 or (not makes_plan(inputs) and fork_is_safe()):
        return None
    procedure = procedure_class(inputs.planning, settings.model, inputs, settings.seed)
    return local_executor(pool, PlanningWarmUp(procedure))


def makes_plan(inputs: DispersionInputs) -> bool:
    """Whether the run optimises its plan (no --steering; the mission declares variables),
    which takes long enough to hide a pool's start behind it."""
    return inputs.steering_path is None and inputs.planning.mission.optimization is not None


LONG_RUN_S = 60.0  # a run estimated longer than this says its estimate before it flies


def _log_estimate(log: Callable[[str], None], samples: int, job: DispersionJob, pool: int,
                  disk_bytes: float, cluster: bool) -> None:
    """The run's estimate, when it is long: the undispersed sample's time (this process,
    compiled) times the samples, over the workers."""
    from launchtool.outputs.resources import human_bytes

    seconds = samples * job.warm_s / (1 if cluster else pool)
    if seconds < LONG_RUN_S:
        return
    where = "on the cluster's workers" if cluster else f"on {pool} worker(s)"
    log(f"{samples} samples: about {_duration(seconds)} {where}"
        f"{' (one worker: divide by their number)' if cluster else ''}, from the undispersed "
        f"sample's {job.warm_s:.3g} s; up to {human_bytes(disk_bytes)} of disk")


def _duration(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.0f} s"


"""`launchtool performance`: the sweep of a grid of circular orbits (altitudes x
inclinations), each point's payload maximised with the reserve held.

One way through, as the dispersions go:

- the inputs, read once (:func:`load_performance_inputs`: the mission with its files, and
  the dispersions report a reserve is taken from);
- the grid and the reserve (:class:`PerformanceSettings`, hashed with the inputs' bytes);
- the lines of the grid (one inclination, every altitude) flown as the chunks of an executor
  of the dispersions (serial, process pool, Dask) and committed to the chunk store: a line
  is swept in order, each point warm-started from its converged neighbour
  (:class:`PerformanceFlyer`), so ``--resume`` flies only the lines not yet committed;
- the table of the points (``launchtool.performance.report`` writes it).

With ``--model enhanced`` every point is solved twice, in the enhanced 3DOF and in the
plain 3DOF, each warm-started from its own model's neighbour: the difference is the
payload the plain 3DOF overstates (the paper's margin component, as payload).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import launchtool.interruption as interruption
from launchtool.config.files import LoadedMission, load_mission
from launchtool.config.loading import InputFiles
from launchtool.dispersions.executor import (
    ChunkStore,
    check_executor,
    executor_for,
    fly_and_commit,
    input_hash,
    open_store,
)
from launchtool.dispersions.worker import one_blas_thread
from launchtool.errors import InputError
from launchtool.optimize.reserve import Reserve, held_reserve, reserve_of_report
from launchtool.outputs.resources import check_fits
from launchtool.performance.grid import parse_altitudes_km, parse_inclinations_deg
from launchtool.performance.point import (
    Orbit,
    PointSolution,
    check_sweepable,
    estimated_azimuth_deg,
    margin_flown_in,
    solve_point,
)
from launchtool.simulation.problem import compile_mission
from launchtool.simulation.run import fly
from launchtool.winds.references import read_model_profile

MODELS = ("3dof", "enhanced")
#: The numeric columns of a point (name -> unit); ``plain_*`` and ``overstated_payload_kg``
#: only with --model enhanced (the plain 3DOF's solve of the same point).
POINT_UNITS = {
    "line": "1",
    "altitude_km": "km",
    "inclination_deg": "deg",
    "converged": "1",
    "payload_kg": "kg",
    "last_point_payload_kg": "kg",
    "propellant_margin_kg": "kg",
    "first_order_optimality": "1",
    "iterations": "1",
    "trajectories": "1",
    "launch_azimuth_deg": "deg",
    "inclination_flown_deg": "deg",
    "altitude_flown_km": "km",
    "max_dynamic_pressure_Pa": "Pa",
    "max_q_alpha_Pa_rad": "Pa rad",
    "warm_start_altitude_km": "km",
    "wall_s": "s",
}
ENHANCED_UNITS = {"plain_converged": "1", "plain_payload_kg": "kg",
                  "overstated_payload_kg": "kg", "plain_optimum_margin_in_model_kg": "kg",
                  "margin_component_kg": "kg"}
TEXT_COLUMNS = ("status", "active_constraints", "message")
_INTEGER_COLUMNS = ("line", "converged", "iterations", "trajectories", "plain_converged")


@dataclass(frozen=True)
class PerformanceInputs:
    """Every input of a sweep, read once."""

    loaded: LoadedMission
    files: InputFiles
    reserve: Reserve

    def roles(self) -> dict[Path, str]:
        """Each input file by its role (what an output folder must never replace)."""
        loaded = self.loaded
        roles = {loaded.mission_path: "mission file", loaded.vehicle_path: "vehicle file"}
        if loaded.wind_path is not None:
            roles[loaded.wind_path] = "wind file"
        if self.reserve.report is not None:
            roles[self.reserve.report] = "dispersions report"
        return roles


def load_performance_inputs(mission_path: Path, reserve_kg: float | None,
                            reserve_from: Path | None) -> PerformanceInputs:
    """Read and validate the mission, its files and the reserve: ``reserve_kg``, the FPR of
    the report ``reserve_from``, else the mission's ``optimization`` reserve (objective
    payload); without any, an InputError."""
    if reserve_kg is not None and reserve_from is not None:
        raise InputError(None, "--reserve-kg", "give --reserve-kg or --reserve-from, not both")
    if reserve_kg is not None and not (math.isfinite(reserve_kg) and reserve_kg >= 0):
        raise InputError(None, "--reserve-kg", f"must be a number >= 0 kg, got {reserve_kg}")
    files = InputFiles()
    loaded = load_mission(mission_path, files=files, models=read_model_profile)
    check_sweepable(loaded.mission, str(mission_path))
    if reserve_kg is not None:
        reserve = Reserve(float(reserve_kg), "--reserve-kg")
    elif reserve_from is not None:
        reserve = reserve_of_report(reserve_from, files=files)
    else:
        mission_reserve = held_reserve(loaded.mission, mission_path, files)
        if mission_reserve is None:
            raise InputError(None, "--reserve-kg", "the reserve to hold: give --reserve-kg R "
                             "or --reserve-from REPORT (or the mission's optimization."
                             "reserve_kg with objective: payload)")
        reserve = mission_reserve
    return PerformanceInputs(loaded, files, reserve)


@dataclass(frozen=True)
class PerformanceSettings:
    """The grid and how it is flown (hashed with the inputs' bytes)."""

    altitudes_km: tuple[float, ...]
    inclinations_deg: tuple[float, ...]  # NaN alone: the mission's own launch azimuth
    reserve_kg: float
    model: str

    @property
    def points(self) -> int:
        """Points of the grid."""
        return len(self.altitudes_km) * len(self.inclinations_deg)

    def orbit(self, index: int) -> Orbit:
        """Point ``index`` (inclination-major: line ``index // altitudes``)."""
        n = len(self.altitudes_km)
        return Orbit(self.altitudes_km[index % n], self.inclinations_deg[index // n])

    def lines(self) -> dict[int, np.ndarray]:
        """Chunk id (the inclination's position) -> the point indices of its line."""
        n = len(self.altitudes_km)
        return {k: np.arange(k * n, (k + 1) * n) for k in range(len(self.inclinations_deg))}


def performance_settings(inputs: PerformanceInputs, altitude_km: str | None,
                         inclination_deg: str | None, model: str) -> PerformanceSettings:
    """The options read: the altitudes (default: the mission's target altitude), the
    inclinations (default: the mission's own launch azimuth, the inclination free)."""
    if model not in MODELS:
        raise InputError(None, "--model", f"performance sweeps {' or '.join(MODELS)}, not "
                         f"{model!r}")
    mission = inputs.loaded.mission
    assert mission.target is not None and mission.target.altitude_m is not None
    assert mission.launch_site is not None
    altitudes = (parse_altitudes_km(altitude_km) if altitude_km is not None
                 else (mission.target.altitude_m / 1e3,))
    inclinations = ((math.nan,) if inclination_deg is None else parse_inclinations_deg(
        inclination_deg, mission.launch_site.latitude_deg, str(inputs.loaded.mission_path)))
    return PerformanceSettings(altitudes, inclinations, inputs.reserve.kg, model)


def performance_hash(inputs: PerformanceInputs, settings: PerformanceSettings) -> str:
    """The run's input hash: the bytes of every input file as read, and the settings."""
    return input_hash(inputs.files, {"command": "performance", **asdict(settings)})


def sweep_order(altitudes_km: tuple[float, ...], start_km: float) -> list[tuple[int, int | None]]:
    """(altitude position, the position it is warm-started from) in the order a line is
    swept: from the altitude nearest ``start_km`` (the mission's own, whose steering is the
    first start) upward, then downward from there, each from its neighbour nearer the
    start."""
    first = int(np.argmin([abs(a - start_km) for a in altitudes_km]))
    order: list[tuple[int, int | None]] = [(first, None)]
    order += [(k, k - 1) for k in range(first + 1, len(altitudes_km))]
    order += [(k, k + 1) for k in range(first - 1, -1, -1)]
    return order


class PerformanceFlyer:
    """The sweep as every worker holds it (pickled once): the mission as loaded, the grid,
    the reserve. A chunk is one line of the grid, swept in :func:`sweep_order`."""

    def __init__(self, loaded: LoadedMission, settings: PerformanceSettings) -> None:
        self.loaded = loaded
        self.settings = settings
        self.models = (settings.model,) if settings.model == "3dof" else (settings.model,
                                                                          "3dof")
        target = loaded.mission.target
        assert target is not None and target.altitude_m is not None
        self.start_km = target.altitude_m / 1e3

    def warm(self) -> list[str]:
        """The mission flown once in each model: every compiled function loaded here."""
        statuses = []
        for model in self.models:
            problem, info = compile_mission(self.loaded, model)
            statuses.append(str(fly(problem, info, record=False, model=model).status))
        return statuses

    def fly_chunk(self, indices: np.ndarray) -> dict[str, np.ndarray]:
        """Sweep the line ``indices`` (one inclination): its table, one row a point."""
        indices = np.asarray(indices, dtype=np.int64)
        settings = self.settings
        orbits = [settings.orbit(int(k)) for k in indices]
        azimuths = [estimated_azimuth_deg(self.loaded, orbit, "3dof")
                    if orbit.held_inclination else None for orbit in orbits]
        solved: dict[str, dict[int, PointSolution]] = {model: {} for model in self.models}
        seconds: dict[int, float] = {}
        warm_from: dict[int, float] = {}
        plan_margin: dict[int, float] = {}  # the plain optimum flown in the enhanced 3DOF
        for position, neighbour in sweep_order(settings.altitudes_km, self.start_km):
            begin = time.perf_counter()
            for model in self.models:
                warm = _converged_neighbour(solved[model], position, neighbour)
                solved[model][position] = solve_point(self.loaded, model, orbits[position],
                                                      settings.reserve_kg, warm,
                                                      azimuths[position])
                if model == settings.model:
                    warm_from[position] = (math.nan if warm is None else
                                           settings.altitudes_km[_warm_position(
                                               solved[model], position, neighbour)])
                interruption.check()  # a signal stops between points (the line is dropped)
            if len(self.models) > 1 and solved["3dof"][position].converged:
                plan_margin[position] = margin_flown_in(self.loaded, settings.model,
                                                        orbits[position],
                                                        solved["3dof"][position])
            seconds[position] = time.perf_counter() - begin
        return point_table(indices, orbits, solved, self.models, seconds, warm_from,
                           int(indices[0]) // len(settings.altitudes_km), plan_margin,
                           settings.reserve_kg)


def _warm_position(solved: dict[int, PointSolution], position: int, neighbour: int | None
                   ) -> int | None:
    """The nearest converged point on the way back to the line's start: the warm start."""
    step = None if neighbour is None else neighbour - position
    k = neighbour
    while k is not None and k in solved:
        if solved[k].converged:
            return k
        k = k + step if step is not None else None
    return None


def _converged_neighbour(solved: dict[int, PointSolution], position: int,
                         neighbour: int | None) -> PointSolution | None:
    k = _warm_position(solved, position, neighbour)
    return None if k is None else solved[k]


def point_table(indices: np.ndarray, orbits: list[Orbit],
                solved: dict[str, dict[int, PointSolution]], models: tuple[str, ...],
                seconds: dict[int, float], warm_from: dict[int, float], line: int,
                plan_margin: dict[int, float], reserve_kg: float) -> dict[str, np.ndarray]:
    """A line's rows: the main model's solution of each point and, with the enhanced model,
    the plain 3DOF's payload beside it, and the margin its optimum keeps flown in the
    enhanced 3DOF (the reserve less it: the paper's margin component)."""
    main = solved[models[0]]
    rows = []
    for position, orbit in enumerate(orbits):
        s = main[position]
        row: dict[str, object] = {
            "line": line, "altitude_km": orbit.altitude_km,
            "inclination_deg": orbit.inclination_deg, "converged": int(s.converged),
            "payload_kg": s.payload_kg if s.converged else math.nan,
            "last_point_payload_kg": s.payload_kg, "propellant_margin_kg": s.margin_kg,
            "first_order_optimality": s.optimality, "iterations": s.iterations,
            "trajectories": s.trajectories, "launch_azimuth_deg": s.azimuth_deg,
            "inclination_flown_deg": s.inclination_flown_deg,
            "altitude_flown_km": s.altitude_flown_km,
            "max_dynamic_pressure_Pa": s.max_dynamic_pressure_Pa,
            "max_q_alpha_Pa_rad": s.max_q_alpha_Pa_rad,
            "warm_start_altitude_km": warm_from[position], "wall_s": seconds[position],
            "status": s.status, "active_constraints": ", ".join(s.active),
            "message": s.message}
        if len(models) > 1:
            plain = solved["3dof"][position]
            row["plain_converged"] = int(plain.converged)
            row["plain_payload_kg"] = plain.payload_kg if plain.converged else math.nan
            row["overstated_payload_kg"] = (plain.payload_kg - s.payload_kg
                                            if plain.converged and s.converged else math.nan)
            margin = plan_margin.get(position, math.nan)
            row["plain_optimum_margin_in_model_kg"] = margin
            row["margin_component_kg"] = reserve_kg - margin
        rows.append(row)
    table: dict[str, np.ndarray] = {"index": indices}
    for name in rows[0]:
        values = [row[name] for row in rows]
        if name in TEXT_COLUMNS:
            table[name] = np.array(values, dtype=str)
        else:
            table[name] = np.array(values, dtype=np.int64 if name in _INTEGER_COLUMNS
                                   else np.float64)
    return table


@dataclass
class PerformanceRun:
    """What a sweep produced (before its files are written)."""

    inputs: PerformanceInputs
    settings: PerformanceSettings
    table: dict[str, np.ndarray]  # one row a point, inclination-major
    input_hash: str
    wall_s: float
    flown_points: int  # points solved by this run (fewer on a resume)
    store: ChunkStore  # the committed lines: removed once the files are written


@one_blas_thread()  # the same numbers as the workers', on any machine
def run_performance(inputs: PerformanceInputs, settings: PerformanceSettings, out_dir: Path,
                    *, workers: int | None = None, resume: bool = False,
                    scheduler: str | None = None,
                    progress: Callable[[int, int, int], None] | None = None,
                    log: Callable[[str], None] | None = None) -> PerformanceRun:
    """Sweep every line of the grid. ``progress(done, total, flown_now)`` follows the points
    (a line lands at once); ``scheduler``: a Dask scheduler's address or ``local:N``."""
    begin = time.perf_counter()
    check_executor(scheduler, workers)
    # A point's row is a few hundred bytes with its text: kept twice (the chunks, the
    # files), the table a few times in memory.
    columns = len(POINT_UNITS) + len(ENHANCED_UNITS) + 64
    check_fits(f"{settings.points} points", out_dir, 2.0 * 8 * columns * settings.points,
               4.0 * 8 * columns * settings.points, option="--altitude-km")
    flyer = PerformanceFlyer(inputs.loaded, settings)
    flyer.warm()  # the numba cache warm before any worker starts
    digest = performance_hash(inputs, settings)
    store = open_store(out_dir, digest, resume)
    chunks = settings.lines()
    done = store.done()
    todo = {k: v for k, v in chunks.items() if k not in done}
    executor = executor_for(scheduler, workers, len(todo), log, flyer)  # warm: forked
    flown = fly_and_commit(flyer, executor, store, chunks, todo, progress)
    return PerformanceRun(inputs, settings, store.scalars(), digest,
                          time.perf_counter() - begin, flown, store)

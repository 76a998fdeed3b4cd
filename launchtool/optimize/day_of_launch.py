"""The day's first-stage design: the steering re-shaped in the wind measured before launch.

A balloon measures the wind a few hours before launch; the first-stage steering is
re-designed for it, every placard held with a margin, the upper stage guided
(docs/flight_day.md, "The day's design"). :class:`DayOfLaunchDesigner` is prepared once from
the plan (the planning mission flying the plan's steering, in memory):

- it makes the upper stage guided (:func:`with_guided_upper_stage`) and compiles the mission
  for the 3DOF;
- it binds the design variables: the mission's first-stage optimisation variables (those
  of the phases before the first guided one), or the ones named;
- it holds each placard the NLP constrains at a fraction of its limit.

:meth:`DayOfLaunchDesigner.design` then takes one measured profile (a
:class:`~launchtool.config.wind.WindProfile` in memory), optionally smooths it
(:func:`running_mean_profile`), maximises the propellant margin over the variables from the
plan's values, and returns a :class:`DayDesign` or a :class:`NoGo` naming the placard that
no design holds (or ``not_converged``, a numerical failure, which is no physical verdict).
:meth:`DayOfLaunchDesigner.case` is the problem that flies a design in another wind (the
launch-time wind), for the dispersions to perturb and fly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum

import numpy as np

from launchtool.config.dispersions import FlightDaySettings
from launchtool.config.files import LoadedMission
from launchtool.config.mission import Mission, OptimizerSettings
from launchtool.config.wind import WindProfile
from launchtool.errors import InputError
from launchtool.optimize.driver import (
    OptimizationResult,
    closest_to_feasible,
    solve_locally,
)
from launchtool.optimize.nlp import Evaluation, TrajectoryNLP, implied_placards
from launchtool.optimize.upper_stage import first_open_phase, with_guided_upper_stage
from launchtool.optimize.variables import (
    CaseBuilder,
    VariableBinding,
    bind_variables,
    steering_document,
)
from launchtool.simulation.bindings import PHASE_PATH, Binding, apply
from launchtool.simulation.problem import Problem, compile_mission
from launchtool.simulation.records import wind_record
from launchtool.simulation.run import Trajectory, fly

# The placards the design holds, by their field in a mission's ``placards`` block, and the
# name of the optimiser's constraint on each (simulation/targets.py).
PLACARD_RESIDUALS = {
    "max_dynamic_pressure_Pa": "max_dynamic_pressure_Pa",
    "max_q_alpha_Pa_rad": "max_q_alpha_Pa_rad",
    "max_fairing_heating_W_m2": "fairing_heating_W_m2",
}
# A placard is held when its peak exceeds the design's limit by at most this fraction of
# the limit: SLSQP ends within ~3e-5 of an active bound (measured on the sample mission).
HELD_TOLERANCE = 1e-4
FILTER_POINTS = 10  # nodes of a smoothed profile per filter length
# A plan that breaks a placard by more than this fraction of its limit in the day's wind is
# first walked onto the placards (least squares on the excesses) before the margin is
# optimised: a day no design flies is then told in a few Jacobians, not an SLSQP run to its
# iteration limit. Below it SLSQP starts from the plan (on the sample mission's set the plan
# breaks max q by up to 8 % in days that have a design; walking first cost ~10 more
# trajectories a design).
RESTORE_FIRST_ABOVE = 0.1
SOLVES = 2  # local solves at most: a solve that stops short is restarted once


class NoGoReason(StrEnum):
    """Why no design was found: a placard no design holds, a vehicle that holds them all but
    cannot reach orbit with propellant left, or the optimiser's failure."""

    MAX_DYNAMIC_PRESSURE = "max_dynamic_pressure_Pa"
    MAX_Q_ALPHA = "max_q_alpha_Pa_rad"
    MAX_FAIRING_HEATING = "max_fairing_heating_W_m2"
    PROPELLANT = "propellant"  # every placard held, but the final stage runs dry
    NOT_CONVERGED = "not_converged"  # numerical: neither a design nor a physical verdict

    @property
    def physical(self) -> bool:
        """A verdict on the day's wind (not the optimiser's failure)."""
        return self is not NoGoReason.NOT_CONVERGED


#: A day's verdict by its code (a table's ``reason`` column): 0 is a go day, then every
#: NoGoReason in its order.
VERDICTS: tuple[str, ...] = ("go", *(reason.value for reason in NoGoReason))
#: The no-go reasons that are a verdict on the day's wind, in code order.
PHYSICAL_REASONS: tuple[str, ...] = tuple(reason.value for reason in NoGoReason
                                          if reason.physical)


@dataclass(frozen=True)
class DesignSettings:
    """How the day's steering is designed (the ``flight_day:`` block of a dispersion file).

    ``variables``: names of the mission's optimisation variables to design (None: every
    first-stage one with ``optimize: true``). ``placard_fraction``: each placard the NLP
    constrains is held at this fraction of its limit (the margin left for the wind change
    until launch); ``placard_fractions`` overrides it per placard, by its field in the
    mission's ``placards`` block. ``filter_m``: the length of the running mean applied to
    the measured wind for the design (None: the wind as measured). ``tolerance``,
    ``max_iterations`` and ``margin_scale_kg`` are the local solve's (OptimizerSettings)."""

    variables: tuple[str, ...] | None = None
    placard_fraction: float = 0.9
    placard_fractions: Mapping[str, float] = field(default_factory=dict)
    filter_m: float | None = None
    tolerance: float = 1e-5
    max_iterations: int = 30
    margin_scale_kg: float = 10.0

    @classmethod
    def of(cls, block: FlightDaySettings | None) -> DesignSettings:
        """The settings of a dispersion file's ``flight_day:`` block (None: the defaults)."""
        if block is None:
            return cls()
        return cls(variables=None if block.variables is None else tuple(block.variables),
                   placard_fraction=block.placard_fraction,
                   placard_fractions=dict(block.placard_fractions), filter_m=block.filter_m,
                   tolerance=block.tolerance, max_iterations=block.max_iterations)

    def fraction(self, placard: str) -> float:
        """The fraction of its limit that ``placard`` is held at."""
        return float(self.placard_fractions.get(placard, self.placard_fraction))


@dataclass(frozen=True)
class DayDesign:
    """The day's steering: the first-stage values the day flies, and its design flight."""

    values: dict[str, float]  # by variable name, in the variables' units
    margin_kg: float  # propellant left at insertion, flown in the design wind
    placards: dict[str, float]  # the design flight's peaks, by placard
    limits: dict[str, float]  # what each was held to (fraction x limit)
    iterations: int  # SLSQP iterations, every local solve
    trajectories: int  # flown for the design, its restoration and replay included
    steering: dict[str, object]  # the values as `simulate --steering` reads them
    go: bool = field(default=True, init=False)


@dataclass(frozen=True)
class NoGo:
    """A day no design flies within the placards (or one the optimiser failed on)."""

    reason: NoGoReason
    detail: str  # one line: what was closest and by how much it misses
    values: dict[str, float]  # the closest approach's variables, by name
    placards: dict[str, float]  # its peaks, by placard
    limits: dict[str, float]
    iterations: int
    trajectories: int
    go: bool = field(default=False, init=False)


DayResult = DayDesign | NoGo


def verdict_code(result: DayResult) -> int:
    """The code of a day's verdict in :data:`VERDICTS`."""
    return 0 if isinstance(result, DayDesign) else VERDICTS.index(result.reason.value)


def first_stage_variables(mission: Mission) -> list[str]:
    """The mission's optimisation variables (``optimize: true``) that steer a phase of
    first-stage (closed-loop) flight, in the mission's order."""
    assert mission.optimization is not None
    first_stage = {phase.name for phase in mission.phases[:first_open_phase(mission)]}
    names = []
    for variable in mission.optimization.variables:
        match = PHASE_PATH.match(variable.target)
        if variable.optimize and match is not None and match["phase"] in first_stage:
            names.append(variable.name)
    return names


def running_mean_profile(profile: WindProfile, length_m: float) -> WindProfile:
    """The profile's north and east components averaged over ``length_m`` of altitude,
    centred: a low-pass filter whose gain at wavelength L is ``sin(pi x) / (pi x)``,
    ``x = length_m / L``, zero for every L = length_m / n.

    The mean is exact for the profile as it is flown (linear between its rows, held beyond
    its ends): differences of the components' running integral. It is sampled every
    ``length_m / FILTER_POINTS`` from the bottom row to the top one."""
    if length_m <= 0 or not math.isfinite(length_m):
        raise ValueError(f"filter length {length_m} m: must be positive")
    altitude = profile.altitude_m
    if altitude.size < 2:
        return profile  # one row: the same wind everywhere
    count = int(math.ceil((altitude[-1] - altitude[0]) * FILTER_POINTS / length_m)) + 1
    grid = np.linspace(altitude[0], altitude[-1], count)
    half = 0.5 * length_m

    def mean(values: np.ndarray) -> np.ndarray:
        return (_running_integral(altitude, values, grid + half)
                - _running_integral(altitude, values, grid - half)) / length_m

    return WindProfile(f"{profile.source} (running mean over {length_m:g} m)", grid,
                       mean(profile.north_mps), mean(profile.east_mps))


def _running_integral(altitude: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The integral from ``altitude[0]`` to each of ``at`` of the piecewise-linear profile
    (held beyond its ends)."""
    widths = np.diff(altitude)
    nodes = np.concatenate([[0.0], np.cumsum(0.5 * widths * (values[:-1] + values[1:]))])
    segment = np.clip(np.searchsorted(altitude, at, side="right") - 1, 0, altitude.size - 2)
    offset = np.clip(at, altitude[0], altitude[-1]) - altitude[segment]
    slope = np.diff(values)[segment] / widths[segment]
    inside = nodes[segment] + offset * (values[segment] + 0.5 * slope * offset)
    below = np.minimum(at - altitude[0], 0.0) * values[0]
    above = np.maximum(at - altitude[-1], 0.0) * values[-1]
    return inside + below + above


def optimizer_settings(settings: DesignSettings, mission: Mission) -> OptimizerSettings:
    """The local solve's settings: the mission's optimiser with the design's tolerance,
    iteration limit and margin scale, one start."""
    assert mission.optimization is not None
    return mission.optimization.optimizer.model_copy(update={
        "tolerance": settings.tolerance, "max_iterations": settings.max_iterations,
        "margin_scale_kg": settings.margin_scale_kg, "starts": 1})


class DayOfLaunchDesigner:
    """The day's first-stage design of one plan, prepared once (and pickled to workers)."""

    def __init__(self, plan: LoadedMission, settings: DesignSettings | None = None) -> None:
        self.settings = settings = settings or DesignSettings()
        mission, file = plan.mission, str(plan.mission_path)
        if mission.optimization is None or mission.target is None:
            raise InputError(file, "optimization", "the day's design optimises the "
                             "first-stage steering: the mission needs a target and "
                             "optimisation variables")
        self.problem, self.info = compile_mission(with_guided_upper_stage(plan), "3dof")
        names = self._variable_names(mission, file)
        # The plan's values are the warm start; a named variable is designed even if the
        # mission fixes it.
        self.bindings = [
            VariableBinding(b.variable.model_copy(update={"optimize": True}), b.binding,
                            b.initial)
            for b in bind_variables(self.info.mission, self.problem, self.info,
                                    from_current=True, names=names)]
        self.limits = self._limits(file)
        placards = mission.placards.model_copy(update={
            field_name: value for field_name, value in self.limits.items()})
        # The NLP's mission: the placards at the design's limits.
        self.design_info = replace(self.info, mission=self.info.mission.model_copy(
            update={"placards": placards}))
        self.optimizer = optimizer_settings(settings, mission)

    def _variable_names(self, mission: Mission, file: str) -> list[str]:
        """The design's variables: the named ones, checked, or the first-stage ones."""
        assert mission.optimization is not None
        if self.settings.variables is None:
            names = first_stage_variables(mission)
            if not names:
                raise InputError(file, "optimization.variables", "the day's design needs "
                                 "variables: no optimised variable steers a first-stage "
                                 "(closed_loop) phase")
            return names
        declared = {v.name: v for v in mission.optimization.variables}
        upper = {phase.name for phase in mission.phases[first_open_phase(mission):]}
        for name in self.settings.variables:
            if name not in declared:
                raise InputError(file, "optimization.variables", f"the day's design names "
                                 f"{name!r}, which is not a variable of the mission "
                                 f"(variables: {', '.join(declared)})")
            match = PHASE_PATH.match(declared[name].target)
            if match is not None and match["phase"] in upper:
                raise InputError(file, "optimization.variables", f"the day's design names "
                                 f"{name!r}, which steers the upper stage: the upper stage "
                                 "is guided")
        return list(self.settings.variables)

    def _limits(self, file: str) -> dict[str, float]:
        """Each placard the NLP constrains at its fraction of the limit (one met by
        construction, the fairing jettisoned on the heating threshold, stays as it is)."""
        settings = self.settings
        unknown = set(settings.placard_fractions) - set(PLACARD_RESIDUALS)
        if unknown:
            raise InputError(file, "placards", f"the day's design holds "
                             f"{', '.join(PLACARD_RESIDUALS)}, not {', '.join(sorted(unknown))}")
        placards = self.info.mission.placards
        implied = implied_placards(self.info.mission)
        limits = {}
        for name, residual in PLACARD_RESIDUALS.items():
            limit = getattr(placards, name)
            if limit is None:
                continue
            fraction = 1.0 if residual in implied else settings.fraction(name)
            if not 0.0 < fraction <= 1.0:
                raise InputError(file, "placards", f"the day's design holds {name} at "
                                 f"{fraction:g} of its limit: a fraction in (0, 1]")
            limits[name] = fraction * limit
        return limits

    # -- one day ----------------------------------------------------------------------------
    def design_wind(self, measured: WindProfile) -> WindProfile:
        """The wind the design is made in: the measured one, smoothed if the settings say."""
        if self.settings.filter_m is None:
            return measured
        return running_mean_profile(measured, self.settings.filter_m)

    def design(self, measured: WindProfile) -> DayResult:
        """The day's design in the measured wind, or the day's no-go."""
        problem = self.problem._replace(wind=wind_record(self.design_wind(measured)))
        nlp = TrajectoryNLP(problem, self.design_info, self.bindings)
        x = nlp.x_initial
        start = nlp.evaluate(x[None])[0]
        if max(self._excess(start).values(), default=0.0) > RESTORE_FIRST_ABOVE:
            # The plan breaks a placard far in this wind: walk onto the placards first. If
            # even that cannot hold them, no design can (from here): a physical no-go.
            x, start = closest_to_feasible(nlp, self.optimizer, x)
            if self._excess(start):
                return self._no_go(start, x, 0, nlp)
            nlp = nlp.restarted(x)
        iterations = 0
        for _ in range(SOLVES):
            solved = solve_locally(nlp, self.optimizer)
            iterations += solved.iterations
            evaluation = solved.evaluation
            if self._designed(solved):
                return self._design(solved, iterations, nlp, problem)
            x = solved.x
            if self._excess(evaluation):
                # Stopped outside a placard: can any design near here hold them all?
                x, evaluation = closest_to_feasible(nlp, self.optimizer, x)
                if self._excess(evaluation):
                    return self._no_go(evaluation, x, iterations, nlp)
            elif solved.success and evaluation.status.cut_off:
                # Converged within the placards, but the final stage runs dry.
                return self._no_go(evaluation, x, iterations, nlp)
            # Stopped short (a line search, the iteration limit): once more from there,
            # with a fresh quasi-Newton start.
            nlp = nlp.restarted(x)
        return self._no_go(evaluation, x, iterations, nlp, solved=False)

    def _excess(self, evaluation: Evaluation) -> dict[str, float]:
        """The placards ``evaluation`` breaks: by how much, as a fraction of the limit."""
        peaks = self._peaks(evaluation)
        return {name: peaks[name] / limit - 1.0 for name, limit in self.limits.items()
                if not peaks[name] <= limit * (1.0 + HELD_TOLERANCE)}

    @staticmethod
    def _peaks(evaluation: Evaluation) -> dict[str, float]:
        by_residual = {r.name: r.value for r in evaluation.residuals}
        return {name: by_residual.get(residual, math.nan)
                for name, residual in PLACARD_RESIDUALS.items()}

    def _designed(self, solved: OptimizationResult) -> bool:
        """A converged solve that flies to orbit with propellant left, every placard held."""
        evaluation = solved.evaluation
        return (solved.success and evaluation.status.cut_off
                and evaluation.margin_kg >= 0.0 and not self._excess(evaluation))

    def _design(self, solved: OptimizationResult, iterations: int, nlp: TrajectoryNLP,
                problem: Problem) -> DayDesign:
        # The design as the day flies it: the mission's own step sizing (the NLP froze its
        # steps at the start), as `optimize` replays its optimum.
        replay = fly(CaseBuilder(problem, self.info, self.bindings).case(solved.x), self.info,
                     record=False)
        placards = replay.placards
        heating = replay.fairing_heating_W_m2()
        return DayDesign(
            values=self._named(solved.x),
            margin_kg=replay.propellant_margin_kg,
            placards={"max_dynamic_pressure_Pa": placards.max_dynamic_pressure_Pa,
                      "max_q_alpha_Pa_rad": placards.max_q_alpha_Pa_rad,
                      "max_fairing_heating_W_m2": heating},
            limits=dict(self.limits), iterations=iterations,
            trajectories=nlp.counters.trajectories + 1,
            steering=steering_document(self.info.mission, self.bindings, solved.x))

    def _no_go(self, evaluation: Evaluation, x: np.ndarray, iterations: int,
               nlp: TrajectoryNLP, solved: bool = True) -> NoGo:
        """The verdict at ``evaluation`` (the flight of ``x``): the placard it breaks most,
        else the propellant it lacks (``solved``: a converged optimum), else the
        optimiser's failure."""
        excess = self._excess(evaluation)
        peaks = self._peaks(evaluation)
        if excess:
            name = max(excess, key=lambda key: excess[key])
            reason = NoGoReason(name)
            detail = "; ".join(
                f"{key} {peaks[key]:.6g} at the closest design, {100 * excess[key]:.3g} % "
                f"above its limit {self.limits[key]:.6g}" for key in sorted(
                    excess, key=lambda key: -excess[key]))
        elif solved and evaluation.status.cut_off and evaluation.margin_kg < 0:
            reason = NoGoReason.PROPELLANT
            detail = (f"every placard held, but the best design needs "
                      f"{-evaluation.margin_kg:.1f} kg more propellant than the final stage "
                      "holds")
        else:
            reason = NoGoReason.NOT_CONVERGED
            detail = (f"the optimiser stopped without a design (last flight "
                      f"{evaluation.status}, margin {evaluation.margin_kg:.1f} kg, every "
                      "placard held)")
        return NoGo(reason, detail, self._named(x), peaks, dict(self.limits), iterations,
                    nlp.counters.trajectories)

    def _named(self, x: np.ndarray) -> dict[str, float]:
        return {b.variable.name: float(v) for b, v in zip(self.bindings, x, strict=True)}

    # -- flying a design ----------------------------------------------------------------------
    def case(self, design: DayDesign, wind: WindProfile) -> Problem:
        """The (3DOF, guided) problem that flies ``design`` in ``wind`` as given (the
        launch-time wind: no filter), the undispersed vehicle, the mission's step sizing.
        Disperse it with the set's bindings (:func:`launchtool.simulation.bindings.apply`)
        before flying it with :attr:`info`."""
        x = np.array([design.values[b.variable.name] for b in self.bindings])
        problem = self.problem._replace(wind=wind_record(wind))
        return CaseBuilder(problem, self.info, self.bindings).case(x)

    def fly(self, design: DayDesign, wind: WindProfile, bindings: list[Binding] | None = None,
            values: np.ndarray | None = None, record: bool = True) -> Trajectory:
        """``design`` flown in ``wind``, the vehicle perturbed by ``bindings`` at ``values``
        (file units) when given."""
        problem = self.case(design, wind)
        if bindings:
            assert values is not None
            problem = apply(problem, self.info, bindings, values)
        return fly(problem, self.info, record=record)


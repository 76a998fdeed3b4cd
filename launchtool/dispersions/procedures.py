"""How each sample of a set is flown: one :class:`Procedure` per ``--mode``.

A procedure is prepared once from the plan (the planning mission with the plan's steering,
in memory): it compiles what it flies and binds the dispersion set to it. It then flies one
sample, its drawn values in, a typed result out (:class:`SampleFlight`), and says what it
adds to the report: its description, what counts as a success, any block, plot or column of
its own. The draws, the table, the statistics and the files are shared (``sampling``,
``flight``, ``statistics``, ``report``, ``writer``). Adding a procedure is one subclass,
registered with :func:`register`.

- ``open_loop``: the plan's steering unchanged; the final stage burns past an empty tank
  (Integration.burn_past_depletion), so a short sample's margin is the propellant it lacked
  (negative) and its insertion errors are still measured;
- ``retarget``: each sample flies its first stage, then its upper-stage steering is
  re-optimised (3DOF, started from the plan's optimum corrected for its hand-over) from its
  own hand-over, maximising the margin subject to the target, as `compare` does per model;
- ``guided``: each sample flies the plan's first stage and its upper stage steers itself to
  the target with the closed-loop guidance (docs/guidance.md): the mission's guided phase,
  or its insertion phase made guided with the default cycle and freeze.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np

from launchtool.config.files import LoadedMission
from launchtool.config.mission import OptimizerSettings
from launchtool.config.wind import WindProfile
from launchtool.dispersions.inputs import (
    DispersionInputs,
    apply_inputs,
    flown_wind,
    resolve_inputs,
)
from launchtool.dispersions.samples import (
    OUTPUT_UNITS,
    Insertion,
    SampleResult,
    measured,
    short_or_as_cut_off,
    status_names,
    target_met,
)
from launchtool.dispersions.statistics import (
    SuccessRule,
    Table,
    guided_misses,
    insertion_error_summary,
)
from launchtool.errors import InputError
from launchtool.optimize.driver import (
    METRIC_RESTORED_WITHIN,
    OptimizationResult,
    solve_locally,
    worst_violation,
)
from launchtool.optimize.nlp import Counters
from launchtool.optimize.upper_stage import (
    PLACARD_NAMES,
    OptimumSensitivity,
    UpperStageStart,
    feasible,
    first_open_phase,
    on_target,
    optimum_sensitivity,
    replan_by_continuation,
    solve_from,
    stopped_short,
    target_miss,
    upper_stage_nlp,
    with_guided_upper_stage,
)
from launchtool.outputs.reports import fmt, markdown_table
from launchtool.simulation.problem import Problem, compile_mission
from launchtool.simulation.results import Status
from launchtool.simulation.run import Trajectory, fly

TO_TARGET = SuccessRule("inserted with propellant left and every target condition within "
                        "tolerance", requires_target=True)


#: What a sample's flight records (``Procedure.fly``): its whole history (True: --histories,
#: --only), or q-alpha alone (:data:`~launchtool.simulation.run.Q_ALPHA`: its envelope).
Record = bool | Literal["q_alpha"]


@dataclass(frozen=True)
class SampleFlight:
    """A flown sample: its result, and the recorded flight its time histories are taken
    from (the flight on the plan; a retarget's re-plan is not recorded)."""

    result: SampleResult
    flight: Trajectory
    # False: the sample was not launched (a flight-day no-go); ``flight`` is then another
    # flight of it (the plan's), kept for --only, never in the envelope or the histories.
    launched: bool = True


@dataclass(frozen=True)
class ProcedureMarkdown:
    """What a procedure adds to report.md: lines after the status counts, and sections
    after the placards."""

    after_counts: list[str] = field(default_factory=list)
    sections: list[str] = field(default_factory=list)


class Procedure(ABC):
    """How every sample of a set is flown, and what that adds to the report.

    Built once from the plan, then pickled to every worker: it holds the compiled problem
    (the undispersed flight every sample perturbs), the set bound to it (a wind model's
    draws are those of the run's ``seed``) and whatever else it flies with, never a path
    to read."""

    name: ClassVar[str]  # its --mode
    description: ClassVar[str]  # the report's account of it
    success: ClassVar[SuccessRule]
    chunk_size: ClassVar[int] = 10  # samples per committed chunk (about a second of flight)
    # Its own output columns (name -> unit) after the shared ones: its results are then a
    # SampleResult subclass whose row() adds them.
    columns: ClassVar[dict[str, str]] = {}
    # A column of its own whose 1 marks the samples that were launched: the margin, reserve
    # and placard statistics are then over those (None: every sample was).
    launched_column: ClassVar[str | None] = None

    def __init__(self, plan: LoadedMission, model: str, inputs: DispersionInputs,
                 seed: int) -> None:
        self.model = model
        self.problem, self.info = compile_mission(self.flown_mission(plan), model)
        self.inputs = resolve_inputs(inputs, self.problem, self.info, seed)

    @property
    def output_units(self) -> dict[str, str]:
        """Every output column of its samples' rows, with its unit."""
        return {**OUTPUT_UNITS, **self.columns}

    def flown_mission(self, plan: LoadedMission) -> LoadedMission:
        """The mission this procedure flies: the plan's, unless it changes it."""
        return plan

    def case(self, values: np.ndarray | None) -> Problem:
        """The problem one sample flies (``None``: the undispersed vehicle)."""
        if values is None:
            return self.problem
        return apply_inputs(self.problem, self.info, self.inputs, values)

    def flown_wind(self, values: np.ndarray) -> WindProfile:
        """The wind a sample flies (its profile or draw, times its speed scale)."""
        return flown_wind(self.problem, self.info, self.inputs, values)

    def fly_plan(self, values: np.ndarray | None, record: Record = True) -> Trajectory:
        """The sample flown on the plan, recorded (wholly, or its q-alpha alone)."""
        return fly(self.case(values), self.info, record=record, model=self.model)

    @abstractmethod
    def fly(self, values: np.ndarray | None, index: int | None = None,
            record: Record = True) -> SampleFlight:
        """Fly one sample: its flown input values (one per bound input, file units), or
        ``None`` for the undispersed vehicle; ``index``, its number in the set (what a
        draw of its own, beside the unit cube's, is seeded by); ``record``, what its
        flight must record at least (the whole history, or ``run.Q_ALPHA`` when the flyer
        keeps only its q-alpha envelope)."""

    def column_attributes(self) -> dict[str, dict[str, Any]]:
        """HDF5 attributes of its own columns beside their units (a code's names), by
        column; none by default."""
        return {}

    def report_blocks(self, table: Table) -> dict[str, Any]:
        """Its own blocks of report.json (computed from the table), none by default."""
        return {}

    def markdown(self, document: dict[str, Any]) -> ProcedureMarkdown:
        """Its own lines of report.md (from its blocks in ``document``)."""
        return ProcedureMarkdown()

    def plot(self, table: Table, folder: Path) -> list[str]:
        """Draw its own figures into the output folder; their file names (none by
        default)."""
        return []


PROCEDURES: dict[str, type[Procedure]] = {}


def register(procedure: type[Procedure]) -> type[Procedure]:
    """Make a procedure a ``--mode``."""
    PROCEDURES[procedure.name] = procedure
    return procedure


@register
class OpenLoop(Procedure):
    """The plan's steering unchanged, the final stage burning past an empty tank."""

    name = "open_loop"
    description = ("every sample flies the nominal steering unchanged; the final stage burns "
                   "past an empty tank, so a short sample's margin is the propellant it lacked "
                   "(negative); insertion errors are measured against the target")
    success = SuccessRule("inserted with propellant left (open loop: insertion errors are "
                          "reported, not counted)", requires_target=False)
    chunk_size = 50

    def case(self, values: np.ndarray | None) -> Problem:
        """The sample's problem, its final stage burning on past an empty tank."""
        case = super().case(values)
        return case._replace(integration=case.integration._replace(burn_past_depletion=True))

    def fly(self, values: np.ndarray | None, index: int | None = None,
            record: Record = True) -> SampleFlight:
        """The plan as it flies."""
        flight = self.fly_plan(values, record)
        return SampleFlight(measured(flight, self.info.mission.target), flight)

    def _wanted(self) -> dict[str, float]:
        """The target's altitude, flight-path angle and inclination (those it gives)."""
        target = self.info.mission.target
        if target is None:
            return {}
        wanted = {"altitude_m": target.altitude_m,
                  "flight_path_angle_deg": target.flight_path_angle_deg,
                  "inclination_deg": target.inclination_deg}
        return {key: value for key, value in wanted.items() if value is not None}

    def report_blocks(self, table: Table) -> dict[str, Any]:
        """The insertion errors against the target."""
        if self.info.mission.target is None:
            return {}
        columns = ("altitude_m", "flight_path_angle_deg", "inclination_deg")
        return {"insertion_errors": insertion_error_summary(
            {key: table[key] for key in columns}, self._wanted())}

    def markdown(self, document: dict[str, Any]) -> ProcedureMarkdown:
        """A table of the insertion errors."""
        if "insertion_errors" not in document:
            return ProcedureMarkdown()
        return ProcedureMarkdown(sections=[
            "", "## Insertion errors (open loop)", "",
            markdown_table(["quantity", "mean error", "std"],
                           [[k, fmt(v["mean_error"], 4), fmt(v["std_error"], 4)]
                            for k, v in document["insertion_errors"].items()]),
            *[f"\n`{key}`: {text}." for key, text in
              document.get("altitude_reference", {}).items()]])

    def plot(self, table: Table, folder: Path) -> list[str]:
        """insertion_scatter.png: altitude against flight-path-angle error, by status."""
        target = self.info.mission.target
        if target is None or target.altitude_m is None:
            return []
        # Here, not at the top: the workers unpickle procedures and never plot.
        from launchtool.outputs.dispersion_plots import plot_insertion_scatter

        tolerances = target.tolerances
        plot_insertion_scatter(table["altitude_m"] - (target.altitude_m or 0.0),
                               table["flight_path_angle_deg"]
                               - (target.flight_path_angle_deg or 0.0),
                               folder / "insertion_scatter.png",
                               getattr(tolerances, "altitude_m", None),
                               getattr(tolerances, "flight_path_angle_deg", None),
                               status_names(table["status"]))
        return ["insertion_scatter.png"]


# Iterations of a re-plan's first solve in the plan optimum's metric, at most: on seed 0
# (200 samples) those that converged took 3-6; the rest wander (then solved as before).
METRIC_ITERATIONS = 8


@dataclass(frozen=True)
class RetargetResult(SampleResult):
    """A retarget sample: beside the shared columns, whether its re-plan held the
    placards (None: no re-plan, or none converged)."""

    placards_held: bool | None = None

    def row(self) -> dict[str, float]:
        """The shared columns and :attr:`Retarget.columns`."""
        held = self.placards_held
        return {**super().row(),
                "replan_placards_held": math.nan if held is None else float(held)}


@register
class Retarget(Procedure):
    """The first stage on the plan, the upper stage re-optimised from its hand-over."""

    name = "retarget"
    description = ("every sample flies its first stage on the nominal steering, then its "
                   "upper-stage steering is re-optimised (3DOF, started from the plan's "
                   "optimum corrected to first order for the sample's hand-over, or reached "
                   "by continuation from the plan's own hand-over when that does not "
                   "converge) from its own hand-over, maximising the margin subject to the "
                   "target and the placards")
    success = SuccessRule("inserted with propellant left, every target condition within "
                          "tolerance and the re-plan within the placards", requires_target=True,
                          requires_column="replan_placards_held")
    # 1: the re-plan met the target within the placards; 0: only beyond one (the placards
    # left out of its NLP); NaN: no re-plan (the flight ended before the hand-over) or none
    # converged.
    columns = {"replan_placards_held": "1"}

    def __init__(self, plan: LoadedMission, model: str, inputs: DispersionInputs,
                 seed: int) -> None:
        super().__init__(plan, model, inputs, seed)
        mission, file = plan.mission, str(plan.mission_path)
        if mission.target is None or mission.optimization is None:
            raise InputError(file, "optimization", "mode retarget re-optimises the upper "
                             "stage: the mission needs a target and optimisation variables")
        self.handover_phase = first_open_phase(mission)
        if mission.phases[self.handover_phase].steering.law == "guided":
            raise InputError(file, "--mode", "mode retarget re-optimises open-loop upper "
                             "stages, but this mission's are guided: use --mode guided")
        # The re-plan is 3DOF, from each sample's hand-over in the model flown.
        self.upper_problem, self.upper_info = compile_mission(plan, "3dof")
        self.upper_inputs = resolve_inputs(inputs, self.upper_problem, self.upper_info, seed)
        retarget = inputs.dispersion.retarget
        self.settings = mission.optimization.optimizer.model_copy(update={
            "tolerance": retarget.tolerance, "max_iterations": retarget.max_iterations,
            "starts": 1})
        # Where the undispersed plan hands over: the plan's values are its upper stage's
        # optimum there, the known end of every sample's continuation.
        self.plan_start: UpperStageStart | None = None
        nominal = self.fly_plan(None)
        if np.any(nominal.history["phase"] == self.handover_phase):
            self.plan_start = UpperStageStart.of(nominal, self.handover_phase,
                                                 self.upper_problem)

    def fly(self, values: np.ndarray | None, index: int | None = None,
            record: Record = True) -> SampleFlight:
        """The first stage on the plan; the upper stage re-planned from wherever it hands
        over, whatever the plan's own upper-stage steering would have done from there
        (recorded wholly whatever ``record`` asks: the hand-over is read from it)."""
        flight = self.fly_plan(values)
        result = measured(flight, self.info.mission.target)
        if np.any(flight.history["phase"] == self.handover_phase):
            result = self._retarget(values, flight, result)
        return SampleFlight(RetargetResult(**vars(result)) if not isinstance(
            result, RetargetResult) else result, flight)

    @cached_property
    def metric_settings(self) -> OptimizerSettings:
        """The re-solve's settings for its first solve in the plan optimum's metric: at most
        METRIC_ITERATIONS iterations."""
        return self.settings.model_copy(update={
            "max_iterations": min(METRIC_ITERATIONS, self.settings.max_iterations)})

    @cached_property
    def sensitivity(self) -> OptimumSensitivity | None:
        """The upper stage's optimum at the plan's hand-over (the plan's vehicle) and its
        first-order change with the hand-over: computed once, by the first re-plan (the
        undispersed sample every run flies before its workers start, which then inherit
        it). None: no plan hand-over, or no optimum there."""
        if self.plan_start is None:
            return None
        return optimum_sensitivity(self.upper_problem, self.upper_info, self.handover_phase,
                                   self.plan_start, self.settings)

    def _retarget(self, values: np.ndarray | None, flight: Trajectory, result: SampleResult
                  ) -> RetargetResult:
        """Re-solve the upper stage from this sample's hand-over (its own vehicle): local
        solves from the plan's optimum corrected to first order for this hand-over
        (:meth:`_first_solves`: by the plan optimum's metric first, then plainly, and
        with the placards left out: a re-plan that meets the target only beyond one, or
        the optimum itself when its flight holds them); when none converges, or the one
        that does keeps no propellant, by continuation from the plan's own hand-over (the
        better of the re-plans that hold the placards). Without a known plan hand-over, a
        warm start from the plan's values."""
        upper = self.upper_problem if values is None else apply_inputs(
            self.upper_problem, self.upper_info, self.upper_inputs, values)
        start = UpperStageStart.of(flight, self.handover_phase, upper)
        sensitivity = self.sensitivity
        if sensitivity is None:
            nlp, _ = upper_stage_nlp(upper, self.upper_info, flight, self.handover_phase, {})
            counters = nlp.counters
            solved = solve_locally(nlp, self.settings, first_order=False)
            iterations, held = solved.iterations, True
        else:
            # The optimum moves smoothly with the hand-over, and a prediction of it starts
            # even a low hand-over's upper stage on an ascent (from the plan's values it
            # dives back into the air): the solve converges where the warm start from the
            # plan's values failed or impacted (docs/dispersions.md, What a re-plan costs).
            counters = Counters()
            solved, iterations, held = self._first_solves(
                upper, start, sensitivity.predicted(start), counters)
        # The continuation also where the re-plan keeps no propellant (it may reach a
        # better optimum: of 2000 samples of seed 0, two relaxed solves from where the first
        # stopped ended ~17 t short where the continuation's ended in orbit) or the first
        # solve stopped short of its optimum.
        answered = (feasible(solved, placards=held) and not stopped_short(solved)
                    and solved.evaluation.margin_kg >= 0.0)
        if sensitivity is not None and not answered:  # (it implies a plan hand-over)
            replan = replan_by_continuation(
                upper, self.upper_info, self.handover_phase, self.plan_start, sensitivity.x,
                start, self.settings, counters)
            if replan is not None:
                iterations += replan.iterations
                if replan.fraction >= 1.0 and _better(replan.result, replan.placards_held,
                                                      solved, held):
                    solved, held = replan.result, replan.placards_held
        evaluation = solved.evaluation
        result = RetargetResult(**vars(result), placards_held=None)
        result = replace(result, retarget_iterations=iterations,
                         trajectories=1 + counters.trajectories)
        # A converged re-plan whose final burn is cut off, in orbit or not, within the
        # placards it was solved under: one that gets there only past an empty tank is
        # propellant_depleted (a physical failure).
        if not feasible(solved, placards=held):
            return replace(result, status=Status.NOT_CONVERGED, propellant_margin_kg=math.nan,
                           target_met=False)
        margin = evaluation.margin_kg
        return replace(result, status=short_or_as_cut_off(margin, evaluation.status),
                       propellant_margin_kg=margin,
                       insertion=Insertion.of(evaluation.conditions, evaluation.time_s),
                       target_met=(target_met(evaluation.conditions, self.info.mission.target)
                                   and not margin < 0.0),
                       placards_held=held)

    def _first_solves(self, upper: Problem, start: UpperStageStart, guess: np.ndarray,
                      counters: Counters) -> tuple[OptimizationResult, int, bool]:
        """The re-plan's local solves before any continuation, from ``guess`` (the plan's
        optimum corrected to first order for the hand-over): the last solve, the
        iterations of all, and whether it is to hold the placards (False: it meets the
        target only with them left out).

        1. By the plan optimum's metric and Jacobian (``solve_from`` ``neighbour``), for
           METRIC_ITERATIONS at most: most samples converge so, in ~20-30 flights.
        2. Where that stopped on the target but short of the optimum (far from the plan's,
           the metric is off and its steps overshoot): the plain solve from there.
        3. Where it stopped cut off with the target's conditions within
           METRIC_RESTORED_WITHIN tolerances but not the placards: first with the
           placards left out, from there. A flight of that optimum that holds them is the
           full problem's optimum too; else the plain solve from it (METRIC_ITERATIONS at
           most), and, when that does not converge, the relaxed optimum (beyond a
           placard).
        4. Otherwise: the plain solve (restored first) from ``guess``, and when that does
           not converge the relaxed one from where it stopped."""
        sensitivity = self.sensitivity
        assert sensitivity is not None
        phase, info, settings = self.handover_phase, self.upper_info, self.settings
        iterations = 0
        if sensitivity.neighbour is not None:
            quick = solve_from(upper, info, start, phase, guess, self.metric_settings,
                               counters, first_order=True, neighbour=sensitivity.neighbour)
            iterations = quick.iterations
            if feasible(quick) and not stopped_short(quick):
                return quick, iterations, True
            if on_target(quick.evaluation):
                guess = quick.x
            elif (quick.evaluation.status.cut_off
                  and target_miss(quick.evaluation) <= METRIC_RESTORED_WITHIN):
                # From the lowest hand-overs the upper stage must climb out of the air: the
                # plain solve stalls beside the q-alpha placard (~100-700 flights) where the
                # relaxed one from here converges in ~10-40.
                relaxed = solve_from(upper, info, start, phase, quick.x, settings, counters,
                                     without=PLACARD_NAMES)
                iterations += relaxed.iterations
                if feasible(relaxed, placards=False):
                    if worst_violation(relaxed.evaluation) <= 1.0:
                        return relaxed, iterations, True
                    # Beyond a placard: an optimum within it is looked for near there (on
                    # 2400 samples of seeds 0 and 7 none was found, from there or from the
                    # prediction in 40 iterations: ~50-700 flights each).
                    plain = solve_from(upper, info, start, phase, relaxed.x,
                                       self.metric_settings, counters, first_order=True)
                    iterations += plain.iterations
                    if feasible(plain):
                        return plain, iterations, True
                    return relaxed, iterations, False
        solved = solve_from(upper, info, start, phase, guess, settings, counters,
                            first_order=True)
        iterations += solved.iterations
        held = True
        if not feasible(solved):
            # Most such samples hand over so low that their upper stage meets the target
            # only beyond a placard (q-alpha): the relaxed solve from where this one
            # stopped gives the re-plan the continuation's halved steps reached last.
            relaxed = solve_from(upper, info, start, phase, solved.x, settings, counters,
                                 without=PLACARD_NAMES)
            iterations += relaxed.iterations
            if feasible(relaxed, placards=False):
                solved, held = relaxed, worst_violation(relaxed.evaluation) <= 1.0
        return solved, iterations, held

    def report_blocks(self, table: Table) -> dict[str, Any]:
        """How many re-plans met the target only beyond a placard."""
        held = table["replan_placards_held"]
        return {"retarget_replans": {"within_placards": int(np.sum(held == 1.0)),
                                     "beyond_placards": int(np.sum(held == 0.0))}}

    def markdown(self, document: dict[str, Any]) -> ProcedureMarkdown:
        """The re-plans beyond the placards, after the status counts."""
        counts = document["retarget_replans"]
        return ProcedureMarkdown(after_counts=[
            f"Re-plans: {counts['within_placards']} within the placards, "
            f"{counts['beyond_placards']} that meet the target only beyond a placard "
            "(`replan_placards_held` 0: the upper stage must climb out of the air at a large "
            "angle of attack; their flights are counted by status, not as successes).", ""])


def _better(candidate: OptimizationResult, held: bool, incumbent: OptimizationResult,
            incumbent_held: bool) -> bool:
    """A continuation's re-plan replaces the incumbent: that did not converge (within the
    placards it was solved under), or this one holds the placards where the incumbent does
    not, or holds them as the incumbent does and keeps more propellant."""
    if not feasible(incumbent, placards=incumbent_held):
        return True
    if held != incumbent_held:
        return held
    return candidate.evaluation.margin_kg > incumbent.evaluation.margin_kg


@register
class Guided(Procedure):
    """The first stage on the plan, the upper stage steering itself to the target."""

    name = "guided"
    description = ("every sample flies its first stage on the nominal steering, then its "
                   "upper stage steers itself to the target with the closed-loop guidance "
                   "(docs/guidance.md), re-solving its thrust direction and cutoff every cycle")
    success = TO_TARGET

    def flown_mission(self, plan: LoadedMission) -> LoadedMission:
        """The plan with every phase after first-stage (closed-loop) flight guided (the
        default cycle and freeze), unless it guides already: the hand-over ``retarget``
        re-plans from is where the guidance takes over."""
        return with_guided_upper_stage(plan)

    def fly(self, values: np.ndarray | None, index: int | None = None,
            record: Record = True) -> SampleFlight:
        """The flight, with the last guidance cycle's verdict once the guidance ran."""
        flight = self.fly_plan(values, record)
        result = measured(flight, self.info.mission.target)
        last = flight.phases[-1]
        if last.flown:
            result = replace(result, guidance_converged=last.guidance_converged)
        return SampleFlight(result, flight)

    def report_blocks(self, table: Table) -> dict[str, Any]:
        """Why the samples that missed did."""
        return {"guided_misses": guided_misses(table)}

    def markdown(self, document: dict[str, Any]) -> ProcedureMarkdown:
        """The misses, after the status counts."""
        counts = document["guided_misses"]
        phrase = ", ".join(f"{name.replace('_', ' ')} {count}"
                           for name, count in counts.items())
        return ProcedureMarkdown(after_counts=[f"Guided misses: {phrase}.", ""])


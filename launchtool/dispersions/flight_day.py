"""``--procedure flight_day``: the first stage re-designed in each sample's measured wind.

A balloon measures the wind a few hours before launch; the first-stage steering is
re-designed for it with every placard held at a fraction of its limit; a day no design
flies is a no-go day; a go day flies its design, upper stages guided, in the wind at launch
(docs/flight_day.md). Each sample:

1. draws its *measured* wind (the set's wind: a profile of a set, a model's draw, times a
   speed scale);
2. designs the day's first stage in it (:class:`~launchtool.optimize.day_of_launch.
   DayOfLaunchDesigner`, the plan its warm start, 3DOF);
3. is ``no_go`` when no design holds the placards (the placard is named in
   ``no_go_reason``; ``not_converged`` when the optimiser failed, a numerical failure kept
   apart);
4. draws the *launch-time* wind: the measured one plus a change over
   ``flight_day.lead_time_h`` (:func:`~launchtool.winds.change.launch_time_profile`) from
   the sample's own stream, ``SeedSequence(seed, spawn_key=(i, 2))``;
5. flies the day's design in it with the sample's vehicle dispersions, upper stages guided,
   the final stage burning on past an empty tank to the guidance's cutoff, so that a short
   launch's margin is the propellant it lacked (negative: ``propellant_depleted``, never a
   success, but a margin the reserve is sized on); and, paired on the same vehicle and
   wind, the seasonal plan (the Guided procedure's flight), whose margin the report sets
   against the design's.

The reserve is conditioned on launch (Hanson & Beard): the statistics of the margin, the
reserve and the placards are over the go samples; the no-go samples count against launch
availability (:func:`availability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from launchtool.config.files import LoadedMission
from launchtool.config.wind import WindProfile
from launchtool.dispersions.inputs import DispersionInputs
from launchtool.dispersions.procedures import (
    TO_TARGET,
    Procedure,
    ProcedureMarkdown,
    Record,
    SampleFlight,
    register,
)
from launchtool.dispersions.samples import SampleResult, measured
from launchtool.dispersions.statistics import (
    PLACARD_PRECISION,
    Table,
    launch_availability,
    margin_summary,
)
from launchtool.errors import InputError, ResultError
from launchtool.optimize.day_of_launch import (
    VERDICTS,
    DayDesign,
    DayOfLaunchDesigner,
    DesignSettings,
    NoGo,
    NoGoReason,
)
from launchtool.optimize.upper_stage import with_guided_upper_stage
from launchtool.optimize.variables import bind_variables
from launchtool.outputs.reports import fmt, markdown_table
from launchtool.simulation.bindings import WIND_KINDS, apply
from launchtool.simulation.problem import Problem
from launchtool.simulation.records import record_wind, wind_record
from launchtool.simulation.results import STATUS_NAMES, Placards, Status
from launchtool.simulation.run import Trajectory, fly

#: What extends sample i's spawn key for its wind change until launch (its unit-cube draws
#: use (i,), a model's wind draw (i, 1)).
WIND_CHANGE_SPAWN_KEY = (2,)
NOT_LAUNCHED = Placards(math.nan, math.nan, math.nan, math.nan)


@dataclass(frozen=True)
class FlightDayResult(SampleResult):
    """A flight-day sample: the day's verdict and design beside the launched flight, and
    the seasonal plan flown on the same vehicle in the same launch-time wind."""

    go: bool = False
    no_go_reason: NoGoReason | None = None
    design_margin_kg: float = math.nan  # the design's, flown in the measured wind
    design_max_q_alpha_Pa_rad: float = math.nan  # the design's (or closest design's) peak
    design_iterations: int = 0
    plan_status: Status | None = None
    plan_margin_kg: float = math.nan
    plan_max_q_alpha_Pa_rad: float = math.nan

    def row(self) -> dict[str, float]:
        """The shared columns and the flight day's (:attr:`FlightDay.columns`)."""
        reason = self.no_go_reason
        return {
            **super().row(),
            "go": 1.0 if self.go else 0.0,
            "no_go_reason": float(VERDICTS.index("go" if reason is None else reason.value)),
            "design_margin_kg": self.design_margin_kg,
            "design_max_q_alpha_Pa_rad": self.design_max_q_alpha_Pa_rad,
            "design_iterations": float(self.design_iterations),
            "plan_status": math.nan if self.plan_status is None else float(
                self.plan_status.code),
            "plan_margin_kg": self.plan_margin_kg,
            "plan_max_q_alpha_Pa_rad": self.plan_max_q_alpha_Pa_rad,
        }


@register
class FlightDay(Procedure):
    """Each sample's first stage designed in its measured wind; go days flown in the wind
    at launch, upper stages guided."""

    name = "flight_day"
    description = ("every sample's first-stage steering is re-designed in its measured wind "
                   "(the plan the warm start, every placard held at its flight_day fraction, "
                   "upper stages guided); a day no design flies within the placards is no-go "
                   "and is not launched; a go day flies its design, with the vehicle's "
                   "dispersions, in the measured wind plus a change drawn over the lead time, "
                   "its upper stage guided. The margin, the reserve and the placards are over "
                   "the go samples (conditioned on launch)")
    success = TO_TARGET
    chunk_size = 4  # about a second of designs
    columns = {"go": "1", "no_go_reason": "code", "design_margin_kg": "kg",
               "design_max_q_alpha_Pa_rad": "Pa rad", "design_iterations": "1",
               "plan_status": "code", "plan_margin_kg": "kg", "plan_max_q_alpha_Pa_rad": "Pa rad"}
    launched_column = "go"

    def __init__(self, plan: LoadedMission, model: str, inputs: DispersionInputs,
                 seed: int) -> None:
        super().__init__(plan, model, inputs, seed)
        block = inputs.dispersion.flight_day
        self.seed = seed
        self.confidence = inputs.dispersion.confidence  # of the availability's bounds
        self.settings = DesignSettings.of(block)
        try:
            self.designer = DayOfLaunchDesigner(plan, self.settings)
        except InputError as error:
            if block is None or block.variables is None or (
                    error.field_path != "optimization.variables"):
                raise
            # The names are the set's: say so at its field.
            raise InputError(str(inputs.source), f"{inputs.prefix}flight_day.variables",
                             error.problem) from None
        # The design's variables, bound to the problem the launched flight flies (this
        # procedure's model: the design is made in the 3DOF).
        names = {b.variable.name for b in self.designer.bindings}
        self.design_bindings = [b.binding for b in bind_variables(
            self.info.mission, self.problem, self.info, from_current=True, names=names)]
        self.vehicle = [k for k, item in enumerate(self.inputs)
                        if item.binding.kind not in WIND_KINDS]
        self.lead_time_h = 0.0 if block is None else block.lead_time_h
        # (load_inputs checked that the model covers the lead time)
        self.change = inputs.wind_change.model if inputs.wind_change is not None else None

    def flown_mission(self, plan: LoadedMission) -> LoadedMission:
        """The plan with its upper stages guided (the launched flight and the paired
        seasonal plan's)."""
        return with_guided_upper_stage(plan)

    # -- one sample -------------------------------------------------------------------------
    def measured_wind(self, values: np.ndarray | None) -> WindProfile:
        """The wind measured before launch: the sample's drawn wind (the plan's wind for
        the undispersed sample)."""
        if values is None:
            return record_wind(self.problem.wind, "the plan's wind")
        return self.flown_wind(values)

    def launch_wind(self, measured_wind: WindProfile, index: int | None) -> WindProfile:
        """The wind at launch: the measured one plus sample ``index``'s change over the
        lead time (the undispersed sample, or no change model: the measured wind)."""
        if index is None or self.change is None or self.lead_time_h == 0.0:
            return measured_wind
        from launchtool.winds.change import launch_time_profile

        generator = np.random.default_rng(np.random.SeedSequence(
            self.seed, spawn_key=(index, *WIND_CHANGE_SPAWN_KEY)))
        return launch_time_profile(measured_wind, self.change, self.lead_time_h, generator)

    def launched_case(self, values: np.ndarray | None, wind: WindProfile,
                      design: DayDesign | None) -> Problem:
        """The problem a sample flies: the day's design (None: the plan's steering), then
        the vehicle's dispersions, in ``wind``."""
        case = self.problem
        if design is not None:
            x = np.array([design.values[b.variable.name] for b in self.designer.bindings])
            case = apply(case, self.info, self.design_bindings, x)
        if values is not None and self.vehicle:
            case = apply(case, self.info, [self.inputs[k].binding for k in self.vehicle],
                         values[self.vehicle])
        # The final stage burns on past an empty tank to the guidance's cutoff: a short
        # launch's margin is the propellant it lacked (negative, status
        # propellant_depleted), which the reserve is sized on, as open_loop measures it.
        return case._replace(wind=wind_record(wind), integration=case.integration._replace(
            burn_past_depletion=True))

    def fly(self, values: np.ndarray | None, index: int | None = None,
            record: Record = True) -> SampleFlight:
        """Design the day, then fly the design (and the plan) in the wind at launch (the
        plan's flight recorded only for a whole history: it is the sample's flight only
        when the day is a no-go, and then kept for --only alone)."""
        measured_wind = self.measured_wind(values)
        verdict = self.designer.design(measured_wind)
        if values is None and not verdict.go:
            assert isinstance(verdict, NoGo)
            raise ResultError(f"the plan's own wind has no day's design within the placards "
                              f"({verdict.reason}: {verdict.detail}): nothing to disperse")
        wind = self.launch_wind(measured_wind, index)
        plan_flight = self._fly(self.launched_case(values, wind, None), record is True)
        plan = measured(plan_flight, self.info.mission.target)
        paired = {"plan_status": plan.status, "plan_margin_kg": plan.propellant_margin_kg,
                  "plan_max_q_alpha_Pa_rad": plan_flight.placards.max_q_alpha_Pa_rad,
                  "design_iterations": verdict.iterations,
                  "design_max_q_alpha_Pa_rad": verdict.placards["max_q_alpha_Pa_rad"]}
        if isinstance(verdict, NoGo):
            status = (Status.NOT_CONVERGED if verdict.reason is NoGoReason.NOT_CONVERGED
                      else Status.NO_GO)
            result = FlightDayResult(status, NOT_LAUNCHED, math.nan, no_go_reason=verdict.reason,
                                     trajectories=verdict.trajectories + 1, **paired)
            return SampleFlight(result, plan_flight, launched=False)
        flight = self._fly(self.launched_case(values, wind, verdict), record)
        launched = measured(flight, self.info.mission.target)
        last = flight.phases[-1]
        result = FlightDayResult(**{**vars(launched), "trajectories": verdict.trajectories + 2,
                                    "guidance_converged": last.guidance_converged
                                    if last.flown else None},
                                 go=True, design_margin_kg=verdict.margin_kg, **paired)
        return SampleFlight(result, flight)

    def _fly(self, case: Problem, record: Record) -> Trajectory:
        return fly(case, self.info, record=record, model=self.model)

    # -- the report -------------------------------------------------------------------------
    def column_attributes(self) -> dict[str, dict[str, Any]]:
        """The names of the codes in ``no_go_reason`` and ``plan_status``."""
        return {"no_go_reason": {"reason_names": list(VERDICTS)},
                "plan_status": {"status_names": list(STATUS_NAMES)}}

    def report_blocks(self, table: Table) -> dict[str, Any]:
        """Launch availability, the paired gain over the seasonal plan, and the settings."""
        return {"availability": availability(table, self.confidence),
                "margin_gain_over_plan": margin_gain(
                    table, self.info.mission.placards.max_q_alpha_Pa_rad),
                "flight_day": self.described()}

    def described(self) -> dict[str, Any]:
        """The procedure's settings as the report states them."""
        limits = self.designer.limits
        return {"design_model": "3dof", "launch_model": self.model,
                "variables": [b.variable.name for b in self.designer.bindings],
                "placard_limits_held": limits,
                "filter_m": self.settings.filter_m, "lead_time_h": self.lead_time_h,
                "wind_change": (None if self.change is None else {
                    "source": self.change.change.source, "lag_h": self.change.lag_h,
                    "exponent": self.change.exponent,
                    "month": self.change.month,
                    "spawn_key": f"(index, {', '.join(map(str, WIND_CHANGE_SPAWN_KEY))})"})}

    def markdown(self, document: dict[str, Any]) -> ProcedureMarkdown:
        """Availability after the status counts; the gain over the plan as a section."""
        block = document["availability"]
        lines = [f"Launch availability: {block['go']} of {block['samples']} days go "
                 f"({fmt(100 * (block['availability'] or 0.0), 3)} %; "
                 f"{fmt(100 * block['lower_bound'], 3)} to {fmt(100 * block['upper_bound'], 3)} "
                 f"%, one-sided Clopper-Pearson bounds at C={block['confidence']:g}). "
                 f"No-go reasons: {_reasons_text(block['no_go_by_reason'])}."]
        if block["not_converged"]:
            lines.append(f"{block['not_converged']} designs did not converge (numerical: no "
                         "verdict on the day; not launched, counted against availability).")
        lines += ["The margin, reserve and placards below are over the go days "
                  "(conditioned on launch).", ""]
        gain = document["margin_gain_over_plan"]
        rows = [[label, fmt(gain[name]["mean"], 5)]
                for label, name in (("the day's design", "day_design_margin_kg"),
                                    ("the seasonal plan", "plan_margin_kg"),
                                    ("gain", "gain_kg"))]
        sections = ["", "## The day's design against the seasonal plan (go days, paired)", "",
                    f"On {gain['paired_samples']} go days both flights inserted; the plan "
                    f"failed on {gain['plan_failed']} go days the day's design flew "
                    f"({_reasons_text(gain['plan_failures'])}). The day's design kept more "
                    f"margin on {fmt(100 * (gain['design_better_fraction'] or 0.0), 3)} % of "
                    f"them; the plan broke the q-alpha placard on "
                    f"{gain['plan_q_alpha_exceeded_on_go_days']} go days, which the design "
                    "holds at its fraction (what the design's margin pays for).", "",
                    markdown_table(["margin (mean over paired go days)", "kg"], rows)]
        percentiles = gain["gain_kg"].get("percentiles") or {}
        if percentiles:
            sections += ["", "Gain percentiles (kg): " + ", ".join(
                f"p{key} {fmt(value, 5)}" for key, value in percentiles.items()) + "."]
        return ProcedureMarkdown(after_counts=lines, sections=sections)

    def plot(self, table: Table, folder: Path) -> list[str]:
        """margin_gain.png: the day's design's margin against the plan's, go days."""
        from launchtool.outputs.dispersion_plots import plot_paired_margins

        go = table["go"] == 1.0
        plot_paired_margins(table["plan_margin_kg"][go], table["propellant_margin_kg"][go],
                            folder / "margin_gain.png")
        return ["margin_gain.png"]


def _reasons_text(counts: dict[str, int]) -> str:
    return ", ".join(f"{name} {count}" for name, count in counts.items() if count) or "none"


def availability(table: Table, confidence: float) -> dict[str, Any]:
    """Launch availability of the set's days (``statistics.launch_availability``): go / N
    with its bounds, the no-go days by reason, ``not_converged`` apart."""
    return launch_availability(table["no_go_reason"], table["design_margin_kg"], confidence)


def margin_gain(table: Table, q_alpha_limit: float | None) -> dict[str, Any]:
    """The day's design against the seasonal plan on the go days, paired (the same vehicle
    in the same launch-time wind): the margins where both inserted, their difference, and
    the go days on which the plan failed or broke the q-alpha placard (``q_alpha_limit``)."""
    go = table["go"] == 1.0
    design = table["propellant_margin_kg"]
    plan = table["plan_margin_kg"]
    paired = go & np.isfinite(design) & np.isfinite(plan)
    plan_failed = go & np.isfinite(design) & ~np.isfinite(plan)
    failures: dict[str, int] = {}
    for code in table["plan_status"][plan_failed]:
        name = str(Status.from_code(int(code)))
        failures[name] = failures.get(name, 0) + 1
    gain = design[paired] - plan[paired]
    limit = float("inf") if q_alpha_limit is None else q_alpha_limit * (1.0 + PLACARD_PRECISION)
    return {"paired_samples": int(np.sum(paired)),
            # What the plan would have cost in loads on those days: the design holds them.
            "plan_q_alpha_exceeded_on_go_days": int(np.sum(
                go & (table["plan_max_q_alpha_Pa_rad"] > limit))),
            "day_design_margin_kg": margin_summary(design[paired]),
            "plan_margin_kg": margin_summary(plan[paired]),
            "gain_kg": margin_summary(gain),
            "design_better_fraction": float(np.mean(gain > 0.0)) if gain.size else None,
            "plan_failed": int(np.sum(plan_failed)), "plan_failures": failures}

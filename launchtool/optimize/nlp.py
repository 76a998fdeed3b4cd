"""The NLP: propellant margin J(x) and constraints c(x) from batches of trajectories.

Formulation: the final burn is cut off on the insertion condition (speed or energy, see
``InsertionTarget``), so the *insertion time* is implicit and the propellant margin is what
is left in the final stage at cutoff; it is maximised over the steering variables subject
to the remaining insertion conditions (equalities) and the placards (inequalities).

Smoothness: every phase keeps the number of RK4 steps of the initial guess (frozen), and
events are located exactly, so J and c are smooth in x (DESIGN.md 2.6). Derivatives are
forward differences computed as one parallel batch of perturbed trajectories; a perturbed
trajectory whose variables steer only later phases is flown on from the point's own flight
where the first of those phases starts (:meth:`TrajectoryNLP.evaluate`'s ``base``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from launchtool.config.mission import InsertionTarget, Mission
from launchtool.config.vehicle import G0_MPS2
from launchtool.optimize.variables import CaseBuilder, VariableBinding
from launchtool.simulation.batch import (
    BatchResult,
    Resume,
    propagate_cases,
    resumable_phases,
)
from launchtool.simulation.orbit import orbit_conditions
from launchtool.simulation.problem import Problem, ProblemInfo, phase_configuration
from launchtool.simulation.results import PhaseRecord, Status
from launchtool.simulation.run import Handover, start_of
from launchtool.simulation.targets import (
    Residual,
    cutoff_field,
    insertion_residuals,
    placard_residuals,
    target_fields,
)

SIZING_SLACK = 0.8  # a frozen phase may take steps up to 1/0.8 of the mission's step_s
SCALED_CLIP = 1e3  # tolerances: far violations are compressed smoothly beyond this
PAST_EMPTY_SLACK_KG = 1e-3  # a tank's rounding residue below empty is not a deficit


def soft_clip(values: np.ndarray) -> np.ndarray:
    """``C asinh(v / C)``: the identity near zero, logarithmic beyond ``C`` tolerances. A
    hard clip would give a far-off constraint a zero gradient row (SLSQP then stops on
    "Singular matrix C"); this keeps every row's slope positive."""
    return SCALED_CLIP * np.arcsinh(values / SCALED_CLIP)


@dataclass
class Evaluation:
    """One trajectory seen by the optimiser."""

    status: Status
    margin_kg: float  # propellant left at insertion, or a negative surrogate (see margin_of)
    residuals: list[Residual]
    conditions: dict[str, float]
    time_s: float
    payload_kg: float = math.nan  # objective payload: the payload flown (else NaN)


@dataclass
class Counters:
    """How much work the optimiser did."""

    trajectories: int = 0
    batches: int = 0
    history: list[tuple[int, float, float]] = field(default_factory=list)


class TrajectoryNLP:
    """J(x) and c(x) of a mission, evaluated in parallel batches."""

    def __init__(self, problem: Problem, info: ProblemInfo, bindings: list[VariableBinding],
                 freeze_steps: bool = True, handover: Handover | None = None,
                 continuation: bool = True, counters: Counters | None = None,
                 reserve_kg: float | None = None):
        self._arguments = (problem, info, freeze_steps, handover, continuation)
        self.info = info
        # Objective payload (docs/performance.md): the payload binding is a variable, the
        # margin an equality at the reserve; None: the margin is the objective.
        self.reserve_kg = reserve_kg
        self.payload_index = next((j for j, b in enumerate(bindings) if b.kind == "payload"),
                                  None)
        if (reserve_kg is None) != (self.payload_index is None):
            raise ValueError("a reserve is held exactly when the payload is a variable")
        if continuation:
            # The final stage burns on past an empty tank: the margin continues smoothly
            # below zero (see Integration.burn_past_depletion).
            problem = problem._replace(
                integration=problem.integration._replace(burn_past_depletion=True))
        self.handover = handover or start_of(problem)
        self.bindings = bindings
        self.counters = counters or Counters()
        mission = info.mission
        assert mission.target is not None
        self.target = mission.target
        self.placards = mission.placards
        self.free = [j for j, b in enumerate(bindings) if b.variable.optimize]
        self.x_initial = np.array([b.initial for b in bindings])
        self.scale = np.array([b.variable.scale for b in bindings])
        self.lower = np.array([b.variable.lower for b in bindings])
        self.upper = np.array([b.variable.upper for b in bindings])
        self.problem = problem
        self.builder = CaseBuilder(problem, info, bindings)
        self.implied = implied_placards(mission, self.handover.phase)
        if mission.phases[-1].steering.law == "guided":
            # The guidance meets the insertion conditions itself: they stay in the reports
            # but not in the NLP (their residuals are the guidance's cutoff accuracy, with
            # noise for derivatives, as for the implied placard above).
            self.implied |= set(insertion_residuals_names(self.target))
        self._sized: Problem | None = None  # the mission's own step sizing, when frozen
        if freeze_steps:
            self._sized = problem
            # Fix each phase's step count at the initial guess's (phases it never reached
            # keep run-time sizing).
            start = self._run(self.x_initial[None])
            steps = start.steps[0]
            frozen = problem.phases.steps.copy()
            # (A phase of no length there, as a first_of may end it, keeps run-time sizing:
            # frozen at one step it would be flown so when it grows.)
            lengths = np.nan_to_num([r.duration_s for r in start.phases(0, info.phase_names)])
            flown = (steps > 0) & (lengths > 0.0)
            frozen[flown] = steps[flown]
            self.problem = problem._replace(phases=problem.phases._replace(steps=frozen))
            self.builder = CaseBuilder(self.problem, info, bindings)
        self._resumable = resumable_phases(self.problem, self.handover.phase)
        # The variables' first phase steered: a law's own; anything else moves the flight
        # from its start.
        self._steers = [b.phase if b.kind == "law" else self.handover.phase
                        for b in bindings]
        self._kept: tuple[np.ndarray, BatchResult] | None = None  # the last batch evaluated
        final = info.final_elements
        self.final_isp_s = float(np.mean([info.vehicle.elements[e].effective_isp_s()
                                          for e in final]))
        # Where the fairing goes (its heating placard): by a mission event, else at the
        # start of a phase (None: neither).
        fairing = self.placards.fairing
        self._jettison_event = next((i for i, event in enumerate(mission.events)
                                     if fairing in event.jettison), None)
        self._jettison_phase = next((p for p, phase in enumerate(mission.phases)
                                     if fairing in phase.jettison), None)
        self._insertion_names = insertion_residuals_names(self.target)
        # What every flight's margin reads, found once: the final stage's elements and
        # their load, the earlier liquid elements (the continuation's past-empty charge).
        elements = info.vehicle.elements
        self._final = list(final)
        self._loaded_kg = float(sum(elements[e].propellant_mass_kg for e in final))
        self._earlier_liquid = [e for e, element in enumerate(elements)
                                if e not in set(final) and element.kind == "liquid"]

    def restarted(self, x_initial: np.ndarray) -> TrajectoryNLP:
        """The same NLP started from ``x_initial`` (physical units, all variables): step
        counts frozen at that start's flight, work counted in the same counters."""
        problem, info, freeze_steps, handover, continuation = self._arguments
        bindings = [replace(b, initial=float(x))
                    for b, x in zip(self.bindings, x_initial, strict=True)]
        return TrajectoryNLP(problem, info, bindings, freeze_steps, handover, continuation,
                             self.counters, self.reserve_kg)

    def coarser_than_sized(self, x: np.ndarray) -> list[str]:
        """Phases whose frozen step count is below SIZING_SLACK of what the mission's own
        sizing gives at ``x`` (physical units): frozen at a start far from ``x``, a phase
        that grew long would be flown in too few steps there."""
        if self._sized is None:
            return []
        sized = propagate_cases([CaseBuilder(self._sized, self.info, self.bindings).case(x)],
                                start=self.handover).steps[0]
        self.counters.trajectories += 1
        frozen = self.problem.phases.steps
        return [self.info.mission.phases[p].name for p in range(len(frozen))
                if frozen[p] > 0 and sized[p] > 0 and frozen[p] < SIZING_SLACK * sized[p]]

    # -- batches ------------------------------------------------------------------------
    def _run(self, xs: np.ndarray, keep_starts: bool = False,
             resume: Resume | None = None) -> BatchResult:
        self.counters.trajectories += xs.shape[0]
        self.counters.batches += 1
        return propagate_cases(self.builder.cases(xs), start=self.handover,
                               keep_starts=keep_starts, resume=resume)

    def _resume(self, xs: np.ndarray, base: np.ndarray) -> Resume | None:
        """How the rows of ``xs`` are flown on from the flight of ``base``: kept from the
        last batch evaluated, or ``xs[0]`` itself; each row from the first phase a
        variable it differs from ``base`` in steers, where that phase may be resumed."""
        kept = self._kept
        row = None if kept is None else next(
            (r for r, x in enumerate(kept[0]) if np.array_equal(x, base)), None)
        if row is not None:
            resume_base: BatchResult | None = kept[1]
        elif np.array_equal(xs[0], base):
            resume_base, row = None, 0
        else:
            return None
        first = self.handover.phase
        phases = []
        for x in xs:
            p = min((self._steers[j] for j in np.flatnonzero(x != base)), default=first)
            phases.append(p if p > first and self._resumable[p] else first)
        return Resume(resume_base, row, phases)

    def evaluate(self, xs: np.ndarray, base: np.ndarray | None = None) -> list[Evaluation]:
        """Fly every row of ``xs`` (physical units, all variables). ``base``: a point flown
        in the last batch evaluated or as ``xs[0]``, from whose flight every row that
        differs from it only in later phases' laws is flown on where the first of those
        phases starts (a forward difference's perturbations): the flight before that
        phase is the base's to the bit, and so is the rest (:func:`resumable_phases`)."""
        batch = self._run(xs, keep_starts=True,
                          resume=None if base is None else self._resume(xs, base))
        self._kept = (xs.copy(), batch)
        earth = self.info.mission.environment.earth
        names, event_names = self.info.phase_names, self.info.event_names
        target, placards_set = self.target, self.placards
        jettison_event, jettison_phase = self._jettison_event, self._jettison_phase
        # The phase records (a tuple of every phase) only where they are read: a
        # phase-jettisoned fairing's heating, a failed flight's margin surrogate.
        phases_always = jettison_event is None and jettison_phase is not None
        out = []
        for k in range(xs.shape[0]):
            status = batch.status(k)
            cut_off = status.cut_off
            phases = batch.phases(k, names) if not cut_off or phases_always else ()
            placards = batch.placards(k)
            y = batch.state[k]
            t_end = float(batch.time_s[k])
            finite = bool(np.all(np.isfinite(y)))
            conditions = orbit_conditions(y[:3], y[3:6], t_end, earth) if finite else {}
            residuals = insertion_residuals(conditions, target) if finite else []
            fairing_heat = math.nan
            if jettison_event is not None:
                fairing_heat = batch.event_records(k, event_names)[jettison_event].heating_W_m2
            elif jettison_phase is not None and ended_in_flight(phases[jettison_phase]):
                fairing_heat = phases[jettison_phase].heating_at_start_W_m2
            residuals += placard_residuals(placards.max_dynamic_pressure_Pa,
                                           placards.max_q_alpha_Pa_rad,
                                           fairing_heat if math.isfinite(fairing_heat) else 0.0,
                                           placards_set)
            margin = self._margin(status, y, finite, conditions, phases, batch.events[k])
            payload = math.nan
            if self.reserve_kg is not None:
                residuals.append(reserve_residual(margin, self.reserve_kg))
                payload = float(xs[k, self.payload_index])
            out.append(Evaluation(status, margin, residuals, conditions, t_end, payload))
        return out

    def margin_of(self, status: Status, y: np.ndarray, conditions: dict[str, float],
                  phases: tuple[PhaseRecord, ...], events: np.ndarray | None = None
                  ) -> float:
        """Propellant margin; for a final stage that ran dry before cutoff, minus the
        propellant it would have needed for the missing speed (rocket equation), which
        joins the inserted branch continuously at zero margin; a large negative number for
        flights that ended before the final phase. Under the continuation, an earlier stage
        that burned on past empty to reach the state event its phase waits for is charged
        the propellant it did not have. ``events``: the flight's event rows (the
        configuration of the last phase)."""
        return self._margin(status, y, bool(np.all(np.isfinite(y))), conditions, phases,
                            events)

    def _margin(self, status: Status, y: np.ndarray, finite: bool,
                conditions: dict[str, float], phases: tuple[PhaseRecord, ...],
                events: np.ndarray | None) -> float:
        """:meth:`margin_of`, told whether ``y`` is finite."""
        first = self.problem.layout.propellant
        left = float(sum(y[first + e] for e in self._final)) if finite else 0.0
        loaded = self._loaded_kg
        left -= self._burned_past_empty(y) if finite else 0.0
        if status.cut_off:  # into an orbit or not: the margin is the propellant left
            return left
        propulsion = self.problem.propulsion
        last = propulsion.inert_mass_kg.shape[0] - 1
        if status == Status.PROPELLANT_DEPLETED and ended_in_flight(phases[last]) and conditions:
            if events is None:
                inert, attached = (float(propulsion.inert_mass_kg[last]),
                                   propulsion.attached[last])
            else:
                inert, attached = phase_configuration(self.problem, last, events)
            mass = inert + sum(y[first + e] for e in np.flatnonzero(attached))
            missing = self._missing_speed(conditions)
            return -mass * math.expm1(max(missing, 0.0) / (G0_MPS2 * self.final_isp_s))
        unflown = sum(not ended_in_flight(record) for record in phases[self.handover.phase:])
        return -loaded * (1.0 + unflown)

    def _burned_past_empty(self, y: np.ndarray) -> float:
        """Propellant the earlier liquid stages burned that they did not have (kg): only
        the continuation burns past empty (1 g of rounding residue is not counted)."""
        if not self.problem.integration.burn_past_depletion:
            return 0.0
        first = self.problem.layout.propellant
        return float(sum(max(0.0, -y[first + e] - PAST_EMPTY_SLACK_KG)
                         for e in self._earlier_liquid))

    def _missing_speed(self, conditions: dict[str, float]) -> float:
        mu = self.info.mission.environment.earth.gravitational_parameter_m3_s2
        integration = self.problem.integration
        if integration.cutoff_on_energy:
            energy_gap = integration.target_energy_J_kg - conditions["specific_energy_J_kg"]
            return energy_gap / conditions["speed_mps"]
        target = integration.target_speed_mps
        if target <= 0:
            target = math.sqrt(mu / conditions["radius_m"])
        return target - conditions["speed_mps"]

    # -- scaled NLP view -----------------------------------------------------------------
    def scaled_start(self) -> np.ndarray:
        """The free variables' start, scaled: where a solve starts."""
        return self.x_initial[self.free] / self.scale[self.free]

    def full_x(self, z: np.ndarray) -> np.ndarray:
        """Physical vector of all variables from the scaled free ones."""
        x = self.x_initial.copy()
        x[self.free] = z * self.scale[self.free]
        return x

    def scaled_values(self, evaluation: Evaluation, margin_scale_kg: float):
        """Objective (minimised), equality and inequality vectors, all O(1)."""
        implied = self.implied
        eq = [r.scaled() for r in evaluation.residuals
              if r.kind == "eq" and r.name not in implied]
        ineq = [r.scaled() for r in evaluation.residuals
                if r.kind == "ineq" and r.name not in implied]
        n_eq = (sum(name not in implied for name in self._insertion_names)
                + (self.reserve_kg is not None))
        if len(eq) != n_eq:  # non-finite end state: push hard but finitely
            eq = [SCALED_CLIP] * n_eq
        eq = soft_clip(np.array([finite_or(v, SCALED_CLIP) for v in eq], dtype=float))
        ineq = soft_clip(np.array([finite_or(v, -SCALED_CLIP) for v in ineq], dtype=float))
        if self.reserve_kg is not None:
            return -evaluation.payload_kg / margin_scale_kg, eq, ineq
        return -evaluation.margin_kg / margin_scale_kg, eq, ineq


NONFINITE_SCALED = 1e12  # what an infinite scaled residual becomes (signed) before the clip


def finite_or(value: float, nan: float) -> float:
    """``value`` made finite as ``np.nan_to_num`` would (``nan`` for NaN, +-1e12 for an
    infinity), on a Python float: the NLP's few residuals are cheaper so than as an
    array (~20 us a call)."""
    if math.isfinite(value):
        return value
    if math.isnan(value):
        return nan
    return NONFINITE_SCALED if value > 0.0 else -NONFINITE_SCALED


RESERVE_RESIDUAL = "propellant_margin_kg"  # the equality of objective payload
RESERVE_TOLERANCE_KG = 1.0  # how far the margin may miss the reserve and count as held


def reserve_residual(margin_kg: float, reserve_kg: float) -> Residual:
    """Objective payload's equality: the propellant margin at insertion held at the reserve
    (a failed flight's margin is its continuous surrogate, see margin_of)."""
    return Residual(RESERVE_RESIDUAL, "eq", margin_kg, reserve_kg, RESERVE_TOLERANCE_KG)


def ended_in_flight(record: PhaseRecord) -> bool:
    """The optimiser's test of a phase reached: it ended after liftoff (a phase never
    reached has a NaN end). Unlike :attr:`PhaseRecord.flown` it counts a phase that began
    and ended at time 0 as not reached, as the margin surrogate always has."""
    return record.end_s > 0.0


def implied_placards(mission: Mission, first_phase: int = 0) -> set[str]:
    """Placards that every trajectory reaching them meets by construction, kept out of the
    NLP (reports still check them): the fairing heating when the fairing is jettisoned by
    an event on heating at or below the placard, or at the end of a flown phase that ends
    on heating at or below it. Its residual is
    then the event locator's (~1e-12 of the bound, derivatives pure noise), and an
    inequality that is always active with a noise gradient g makes SLSQP's linearisation
    c + g d >= 0 cap the step of every variable that moves the event at ~|c / g| ~ 1e-6."""
    bound = mission.placards.max_fairing_heating_W_m2
    event = next((event for event in mission.events
                  if mission.placards.fairing in event.jettison), None)
    if bound is not None and event is not None:
        # An event dropping it when the heating falls to the bound or below meets it.
        threshold = event.when.heating_below_W_m2
        return ({"fairing_heating_W_m2"} if threshold is not None and threshold <= bound
                else set())
    phases = mission.phases
    p = next((p for p, ph in enumerate(phases) if mission.placards.fairing in ph.jettison), None)
    if bound is None or p is None or p - 1 < first_phase:
        return set()
    threshold = phases[p - 1].end.heating_below_W_m2
    return {"fairing_heating_W_m2"} if threshold is not None and threshold <= bound else set()


def insertion_residuals_names(target: InsertionTarget) -> list[str]:
    """Names of the equality constraints a target produces."""
    return target_fields(target, cutoff_field(target))

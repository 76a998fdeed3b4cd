"""The upper stage of a mission: the phases after first-stage (closed-loop) flight.

- The upper-stage NLP re-optimises their steering from the state a flight hands over there
  (`compare` per model, `dispersions --mode retarget` per sample): a re-plan starts from
  the plan's optimum corrected to first order for the sample's hand-over
  (:func:`optimum_sensitivity`), and :func:`replan_by_continuation` walks it there from a
  hand-over whose optimum is known (the plan's) when that does not converge.
- :func:`with_guided_upper_stage` makes them guided (`dispersions --mode guided`, the day's
  first-stage design of :mod:`launchtool.optimize.day_of_launch`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from launchtool.config.files import LoadedMission
from launchtool.config.mission import GuidedSteering, Mission, OptimizerSettings
from launchtool.errors import InputError
from launchtool.optimize.driver import (
    Neighbour,
    OptimizationResult,
    neighbour_at,
    solve_locally,
    worst_violation,
)
from launchtool.optimize.nlp import Counters, Evaluation, TrajectoryNLP
from launchtool.optimize.variables import VariableBinding, bind_variables
from launchtool.simulation.problem import Problem, ProblemInfo
from launchtool.simulation.run import Handover, Trajectory, handover_at


def first_open_phase(mission) -> int:
    """Index of the first phase after first-stage (closed-loop) flight."""
    closed = [phase.closed_loop for phase in mission.phases]
    if not any(closed) or all(closed):
        raise InputError(None, "phases", "the upper-stage re-optimisation needs closed_loop "
                         "first-stage phases followed by open-loop phases")
    return closed.index(False)


@dataclass(frozen=True)
class UpperStageStart:
    """Where an upper stage starts: the hand-over state and the pitch and yaw it starts
    from (radians)."""

    handover: Handover
    pitch_rad: float
    yaw_rad: float

    @classmethod
    def of(cls, trajectory: Trajectory, phase: int, problem: Problem) -> UpperStageStart:
        """Where ``trajectory`` starts ``phase``, in ``problem``'s point-mass layout."""
        return cls(*handover_at(trajectory, phase, problem))

    def parameters(self) -> np.ndarray:
        """The start as one vector: the state, then time, pitch and yaw (what
        :meth:`toward` interpolates)."""
        return np.concatenate([self.handover.state,
                               [self.handover.time_s, self.pitch_rad, self.yaw_rad]])

    def with_parameters(self, parameters: np.ndarray) -> UpperStageStart:
        """This start with :meth:`parameters` ``parameters`` instead (ignition times and
        fired events kept)."""
        n = self.handover.state.size
        return UpperStageStart(replace(self.handover, state=np.array(parameters[:n]),
                                       time_s=float(parameters[n])),
                               float(parameters[n + 1]), float(parameters[n + 2]))

    def toward(self, other: UpperStageStart, fraction: float) -> UpperStageStart:
        """The start a ``fraction`` of the way from this one to ``other``: state, time,
        pitch and yaw interpolated linearly (ignition times and fired events ``other``'s,
        the two starts being the same phase of the same mission)."""
        a, b = self.handover, other.handover
        return UpperStageStart(
            replace(b, state=a.state + fraction * (b.state - a.state),
                    time_s=a.time_s + fraction * (b.time_s - a.time_s)),
            self.pitch_rad + fraction * (other.pitch_rad - self.pitch_rad),
            self.yaw_rad + fraction * (other.yaw_rad - self.yaw_rad))


def upper_stage_nlp(problem: Problem, info: ProblemInfo, trajectory: Trajectory, phase: int,
                    current: dict[str, float]) -> tuple[TrajectoryNLP, list[VariableBinding]]:
    """The NLP over the variables of phases from ``phase`` on, flown in ``problem`` (a
    point-mass model) from where ``trajectory`` starts that phase, each variable started
    from ``current`` (by target path; the mission's value where absent)."""
    return upper_stage_nlp_from(problem, info, UpperStageStart.of(trajectory, phase, problem),
                                phase, current)


def upper_stage_nlp_from(problem: Problem, info: ProblemInfo, start: UpperStageStart,
                         phase: int, current: dict[str, float],
                         counters: Counters | None = None, x: np.ndarray | None = None
                         ) -> tuple[TrajectoryNLP, list[VariableBinding]]:
    """:func:`upper_stage_nlp` from a given start (``counters``: where its work is
    counted); ``x`` (every variable, physical units), when given, is where the variables
    start instead of ``current``, each held within its bounds."""
    handover = start.handover
    problem = problem._replace(steering=problem.steering._replace(theta0_rad=start.pitch_rad,
                                                                  psi0_rad=start.yaw_rad))
    bindings = [b for b in bind_variables(info.mission, problem, info, from_current=True)
                if b.kind != "azimuth" and b.phase >= phase]
    if not bindings:
        raise InputError(str(info.mission_path), "optimization.variables",
                         "the upper stage is re-optimised, but no variable steers a phase "
                         "after first-stage flight")
    bindings = [VariableBinding(b.variable, b.binding, current.get(b.binding.path, b.initial))
                for b in bindings]
    if x is not None:
        bindings = [replace(b, initial=float(np.clip(value, b.variable.lower, b.variable.upper)))
                    for b, value in zip(bindings, np.asarray(x, dtype=float), strict=True)]
    return TrajectoryNLP(problem, info, bindings, handover=handover,
                         counters=counters), bindings


CONTINUATION_FIRST_STEP = 0.25  # of the way from the known start to the sample's
CONTINUATION_SOLVES = 8  # local solves of one continuation, at most
# Tolerances: a continuation's restoration stops once every condition is met this closely;
# SLSQP converges from there (the least squares' own end costs ~15 flights more a solve).
RESTORED_WITHIN = 1e-2
#: The residual name of every placard (simulation.targets.placard_residuals).
PLACARD_NAMES = frozenset({"max_dynamic_pressure_Pa", "max_q_alpha_Pa_rad",
                           "fairing_heating_W_m2"})


@dataclass
class Replan:
    """A re-plan reached by :func:`replan_by_continuation`: its last local solve, how far
    along the way it got (1: at the sample's own start) and whether it held the placards
    (False: it meets the target only with them left out of the NLP)."""

    result: OptimizationResult
    fraction: float
    iterations: int  # of every local solve it took
    placards_held: bool = True


def feasible(result: OptimizationResult, placards: bool = True) -> bool:
    """A converged solve that cuts off (in orbit or not) with every target condition and
    (``placards``) every placard within tolerance; its margin may be negative (past an
    empty tank)."""
    return result.success and on_target(result.evaluation, placards)


def target_miss(evaluation: Evaluation) -> float:
    """The worst target condition's miss, in tolerances (0: none)."""
    return max((abs(r.error) / r.tolerance for r in evaluation.residuals if r.kind == "eq"),
               default=0.0)


def on_target(evaluation: Evaluation, placards: bool = True) -> bool:
    """A flight that cuts off (in orbit or not) with every target condition and
    (``placards``) every placard within tolerance."""
    if not evaluation.status.cut_off:
        return False
    if placards:
        return worst_violation(evaluation) <= 1.0
    return all(abs(r.error) <= r.tolerance for r in evaluation.residuals if r.kind == "eq")


def replan_by_continuation(problem: Problem, info: ProblemInfo, phase: int,
                           known: UpperStageStart, x_known: np.ndarray,
                           target: UpperStageStart, settings: OptimizerSettings,
                           counters: Counters) -> Replan | None:
    """The upper stage re-planned from ``target`` by continuation from ``known``, a start
    whose optimum ``x_known`` (every variable, physical units) is known: each local solve
    (restored first when far off) starts from the last converged one, its start a step
    further toward ``target``; the step doubles after a converged solve and halves after a
    failed one, for at most CONTINUATION_SOLVES solves. A step back to a fraction short of
    the target's that failed before takes its slot as failed again without being solved
    (why: the note in the loop).

    A warm start from far off (an upper stage handed over low, that dives back into the
    air and cuts off in it or impacts, or lofted) lies where the margin and the insertion
    conditions jump from one flight to the next; the optimum moves smoothly with the
    hand-over instead. At the first failed step of a path whose optima keep propellant, and
    when the last steps fail, the target is solved for with the placards left out of the
    NLP, from the last optimum: a re-plan that meets the target only beyond a placard (an
    upper stage that must climb out of the air at a large angle of attack) is reported as
    such (``placards_held`` False), not as unconverged; the first such solve ends the walk
    when it converges beyond a placard with propellant left (else the walk goes on). None:
    neither a step nor the last relaxed solve converged."""
    x = np.asarray(x_known, dtype=float)
    fraction, step, last, iterations = 0.0, CONTINUATION_FIRST_STEP, None, 0
    solved = [(0.0, x)]  # (fraction, optimum) of the known start and every converged solve
    failed: set[float] = set()  # fractions short of 1 whose solve failed
    relaxed: tuple[np.ndarray, OptimizationResult] | None = None  # (from, its solve)

    def solve_relaxed() -> OptimizationResult:
        """The target without the placards, from the last optimum (one solve per point:
        a solve is deterministic)."""
        nonlocal relaxed, iterations
        if relaxed is None or relaxed[0] is not x:
            relaxed = (x, solve_from(problem, info, target, phase, x, settings, counters,
                                     without=PLACARD_NAMES))
            iterations += relaxed[1].iterations
        return relaxed[1]

    for _ in range(CONTINUATION_SOLVES):
        trial = min(1.0, fraction + step)
        if trial in failed:
            # Not solved again from the later (different) first guess a step back brings:
            # on the first 200 samples of seeds 0 and 7 each of the 22 such re-solves
            # failed again, 16 at the point (within 0.01 kg) an earlier one stopped at
            # (SLSQP's line search stalled beside the q-alpha placard), 6-140 flights each.
            # The sample's own fraction (1) is re-solved: one such re-solve converged
            # (seed 7's sample 47, to its best optimum).
            step *= 0.5
            continue
        result = solve_from(problem, info, known.toward(target, trial), phase,
                             predicted(solved, trial, x), settings, counters)
        iterations += result.iterations
        if feasible(result):
            fraction, x, last = trial, result.x, result
            solved.append((fraction, x))
            if fraction >= 1.0:
                return Replan(result, 1.0, iterations)
            step = min(2.0 * step, 1.0 - fraction)
            continue
        if trial < 1.0:
            failed.add(trial)
        step *= 0.5
        if relaxed is None and (last is None or last.evaluation.margin_kg >= 0.0):
            # The first failed step on a path that keeps propellant: a sample that meets
            # the target only beyond a placard is named so here, not after the halved
            # steps that fail beside the placard too (280-460 flights a sample of seed 0's
            # tail). Of the 2000 samples of seed 0 (BLAS on its own threads) every walk
            # with a failed step ended in the relaxed solve but one: sample 320, depleted,
            # whose path's optima keep no propellant from three quarters of the way on,
            # reached the target within the placards at its third try at the sample's own
            # start. A relaxed re-plan that keeps no propellant walks on too (the walk may
            # find more), and so does one whose flight holds the placards: it may be where
            # SLSQP stopped short (seed 7's sample 47 at 5648.2 kg; the walk reaches 6153.4
            # kg at the sample's own start).
            early = solve_relaxed()
            if (feasible(early, placards=False) and early.evaluation.margin_kg >= 0.0
                    and worst_violation(early.evaluation) > 1.0):
                return Replan(early, 1.0, iterations, placards_held=False)
    end = solve_relaxed()
    if feasible(end, placards=False):
        # Its flight may meet the placards after all (then it is the full problem's
        # optimum too: a relaxation's optimum that is feasible).
        return Replan(end, 1.0, iterations,
                      placards_held=worst_violation(end.evaluation) <= 1.0)
    return None if last is None else Replan(last, fraction, iterations)


# The steps of the hand-over by which the optimum's sensitivity is differenced: large
# enough that the optimum moves well beyond the solves' tolerance (~1e-6 scaled), small
# beside the samples' spread (their hand-overs differ by km and tens of m/s).
SENSITIVITY_POSITION_STEP_M = 1000.0
SENSITIVITY_VELOCITY_STEP_MPS = 10.0
SENSITIVITY_PROPELLANT_STEP_KG = 500.0  # of an element with more than twice this left
SENSITIVITY_TIME_STEP_S = 1.0
SENSITIVITY_ANGLE_STEP_RAD = 0.01


@dataclass(frozen=True)
class OptimumSensitivity:
    """The upper stage's optimum at a known start and its first-order change with the
    start: ``x`` (every variable, physical units) at the start of :meth:`parameters`
    ``parameters``, ``jacobian`` d x / d parameters (a column of zeros: a parameter not
    differenced, or whose perturbed solve did not converge)."""

    parameters: np.ndarray
    x: np.ndarray
    jacobian: np.ndarray
    # The optimum's metric and Jacobian (driver.neighbour_at): what a sample's first solve
    # takes its steps by. None: not computed.
    neighbour: Neighbour | None = None

    def predicted(self, start: UpperStageStart) -> np.ndarray:
        """The optimum predicted at ``start``: ``x`` corrected to first order."""
        return self.x + self.jacobian @ (start.parameters() - self.parameters)


def optimum_sensitivity(problem: Problem, info: ProblemInfo, phase: int,
                        known: UpperStageStart, settings: OptimizerSettings,
                        counters: Counters | None = None) -> OptimumSensitivity | None:
    """The optimum at ``known`` (solved from the mission's values) and its sensitivity to
    the start, by forward differences of solves at starts stepped in one parameter each
    (position, velocity, the propellant of elements with some left, time, pitch and yaw),
    each from that optimum. About 250 flights on the sample mission, once per run: a
    sample's re-plan started at the prediction converges where a warm start from the
    plan's values fails or impacts (docs/dispersions.md). None: the optimum at ``known``
    did not converge."""
    counters = counters or Counters()
    nlp, _ = upper_stage_nlp_from(problem, info, known, phase, {}, counters)
    optimum = solve_from(problem, info, known, phase, nlp.x_initial, settings, counters)
    if not feasible(optimum):
        return None
    origin = known.parameters()
    layout = problem.layout
    n = known.handover.state.size
    steps = np.zeros(origin.size)
    steps[0:3], steps[3:6] = SENSITIVITY_POSITION_STEP_M, SENSITIVITY_VELOCITY_STEP_MPS
    propellant = slice(layout.propellant, layout.propellant + layout.n_elements)
    steps[propellant] = np.where(origin[propellant] > 2.0 * SENSITIVITY_PROPELLANT_STEP_KG,
                                 SENSITIVITY_PROPELLANT_STEP_KG, 0.0)
    steps[n], steps[n + 1:n + 3] = SENSITIVITY_TIME_STEP_S, SENSITIVITY_ANGLE_STEP_RAD
    jacobian = np.zeros((optimum.x.size, origin.size))
    for j in np.flatnonzero(steps):
        stepped = origin.copy()
        stepped[j] += steps[j]
        moved = solve_from(problem, info, known.with_parameters(stepped), phase, optimum.x,
                           settings, counters)
        if feasible(moved):
            jacobian[:, j] = (moved.x - optimum.x) / steps[j]
    at_optimum, _ = upper_stage_nlp_from(problem, info, known, phase, {}, counters,
                                         x=optimum.x)
    return OptimumSensitivity(origin, optimum.x, jacobian,
                              neighbour_at(at_optimum, settings))


def predicted(solved: list[tuple[float, np.ndarray]], fraction: float, x: np.ndarray
              ) -> np.ndarray:
    """Where a continuation's solve at ``fraction`` starts: the optimum extrapolated along
    the secant of the last two converged points of the path (the known start's optimum
    among them), else ``x``, the last optimum. The path of optima is smooth in the
    hand-over; the known start's optimum is the plan vehicle's, not quite the sample's,
    so the first secant is rougher than the later ones (the solves converge from either:
    this saves a few per cent of their flights)."""
    if len(solved) < 2:
        return x
    (f_a, x_a), (f_b, x_b) = solved[-2:]
    return x_b + (x_b - x_a) * ((fraction - f_b) / (f_b - f_a))


def solve_from(problem: Problem, info: ProblemInfo, start: UpperStageStart, phase: int,
               x: np.ndarray, settings: OptimizerSettings, counters: Counters,
               without: frozenset[str] = frozenset(), first_order: bool = False,
               neighbour: Neighbour | None = None) -> OptimizationResult:
    """One local solve of the upper stage from ``start``, its variables started at ``x``
    (held within their bounds), with the constraints named in ``without`` left out of the
    NLP (reports still see them); ``first_order``: with the optimum's first-order
    optimality; ``neighbour``: a neighbouring optimum's metric and Jacobian, which its steps
    take (``solve_locally``)."""
    # Built at x directly: its step counts are frozen at x's flight, the one flight it
    # makes before the solve (not also at the mission's values, to be restarted from x).
    nlp, _ = upper_stage_nlp_from(problem, info, start, phase, {}, counters, x=x)
    nlp.implied |= set(without)
    return solve_locally(nlp, settings, restore=True,
                         restore_within=RESTORED_WITHIN, first_order=first_order,
                         neighbour=neighbour)


# First-order optimality (scaled, ``kkt_residual``) beyond which a converged solve stopped
# short: SLSQP's first iterations, on its identity Hessian, take steps of the gradient's
# size, and where the margin is flat along a variable (~3e-4 scaled) the objective changes
# by less than its tolerance and the solve ends there. On seeds 0 and 7 (200 samples each)
# every converged re-plan at its optimum was within 1.2e-5; seed 7's sample 47 stopped at
# 3.6e-4, 505 kg short of its optimum.
STOPPED_SHORT_ABOVE = 1e-4


def stopped_short(result: OptimizationResult) -> bool:
    """A converged solve whose first-order optimality (NaN: not computed) says it stopped
    short of the optimum (STOPPED_SHORT_ABOVE)."""
    return result.success and result.optimality > STOPPED_SHORT_ABOVE


def with_guided_upper_stage(loaded: LoadedMission) -> LoadedMission:
    """The mission with every phase after first-stage (closed-loop) flight guided (the
    default cycle and freeze), unless it guides already."""
    mission = loaded.mission
    if any(phase.steering.law == "guided" for phase in mission.phases):
        return loaded
    if not mission.phases[-1].end.insertion:
        raise InputError(str(loaded.mission_path), f"phases[{len(mission.phases) - 1}].end",
                         "a guided upper stage steers to the insertion: the last phase must "
                         "end at insertion")
    first = first_open_phase(mission)
    phases = [phase if p < first else phase.model_copy(
        update={"steering": GuidedSteering(law="guided"), "steps": None})
        for p, phase in enumerate(mission.phases)]
    return replace(loaded, mission=Mission.model_validate(
        {**mission.model_dump(), "phases": [p.model_dump() for p in phases]}))

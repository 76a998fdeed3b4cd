"""NLP driver on scipy.optimize, with batched finite-difference gradients."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

import launchtool.interruption as interruption
from launchtool.config.mission import OptimizerSettings
from launchtool.optimize.nlp import Evaluation, TrajectoryNLP

if TYPE_CHECKING:
    # scipy.optimize is imported by the solves that run it: a dispersion worker whose
    # procedure may re-plan imports this module, and most never solve (~0.2-0.3 s a process).
    from scipy.optimize import Bounds


@dataclass
class OptimizationResult:
    """What the NLP found (physical units) and how it got there."""

    x: np.ndarray
    success: bool
    message: str
    iterations: int
    trajectories: int
    wall_s: float
    evaluation: Evaluation
    initial: Evaluation
    optimality: float = math.nan  # first-order optimality at x (scaled units, see kkt_residual)
    active: list[str] | None = None  # constraints and bounds active at x
    starts: list[dict] | None = None  # every local solve of a multi-start (see optimize)
    # Stopped by a signal: x is the last iterate (in a multi-start, the best converged
    # solve's optimum when one converged before the signal).
    interrupted: bool = False


ProgressCallback = Callable[[int, float, float], None]


def _same(z: np.ndarray, kept: np.ndarray | None) -> bool:
    """``z`` is the point kept (``np.array_equal`` of two scaled points, without its ~4 us
    of argument handling: the solvers ask about a point a dozen times an iteration)."""
    return kept is not None and z.shape == kept.shape and bool((z == kept).all())


class _Cache:
    """Values and derivatives at the last point asked for, computed in one batch."""

    def __init__(self, nlp: TrajectoryNLP, settings: OptimizerSettings):
        self.nlp = nlp
        self.settings = settings
        self.z: np.ndarray | None = None
        self.values = None
        self.evaluation: Evaluation | None = None
        self.z_grad: np.ndarray | None = None
        self.grads = None

    def _scaled(self, evaluation: Evaluation):
        return self.nlp.scaled_values(evaluation, self.settings.margin_scale_kg)

    def at(self, z: np.ndarray):
        if not _same(z, self.z):
            evaluation = self.nlp.evaluate(self.nlp.full_x(z)[None])[0]
            self.z, self.evaluation, self.values = z.copy(), evaluation, self._scaled(evaluation)
        return self.values

    def gradients(self, z: np.ndarray):
        if _same(z, self.z_grad):
            return self.grads
        interruption.check()  # a signal stops the solve at an iteration boundary
        nlp = self.nlp
        free = nlp.free
        hi = nlp.upper[free] / nlp.scale[free]
        steps = self.settings.finite_difference_step * np.maximum(1.0, np.abs(z))
        steps = np.where(z + steps > hi, -steps, steps)  # stay inside the bounds
        zs = np.repeat(z[None], len(z) + 1, axis=0)
        zs[1:] += np.diag(steps)
        # The point itself is flown with its perturbations unless it was just flown (the
        # solvers ask for the values at a point, then its derivatives): a flight is
        # deterministic, so the one kept is the one the batch would fly.
        first = 1 if _same(z, self.z) else 0
        rows = zs[first:]
        # Each perturbation flown on from the point's flight where the phase its variable
        # steers starts (the same flight to the bit: TrajectoryNLP.evaluate).
        evaluations = nlp.evaluate(np.array([nlp.full_x(row) for row in rows]),
                                   base=nlp.full_x(z)) if len(rows) else []
        if not first:
            self.z, self.evaluation, self.values = (z.copy(), evaluations[0],
                                                    self._scaled(evaluations[0]))
        base = self.values
        perturbed = [self._scaled(e) for e in evaluations[1 - first:]]
        grads = []
        for part in range(3):
            columns = [(np.asarray(values[part]) - np.asarray(base[part])) / h
                       for values, h in zip(perturbed, steps, strict=True)]
            grads.append(np.array(columns).T if columns else np.zeros((0, len(z))))
        self.z_grad, self.grads = z.copy(), grads
        return grads


def optimize(nlp: TrajectoryNLP, settings: OptimizerSettings,
             progress: ProgressCallback | None = None,
             log: Callable[[str], None] | None = None) -> OptimizationResult:
    """Maximise the propellant margin subject to the target and placards: one local solve
    from the mission's values, then, with ``settings.starts`` > 1, further local solves from
    the best points of a scan of the bounds (``scan_starts``). The result is the best
    converged optimum (the first solve's when none converges); every solve is listed in
    ``OptimizationResult.starts``."""
    begin = time.perf_counter()
    result = _solve_resized(nlp, settings, progress, log)
    solves = [("mission values", result)]
    if settings.starts > 1 and not result.interrupted:
        for label, x0 in scan_starts(nlp, settings, settings.starts - 1):
            if log is not None:
                log(f"local solve from {label}")
            solves.append((label, _solve_resized(nlp.restarted(x0), settings, progress, log)))
            if solves[-1][1].interrupted:
                break
        converged = [(k, r) for k, (_, r) in enumerate(solves) if _feasible_optimum(r)]
        if solves[-1][1].interrupted:
            # Stopped: the best converged solve so far, else the interrupted one; either
            # way the run is reported as interrupted.
            result = max((r for _, r in converged), default=solves[-1][1],
                         key=lambda r: objective_kg(r.evaluation))
            result.interrupted = True
        elif converged:
            # Best margin; on a tie (within the report's 0.1 kg) the earlier solve.
            best = max(objective_kg(r.evaluation) for _, r in converged)
            result = next(r for _, r in converged if objective_kg(r.evaluation) >= best - 0.05)
    result.starts = [
        {"start": label, "converged": _feasible_optimum(r), "status": r.evaluation.status,
         # Negative: insertion only by burning past an empty tank (NLP continuation).
         "margin_kg": r.evaluation.margin_kg if r.evaluation.status.cut_off else None,
         "iterations": r.iterations, "first_order_optimality": r.optimality,
         "message": r.message, "x": [float(v) for v in r.x],
         **({"payload_kg": r.evaluation.payload_kg} if nlp.reserve_kg is not None else {})}
        for label, r in solves]
    result.initial = solves[0][1].initial
    result.iterations = sum(r.iterations for _, r in solves)
    result.trajectories = nlp.counters.trajectories
    result.wall_s = time.perf_counter() - begin
    return result


def objective_kg(evaluation: Evaluation) -> float:
    """What the solve maximised: the payload under objective payload, else the margin."""
    return evaluation.margin_kg if math.isnan(evaluation.payload_kg) else evaluation.payload_kg


RESIZE_PASSES = 3  # re-solves with step counts re-frozen at the last optimum, at most


def _solve_resized(nlp: TrajectoryNLP, settings: OptimizerSettings,
                   progress: ProgressCallback | None, log: Callable[[str], None] | None
                   ) -> OptimizationResult:
    """A local solve (restored first if far off), repeated from its end point with the step
    counts frozen there while any phase flew coarser than the mission's sizing asks: from a
    far start the frozen steps are those of a very different flight."""
    result = solve_locally(nlp, settings, progress, restore=True)
    iterations = result.iterations
    for _ in range(RESIZE_PASSES):
        if result.interrupted or not result.success:
            break
        coarse = nlp.coarser_than_sized(result.x)
        if not coarse:
            break
        if log is not None:
            log(f"re-solving with steps sized at this point ({', '.join(coarse)} too coarse)")
        nlp = nlp.restarted(result.x)
        result = solve_locally(nlp, settings, progress, restore=True)
        iterations += result.iterations
    result.iterations = iterations
    return result


def _feasible_optimum(result: OptimizationResult) -> bool:
    """A converged solve whose optimum is a flight: cut off on target with propellant left
    (on a target that is an orbit, inserted; a suborbital target is met as asked)."""
    return (result.success and result.evaluation.status.cut_off
            and result.evaluation.margin_kg >= 0.0 and worst_violation(result.evaluation) <= 1.0)


def scan_starts(nlp: TrajectoryNLP, settings: OptimizerSettings, count: int
                ) -> list[tuple[str, np.ndarray]]:
    """The ``count`` best of ``settings.scan_samples`` scrambled-Sobol points (seed
    ``settings.scan_seed``) spread over the free variables' bounds: flights that reach the
    cutoff (into an orbit or not), ranked by their worst constraint violation (fixed
    variables keep the mission's values). Deterministic: the same points on every machine."""
    from scipy.stats import qmc

    free = nlp.free
    unit = qmc.Sobol(len(free), scramble=True, seed=settings.scan_seed).random(
        settings.scan_samples)
    xs = np.repeat(nlp.x_initial[None], settings.scan_samples, axis=0)
    xs[:, free] = nlp.lower[free] + unit * (nlp.upper[free] - nlp.lower[free])
    evaluations = nlp.evaluate(xs)
    rank = [(worst_violation(e), k) for k, e in enumerate(evaluations)
            if e.status.cut_off and math.isfinite(worst_violation(e))]
    return [(f"scan point {k} ({violation:.3g} tolerances off)", xs[k])
            for violation, k in sorted(rank)[:count]]


RESTORE_ABOVE = 1.0  # tolerances: a start missing the target by more is restored first
RESTORE_EVALUATIONS = 60  # Jacobians of the restoration's least squares, at most


class _RestoredError(Exception):
    """Raised from the restoration's residuals at a point within ``within`` of every
    condition it restores: the least squares stops there."""

    def __init__(self, z: np.ndarray):
        super().__init__("restored")
        self.z = z


def restore_feasibility(cache: _Cache, z0: np.ndarray, bounds: Bounds,
                        iterate: Callable[[np.ndarray], None] | None = None,
                        within: float | None = None) -> np.ndarray:
    """A point near ``z0`` that meets the target and placards, or comes closest: bounded
    least squares (trust-region reflective) on the scaled equality residuals and the
    violated part of the inequalities, the margin ignored. SLSQP started far off trades
    margin against violation in its merit function and can stall; this first walks onto
    (or toward) the constraint surface. ``iterate`` is told each point the least squares
    accepts (what an interrupted restoration keeps). ``within`` (tolerances): stop at the
    first point that misses no condition by more, for SLSQP to converge from (None: the
    least squares runs to its own end, which near a root spends its last flights on
    rejected steps that cannot lower a cost of ~1e-20)."""
    from scipy.optimize import least_squares

    def violations(z: np.ndarray, placards: bool) -> np.ndarray:
        _, eq, ineq = cache.at(z)
        missed = np.concatenate([eq, np.minimum(ineq, 0.0) * placards])
        if within is not None and np.all(np.abs(missed) <= within):
            raise _RestoredError(z.copy())
        return missed

    def jacobian(z: np.ndarray, placards: bool) -> np.ndarray:
        _, jac_eq, jac_ineq = cache.gradients(z)
        if iterate is not None:
            iterate(z.copy())  # trf takes a Jacobian at its start and at each accepted step
        _, _, ineq = cache.at(z)
        return np.vstack([jac_eq, jac_ineq * ((np.asarray(ineq) < 0.0) * placards)[:, None]])

    # The target first, then target and placards: a start that does not reach orbit has
    # placard values of its fall (a dive through the atmosphere gives q-alpha of 1e5 Pa rad),
    # whose gradients pull away from the ascent that meets the target.
    z = z0
    for placards in ((False, True) if len(cache.at(z0)[1]) else (True,)):
        try:
            z = least_squares(violations, z, jac=jacobian, bounds=(bounds.lb, bounds.ub),
                              method="trf", x_scale="jac", max_nfev=RESTORE_EVALUATIONS,
                              args=(placards,)).x
        except _RestoredError as restored:
            # What this pass restores is met: done if the placards are too, else the
            # placards' pass goes on from here (the target-only pass run on to a cost of
            # ~1e-20 beside a violated placard was ~60 flights a solve the placards' pass
            # then moved away from).
            z = restored.z
            if placards or np.all(np.asarray(cache.at(z)[2]) >= -within):
                return z
    return z


def closest_to_feasible(nlp: TrajectoryNLP, settings: OptimizerSettings, x: np.ndarray
                        ) -> tuple[np.ndarray, Evaluation]:
    """Where :func:`restore_feasibility` goes from ``x`` (physical units, all variables): a
    point that meets the target and placards, or the closest it comes, with its flight."""
    from scipy.optimize import Bounds

    cache = _Cache(nlp, settings)
    free = nlp.free
    bounds = Bounds(nlp.lower[free] / nlp.scale[free], nlp.upper[free] / nlp.scale[free])
    z = restore_feasibility(cache, x[free] / nlp.scale[free], bounds)
    cache.at(z)
    assert cache.evaluation is not None
    return nlp.full_x(z), cache.evaluation


def solve_locally(nlp: TrajectoryNLP, settings: OptimizerSettings,
                  progress: ProgressCallback | None = None,
                  restore: bool = False, restore_within: float | None = None,
                  initial: Evaluation | None = None, first_order: bool = True,
                  neighbour: Neighbour | None = None) -> OptimizationResult:
    """One local optimisation from the NLP's start: maximise the propellant margin subject
    to the target and placards. With ``restore``, a start that misses the target by more
    than RESTORE_ABOVE tolerances is first brought toward it (``restore_feasibility``, to
    within ``restore_within`` tolerances when given). ``initial``: the start's flight
    (``nlp.evaluate`` of ``nlp.full_x(nlp.scaled_start())``) when the caller has flown it
    already (it is not flown again). ``first_order`` False leaves the optimum's
    first-order optimality and active set out (NaN and None): a re-plan reads neither,
    and where the solve stopped off its last gradient they cost a gradient's flights.
    ``neighbour`` (SLSQP only): what a neighbouring optimum knows (:func:`neighbour_at`):
    a start farther than METRIC_START_WITHIN tolerances from any condition is first
    brought within METRIC_RESTORED_WITHIN by secant steps on the neighbour's Jacobian (the
    solve is given up, unsuccessful, when they do not get it within METRIC_START_WITHIN),
    and SLSQP then runs in the coordinates in which the neighbour's metric is the
    identity, the Hessian its BFGS starts from: it takes near-Newton steps toward the
    constraints and the optimum together from its first iteration, and is given up when
    an iterate strays beyond METRIC_START_WITHIN tolerances again."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    start = time.perf_counter()
    cache = _Cache(nlp, settings)
    free = nlp.free
    z0 = nlp.scaled_start()
    bounds = Bounds(nlp.lower[free] / nlp.scale[free], nlp.upper[free] / nlp.scale[free])
    if initial is not None:
        cache.z, cache.evaluation, cache.values = z0.copy(), initial, cache._scaled(initial)
    cache.at(z0)
    initial = cache.evaluation
    assert initial is not None
    last = [z0]  # the latest iterate: what an interrupted solve keeps
    violations: list[float] = []  # worst violation of every iteration

    def keep(z: np.ndarray) -> None:
        last[0] = z

    if settings.method != "SLSQP":
        neighbour = None
    metric = None if neighbour is None else neighbour.metric
    try:
        if neighbour is not None and worst_violation(initial) > METRIC_START_WITHIN:
            # Far off: brought into the metric's reach in a few flights (a start that
            # needs more is a hard one, for the caller's other solves).
            z0 = _secant_restoration(cache, z0, bounds, neighbour.equality_jacobian)
            keep(z0)
            cache.at(z0)
            if worst_violation(cache.evaluation) > METRIC_START_WITHIN:
                return _unrestored_result(nlp, cache, z0, start, initial)
        elif restore and neighbour is None and worst_violation(initial) > RESTORE_ABOVE:
            z0 = restore_feasibility(cache, z0, bounds, keep, restore_within)
            keep(z0)
        n_eq = len(cache.values[1])
        n_ineq = len(cache.values[2])
        iteration = [0]

        def objective(z: np.ndarray) -> float:
            return float(cache.at(z)[0])

        def objective_grad(z: np.ndarray) -> np.ndarray:
            return cache.gradients(z)[0].reshape(-1)

        def report(z: np.ndarray, *_: object) -> None:
            keep(z.copy())
            iteration[0] += 1
            _, eq, ineq = cache.at(z)
            evaluation = cache.evaluation
            assert evaluation is not None
            worst = worst_violation(evaluation)
            nlp.counters.history.append((iteration[0], evaluation.margin_kg, worst))
            if progress is not None:
                # A failed flight's margin is a surrogate, not a margin: shown as n/a.
                shown = objective_kg(evaluation) if evaluation.status.cut_off else math.nan
                progress(iteration[0], shown, worst)
            violations.append(worst)
            # In a metric, an iterate beyond its reach has left the start's neighbourhood
            # (trading the target for margin): given up, for the caller's other solves.
            if stalled(violations) or (metric is not None and worst > METRIC_START_WITHIN):
                raise _InfeasibleError(z.copy(), iteration[0])

        constraints: list[object] = []
        if metric is not None:
            result = _slsqp_in_metric(cache, z0, bounds, metric, settings, n_eq, n_ineq,
                                      objective, objective_grad, report)
        elif settings.method == "SLSQP":
            if n_eq:
                constraints.append({"type": "eq", "fun": lambda z: cache.at(z)[1],
                                    "jac": lambda z: cache.gradients(z)[1]})
            if n_ineq:
                constraints.append({"type": "ineq", "fun": lambda z: cache.at(z)[2],
                                    "jac": lambda z: cache.gradients(z)[2]})
            result = minimize(objective, z0, jac=objective_grad, method="SLSQP",
                              bounds=bounds, constraints=constraints, callback=report,
                              options={"maxiter": settings.max_iterations,
                                       "ftol": settings.tolerance})
        else:
            if n_eq:
                constraints.append(NonlinearConstraint(lambda z: cache.at(z)[1], 0.0, 0.0,
                                                       jac=lambda z: cache.gradients(z)[1]))
            if n_ineq:
                constraints.append(NonlinearConstraint(lambda z: cache.at(z)[2], 0.0, np.inf,
                                                       jac=lambda z: cache.gradients(z)[2]))
            result = minimize(objective, z0, jac=objective_grad, method="trust-constr",
                              bounds=bounds, constraints=constraints, callback=report,
                              options={"maxiter": settings.max_iterations,
                                       "gtol": settings.tolerance, "xtol": settings.tolerance})
        iterations = int(result.nit)
    except _InfeasibleError as stop:  # raised by ``report`` under either method
        return _infeasible_result(nlp, cache, stop, bounds, start, initial)
    except interruption.SignalStopError as stop:
        cache.at(last[0])
        assert cache.evaluation is not None
        return OptimizationResult(
            x=nlp.full_x(last[0]), success=False,
            message=f"interrupted ({stop}) after {len(violations)} iterations; the last "
            "iterate is kept", iterations=len(violations),
            trajectories=nlp.counters.trajectories, wall_s=time.perf_counter() - start,
            evaluation=cache.evaluation, initial=initial, interrupted=True)
    optimality, active = (kkt_residual(cache, result.x, bounds) if first_order
                          else (math.nan, None))
    message = str(result.message)
    if not result.success:
        message = explain(message, insensitive_constraints(cache, result.x))
    cache.at(result.x)
    final = cache.evaluation
    assert final is not None
    return OptimizationResult(
        x=nlp.full_x(result.x), success=bool(result.success), message=message,
        iterations=iterations, trajectories=nlp.counters.trajectories,
        wall_s=time.perf_counter() - start, evaluation=final, initial=initial,
        optimality=optimality, active=active,
    )


def _slsqp_in_metric(cache: _Cache, z0: np.ndarray, bounds: Bounds, metric: np.ndarray,
                     settings: OptimizerSettings, n_eq: int, n_ineq: int,
                     objective: Callable[[np.ndarray], float],
                     objective_grad: Callable[[np.ndarray], np.ndarray],
                     report: Callable[[np.ndarray], None]):
    """SLSQP in the coordinates ``w`` of ``z = z0 + T w``, T = V diag(1/sqrt(eig)) from the
    eigenvectors V of ``metric``: there the metric is the identity, SLSQP's first Hessian.
    The bounds of z become linear inequalities in w (no flight); every flight is still
    made at z (held within its bounds) and its finite differences taken along z's axes.
    The result's ``x`` is z."""
    from scipy.optimize import minimize

    eigenvalues, vectors = np.linalg.eigh(0.5 * (metric + metric.T))
    frame = vectors / np.sqrt(eigenvalues)
    lower, upper = bounds.lb, bounds.ub

    def to_z(w: np.ndarray) -> np.ndarray:
        return np.clip(z0 + frame @ w, lower, upper)

    constraints: list[object] = [
        {"type": "ineq", "fun": lambda w: np.concatenate([to_z(w) - lower, upper - to_z(w)]),
         "jac": lambda w: np.vstack([frame, -frame])}]
    if n_eq:
        constraints.append({"type": "eq", "fun": lambda w: cache.at(to_z(w))[1],
                            "jac": lambda w: cache.gradients(to_z(w))[1] @ frame})
    if n_ineq:
        constraints.append({"type": "ineq", "fun": lambda w: cache.at(to_z(w))[2],
                            "jac": lambda w: cache.gradients(to_z(w))[2] @ frame})
    result = minimize(lambda w: objective(to_z(w)), np.zeros(z0.size),
                      jac=lambda w: frame.T @ objective_grad(to_z(w)), method="SLSQP",
                      constraints=constraints, callback=lambda w, *_: report(to_z(w)),
                      options={"maxiter": settings.max_iterations, "ftol": settings.tolerance})
    result.x = to_z(result.x)
    return result


# Tolerances: a start missing no condition by more is solved in the metric given at once; a
# farther one is first brought within METRIC_RESTORED_WITHIN by secant steps (from starts
# 700-1000 tolerances off, the metric's own first steps left the ascent: the linearised
# constraints are far from the flight's there), and a solve whose iterate strays beyond
# METRIC_START_WITHIN again is given up. On the sample mission's retarget (seed 0) starts
# within it converged in ~20 flights against ~30 restored by the least squares first.
METRIC_START_WITHIN = 100.0
METRIC_RESTORED_WITHIN = 30.0
METRIC_RESTORE_EVALUATIONS = 8  # flights of that restoration, at most
SECANT_HALVINGS = 2  # shortened steps after one that did not lower the miss, at most


def _unrestored_result(nlp: TrajectoryNLP, cache: _Cache, z: np.ndarray, start: float,
                       initial: Evaluation) -> OptimizationResult:
    """A solve in a metric given up: its start not restored into the metric's reach."""
    assert cache.evaluation is not None
    return OptimizationResult(
        x=nlp.full_x(z), success=False,
        message=(f"not brought within {METRIC_START_WITHIN:g} tolerances in "
                 f"{METRIC_RESTORE_EVALUATIONS} secant steps: too far off for the "
                 "neighbour's metric"), iterations=0, trajectories=nlp.counters.trajectories,
        wall_s=time.perf_counter() - start, evaluation=cache.evaluation, initial=initial)


HESSIAN_STEP = 1e-3  # of a Lagrangian Hessian's differences, scaled, times max(1, |z|)
# The metric's eigenvalues are held at least this fraction of its largest: positive
# definite, and its frame no steeper than 1e3 times the metric's widest direction.
METRIC_FLOOR = 1e-6


@dataclass(frozen=True)
class Neighbour:
    """What an optimum tells a solve of a neighbouring problem (the same variables, scaled
    and free, and constraints): ``metric``, its Lagrangian's Hessian made positive definite,
    and ``equality_jacobian``, its equality constraints' Jacobian."""

    metric: np.ndarray
    equality_jacobian: np.ndarray


def neighbour_at(nlp: TrajectoryNLP, settings: OptimizerSettings) -> Neighbour | None:
    """At the NLP's start, an optimum: the Hessian of its Lagrangian over the scaled free
    variables (forward differences of the Lagrangian's gradient, the multipliers held at
    the optimum's least-squares ones), its eigenvalues made positive (their magnitudes, at
    least METRIC_FLOOR of the largest), and its equalities' Jacobian: a neighbouring
    solve's :func:`solve_locally` ``neighbour``. About 4 gradients' flights. None: a
    gradient is not finite there."""
    from scipy.optimize import Bounds

    free = nlp.free
    return neighbour_of(_Cache(nlp, settings), nlp.scaled_start(),
                        Bounds(nlp.lower[free] / nlp.scale[free],
                               nlp.upper[free] / nlp.scale[free]))


def neighbour_of(cache: _Cache, z: np.ndarray, bounds: Bounds) -> Neighbour | None:
    """:func:`neighbour_at` an optimum ``z`` (scaled free variables) of the problem whose
    values and gradients ``cache`` gives, within ``bounds``."""
    cache.at(z)
    multipliers, rows = _multipliers(cache, z, bounds)

    def gradient_of_lagrangian(at: np.ndarray) -> np.ndarray:
        grad_f, jac_eq, jac_ineq = cache.gradients(at)
        jac = np.vstack([jac_eq, jac_ineq])[rows]
        return grad_f - jac.T @ multipliers

    base = gradient_of_lagrangian(z)
    equality_jacobian = cache.gradients(z)[1]  # (kept: the point's gradients just made)
    steps = HESSIAN_STEP * np.maximum(1.0, np.abs(z))
    steps = np.where(z + steps > bounds.ub, -steps, steps)
    hessian = np.zeros((z.size, z.size))
    for j in range(z.size):
        moved = z.copy()
        moved[j] += steps[j]
        cache.at(moved)
        hessian[:, j] = (gradient_of_lagrangian(moved) - base) / steps[j]
    hessian = 0.5 * (hessian + hessian.T)
    if not (np.all(np.isfinite(hessian)) and np.all(np.isfinite(equality_jacobian))):
        return None
    eigenvalues, vectors = np.linalg.eigh(hessian)
    magnitudes = np.abs(eigenvalues)
    magnitudes = np.maximum(magnitudes, METRIC_FLOOR * max(float(np.max(magnitudes)), 1e-300))
    return Neighbour((vectors * magnitudes) @ vectors.T, equality_jacobian)


def _secant_restoration(cache: _Cache, z: np.ndarray, bounds: Bounds,
                        jacobian: np.ndarray) -> np.ndarray:
    """Toward the equalities from ``z``: minimum-norm Newton steps on a neighbour's
    Jacobian, corrected by Broyden's update after each, one flight a step, held within the
    bounds; until every equality is within METRIC_RESTORED_WITHIN tolerances (scaled:
    error / tolerance), after METRIC_RESTORE_EVALUATIONS steps, or when a step halved
    SECANT_HALVINGS times does not lower the worst equality's miss either. The last point
    that lowered it."""
    jacobian = np.array(jacobian, dtype=float)
    eq = np.asarray(cache.at(z)[1], dtype=float)
    if eq.size == 0:
        return z
    halvings = 0  # steps running that did not lower the miss
    for _ in range(METRIC_RESTORE_EVALUATIONS):
        if np.max(np.abs(eq)) <= METRIC_RESTORED_WITHIN:
            break
        # Newton's step on the Jacobian as updated so far; after one that did not lower the
        # miss, the same shortened (the update has learnt from it meanwhile).
        step = -np.linalg.lstsq(jacobian, eq, rcond=None)[0] * 0.5 ** halvings
        moved = np.clip(z + step, bounds.lb, bounds.ub)
        moved_eq = np.asarray(cache.at(moved)[1], dtype=float)
        taken = moved - z
        if float(taken @ taken) > 0.0 and np.all(np.isfinite(moved_eq)):
            jacobian += np.outer(moved_eq - eq - jacobian @ taken, taken) / float(taken @ taken)
        if np.max(np.abs(moved_eq)) < np.max(np.abs(eq)):
            z, eq, halvings = moved, moved_eq, 0
        elif halvings == SECANT_HALVINGS:
            break
        else:
            halvings += 1
    cache.at(z)
    return z


STALL_ITERATIONS = 20
STALL_SPREAD = 0.1


def stalled(violations: list[float]) -> bool:
    """The target is out of reach: for the last STALL_ITERATIONS iterations the worst
    violation stayed above one tolerance, within STALL_SPREAD of its smallest value, and no
    lower than before. A run converging from a poor guess wanders (its violation swings by
    orders of magnitude while the merit function improves); a stuck one does not."""
    if len(violations) < STALL_ITERATIONS:
        return False
    window = violations[-STALL_ITERATIONS:]
    low = min(window)
    earlier = min(violations[:-STALL_ITERATIONS], default=math.inf)
    return (low > 1.0 and math.isfinite(low) and max(window) <= low * (1.0 + STALL_SPREAD)
            and low >= 0.99 * min(earlier, low))


class _InfeasibleError(Exception):
    """Raised from the iteration callback to stop an optimisation that cannot get feasible."""

    def __init__(self, z: np.ndarray, iteration: int):
        super().__init__("infeasible")
        self.z = z
        self.iteration = iteration


def _infeasible_result(nlp: TrajectoryNLP, cache: _Cache, stop: _InfeasibleError, bounds: Bounds,
                       start: float, initial: Evaluation) -> OptimizationResult:
    """The closest approach of a stalled run, stated as infeasible."""
    cache.at(stop.z)
    evaluation = cache.evaluation
    assert evaluation is not None
    worst = sorted(((abs(r.error) if r.kind == "eq" else r.error) / r.tolerance, r.name, r)
                   for r in evaluation.residuals)[-3:]
    missed = ", ".join(f"{name} off by {r.error:+.4g} ({ratio:.3g} tolerances)"
                       for ratio, name, r in reversed(worst) if ratio > 1.0)
    at_bound = [nlp.bindings[nlp.free[j]].variable.name for j in np.flatnonzero(
        (np.abs(stop.z - bounds.lb) < ACTIVE_TOLERANCE)
        | (np.abs(stop.z - bounds.ub) < ACTIVE_TOLERANCE))]
    message = (f"infeasible from here: no progress toward the target in {STALL_ITERATIONS} "
               f"iterations (the target is out of reach of these variables, or this start is "
               f"too far from a trajectory that reaches it); closest approach at "
               f"iteration {stop.iteration}: {missed or 'status ' + evaluation.status}"
               + (f"; variables at their bounds: {', '.join(at_bound)}" if at_bound else ""))
    return OptimizationResult(
        x=nlp.full_x(stop.z), success=False, message=message, iterations=stop.iteration,
        trajectories=nlp.counters.trajectories, wall_s=time.perf_counter() - start,
        evaluation=evaluation, initial=initial, optimality=math.nan, active=at_bound)


SCIPY_MESSAGES = {
    "Singular matrix C in LSQ subproblem": (
        "the constraints' derivatives are linearly dependent or zero here{rows}: the "
        "target over-determines the variables, or the guess is so far off that a "
        "condition no longer responds to them; start from a guess that reaches orbit, or "
        "drop a redundant target condition"),
    "Positive directional derivative for linesearch": (
        "the line search found no step that improves margin and constraints together: the "
        "functions are noisy or non-smooth near this point (a phase switching on or off, a "
        "flight that fails nearby); check the trajectory at the last point"),
    "Inequality constraints incompatible": (
        "the placards and bounds cannot all be met in the linearised problem; loosen a "
        "placard or widen a variable's bounds"),
    "Iteration limit reached": (
        "the iteration limit was reached before convergence; raise "
        "optimization.optimizer.max_iterations or start closer"),
    "Positive directional derivative in linesearch": (
        "the line search found no step that improves margin and constraints together"),
}


def explain(message: str, zero_rows: list[str] | None = None) -> str:
    """scipy's stopping message in a planner's words (the original kept in brackets)."""
    for key, text in SCIPY_MESSAGES.items():
        if key in message:
            rows = f" ({', '.join(zero_rows)} barely respond to any variable)" if zero_rows \
                else ""
            return f"{text.format(rows=rows)} [scipy: {message}]"
    return message


def insensitive_constraints(cache: _Cache, z: np.ndarray) -> list[str]:
    """Names of the equality constraints whose gradient row is (nearly) zero at ``z``."""
    _, jac_eq, _ = cache.gradients(z)
    names = [r.name for r in cache.evaluation.residuals
             if r.kind == "eq" and r.name not in cache.nlp.implied]
    scale = max(float(np.max(np.abs(jac_eq))) if jac_eq.size else 0.0, 1e-300)
    return [names[i] for i, row in enumerate(jac_eq)
            if i < len(names) and float(np.max(np.abs(row))) < 1e-8 * scale]


ACTIVE_TOLERANCE = 1e-6  # scaled: a constraint or bound this close is treated as active


def _multipliers(cache: _Cache, z: np.ndarray, bounds: Bounds
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares multipliers at ``z`` of the equalities and the active inequalities
    (an inequality whose multiplier comes out negative is not holding the point and is
    dropped), over the variables not at a bound; and which rows of [equalities;
    inequalities] they belong to."""
    grad_f, jac_eq, jac_ineq = cache.gradients(z)
    free = ~_at_bound(z, bounds)
    active_ineq = np.flatnonzero(np.asarray(cache.at(z)[2]) < ACTIVE_TOLERANCE)
    n_eq = jac_eq.shape[0]
    for _ in range(len(active_ineq) + 1):
        jac = np.vstack([jac_eq, jac_ineq[active_ineq]])
        jac_free = jac[:, free]
        if jac_free.size:
            multipliers, *_ = np.linalg.lstsq(jac_free.T, grad_f[free], rcond=None)
        else:
            multipliers = np.zeros(jac.shape[0])
        ineq_multipliers = multipliers[n_eq:]
        if not np.any(ineq_multipliers < 0.0):
            break
        active_ineq = active_ineq[ineq_multipliers >= 0.0]
    return multipliers, np.concatenate([np.arange(n_eq), n_eq + active_ineq]).astype(int)


def _at_bound(z: np.ndarray, bounds: Bounds) -> np.ndarray:
    return (np.abs(z - bounds.lb) < ACTIVE_TOLERANCE) | (np.abs(z - bounds.ub) < ACTIVE_TOLERANCE)


def kkt_residual(cache: _Cache, z: np.ndarray, bounds: Bounds) -> tuple[float, list[str]]:
    """First-order optimality at ``z``: the largest component, over the variables not at a
    bound, of the gradient of the Lagrangian ``grad f - J_active^T lambda``, with least-squares
    multipliers of the equalities and the active inequalities (scaled units: objective
    ``-margin / margin_scale_kg``, variables ``x / scale``). An inequality whose multiplier
    comes out negative is not holding the optimum and is dropped. Near 0 at a KKT point; a
    stalled run leaves it of the order of the gradient itself. Returns it and the names of
    the active constraints and bounds."""
    grad_f, jac_eq, jac_ineq = cache.gradients(z)
    multipliers, rows = _multipliers(cache, z, bounds)
    at_bound = _at_bound(z, bounds)
    free = ~at_bound
    jac_free = np.vstack([jac_eq, jac_ineq])[rows][:, free]
    lagrangian = grad_f[free] - (jac_free.T @ multipliers if jac_free.size else 0.0)
    value = float(np.max(np.abs(lagrangian))) if lagrangian.size else 0.0
    names_eq = [r.name for r in cache.evaluation.residuals
                if r.kind == "eq" and r.name not in cache.nlp.implied]
    names_ineq = [r.name for r in cache.evaluation.residuals
                  if r.kind == "ineq" and r.name not in cache.nlp.implied]
    n_eq = jac_eq.shape[0]
    names = names_eq + [names_ineq[i - n_eq] for i in rows[n_eq:]]
    nlp = cache.nlp
    names += [f"bound of {nlp.bindings[nlp.free[j]].variable.name}"
              for j in np.flatnonzero(at_bound)]
    return value, names


def worst_violation(evaluation: Evaluation) -> float:
    """Largest constraint violation in units of its tolerance (0 when all are met)."""
    worst = 0.0
    for residual in evaluation.residuals:
        if residual.kind == "eq":
            worst = max(worst, abs(residual.error) / residual.tolerance)
        else:
            worst = max(worst, residual.error / residual.tolerance)
    if not evaluation.status.cut_off:
        worst = max(worst, math.inf if not evaluation.residuals else worst)
    return worst

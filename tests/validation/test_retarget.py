"""dispersions --procedure retarget: the re-plan by continuation from the plan's hand-over.

Samples of the sample mission's January set (seed 0) whose first stage hands over low: the
warm start from the plan's values dives back into the air (it impacts), and the NLP from
there sees flat functions; the plan's optimum corrected to first order for the hand-over,
or the continuation, reaches the sample's own optimum.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import MISSIONS, one_start_plan

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def retarget(tmp_path_factory: pytest.TempPathFactory):
    """The retarget procedure of the sample mission on a one-start plan, seed 0, and its
    draws."""
    from launchtool.dispersions.inputs import load_inputs
    from launchtool.dispersions.run import prepare_job, run_settings

    folder = tmp_path_factory.mktemp("retarget")
    inputs = load_inputs(MISSIONS / "heavy_185km.yaml", one_start_plan(folder), None)
    job = prepare_job(inputs, run_settings(inputs, samples=200, procedure="retarget"),
                      folder / "out")
    return job.procedure, job.flyer.draws


def _values(draws, index: int) -> np.ndarray:
    return draws.values(np.array([index]))[0]


def test_a_low_hand_over_the_warm_start_cannot_solve_is_re_planned(retarget) -> None:
    """Sample 0 (a weak tail wind: the first stage stays low): from the plan's values the
    upper stage impacts and the local solve stops unconverged (the old not_converged);
    the re-plan reaches an optimum that meets every constraint with propellant left."""
    from launchtool.dispersions.inputs import apply_inputs
    from launchtool.optimize.driver import solve_locally, worst_violation
    from launchtool.optimize.upper_stage import feasible, upper_stage_nlp
    from launchtool.simulation.results import Status

    procedure, draws = retarget
    values = _values(draws, 0)
    flight = procedure.fly_plan(values)
    upper = apply_inputs(procedure.upper_problem, procedure.upper_info,
                         procedure.upper_inputs, values)
    nlp, _ = upper_stage_nlp(upper, procedure.upper_info, flight, procedure.handover_phase,
                             {})
    start = nlp.evaluate(nlp.x_initial[None])[0]
    assert start.status == Status.IMPACT
    assert not feasible(solve_locally(nlp, procedure.settings))

    result = procedure.fly(values, 0).result
    assert result.status == Status.INSERTED and result.target_met
    assert result.placards_held is True
    assert result.propellant_margin_kg > 1000.0
    assert abs(result.insertion.altitude_m - 185000.0) <= 1000.0
    assert abs(result.insertion.flight_path_angle_deg) <= 0.05
    assert worst_violation(start) > 100.0  # far off before: the continuation was needed


def test_a_re_plan_beyond_a_placard_is_named_and_is_no_success(retarget) -> None:
    """Sample 172 hands over so low that its upper stage can reach the target only by
    climbing out of the air at a large angle of attack: q-alpha several times its limit.
    It is no longer `not_converged`: its flight is reported (inserted, on target) with
    ``replan_placards_held`` 0, and the success rule does not count it."""
    from launchtool.dispersions.procedures import Retarget
    from launchtool.simulation.results import Status

    procedure, draws = retarget
    result = procedure.fly(_values(draws, 172), 172).result
    assert result.status == Status.INSERTED and result.target_met
    assert result.placards_held is False
    row = result.row()
    assert row["replan_placards_held"] == 0.0
    table = {name: np.array([value]) for name, value in row.items()}
    assert not Retarget.success.holds(table)[0]
    table["replan_placards_held"] = np.array([1.0])
    assert Retarget.success.holds(table)[0]


def test_the_continuation_path_joins_its_two_starts(retarget) -> None:
    """``toward`` interpolates the hand-over: its ends are the two starts themselves."""
    from launchtool.optimize.upper_stage import UpperStageStart

    procedure, draws = retarget
    sample = UpperStageStart.of(procedure.fly_plan(_values(draws, 0)),
                                procedure.handover_phase, procedure.upper_problem)
    plan = procedure.plan_start
    assert plan is not None
    assert np.array_equal(plan.toward(sample, 0.0).handover.state, plan.handover.state)
    end = plan.toward(sample, 1.0)
    assert np.allclose(end.handover.state, sample.handover.state, rtol=1e-15, atol=1e-9)
    assert end.pitch_rad == pytest.approx(sample.pitch_rad, abs=1e-15)
    half = plan.toward(sample, 0.5)
    assert np.allclose(half.handover.state,
                       0.5 * (plan.handover.state + sample.handover.state))
    assert half.handover.time_s == pytest.approx(
        0.5 * (plan.handover.time_s + sample.handover.time_s))


def test_a_success_rule_may_require_a_procedure_column() -> None:
    from launchtool.dispersions.statistics import SuccessRule
    from launchtool.simulation.results import Status

    inserted = Status.INSERTED.code
    table = {"status": np.array([inserted, inserted, inserted]),
             "target_met": np.array([1.0, 1.0, 0.0]),
             "held": np.array([1.0, 0.0, 1.0])}
    assert SuccessRule("x", True).holds(table).tolist() == [True, True, False]
    assert SuccessRule("x", True, "held").holds(table).tolist() == [True, False, False]


def test_a_start_whose_plan_values_impact_is_re_planned_in_one_solve(retarget, monkeypatch
                                                                     ) -> None:
    """Sample 0's plan-value start impacts; its re-plan starts from the plan's optimum
    corrected to first order for its hand-over and converges there: one solve, no
    continuation, the margin the continuation reaches (within the solver's tolerance)."""
    import launchtool.dispersions.procedures as procedures
    from launchtool.dispersions.inputs import apply_inputs
    from launchtool.optimize.nlp import Counters
    from launchtool.optimize.upper_stage import UpperStageStart
    from launchtool.simulation.results import Status

    procedure, draws = retarget
    values = _values(draws, 0)
    solves, continued = [], []
    solve, replan = procedures.solve_from, procedures.replan_by_continuation
    monkeypatch.setattr(procedures, "solve_from",
                        lambda *a, **k: solves.append(1) or solve(*a, **k))
    monkeypatch.setattr(procedures, "replan_by_continuation",
                        lambda *a, **k: continued.append(1) or replan(*a, **k))
    predicted = procedure.fly(values, 0).result
    assert predicted.status == Status.INSERTED and predicted.placards_held is True
    assert (solves, continued) == ([1], [])
    assert predicted.trajectories < 80

    upper = apply_inputs(procedure.upper_problem, procedure.upper_info,
                         procedure.upper_inputs, values)
    start = UpperStageStart.of(procedure.fly_plan(values), procedure.handover_phase, upper)
    assert procedure.plan_start is not None and procedure.sensitivity is not None
    continuation = replan(upper, procedure.upper_info, procedure.handover_phase,
                          procedure.plan_start, procedure.sensitivity.x, start,
                          procedure.settings, Counters())
    assert continuation is not None and continuation.fraction == 1.0
    assert abs(continuation.result.evaluation.margin_kg
               - predicted.propellant_margin_kg) < 1e-3


def test_the_sensitivity_predicts_the_optimum_of_a_moved_hand_over(retarget) -> None:
    """Part of the way from the plan's hand-over to sample 0's (a low one): the first-order
    prediction lies closer to that start's optimum than the plan's optimum does, and its
    error relative to the optimum's move shrinks with the step (second order: about
    in proportion)."""
    from launchtool.optimize.nlp import Counters
    from launchtool.optimize.upper_stage import UpperStageStart, feasible, solve_from

    procedure, draws = retarget
    sensitivity, plan = procedure.sensitivity, procedure.plan_start
    assert sensitivity is not None and plan is not None
    assert np.array_equal(sensitivity.predicted(plan), sensitivity.x)
    assert np.all(sensitivity.jacobian[:, :3] != 0.0)  # the position was differenced
    sample = UpperStageStart.of(procedure.fly_plan(_values(draws, 0)),
                                procedure.handover_phase, procedure.upper_problem)
    relative = []
    for fraction in (0.1, 0.25):
        moved = plan.toward(sample, fraction)
        optimum = solve_from(procedure.upper_problem, procedure.upper_info, moved,
                             procedure.handover_phase, sensitivity.x, procedure.settings,
                             Counters())
        assert feasible(optimum)
        error = np.max(np.abs(sensitivity.predicted(moved) - optimum.x))
        relative.append(error / np.max(np.abs(sensitivity.x - optimum.x)))
    assert relative[1] < 0.5
    assert relative[0] < 0.6 * relative[1]


def test_a_continuation_solve_builds_its_nlp_at_its_start_point(retarget) -> None:
    """``upper_stage_nlp_from(x=...)`` is the NLP that the mission-value NLP restarted at
    ``x`` (held within the bounds) is: the same start, the same frozen step counts, the
    same first flight, bit for bit; but it flies one trajectory (its freeze flight at
    ``x``), not two."""
    from launchtool.optimize.nlp import Counters
    from launchtool.optimize.upper_stage import UpperStageStart, upper_stage_nlp_from

    procedure, draws = retarget
    sample = UpperStageStart.of(procedure.fly_plan(_values(draws, 0)),
                                procedure.handover_phase, procedure.upper_problem)
    plan = procedure.plan_start
    assert plan is not None
    start = plan.toward(sample, 0.5)
    args = (procedure.upper_problem, procedure.upper_info, start, procedure.handover_phase,
            {})
    mission_values, _ = upper_stage_nlp_from(*args, Counters())
    # A point off the mission's values, one variable beyond its upper bound.
    x = mission_values.x_initial * 1.02
    x[0] = mission_values.upper[0] + 1.0
    restarted_counters, direct_counters = Counters(), Counters()
    restarted = upper_stage_nlp_from(*args, restarted_counters)[0].restarted(
        np.clip(x, mission_values.lower, mission_values.upper))
    direct, _ = upper_stage_nlp_from(*args, direct_counters, x=x)
    assert direct.x_initial[0] == mission_values.upper[0]
    assert np.array_equal(direct.x_initial, restarted.x_initial)
    assert not np.array_equal(direct.x_initial, mission_values.x_initial)
    assert np.array_equal(direct.problem.phases.steps, restarted.problem.phases.steps)
    assert (direct_counters.trajectories, restarted_counters.trajectories) == (1, 2)
    first, again = (nlp.evaluate(nlp.x_initial[None])[0] for nlp in (direct, restarted))
    assert (first.margin_kg, first.status, first.time_s) == (again.margin_kg, again.status,
                                                            again.time_s)
    assert [r.value for r in first.residuals] == [r.value for r in again.residuals]


def test_a_re_plans_solve_leaves_the_first_order_report_out(retarget) -> None:
    """Sample 1's warm-started solve with ``first_order=False``: the same optimum, bit for
    bit, with no KKT residual or active set (a re-plan reads neither), in no more
    flights."""
    import math

    from launchtool.dispersions.inputs import apply_inputs
    from launchtool.optimize.driver import solve_locally
    from launchtool.optimize.upper_stage import upper_stage_nlp

    procedure, draws = retarget
    values = _values(draws, 1)
    flight = procedure.fly_plan(values)
    upper = apply_inputs(procedure.upper_problem, procedure.upper_info,
                         procedure.upper_inputs, values)
    solves = {}
    for first_order in (True, False):
        nlp, _ = upper_stage_nlp(upper, procedure.upper_info, flight,
                                 procedure.handover_phase, {})
        solves[first_order] = (solve_locally(nlp, procedure.settings,
                                             first_order=first_order),
                               nlp.counters.trajectories)
    (full, full_flights), (bare, bare_flights) = solves[True], solves[False]
    assert full.success and bare.success
    assert np.array_equal(full.x, bare.x)
    assert full.evaluation.margin_kg == bare.evaluation.margin_kg
    assert math.isfinite(full.optimality) and full.active is not None
    assert math.isnan(bare.optimality) and bare.active is None
    assert bare_flights <= full_flights


def test_the_first_solve_in_the_plan_optimums_metric_reaches_the_same_optimum(retarget
                                                                            ) -> None:
    """Samples 1-16: the first solve by the plan optimum's metric and Jacobian (secant
    steps into its reach, then SLSQP in the coordinates where that Hessian is the
    identity) reaches the optimum the plain solve (restored by least squares, SLSQP from
    the identity) reaches from the same prediction, within 1e-3 kg, on most samples
    (13 of the 15 the plain solve converges on), in about two thirds of its flights (the
    two it gives up on included); the procedure solves those as before."""
    from launchtool.dispersions.inputs import apply_inputs
    from launchtool.optimize.nlp import Counters
    from launchtool.optimize.upper_stage import (
        UpperStageStart,
        feasible,
        solve_from,
        stopped_short,
    )

    procedure, draws = retarget
    sensitivity = procedure.sensitivity
    assert sensitivity is not None and sensitivity.neighbour is not None
    converged, flights = 0, {"metric": 0, "plain": 0}
    for index in range(1, 17):
        values = _values(draws, index)
        upper = apply_inputs(procedure.upper_problem, procedure.upper_info,
                             procedure.upper_inputs, values)
        start = UpperStageStart.of(procedure.fly_plan(values), procedure.handover_phase,
                                   upper)
        guess = sensitivity.predicted(start)
        counted = {"metric": Counters(), "plain": Counters()}
        quick = solve_from(upper, procedure.upper_info, start, procedure.handover_phase,
                           guess, procedure.metric_settings, counted["metric"],
                           first_order=True, neighbour=sensitivity.neighbour)
        plain = solve_from(upper, procedure.upper_info, start, procedure.handover_phase,
                           guess, procedure.settings, counted["plain"], first_order=True)
        if not (feasible(plain) and not stopped_short(plain)):
            continue
        flights["plain"] += counted["plain"].trajectories
        flights["metric"] += counted["metric"].trajectories
        if feasible(quick) and not stopped_short(quick):
            converged += 1
            assert abs(quick.evaluation.margin_kg - plain.evaluation.margin_kg) < 1e-3
    assert converged >= 12
    assert flights["metric"] < 0.75 * flights["plain"]


def test_a_walk_whose_step_fails_beside_a_placard_is_named_beyond_it_at_once(retarget,
                                                                            monkeypatch
                                                                            ) -> None:
    """Sample 34 hands over so low that its upper stage meets the target only beyond the
    q-alpha placard: its continuation's first step (a quarter of the way) fails beside the
    placard, and the relaxed solve at the sample's own start from the plan's optimum names
    it beyond a placard there: two solves in ~220 flights, where the halved steps went on
    for seven more (~710 flights), four of them converging, three failing beside the
    placard, to the same relaxed solve. The re-plan is the one the relaxed solve from a
    point further along the path reaches."""
    import launchtool.optimize.upper_stage as upper_stage
    from launchtool.dispersions.inputs import apply_inputs
    from launchtool.optimize.nlp import Counters
    from launchtool.optimize.upper_stage import (
        PLACARD_NAMES,
        UpperStageStart,
        feasible,
        replan_by_continuation,
    )

    procedure, draws = retarget
    values = _values(draws, 34)
    upper = apply_inputs(procedure.upper_problem, procedure.upper_info,
                         procedure.upper_inputs, values)
    start = UpperStageStart.of(procedure.fly_plan(values), procedure.handover_phase, upper)
    assert procedure.plan_start is not None and procedure.sensitivity is not None
    solves: list[tuple[bool, bool]] = []  # (relaxed, converged) of every solve
    solve = upper_stage.solve_from

    def counted(*args, **kwargs):
        result = solve(*args, **kwargs)
        relaxed = bool(kwargs.get("without"))
        solves.append((relaxed, feasible(result, placards=not relaxed)))
        return result

    monkeypatch.setattr(upper_stage, "solve_from", counted)
    counters = Counters()
    replan = replan_by_continuation(upper, procedure.upper_info, procedure.handover_phase,
                                    procedure.plan_start, procedure.sensitivity.x, start,
                                    procedure.settings, counters)
    assert replan is not None and replan.fraction == 1.0
    assert replan.placards_held is False and replan.result.evaluation.margin_kg > 0.0
    assert solves == [(False, False), (True, True)]
    assert counters.trajectories < 450

    # The path's optimum an eighth of the way (the halved step the walk took next), and
    # the relaxed solve from there: the same re-plan.
    plan, phase, info = procedure.plan_start, procedure.handover_phase, procedure.upper_info
    eighth = solve(upper, info, plan.toward(start, 0.125), phase, procedure.sensitivity.x,
                   procedure.settings, Counters())
    assert feasible(eighth)
    later = solve(upper, info, start, phase, eighth.x, procedure.settings, Counters(),
                  without=PLACARD_NAMES)
    assert feasible(later, placards=False)
    assert abs(later.evaluation.margin_kg - replan.result.evaluation.margin_kg) < 0.01

"""The continuation's schedule of fractions: a step back to a fraction short of the
target's that failed takes its slot without a solve; the target's own fraction is solved
again. The first failed step of a path that keeps propellant is followed by the relaxed
solve (the placards left out) at the target, which ends the walk when it converges with
propellant left."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import launchtool.optimize.upper_stage as upper_stage


class _Start:
    """A start whose step toward the sample's is the fraction itself."""

    def toward(self, other: object, fraction: float) -> float:
        return fraction


def _solves(monkeypatch: pytest.MonkeyPatch, failing: set[float], relaxed_converges: bool,
            path_margin_kg: float = 1000.0, relaxed_margin_kg: float = 500.0,
            worst_violation: float = 2.0) -> tuple[list[object], object]:
    """The fractions the continuation solves at (``"relaxed"``: the placard-free solve,
    from the optimum named after it), each step failing exactly at ``failing``, the relaxed
    solve converging as told, every flight's worst violation ``worst_violation``
    (tolerances); and what the continuation returned."""
    solved: list[object] = []

    def solve_from(problem, info, start, phase, x, settings, counters,
                   without=frozenset()):
        solved.append(("relaxed", float(x[0])) if without else start)
        if without:
            return SimpleNamespace(iterations=1, x=np.array([1.0]),
                                   converged=relaxed_converges,
                                   evaluation=SimpleNamespace(margin_kg=relaxed_margin_kg))
        return SimpleNamespace(iterations=1, x=np.array([start]),
                               converged=start not in failing,
                               evaluation=SimpleNamespace(margin_kg=path_margin_kg))

    monkeypatch.setattr(upper_stage, "solve_from", solve_from)
    monkeypatch.setattr(upper_stage, "feasible", lambda result, placards=True:
                        result.converged)
    monkeypatch.setattr(upper_stage, "worst_violation", lambda evaluation: worst_violation)
    replan = upper_stage.replan_by_continuation(None, None, 0, _Start(), np.array([0.0]),
                                                None, None, None)
    return solved, replan


def test_a_failed_fraction_short_of_the_target_is_not_solved_again(monkeypatch) -> None:
    # 0.25 converges, 0.75 fails (the relaxed solve from 0.25's optimum fails too), 0.5
    # converges, 1 fails; the halved step leads back to 0.75: its slot passes unsolved;
    # 0.625 and 0.875 converge, 1 is solved again, then the relaxed solve from 0.875's.
    solved, replan = _solves(monkeypatch, {0.75, 1.0}, relaxed_converges=False)
    assert solved == [0.25, 0.75, ("relaxed", 0.25), 0.5, 1.0, 0.625, 0.875, 1.0,
                      ("relaxed", 0.875)]
    assert replan.fraction == 0.875


def test_a_path_without_failures_is_the_doubling_one(monkeypatch) -> None:
    solved, replan = _solves(monkeypatch, set(), relaxed_converges=True)
    assert solved == [0.25, 0.75, 1.0]
    assert replan.fraction == 1.0 and replan.placards_held


def test_the_first_failed_step_is_followed_by_the_relaxed_solve_that_ends_the_walk(
        monkeypatch) -> None:
    """A relaxed re-plan with propellant left, beyond a placard (the stub's flights miss
    them all), names the sample so after one failed step, not after the halved ones."""
    solved, replan = _solves(monkeypatch, {0.75, 1.0}, relaxed_converges=True)
    assert solved == [0.25, 0.75, ("relaxed", 0.25)]
    assert replan.fraction == 1.0 and replan.placards_held is False


def test_a_relaxed_re_plan_without_propellant_does_not_end_the_walk(monkeypatch) -> None:
    solved, replan = _solves(monkeypatch, {0.75, 1.0}, relaxed_converges=True,
                             relaxed_margin_kg=-10.0)
    assert solved == [0.25, 0.75, ("relaxed", 0.25), 0.5, 1.0, 0.625, 0.875, 1.0,
                      ("relaxed", 0.875)]
    assert replan.fraction == 1.0 and replan.placards_held is False


def test_a_path_whose_optima_keep_no_propellant_walks_on_before_the_relaxed_solve(
        monkeypatch) -> None:
    solved, _ = _solves(monkeypatch, {0.75, 1.0}, relaxed_converges=True,
                        path_margin_kg=-10.0)
    assert solved == [0.25, 0.75, 0.5, 1.0, 0.625, 0.875, 1.0, ("relaxed", 0.875)]


def test_the_relaxed_solve_from_an_optimum_is_solved_once(monkeypatch) -> None:
    """Every step fails: the relaxed solve from the known optimum after the first is the
    walk's last one too (a solve is deterministic), not flown again."""
    solved, replan = _solves(monkeypatch, {0.25, 0.125, 0.0625, 0.03125, 0.015625,
                                           0.0078125, 0.00390625, 0.001953125},
                             relaxed_converges=False)
    assert solved.count(("relaxed", 0.0)) == 1 and solved[1] == ("relaxed", 0.0)
    assert len(solved) == 9 and replan is None


def test_a_relaxed_flight_within_the_placards_does_not_end_the_walk(monkeypatch) -> None:
    """It may be where SLSQP stopped short (seed 7's sample 47: 5648.2 kg, where the walk
    reaches 6153.4): the walk goes on, and its own end is the re-plan."""
    solved, replan = _solves(monkeypatch, {0.75}, relaxed_converges=True,
                             worst_violation=0.5)
    assert solved == [0.25, 0.75, ("relaxed", 0.25), 0.5, 1.0]
    assert replan.fraction == 1.0 and replan.placards_held is True
    assert replan.result.x[0] == 1.0 and replan.result.evaluation.margin_kg == 1000.0

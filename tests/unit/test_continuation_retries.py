"""The continuation's schedule of fractions: a step back to a fraction short of the
target's that failed takes its slot without a solve; the target's own fraction is solved
again."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import launchtool.optimize.upper_stage as upper_stage


class _Start:
    """A start whose step toward the sample's is the fraction itself."""

    def toward(self, other: object, fraction: float) -> float:
        return fraction


def _solves(monkeypatch: pytest.MonkeyPatch, failing: set[float]) -> list[object]:
    """The fractions the continuation solves at (``"relaxed"``: the placard-free solve),
    each solve failing exactly at ``failing``."""
    solved: list[object] = []

    def solve_from(problem, info, start, phase, x, settings, counters,
                   without=frozenset()):
        solved.append("relaxed" if without else start)
        fraction = 1.0 if without else start
        return SimpleNamespace(iterations=1, x=np.array([fraction]),
                               converged=bool(without) or fraction not in failing,
                               evaluation=None)

    monkeypatch.setattr(upper_stage, "solve_from", solve_from)
    monkeypatch.setattr(upper_stage, "feasible", lambda result, placards=True:
                        result.converged)
    monkeypatch.setattr(upper_stage, "worst_violation", lambda evaluation: 0.0)
    upper_stage.replan_by_continuation(None, None, 0, _Start(), np.array([0.0]), None, None,
                                       None)
    return solved


def test_a_failed_fraction_short_of_the_target_is_not_solved_again(monkeypatch) -> None:
    # 0.25 converges, 0.75 fails, 0.5 converges, 1 fails; the halved step leads back to
    # 0.75: its slot passes unsolved; 0.625 and 0.875 converge, 1 is solved again.
    assert _solves(monkeypatch, {0.75, 1.0}) == [0.25, 0.75, 0.5, 1.0, 0.625, 0.875, 1.0,
                                                 "relaxed"]


def test_a_path_without_failures_is_the_doubling_one(monkeypatch) -> None:
    assert _solves(monkeypatch, set()) == [0.25, 0.75, 1.0]

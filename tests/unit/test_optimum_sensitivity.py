"""The retarget's first guess: the plan's optimum corrected to first order for a sample's
hand-over, and the test of a solve that stopped short of its optimum."""

from __future__ import annotations

import math

import numpy as np

from launchtool.optimize.upper_stage import (
    STOPPED_SHORT_ABOVE,
    OptimumSensitivity,
    UpperStageStart,
    stopped_short,
)
from launchtool.simulation.run import Handover


def _start(state: list[float], time_s: float, pitch_rad: float, yaw_rad: float
           ) -> UpperStageStart:
    return UpperStageStart(Handover(np.array(state), time_s, 2, np.array([0.0, 120.0]),
                                    None), pitch_rad, yaw_rad)


def test_a_start_is_a_vector_of_state_time_pitch_and_yaw_and_back() -> None:
    start = _start([1.0, 2.0, 3.0], 140.0, 0.4, 0.07)
    assert start.parameters().tolist() == [1.0, 2.0, 3.0, 140.0, 0.4, 0.07]
    moved = start.with_parameters(np.array([4.0, 5.0, 6.0, 141.0, 0.5, 0.08]))
    assert moved.handover.state.tolist() == [4.0, 5.0, 6.0]
    assert (moved.handover.time_s, moved.pitch_rad, moved.yaw_rad) == (141.0, 0.5, 0.08)
    # Ignition times and phase are the start's.
    assert moved.handover.phase == 2
    assert moved.handover.ignition_times.tolist() == [0.0, 120.0]


def test_the_prediction_is_the_known_optimum_moved_along_its_sensitivity() -> None:
    known = _start([1.0, 2.0, 3.0], 140.0, 0.4, 0.07)
    jacobian = np.zeros((2, 6))
    jacobian[0, 0] = 0.5  # the first variable moves half the first state's change
    jacobian[1, 3] = -2.0  # the second twice the time's, the other way
    sensitivity = OptimumSensitivity(known.parameters(), np.array([10.0, 20.0]), jacobian)
    assert sensitivity.predicted(known).tolist() == [10.0, 20.0]
    sample = _start([3.0, 2.0, 9.0], 141.5, 0.4, 0.07)
    assert sensitivity.predicted(sample).tolist() == [11.0, 17.0]


def test_a_converged_solve_far_from_first_order_optimality_stopped_short() -> None:
    def result(success: bool, optimality: float):
        return type("Result", (), {"success": success, "optimality": optimality})()

    assert stopped_short(result(True, 3.6e-4))  # seed 7's sample 47 before
    assert not stopped_short(result(True, 1.2e-5))  # the largest at an optimum
    assert not stopped_short(result(True, STOPPED_SHORT_ABOVE))
    assert not stopped_short(result(False, 1.0))  # unconverged: another test's business
    assert not stopped_short(result(True, math.nan))  # not computed

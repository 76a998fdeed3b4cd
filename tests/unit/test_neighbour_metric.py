"""A solve near a known optimum (the retarget's first solve, from the plan's optimum
corrected for the sample's hand-over): the neighbour's Hessian and Jacobian
(``driver.neighbour_of``), SLSQP in the coordinates where that Hessian is the identity
(``driver._slsqp_in_metric``) and the secant steps that bring a far start within its reach
(``driver._secant_restoration``), on stand-ins for the NLP's cache with known answers."""

from __future__ import annotations

import numpy as np
from scipy.optimize import Bounds

from launchtool.optimize.driver import (
    METRIC_FLOOR,
    METRIC_RESTORED_WITHIN,
    _secant_restoration,
    _slsqp_in_metric,
    neighbour_of,
    restore_feasibility,
)

WIDE = Bounds(np.full(3, -100.0), np.full(3, 100.0))


class _Quadratic:
    """A stand-in for the NLP's cache: objective 1/2 z^T Q z + g^T z, one linear equality
    a^T z = b, no inequality; exact gradients; flights counted as the cache counts them
    (one a point, one a variable a gradient)."""

    def __init__(self, q: np.ndarray, g: np.ndarray | None = None) -> None:
        self.q = q
        self.g = np.array([1.0, -2.0, 0.5]) if g is None else g
        self.a = np.array([[1.0, 1.0, 1.0]])
        self.b = np.array([1.0])
        self.flights = 0
        self.evaluation = None

    def at(self, z: np.ndarray):
        self.flights += 1
        return (float(0.5 * z @ self.q @ z + self.g @ z), self.a @ z - self.b, np.zeros(0))

    def gradients(self, z: np.ndarray):
        self.flights += len(z)
        return self.q @ z + self.g, self.a.copy(), np.zeros((0, len(z)))

    def optimum(self) -> np.ndarray:
        """The KKT point of the equality-constrained quadratic, solved directly."""
        n = len(self.g)
        kkt = np.block([[self.q, self.a.T], [self.a, np.zeros((1, 1))]])
        return np.linalg.solve(kkt, np.concatenate([-self.g, self.b]))[:n]


# An ill-conditioned objective (curvatures 1 to 400 along rotated axes), as the upper
# stage's pitch rates are: a steep direction and flat ones.
_ROTATION = np.linalg.qr(np.array([[1.0, 2.0, 0.5], [0.3, -1.0, 2.0], [2.0, 0.1, -0.7]]))[0]
STEEP = _ROTATION @ np.diag([400.0, 20.0, 1.0]) @ _ROTATION.T


def test_the_neighbour_of_a_quadratic_is_its_hessian_and_jacobian() -> None:
    """The Lagrangian of a quadratic with linear constraints has the objective's Hessian:
    the differences of its gradient give it back, and the equalities' Jacobian is a."""
    problem = _Quadratic(STEEP)
    neighbour = neighbour_of(problem, problem.optimum(), WIDE)
    assert neighbour is not None
    assert np.allclose(neighbour.metric, STEEP, rtol=1e-9, atol=1e-9)
    assert np.array_equal(neighbour.equality_jacobian, problem.a)


def test_an_indefinite_hessian_gives_a_positive_definite_metric() -> None:
    """Its eigenvalues' magnitudes, none below METRIC_FLOOR of the largest: SLSQP's first
    Hessian must be positive definite."""
    indefinite = _ROTATION @ np.diag([50.0, -5.0, 0.0]) @ _ROTATION.T
    problem = _Quadratic(indefinite)
    neighbour = neighbour_of(problem, np.zeros(3), WIDE)
    assert neighbour is not None
    eigenvalues = np.linalg.eigvalsh(neighbour.metric)
    assert np.allclose(eigenvalues, [50.0 * METRIC_FLOOR, 5.0, 50.0], rtol=1e-6)


def _solve(problem: _Quadratic, metric: np.ndarray, z0: np.ndarray):
    from launchtool.config.mission import OptimizerSettings

    iterates: list[np.ndarray] = []
    result = _slsqp_in_metric(problem, z0, WIDE, metric, OptimizerSettings(tolerance=1e-10),
                              1, 0, lambda z: problem.at(z)[0],
                              lambda z: problem.gradients(z)[0], iterates.append)
    return result, iterates


def test_slsqp_in_the_neighbours_metric_takes_newton_steps() -> None:
    """In the coordinates where the true Hessian is the identity, SLSQP's first step from
    a start off the constraint is the Newton step: it lands on the optimum, and the solve
    stops within a few iterations; from the identity (the plain solve) it needs many
    more. Both reach the optimum, and every iterate reported is in the variables z."""
    problem = _Quadratic(STEEP)
    z0 = np.array([3.0, -1.0, 2.0])
    optimum = problem.optimum()
    in_metric, iterates = _solve(problem, STEEP, z0)
    plain, _ = _solve(_Quadratic(STEEP), np.eye(3), z0)
    assert in_metric.success and plain.success
    assert np.allclose(in_metric.x, optimum, atol=1e-6)
    assert np.allclose(plain.x, optimum, atol=1e-5)
    assert np.allclose(iterates[0], optimum, atol=1e-9)  # the first step is Newton's
    assert in_metric.nit <= 3 < plain.nit


def test_the_variables_bounds_hold_in_the_metric() -> None:
    """The bounds of z, linear inequalities in the metric's coordinates: an optimum beyond
    one is held on it."""
    problem = _Quadratic(STEEP, g=np.array([-400.0, 0.0, 0.0]))
    from launchtool.config.mission import OptimizerSettings

    tight = Bounds(np.full(3, -1.0), np.full(3, 1.0))
    result = _slsqp_in_metric(problem, np.zeros(3), tight, STEEP,
                              OptimizerSettings(tolerance=1e-10), 1, 0,
                              lambda z: problem.at(z)[0], lambda z: problem.gradients(z)[0],
                              lambda z: None)
    assert result.success
    assert np.all(result.x <= 1.0) and np.all(result.x >= -1.0)
    assert problem.optimum()[0] > 5.0  # without the bounds, far beyond
    assert abs(result.x[0] - 1.0) < 1e-9
    assert abs(float((problem.a @ result.x)[0]) - 1.0) < 1e-9


class _Saturating:
    """A stand-in for the NLP's cache: equalities 300 tanh((A z - b) / 300) (tolerances),
    nonlinear far off; no objective, no inequality; flights counted."""

    def __init__(self) -> None:
        self.a = np.array([[2.0, 1.0, 0.5], [1.0, 3.0, -1.0]])
        self.b = np.array([1.0, 2.0])
        self.flights = 0
        self.evaluation = None

        self.last: np.ndarray | None = None

    def at(self, z: np.ndarray):
        if self.last is None or not np.array_equal(z, self.last):  # as the cache keeps one
            self.flights += 1
            self.last = np.array(z)
        return 0.0, 300.0 * np.tanh((self.a @ z - self.b) / 300.0), np.zeros(0)

    def gradients(self, z: np.ndarray):
        self.flights += len(z)
        slope = 1.0 / np.cosh((self.a @ z - self.b) / 300.0) ** 2
        return np.zeros(len(z)), slope[:, None] * self.a, np.zeros((0, len(z)))


def test_secant_steps_on_a_neighbours_jacobian_restore_in_a_few_flights() -> None:
    """From ~500 tolerances off, on the Jacobian of a neighbouring point (each entry 10 %
    off), Broyden-corrected steps bring every equality within METRIC_RESTORED_WITHIN in a
    few flights, one a step; the least squares asked the same needs more (a Jacobian is a
    flight a variable)."""
    z0 = np.array([120.0, 80.0, -60.0])
    secant, least_squares = _Saturating(), _Saturating()
    assert np.max(np.abs(secant.at(z0)[1])) > 200.0
    secant.flights = 0  # the start is flown (the solve's first flight)
    neighbour_jacobian = secant.a * np.array([[1.1, 0.9, 1.1], [0.9, 1.1, 0.9]])
    z = _secant_restoration(secant, z0, Bounds(np.full(3, -1e3), np.full(3, 1e3)),
                            neighbour_jacobian)
    assert np.max(np.abs(secant.at(z)[1])) <= METRIC_RESTORED_WITHIN
    restored = restore_feasibility(least_squares, z0, Bounds(np.full(3, -1e3),
                                                             np.full(3, 1e3)),
                                   within=METRIC_RESTORED_WITHIN)
    assert np.max(np.abs(least_squares.at(restored)[1])) <= METRIC_RESTORED_WITHIN
    assert secant.flights <= 4 < least_squares.flights


def test_broydens_update_corrects_a_jacobian_of_the_wrong_sign() -> None:
    """The neighbour's Jacobian pointing the wrong way: the first step raises the miss, the
    update learns from it, and the shortened steps that follow restore (the chord method,
    the Jacobian kept, would only walk away)."""
    problem = _Saturating()
    z0 = np.array([120.0, 80.0, -60.0])
    z = _secant_restoration(problem, z0, Bounds(np.full(3, -1e3), np.full(3, 1e3)),
                            -problem.a)
    assert np.max(np.abs(problem.at(z)[1])) <= METRIC_RESTORED_WITHIN


def test_secant_steps_stop_where_no_step_lowers_the_miss() -> None:
    """A Jacobian blind to the variables gives no step: after SECANT_HALVINGS shortened
    tries the start is kept, the solve given up for the caller's others."""
    problem = _Saturating()
    z0 = np.array([120.0, 80.0, -60.0])
    z = _secant_restoration(problem, z0, Bounds(np.full(3, -1e3), np.full(3, 1e3)),
                            np.zeros((2, 3)))
    assert np.array_equal(z, z0)

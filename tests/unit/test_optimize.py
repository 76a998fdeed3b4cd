"""The optimiser against known answers: an independent scan of a known optimum, smooth
margin and constraints, scipy's stopping messages, drag vehicles, the q-alpha placard.
(`launchtool optimize` end to end: tests/cli/test_optimize_cli.py.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import least_squares, minimize_scalar

from launchtool.optimize.driver import explain, optimize
from launchtool.optimize.nlp import TrajectoryNLP
from launchtool.optimize.variables import bind_variables
from launchtool.simulation.run import fly, prepare
from tests.conftest import MISSIONS, TEST_DATA

DATA = TEST_DATA / "optimize"


def make_nlp(mission: Path, model: str = "3dof") -> TrajectoryNLP:
    problem, info, _ = prepare(mission, model=model)
    return TrajectoryNLP(problem, info, bind_variables(info.mission, problem, info))



@pytest.fixture(scope="module")
def vacuum_nlp() -> TrajectoryNLP:
    return make_nlp(DATA / "vacuum_single_stage.yaml")


def scan_optimum(nlp: TrajectoryNLP) -> tuple[float, float]:
    """Independent optimum: for each pitch-over rate x1, solve the two linear-tangent
    coefficients that meet altitude and flight-path angle exactly, then maximise the margin
    over x1 alone (bounded Brent search)."""
    guess = [np.array([2.35, -0.0205])]

    def margin_on_constraints(x1: float) -> float:
        def residual(ab: np.ndarray) -> list[float]:
            e = nlp.evaluate(np.array([[x1, *ab]]))[0]
            return [(e.conditions["altitude_m"] - 150e3) / 1e3,
                    e.conditions["flight_path_angle_deg"]]

        sol = least_squares(residual, guess[0], diff_step=1e-7, xtol=1e-15, ftol=1e-15,
                            gtol=1e-15)
        guess[0] = sol.x
        evaluation = nlp.evaluate(np.array([[x1, *sol.x]]))[0]
        assert evaluation.status == "inserted"
        assert max(abs(r) for r in residual(sol.x)) < 1e-6
        return evaluation.margin_kg

    best = minimize_scalar(lambda x1: -margin_on_constraints(x1), bounds=(1.0, 5.0),
                           method="bounded", options={"xatol": 1e-3})
    return float(best.x), -float(best.fun)


@pytest.mark.parametrize("method", ["SLSQP", "trust-constr"])
def test_known_optimum_matches_independent_scan(vacuum_nlp: TrajectoryNLP, method: str) -> None:
    x1_scan, margin_scan = scan_optimum(vacuum_nlp)
    assert 1.5 < x1_scan < 4.5  # interior optimum: the test means something
    settings = vacuum_nlp.info.mission.optimization.optimizer.model_copy(
        update={"method": method})
    result = optimize(vacuum_nlp, settings)
    assert result.evaluation.status == "inserted"
    assert all(r.satisfied for r in result.evaluation.residuals)
    # The margin is flat near the optimum (d2J/dx1^2 ~ -1 kg per (deg/s)^2), so the
    # margin is the sharp check and x1 the loose one.
    assert result.evaluation.margin_kg == pytest.approx(margin_scan, abs=0.05)
    assert result.evaluation.margin_kg >= margin_scan - 0.05
    assert result.x[0] == pytest.approx(x1_scan, abs=0.25)


def forward_derivatives(nlp: TrajectoryNLP, relative_step: float) -> np.ndarray:
    """d(margin, constraint values)/dx by forward differences at one relative step."""
    x0 = nlp.x_initial
    steps = relative_step * np.maximum(np.abs(x0), nlp.scale)
    xs = np.vstack([x0, x0 + np.diag(steps)])
    evaluations = nlp.evaluate(xs)
    values = np.array([[e.margin_kg] + [r.value for r in e.residuals] for e in evaluations])
    return (values[1:] - values[0]) / steps[:, None]


@pytest.mark.parametrize("model", ["3dof", "enhanced"])
def test_margin_and_constraints_are_smooth(model: str) -> None:
    """Forward differences at relative steps 1e-4 and 1e-6 agree within 1 % for the margin
    and every constraint against every variable (the paper's reason for keeping discrete
    time out of the NLP). Derivatives that are structurally zero (a placard met by
    construction) must be negligible at both steps instead."""
    nlp = make_nlp(MISSIONS / "heavy_185km.yaml", model)
    coarse = forward_derivatives(nlp, 1e-4)
    fine = forward_derivatives(nlp, 1e-6)
    evaluation = nlp.evaluate(nlp.x_initial[None])[0]
    # A derivative is structurally zero when one scale unit of the variable moves the
    # quantity by less than 1 ppm of its size (event location is converged to 1e-10 s,
    # which is the noise floor of such derivatives at the 1e-6 step).
    magnitude = np.array([abs(evaluation.margin_kg)]
                         + [max(abs(r.value), r.tolerance) for r in evaluation.residuals])
    negligible = 1e-6 * magnitude / nlp.scale[:, None]
    for j in range(coarse.shape[0]):
        for k in range(coarse.shape[1]):
            a, b = coarse[j, k], fine[j, k]
            if max(abs(a), abs(b)) < negligible[j, k]:
                continue
            assert abs(a - b) <= 0.01 * max(abs(a), abs(b)), (j, k, a, b)


def test_scipy_stopping_messages_are_explained() -> None:
    text = explain("Singular matrix C in LSQ subproblem", ["altitude_m"])
    assert "linearly dependent" in text and "altitude_m" in text and "[scipy:" in text
    assert "line search" in explain("Positive directional derivative for linesearch")
    assert explain("something new") == "something new"


def test_margin_continues_smoothly_through_zero() -> None:
    """Inside the NLP the final stage may burn past an empty tank: adding payload takes the
    margin from positive to negative along one smooth curve (no switch of surrogate)."""
    from launchtool.simulation.bindings import apply, bind

    nlp = make_nlp(MISSIONS / "heavy_185km.yaml")
    problem, info = nlp.problem, nlp.info
    payload = bind(info.mission, problem, info, "payload_mass_kg", "test", "payload")
    base = info.mission.payload_mass_kg
    extra = np.linspace(0.0, 6000.0, 13)  # kg of payload: the 3096 kg margin runs out
    margins = []
    for added in extra:
        case = apply(problem, info, [payload], np.array([base + added]))
        trajectory = fly(case, info, record=False)
        assert trajectory.status.cut_off  # (the heaviest short of orbit: suborbital)
        margins.append(trajectory.propellant_margin_kg)
    margins = np.array(margins)
    assert margins[0] > 0.0 > margins[-1]
    assert np.all(np.diff(margins) < 0.0)
    # Smooth through zero: the slope (about -0.85 kg of margin per kg of payload) changes
    # by well under 2 % from one step to the next, across the zero crossing too.
    first = np.diff(margins)
    assert np.max(np.abs(np.diff(first))) < 0.02 * np.max(np.abs(first))


def test_point_mass_drag_vehicle_optimises(tmp_path: Path, vacuum_nlp: TrajectoryNLP) -> None:
    """The known-optimum case flown through an exponential atmosphere by a vehicle with
    point-mass aerodynamics (C_D, C_L_alpha): it converges to a KKT point, and the drag
    costs propellant against the vacuum optimum."""
    mission = yaml.safe_load((DATA / "vacuum_single_stage.yaml").read_text())
    vehicle = yaml.safe_load((DATA / "vacuum_single_stage_vehicle.yaml").read_text())
    vehicle["aerodynamics"] = [{"name": "body", "reference_area_m2": 4.0, "mach": [0.0, 5.0],
                                "drag_coefficient": [0.3, 0.25],
                                "lift_coefficient_slope_per_rad": [0.5, 0.4]}]
    for phase in mission["phases"]:
        phase["aero"] = "body"
    mission["environment"]["atmosphere"] = {"model": "exponential", "density0_kg_m3": 1.225,
                                            "scale_height_m": 7200.0}
    # ftol above the evaluation noise of a flight through air (docs/optimization.md).
    mission["optimization"]["optimizer"]["tolerance"] = 1e-8
    (tmp_path / "vehicle.yaml").write_text(yaml.safe_dump(vehicle))
    mission["vehicle"] = "vehicle.yaml"
    path = tmp_path / "drag_single_stage.yaml"
    path.write_text(yaml.safe_dump(mission, sort_keys=False))
    nlp = make_nlp(path)
    result = optimize(nlp, nlp.info.mission.optimization.optimizer)
    assert result.success, result.message
    assert result.evaluation.status == "inserted"
    assert result.optimality < 1e-4
    vacuum = optimize(vacuum_nlp, vacuum_nlp.info.mission.optimization.optimizer)
    assert vacuum.success
    assert 1.0 < vacuum.evaluation.margin_kg - result.evaluation.margin_kg < 2000.0


def test_sample_q_alpha_placard_is_a_structural_limit_and_is_checked() -> None:
    """The sample's q-alpha placard is 100 kPa deg (docs/sample_vehicles.md), not the
    1.75e5 Pa rad (10^4 kPa deg) it once was, which no flight could exceed: the hand-tuned
    flight sits below it, a pitch-over at the variable's upper bound far above it."""
    import math

    from launchtool.simulation.targets import trajectory_residuals

    problem, info, loaded = prepare(MISSIONS / "heavy_185km.yaml")
    limit = loaded.mission.placards.max_q_alpha_Pa_rad
    assert limit == pytest.approx(1.0e5 * math.pi / 180.0, rel=1e-3)
    residual = {r.name: r for r in trajectory_residuals(fly(problem, info, record=False))}
    assert residual["max_q_alpha_Pa_rad"].satisfied
    assert 0.5 * limit < residual["max_q_alpha_Pa_rad"].value < limit
    steep = problem._replace(steering=problem.steering._replace(
        parameters=problem.steering.parameters.copy()))
    steep.steering.parameters[2, 0] = math.radians(5.0)  # pitch_over rate at its bound
    residual = {r.name: r for r in trajectory_residuals(fly(steep, info, record=False))}
    assert not residual["max_q_alpha_Pa_rad"].satisfied


def test_gto_upper_stage_steering_meets_orbital_elements(tmp_path: Path) -> None:
    """The fast tier's orbital-element check (the full one, 40 variables in both aero forms:
    tests/validation/test_optimize_gto.py): missions/validation/gto_point_mass_phase_fairing
    .yaml with the first-stage nodes fixed at their guess and the 13 upper-stage pitch and
    yaw nodes and the azimuth free. From the guess, which misses inclination, eccentricity,
    RAAN and argument of perigee, the restoration and SLSQP meet every element within
    tolerance, inserted, with first-order optimality below 1e-4."""
    from dataclasses import replace

    from launchtool.config.files import load_mission
    from launchtool.optimize.run import run_optimize

    loaded = load_mission(MISSIONS / "validation" / "gto_point_mass_phase_fairing.yaml")
    settings = loaded.mission.optimization
    assert settings is not None
    variables = [v.model_copy(update={"optimize": v.name.startswith(("upper_burn", "azimuth"))})
                 for v in settings.variables]
    assert sum(v.optimize for v in variables) == 13
    mission = loaded.mission.model_copy(
        update={"optimization": settings.model_copy(update={"variables": variables})})
    outcome = run_optimize(replace(loaded, mission=mission), tmp_path)
    assert outcome.converged, outcome.result.message
    assert outcome.result.evaluation.status == "inserted"
    assert outcome.result.optimality < 1e-4
    equalities = [r for r in outcome.residuals if r.kind == "eq"]
    assert len(equalities) == 4
    for residual in equalities:
        assert abs(residual.error) <= residual.tolerance, residual.name


def test_gradient_reuses_the_point_just_flown(vacuum_nlp: TrajectoryNLP) -> None:
    """Derivatives asked for at the point just evaluated fly the n perturbations only, and
    equal, bit for bit, those of a batch that flies the point too."""
    from launchtool.config.mission import OptimizerSettings
    from launchtool.optimize.driver import _Cache

    settings = OptimizerSettings()
    z = vacuum_nlp.x_initial[vacuum_nlp.free] / vacuum_nlp.scale[vacuum_nlp.free]
    fresh = _Cache(vacuum_nlp, settings)
    before = vacuum_nlp.counters.trajectories
    expected = fresh.gradients(z)
    assert vacuum_nlp.counters.trajectories - before == len(z) + 1
    warm = _Cache(vacuum_nlp, settings)
    values = warm.at(z)
    before = vacuum_nlp.counters.trajectories
    grads = warm.gradients(z)
    assert vacuum_nlp.counters.trajectories - before == len(z)
    for got, want in zip(grads, expected, strict=True):
        assert np.array_equal(got, want)
    assert warm.at(z) is values  # the point's values kept, not flown again


def test_finite_or_is_nan_to_num_on_a_float() -> None:
    from launchtool.optimize.nlp import finite_or

    values = [0.5, -3.0, np.nan, np.inf, -np.inf, 1e300]
    want = np.nan_to_num(np.array(values), nan=-7.0, posinf=1e12, neginf=-1e12)
    assert np.array_equal([finite_or(v, -7.0) for v in values], want)


def test_continuation_starts_on_the_secant_of_its_path() -> None:
    from launchtool.optimize.upper_stage import predicted

    x0, x1 = np.array([1.0, 2.0]), np.array([2.0, 1.0])
    assert np.array_equal(predicted([(0.0, x0)], 0.25, x0), x0)  # one point: itself
    # From 0.25 and 0.75 to 1.0: half a step on along the same line.
    assert np.allclose(predicted([(0.0, x0), (0.25, x0), (0.75, x1)][1:], 1.0, x1),
                       [2.5, 0.5])


class _Linear:
    """A stand-in for the NLP's cache: equalities A z - b, no inequalities, flights
    counted."""

    def __init__(self) -> None:
        self.a = np.array([[2.0, 1.0], [1.0, 3.0]])
        self.b = np.array([1.0, 2.0])
        self.flights = 0

    def at(self, z: np.ndarray):
        self.flights += 1
        return 0.0, 50.0 * np.tanh((self.a @ z - self.b) / 50.0), np.zeros(0)

    def gradients(self, z: np.ndarray):
        self.flights += len(z)
        slope = 1.0 / np.cosh((self.a @ z - self.b) / 50.0) ** 2
        return np.zeros(len(z)), slope[:, None] * self.a, np.zeros((0, len(z)))


def test_restoration_stops_within_the_tolerance_asked() -> None:
    """The least squares run to its end lands on the root; told ``within``, it stops at
    the first point that misses each condition by no more, after fewer flights."""
    from scipy.optimize import Bounds

    from launchtool.optimize.driver import restore_feasibility

    bounds = Bounds(np.full(2, -100.0), np.full(2, 100.0))
    root = np.linalg.solve(_Linear().a, _Linear().b)
    full, early = _Linear(), _Linear()
    z_full = restore_feasibility(full, np.array([40.0, -30.0]), bounds)
    z_early = restore_feasibility(early, np.array([40.0, -30.0]), bounds, within=0.1)
    assert np.allclose(z_full, root, atol=1e-9)
    assert np.max(np.abs(early.a @ z_early - early.b)) <= 0.1
    assert early.flights < full.flights


class _LinearWithPlacard:
    """A stand-in for the NLP's cache: one equality 2 z0 + z1 - 1 (the target) and one
    inequality z1 - 2 >= 0 (a placard), violated where the least squares on the target
    alone lands from (40, -30)."""

    def at(self, z: np.ndarray):
        return 0.0, np.array([2.0 * z[0] + z[1] - 1.0]), np.array([z[1] - 2.0])

    def gradients(self, z: np.ndarray):
        return np.zeros(2), np.array([[2.0, 1.0]]), np.array([[0.0, 1.0]])


def test_restoration_goes_on_to_the_placards_once_the_target_is_met(monkeypatch) -> None:
    """Told ``within``, the target-only pass stops at the first point that meets the
    target so closely, the placard still violated there; the placards' pass starts from
    that point (not from the target's root, ~60 flights on in a re-plan) and ends
    within the tolerance asked of both."""
    import scipy.optimize
    from scipy.optimize import Bounds

    from launchtool.optimize.driver import restore_feasibility

    passes = []
    least_squares = scipy.optimize.least_squares

    def recorded(fun, x0, *args, **kwargs):
        passes.append((kwargs["args"][0], np.array(x0, dtype=float)))
        return least_squares(fun, x0, *args, **kwargs)

    monkeypatch.setattr(scipy.optimize, "least_squares", recorded)
    cache = _LinearWithPlacard()
    z = restore_feasibility(cache, np.array([40.0, -30.0]), Bounds(np.full(2, -100.0),
                                                                    np.full(2, 100.0)),
                            within=0.1)
    _, eq, ineq = cache.at(z)
    assert abs(eq[0]) <= 0.1 and ineq[0] >= -0.1
    assert [placards for placards, _ in passes] == [False, True]
    _, eq_start, ineq_start = cache.at(passes[1][1])
    assert 1e-6 < abs(eq_start[0]) <= 0.1  # met to within, not run down to the root
    assert ineq_start[0] < -0.1

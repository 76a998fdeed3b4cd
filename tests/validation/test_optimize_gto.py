"""The optimiser on an orbital-element target (issue 21, part 2): a geostationary-transfer
ascent with 40 attitude-table variables and strap-ons in two groups converges in both
aerodynamic forms, to optima that differ by the aerodynamic model only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from launchtool.optimize.run import run_optimize
from tests.conftest import MISSIONS

VALIDATION = MISSIONS / "validation"


def extra_drag_dv_mps(outcome, vehicle_sets: dict[str, dict]) -> float:
    """The speed (m/s) the body-axis form loses to drag that the point-mass conversion of
    its coefficients (C_D = C_A, C_L_alpha = C_N_alpha - C_A) does not have, along the
    recorded flight: per unit mass q S [C_A (cos(alpha) - 1) + C_N_alpha sin(alpha)^2]
    (the body-axis drag A cos(alpha) + N sin(alpha) less C_A q S), integrated in time."""
    history = outcome.final.history
    phases = outcome.final.info.mission.phases
    t = history["time"]
    extra = np.zeros_like(t)
    for k, (mach, alpha, q, mass, phase) in enumerate(zip(
            history["mach"], history["alpha_total"], history["dynamic_pressure"],
            history["mass"], history["phase"], strict=True)):
        aero = vehicle_sets[phases[int(phase)].aero]
        axial = np.interp(mach, aero.mach, aero.axial_coefficient_power_on)
        normal = np.interp(mach, aero.mach, aero.normal_force_slope_per_rad)
        extra[k] = q * aero.reference_area_m2 * (
            axial * (np.cos(alpha) - 1.0) + normal * np.sin(alpha) ** 2) / mass
    return float(np.sum(0.5 * (extra[1:] + extra[:-1]) * np.diff(t)))


@pytest.mark.slow
def test_gto_by_orbital_elements_converges_in_both_aero_forms(tmp_path: Path) -> None:
    """missions/validation/gto_body_axis.yaml and gto_point_mass.yaml fly the same vehicle
    and steering guess, the vehicle's aerodynamics given as body-axis C_A, C_N_alpha or as
    their small-angle point-mass conversion C_D = C_A, C_L_alpha = C_N_alpha - C_A. From the
    guess (which misses eccentricity, inclination, RAAN and argument of perigee by a few
    tolerances, so the restoration runs first) both converge to an insertion on every
    element within tolerance with first-order optimality below 1e-4.

    The optima differ by the aerodynamic model only. The conversion is exact at zero angle
    of attack; above it the body-axis drag A cos(alpha) + N sin(alpha) exceeds C_A q S by
    q S [C_A (cos(alpha) - 1) + C_N_alpha sin(alpha)^2], second order in alpha, and the
    lift differs at third order. The optimum flies up to ~18 deg of angle of attack where q
    is small (the attitude tables pitch ahead of the velocity), so the body-axis vehicle loses
    ~7 m/s more to drag (measured on its optimum), ~9 kg of upper-stage propellant; with the
    trajectories re-shaped for each model, the margins differ by 17.9 kg (560.0 kg
    body-axis, 577.9 kg point-mass: 3 %). The test checks the sign and size: the point-mass
    optimum is the better by more than nothing and less than 5 % of the margin, and the
    body-axis optimum does lose speed to that second-order drag."""
    outcomes = {form: run_optimize(VALIDATION / f"gto_{form}.yaml", tmp_path / form)
                for form in ("body_axis", "point_mass")}
    for form, outcome in outcomes.items():
        result = outcome.result
        assert outcome.converged, (form, result.message)
        assert result.evaluation.status == "inserted"
        assert result.optimality < 1e-4, form
        for residual in outcome.residuals:
            if residual.kind == "eq":
                assert abs(residual.error) <= residual.tolerance, (form, residual.name)
    body = outcomes["body_axis"].final.propellant_margin_kg
    point_mass = outcomes["point_mass"].final.propellant_margin_kg
    assert 0.0 < point_mass - body < 0.05 * body
    vehicle = outcomes["body_axis"].final.info.vehicle
    sets = {aero.name: aero for aero in vehicle.aerodynamics}
    assert extra_drag_dv_mps(outcomes["body_axis"], sets) > 1.0


@pytest.mark.slow
def test_gto_with_the_fairing_dropped_at_a_phase_end_converges(tmp_path: Path) -> None:
    """The issue's failure case as its mission was written then: gto_point_mass.yaml with
    the fairing dropped at the end of a phase ending on heating below 1135 W/m^2
    (core_with_fairing), not by a mission-level event. From the same guess it converges to
    an insertion on every element, the fairing dropped while the core still burns (the
    phase order held: core_alone has a length), with first-order optimality below 1e-4."""
    outcome = run_optimize(VALIDATION / "gto_point_mass_phase_fairing.yaml", tmp_path)
    result = outcome.result
    assert outcome.converged, result.message
    assert result.evaluation.status == "inserted"
    assert result.optimality < 1e-4
    for residual in outcome.residuals:
        if residual.kind == "eq":
            assert abs(residual.error) <= residual.tolerance, residual.name
    names = [phase.name for phase in outcome.final.phases]
    fairing, core = (outcome.final.phases[names.index(name)]
                     for name in ("core_with_fairing", "core_alone"))
    assert fairing.end_s == core.start_s
    assert core.duration_s > 0.0

"""Closed-loop upper-stage guidance (docs/guidance.md): optimality against the optimiser,
insensitivity to the stage's performance, plane control, convergence, best effort, and the
commands that fly it.

(Through the command line: tests/cli/test_guidance_cli.py.)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from launchtool.config.loading import read_yaml_mapping
from launchtool.guidance import peg, phase_start
from launchtool.optimize.run import run_optimize
from launchtool.simulation.run import Trajectory, prepare, simulate_file
from launchtool.simulation.targets import trajectory_residuals
from tests.conftest import MISSIONS, TEST_DATA

DATA = TEST_DATA / "guidance"
GUIDED = MISSIONS / "heavy_185km_guided.yaml"
HEAVY = MISSIONS / "heavy_185km.yaml"


def mission_variant(source: Path, folder: Path, name: str,
                    change: Any = None, guided: bool = True) -> Path:
    """A copy of a mission in ``folder`` with absolute file paths, its last phase guided
    (optimisation dropped) when ``guided``, and ``change(data)`` applied."""
    data = read_yaml_mapping(source)  # the tool's reader: 4.67e5 is a number
    data["vehicle"] = str((source.parent / data["vehicle"]).resolve())
    if data.get("wind"):
        data["wind"] = str((source.parent / data["wind"]).resolve())
    data.pop("dispersions", None)
    if guided:
        last = data["phases"][-1]
        last["steering"] = {"law": "guided"}
        last.pop("steps", None)
        data.pop("optimization", None)
    if change is not None:
        change(data)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def target_met(trajectory: Trajectory) -> bool:
    """Every insertion condition within the mission's tolerance."""
    return all(r.satisfied for r in trajectory_residuals(trajectory) if r.kind == "eq")


@pytest.mark.parametrize("case", ["vacuum", "flat", "spherical"])
def test_guided_margin_matches_the_optimised_linear_tangent_law(case: str,
                                                                 tmp_path: Path) -> None:
    """Where the linear-tangent law is the optimum (free space, a flat Earth) or all but
    (a round one), the guidance flies to within 1 kg of what the optimiser finds."""
    source = DATA / f"{case}.yaml"
    optimum = run_optimize(source, tmp_path / "optimize")
    assert optimum.converged, optimum.result.message
    guided = simulate_file(mission_variant(source, tmp_path, "guided"))
    # (The flat Earth's target is met on a path that would come down: suborbital.)
    assert guided.status.cut_off and target_met(guided)
    assert abs(guided.propellant_margin_kg - optimum.final.propellant_margin_kg) < 1.0
    # The cutoff is exact: the speed is the target's (or the local circular speed).
    speed = guided.insertion()["speed_mps"]
    wanted = guided.info.mission.target.inertial_speed_mps or math.sqrt(
        guided.info.mission.environment.earth.gravitational_parameter_m3_s2
        / guided.insertion()["radius_m"])
    assert abs(speed - wanted) < 1e-6


def test_thrust_integrals_are_the_rocket_equation_and_exact_when_turning() -> None:
    ve, tau, t_go = 3000.0, 400.0, 250.0
    stages = np.zeros((peg.MAX_STAGES, peg.ST_SIZE))
    stages[0] = (np.inf, ve, tau)
    burn = np.zeros(peg.MAX_STAGES)
    vgo = ve * math.log(tau / (tau - t_go))
    k = peg.burn_of(vgo, stages, 1, burn)
    assert burn[0] == pytest.approx(t_go, rel=1e-12)
    # No turning: L, J - kL, S, Q - kS of the closed forms (Jaggers' recurrences).
    big_l = vgo
    big_j = big_l * tau - ve * t_go
    big_s = big_l * t_go - big_j
    big_q = big_s * tau - 0.5 * ve * t_go**2
    assert k == pytest.approx(big_j / big_l, rel=1e-12)
    # (8-node Gauss-Legendre: ~1e-9 with the acceleration's pole 150 s beyond the burn.)
    a_v, b_v, a_r, b_r = peg.thrust_integrals(stages, 1, burn, k, 0.0, 0.0)
    assert a_v == pytest.approx(big_l, rel=1e-8)
    assert abs(b_v) < 1e-8 * big_l * t_go
    assert a_r == pytest.approx(big_s, rel=1e-8)
    assert b_r == pytest.approx(big_q - k * big_s, rel=1e-8)
    # Turning by 0.4 rad over the burn, lambda_dot not normal to lambda: a fine trapezoid.
    w2, lam_ldot = (0.4 / t_go) ** 2, 0.3 / t_go
    t = np.linspace(0.0, t_go, 400001)
    s = t - k
    a = ve / (tau - t) / np.sqrt(1.0 + 2.0 * lam_ldot * s + w2 * s * s)
    expected = [np.trapezoid(f, t) for f in (a, a * s, (t_go - t) * a, (t_go - t) * a * s)]
    got = peg.thrust_integrals(stages, 1, burn, k, w2, lam_ldot)
    np.testing.assert_allclose(got, expected, rtol=1e-7)


def test_two_stages_split_the_velocity_to_be_gained() -> None:
    stages = np.zeros((peg.MAX_STAGES, peg.ST_SIZE))
    stages[0] = (100.0, 3000.0, 300.0)  # 100 s left in the first stage
    stages[1] = (np.inf, 3200.0, 500.0)
    burn = np.zeros(peg.MAX_STAGES)
    first = 3000.0 * math.log(300.0 / 200.0)
    peg.burn_of(first + 1000.0, stages, 2, burn)
    assert burn[0] == pytest.approx(100.0, rel=1e-12)
    assert burn[1] == pytest.approx(500.0 * (1.0 - math.exp(-1000.0 / 3200.0)), rel=1e-12)
    peg.burn_of(0.5 * first, stages, 2, burn)  # fits in the first stage
    assert burn[1] == 0.0 and burn[0] < 100.0


@pytest.fixture(scope="module")
def open_loop_optimum(tmp_path_factory: pytest.TempPathFactory):
    """`launchtool optimize missions/heavy_185km.yaml` (the all-open-loop optimum)."""
    outcome = run_optimize(HEAVY, tmp_path_factory.mktemp("heavy_optimum"))
    assert outcome.converged
    return outcome


def test_guided_sample_mission_is_within_the_promised_band_of_the_open_loop_optimum(
        open_loop_optimum) -> None:
    optimum = open_loop_optimum.final.propellant_margin_kg
    guided = simulate_file(GUIDED)
    assert guided.status == "inserted" and target_met(guided)
    assert all(r.satisfied for r in trajectory_residuals(guided))  # placards too
    band = max(20.0, 0.003 * optimum)
    assert abs(guided.propellant_margin_kg - optimum) < band
    # Every guided cycle converged but the few right after the fairing jettison (4.5 t the
    # stage table does not foresee), and the last predicted miss is small.
    h = guided.history
    cycles = np.isfinite(h["time_to_go"])
    flags = h["guidance_converged"][cycles]
    jettison = dict((name, time) for name, time in guided.events)["jettison fairing"]
    after = (h["time"][cycles] >= jettison) & (h["time"][cycles] < jettison + 5.0)
    assert flags.size > 300 and np.all(flags[~after] == 1.0) and np.any(flags[after] == 0.0)
    assert abs(h["guidance_miss_altitude"][-1]) < 1.0


def test_optimiser_plans_while_the_guidance_flies(open_loop_optimum, tmp_path: Path) -> None:
    """From the hand-tuned first stage of heavy_185km, optimize shapes the first-stage
    variables with the guided upper stages: no worse than the open-loop optimum by more
    than a few kg."""
    hand_tuned = read_yaml_mapping(HEAVY)["phases"]

    def first_stage_as_hand_tuned(data: dict) -> None:
        for phase, original in zip(data["phases"], hand_tuned, strict=True):
            if phase["steering"]["law"] in ("pitch_over", "pitch_rate"):
                phase["steering"] = original["steering"]

    mission = mission_variant(GUIDED, tmp_path, "planned", first_stage_as_hand_tuned,
                              guided=False)
    outcome = run_optimize(mission, tmp_path / "optimize")
    optimum = open_loop_optimum.final.propellant_margin_kg
    assert outcome.converged
    assert outcome.initial.propellant_margin_kg < optimum - 2000.0  # a real start
    assert outcome.final.propellant_margin_kg > optimum - 5.0


@pytest.mark.parametrize("element_change", [
    {"thrust_vac_N": 1.02},  # +2 % thrust (same flow: higher Isp too)
    {"isp_vac_s": 0.99},  # -1 % Isp (same thrust: more flow)
], ids=["thrust+2%", "isp-1%"])
def test_upper_stage_performance_errors_are_absorbed(element_change: dict, open_loop_optimum,
                                                     tmp_path: Path) -> None:
    vehicle = read_yaml_mapping(MISSIONS / "vehicles" / "heavy_titan4_class.yaml")
    for element in vehicle["elements"]:
        if element["name"] == "core2":
            for key, factor in element_change.items():
                element[key] *= factor
    vehicle_path = tmp_path / "vehicle.yaml"
    vehicle_path.write_text(yaml.safe_dump(vehicle, sort_keys=False))

    def use_vehicle(data: dict) -> None:
        data["vehicle"] = str(vehicle_path)

    flown = simulate_file(mission_variant(GUIDED, tmp_path, "dispersed", use_vehicle,
                                          guided=False))
    assert flown.status == "inserted" and target_met(flown)
    residuals = {r.name: abs(r.error) for r in trajectory_residuals(flown)}
    # The open-loop optimum flown with the same stage misses by far more.
    open_loop = simulate_file(mission_variant(HEAVY, tmp_path, "open_loop", use_vehicle,
                                              guided=False), open_loop_optimum.steering_path)
    missed = {r.name: abs(r.error) for r in trajectory_residuals(open_loop)}
    assert missed["altitude_m"] > 100.0 * max(residuals["altitude_m"], 0.1)


def _heading_state(azimuth_deg: float):
    def change(data: dict) -> None:
        a = math.radians(azimuth_deg)
        data["initial_state"]["latitude_deg"] = 28.5
        data["initial_state"]["velocity_ned_mps"] = [3000.0 * math.cos(a),
                                                     3000.0 * math.sin(a), -200.0]
    return change


def test_launch_azimuth_error_is_corrected_to_the_target_inclination(tmp_path: Path) -> None:
    nominal = simulate_file(mission_variant(DATA / "spherical.yaml", tmp_path, "nominal",
                                            _heading_state(60.0)))
    inclination = nominal.insertion()["inclination_deg"]

    def off_by_one_degree(data: dict) -> None:
        _heading_state(61.0)(data)
        data["target"]["inclination_deg"] = inclination
        data["target"]["tolerances"]["inclination_deg"] = 0.01

    corrected = simulate_file(mission_variant(DATA / "spherical.yaml", tmp_path, "corrected",
                                              off_by_one_degree))
    assert corrected.status == "inserted" and target_met(corrected)
    assert abs(corrected.insertion()["inclination_deg"] - inclination) < 0.01
    # Without the inclination target the guidance holds the plane it engaged in.
    uncorrected = simulate_file(mission_variant(DATA / "spherical.yaml", tmp_path, "held",
                                                _heading_state(61.0)))
    assert abs(uncorrected.insertion()["inclination_deg"] - inclination) > 0.3


def test_time_to_go_converges_from_a_poor_guess_within_five_cycles() -> None:
    problem, _, _ = prepare(DATA / "spherical.yaml")
    y = problem.initial_state
    propulsion = problem.propulsion
    mass = propulsion.inert_mass_kg[0] + y[problem.layout.propellant]
    stages = np.zeros((peg.MAX_STAGES, peg.ST_SIZE))
    stages[0] = (np.inf, 320.0 * 9.80665, mass / (5.0e5 / (320.0 * 9.80665)))
    target = peg.GuidanceTarget(185000.0, peg.SPEED_CIRCULAR, 0.0, 0.0, 0.0,
                                peg.PLANE_ENGAGEMENT, 0.0, 0.0)
    gs, gw = np.zeros(peg.GS_SIZE), np.zeros((peg.GW_ROWS, 3))
    ps, burn = np.zeros(phase_start.PS_IGNITION + 1), np.zeros(peg.MAX_STAGES)
    peg.engage(problem.earth, target, y, stages, 1, gs, gw, burn)
    converged = peg.peg_cycle(problem.earth, target, 0.0, y, stages, 1, 40, gs, ps, gw, burn)
    assert ps[phase_start.PS_G_CONVERGED] == 1.0
    # A poor guess: 30 % too much velocity to be gained, 10 deg off in direction.
    gs[peg.GS_VGO:peg.GS_VGO + 3] *= 1.3
    c, s = math.cos(0.17), math.sin(0.17)
    vx, vy = gs[peg.GS_VGO], gs[peg.GS_VGO + 1]
    gs[peg.GS_VGO], gs[peg.GS_VGO + 1] = c * vx - s * vy, s * vx + c * vy
    t_go, flags = [], []
    for _ in range(12):
        t_go.append(peg.peg_cycle(problem.earth, target, 0.0, y, stages, 1, 1, gs, ps, gw,
                                  burn))
        flags.append(ps[phase_start.PS_G_CONVERGED])
    assert abs(t_go[0] - converged) > 0.05 * converged  # really poor
    # The time to go within 1 % in five cycles; the velocity miss within tolerance soon
    # after, and it stays there.
    assert all(abs(t - converged) < 0.01 * converged for t in t_go[4:])
    assert flags[-3:] == [1.0] * 3 and abs(t_go[-1] - converged) < 1e-3 * converged


def test_a_stage_too_small_ends_depleted_with_best_effort(tmp_path: Path) -> None:
    def short_of_propellant(data: dict) -> None:
        data["vehicle"] = str(tmp_path / "small.yaml")

    vehicle = read_yaml_mapping(DATA / "upper_stage_vehicle.yaml")
    vehicle["elements"][0]["propellant_mass_kg"] = 4000.0
    (tmp_path / "small.yaml").write_text(yaml.safe_dump(vehicle))
    flown = simulate_file(mission_variant(DATA / "spherical.yaml", tmp_path, "short",
                                          short_of_propellant))
    assert flown.status == "propellant_depleted"
    assert np.all(np.isfinite(flown.state))
    assert flown.propellant[0] == pytest.approx(0.0, abs=1e-6)
    burn = 4000.0 / (5.0e5 / (320.0 * 9.80665))
    assert flown.time_s == pytest.approx(burn, rel=1e-9)  # flown to the last kilogram


def test_every_guided_miss_is_explained() -> None:
    from launchtool.dispersions.statistics import guided_misses
    from launchtool.simulation.results import Status

    status = [Status.INSERTED] * 3 + [Status.PROPELLANT_DEPLETED, Status.IMPACT]
    table = {"status": np.array([s.code for s in status]),
             "target_met": np.array([1.0, 0.0, 0.0, 0.0, 0.0]),
             "guidance_converged": np.array([1.0, 0.0, 1.0, 0.0, np.nan])}
    assert guided_misses(table) == {
        "propellant_depleted": 1, "off_target_guidance_not_converged": 1,
        "off_target_guidance_converged": 1, "ended_before_guidance": 1}


def test_readme_guided_figures_are_the_code_s() -> None:
    readme = (MISSIONS.parent / "README.md").read_text()
    block = readme[readme.index("$ launchtool simulate missions/heavy_185km_guided.yaml"):]
    stated = float(block.split("propellant margin ")[1].split(" kg")[0])
    assert stated == round(simulate_file(GUIDED, record=False).propellant_margin_kg, 1)


def test_compare_with_guided_upper_stages(tmp_path: Path) -> None:
    """`compare` on the guided twin: no re-optimisation, each model's upper stages steered
    from its own hand-over; the enhanced 3DOF still stands in for the 6DOF."""
    from launchtool.compare.report import compare_document
    from launchtool.compare.run import run_compare

    outcome = run_compare(GUIDED, tmp_path)
    assert all(run.upper is None and run.converged for run in outcome.runs.values())
    document = compare_document(outcome)
    assert document["claim_met"] is True
    assert document["upper_stage"].startswith("guided")
    component = outcome.margin_component_kg
    assert component["3dof_vs_6dof"] > 300.0 and abs(component["enhanced_vs_6dof"]) < 5.0
    assert document["first_stage"]["attitude_rms_deg"]["enhanced_vs_6dof"] < 0.05

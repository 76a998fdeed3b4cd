"""The day's first-stage design in a measured wind (optimize/day_of_launch.py,
docs/flight_day.md): the calm-wind optimum reproduced, a family of winds scaled until no
design holds q-alpha (its threshold found apart, by flights alone), the placard fraction
held, the filter, the verdicts (a placard, the propellant, the optimiser's failure) and
the design flown in another wind.

The plan is the sample mission with guided upper stages (missions/heavy_185km_guided.yaml):
its first-stage values, the optimum in the design wind, are the warm start.
"""

from __future__ import annotations

import math
import pickle
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from launchtool.config.files import (
    LoadedMission,
    SteeringFile,
    apply_steering,
    load_mission,
)
from launchtool.config.wind import WindProfile, load_wind_profile
from launchtool.errors import InputError
from launchtool.optimize.day_of_launch import (
    HELD_TOLERANCE,
    DayDesign,
    DayOfLaunchDesigner,
    DesignSettings,
    NoGo,
    NoGoReason,
    first_stage_variables,
    running_mean_profile,
)
from launchtool.optimize.run import run_optimize
from launchtool.simulation.bindings import apply, bind
from launchtool.simulation.problem import compile_mission
from launchtool.simulation.records import wind_record
from launchtool.simulation.run import fly
from launchtool.simulation.targets import trajectory_residuals
from tests.conftest import MISSIONS, WINDS
from tests.day_of_launch_support import early_peak_q_alpha, low_level_scaled, q_alpha_threshold

GUIDED = MISSIONS / "heavy_185km_guided.yaml"
Q_ALPHA_LIMIT = 1745.0  # the sample mission's placard, Pa rad
# q-alpha held at 0.9 of its limit, max q at its own: the sample vehicle rides max q in the
# seasonal plan, and at 0.9 of it no design flies the design wind (see test below).
Q_ALPHA_AT_90 = DesignSettings(placard_fractions={"max_dynamic_pressure_Pa": 1.0})


@pytest.fixture(scope="module")
def plan() -> LoadedMission:
    return load_mission(GUIDED)


@pytest.fixture(scope="module")
def design_wind() -> WindProfile:
    return load_wind_profile(WINDS / "design_cape_winter_95.csv")


def with_placards(loaded: LoadedMission, **limits: float) -> LoadedMission:
    """The mission with some placards' limits changed (in memory)."""
    mission = loaded.mission
    placards = mission.placards.model_copy(update=limits)
    return replace(loaded, mission=mission.model_copy(update={"placards": placards}))


# -- the filter --------------------------------------------------------------------------------
def test_running_mean_has_the_boxcar_gain_and_holds_the_ends() -> None:
    """Known answers: a sinusoid of wavelength W comes out times sin(pi x) / (pi x),
    x = L / W (zero for W = L / n); a linear profile stays as it is inside, and at the
    bottom, where the profile holds its first value below, the mean over [-L/2, L/2] of
    a + b h is a + b L / 8."""
    length = 1000.0
    altitude = np.arange(0.0, 30000.0 + 1.0, 2.5)
    for wavelength in (250.0, 500.0, 1500.0, 4000.0):
        ripple = np.sin(2 * np.pi * altitude / wavelength)
        smoothed = running_mean_profile(WindProfile("r", altitude, ripple, 2 * ripple), length)
        x = length / wavelength
        gain = math.sin(math.pi * x) / (math.pi * x)
        inside = (smoothed.altitude_m > length) & (smoothed.altitude_m < 29000.0)
        expected = gain * np.sin(2 * np.pi * smoothed.altitude_m[inside] / wavelength)
        # Linear interpolation of the sampled sine: errors ~ (2.5 pi / W)^2 / 6 < 2e-4.
        assert np.max(np.abs(smoothed.north_mps[inside] - expected)) < 2e-4, wavelength
        assert np.max(np.abs(smoothed.east_mps[inside] - 2 * expected)) < 4e-4, wavelength
    linear = running_mean_profile(WindProfile("l", np.array([0.0, 10000.0]),
                                              np.array([3.0, 23.0]), np.array([-1.0, -1.0])),
                                  length)
    assert linear.north_mps[0] == pytest.approx(3.0 + 0.002 * length / 8, rel=1e-12)
    inside = (linear.altitude_m >= length / 2) & (linear.altitude_m <= 10000.0 - length / 2)
    np.testing.assert_allclose(linear.north_mps[inside], 3.0 + 0.002 * linear.altitude_m[inside],
                               rtol=1e-12)
    np.testing.assert_allclose(linear.east_mps, -1.0, rtol=1e-12)
    assert linear.altitude_m[1] - linear.altitude_m[0] == pytest.approx(length / 10)
    calm = WindProfile.calm()
    assert running_mean_profile(calm, length) is calm
    with pytest.raises(ValueError, match="positive"):
        running_mean_profile(linear, 0.0)


def test_a_short_ripple_designs_like_the_profile_it_rides_on(plan: LoadedMission) -> None:
    """A 5 m/s, 500 m ripple on the season's mean wind moves the unfiltered design by more
    than 100 kg; with a 1 km running mean (two wavelengths: its gain there is zero) it
    designs like the smooth profile, filtered the same way, within 0.1 kg."""
    mean = load_wind_profile(WINDS / "cape_winter_mean.csv")
    altitude = np.arange(0.0, 30000.0 + 1.0, 50.0)
    north = np.interp(altitude, mean.altitude_m, mean.north_mps)
    east = np.interp(altitude, mean.altitude_m, mean.east_mps)
    ripple = 5.0 * np.sin(2 * np.pi * altitude / 500.0)
    smooth = WindProfile("smooth", altitude, north, east)
    rippled = WindProfile("rippled", altitude, north, east + ripple)
    margins = {}
    values = {}
    for filter_m in (None, 1000.0):
        designer = DayOfLaunchDesigner(plan, replace(Q_ALPHA_AT_90, filter_m=filter_m))
        for name, wind in (("smooth", smooth), ("rippled", rippled)):
            result = designer.design(wind)
            assert isinstance(result, DayDesign), (filter_m, name, result)
            margins[filter_m, name] = result.margin_kg
            values[filter_m, name] = np.array(list(result.values.values()))
    assert margins[None, "smooth"] - margins[None, "rippled"] > 100.0
    assert abs(margins[1000.0, "smooth"] - margins[1000.0, "rippled"]) < 0.1
    np.testing.assert_allclose(values[1000.0, "rippled"], values[1000.0, "smooth"], atol=2e-3)


# -- the variables and the settings ------------------------------------------------------------
def test_the_first_stage_variables_are_those_before_the_upper_stage() -> None:
    mission = load_mission(MISSIONS / "heavy_185km.yaml").mission
    assert first_stage_variables(mission) == ["x1_pitch_over_rate", "srm_late_pitch_rate",
                                              "core1_ignition_pitch_rate"]


@pytest.mark.parametrize(("settings", "message"), [
    (DesignSettings(variables=("nope",)), "'nope', which is not a variable"),
    (DesignSettings(variables=("core2_pitch_rate",)), "steers the upper stage"),
    (DesignSettings(placard_fraction=0.0), "a fraction in \\(0, 1\\]"),
    (DesignSettings(placard_fractions={"max_q_alpha_Pa_rad": 1.2}), "a fraction in"),
    (DesignSettings(placard_fractions={"max_mach": 0.9}), "not max_mach"),
])
def test_bad_settings_are_input_errors(settings: DesignSettings, message: str) -> None:
    """The open-loop mission: its upper-stage variables exist, but the design makes the upper
    stage guided."""
    with pytest.raises(InputError, match=message):
        DayOfLaunchDesigner(load_mission(MISSIONS / "heavy_185km.yaml"), settings)


def test_named_variables_alone_are_designed(plan: LoadedMission,
                                            design_wind: WindProfile) -> None:
    """Only the pitch-over rate: the other two keep the plan's values."""
    designer = DayOfLaunchDesigner(plan, replace(Q_ALPHA_AT_90,
                                                 variables=("x1_pitch_over_rate",)))
    result = designer.design(low_level_scaled(design_wind, 1.5))
    assert isinstance(result, DayDesign)
    steering = plan.mission.phases
    assert list(result.values) == ["x1_pitch_over_rate"]
    assert result.values["x1_pitch_over_rate"] != steering[2].steering.rate_deg_s
    assert result.steering["phases"] == {
        "pitch_over": {"rate_deg_s": result.values["x1_pitch_over_rate"]}}


# -- known answers -----------------------------------------------------------------------------
def test_a_calm_day_reproduces_the_calm_wind_optimum(plan: LoadedMission,
                                                     tmp_path: Path) -> None:
    """The day's design in a calm measured wind against `optimize` of the same variables,
    upper stages guided, on a copy of the mission flown in winds/calm.csv with the
    placards at 0.9 of their limits (the fraction the design holds them at), solved to a
    tolerance of 1e-10: within 0.1 kg. The copy's max q limit is 50 kPa: at the sample
    mission's 40 kPa no design flies calm air (next test)."""
    raised = with_placards(plan, max_dynamic_pressure_Pa=50000.0)
    result = DayOfLaunchDesigner(raised).design(WindProfile.calm())
    assert isinstance(result, DayDesign)

    reference = replace(with_placards(raised, max_dynamic_pressure_Pa=45000.0,
                                      max_q_alpha_Pa_rad=0.9 * Q_ALPHA_LIMIT),
                        wind=load_wind_profile(WINDS / "calm.csv"))
    optimization = reference.mission.optimization
    assert optimization is not None
    tight = optimization.model_copy(update={"optimizer": optimization.optimizer.model_copy(
        update={"tolerance": 1e-10})})
    reference = replace(reference, mission=reference.mission.model_copy(
        update={"optimization": tight}))
    optimum = run_optimize(reference, tmp_path)
    assert optimum.converged
    assert abs(result.margin_kg - optimum.final.propellant_margin_kg) < 0.1
    np.testing.assert_allclose(list(result.values.values()), optimum.result.x, atol=1e-3)
    # The optimum rides max q: the fraction is what holds it there.
    assert result.placards["max_dynamic_pressure_Pa"] == pytest.approx(45000.0, rel=1e-4)


def test_calm_air_is_a_max_q_no_go_for_the_sample_mission(plan: LoadedMission) -> None:
    """Known answer: max q (about 55 s) comes before srm_late_burn (90 s), so only the
    pitch-over rate moves it, and it rises with the rate over its whole range [2, 5] deg/s:
    the slowest pitch-over, at the bound, is the best any design does, 41.15 kPa, above
    the 40 kPa limit, let alone 0.9 of it. In calm air there is no tailwind to lower the
    airspeed at max q."""
    problem, info = compile_mission(plan)
    designer = DayOfLaunchDesigner(plan)
    builder_x = [b.initial for b in designer.bindings]
    peaks = []
    for rate in np.linspace(2.0, 5.0, 13):
        x = np.array([rate, *builder_x[1:]])
        case = apply(problem._replace(wind=wind_record(WindProfile.calm())), info,
                     [b.binding for b in designer.bindings], x)
        peaks.append(fly(case, info, record=False).placards.max_dynamic_pressure_Pa)
    assert np.all(np.diff(peaks) > 0)
    lowest = peaks[0]
    assert 40000.0 < lowest < 42000.0
    for settings in (DesignSettings(), Q_ALPHA_AT_90):
        result = DayOfLaunchDesigner(plan, settings).design(WindProfile.calm())
        assert isinstance(result, NoGo)
        assert result.reason == NoGoReason.MAX_DYNAMIC_PRESSURE and result.reason.physical
        assert result.placards["max_dynamic_pressure_Pa"] == pytest.approx(lowest, rel=1e-5)
        assert result.values["x1_pitch_over_rate"] == pytest.approx(2.0, abs=1e-4)
        assert "max_dynamic_pressure_Pa" in result.detail


def test_winds_scaled_beyond_the_q_alpha_threshold_are_no_go_days(
        plan: LoadedMission, design_wind: WindProfile) -> None:
    """The design wind with its lowest 3 km scaled by k. The threshold k* is found apart,
    by flights alone: q-alpha peaks in the pitch-over (the first stage flies at zero angle of
    attack from 25 to 90 s), before any other variable acts, and there it rises with the
    pitch-over rate, so the slowest pitch-over (2 deg/s, the bound) is the best any design
    does; k* is where that best reaches 0.9 x 1745 Pa rad (bisection). Exactly the profiles
    beyond k* are no-go days, for q-alpha; the others have a design that holds every
    placard, checked on its own flight."""
    designer = DayOfLaunchDesigner(plan, Q_ALPHA_AT_90)
    rest = np.array([-0.5, 0.45])
    later = [early_peak_q_alpha(designer, low_level_scaled(design_wind, 2.0),
                                np.array([2.0, *r])) for r in (rest, [-1.5, -1.5], [0.5, 0.5])]
    assert later[0] == later[1] == later[2]  # the other variables act later
    limit = 0.9 * Q_ALPHA_LIMIT

    def best(k: float) -> float:
        return early_peak_q_alpha(designer, low_level_scaled(design_wind, k),
                                  np.array([2.0, *rest]))

    assert best(1.0) < limit < best(4.0)
    threshold = q_alpha_threshold(designer, design_wind, rest, limit)
    assert 2.0 < threshold < 2.5  # where it came out (2.2223): the set below straddles it

    scales = [1.0, 1.5, 2.0, threshold - 0.02, threshold + 0.02, 2.5, 3.0, 4.0]
    for k in scales:
        wind = low_level_scaled(design_wind, k)
        result = designer.design(wind)
        if k > threshold:
            # No design does better than the slowest pitch-over, at any scale flown.
            rates = np.linspace(2.0, 5.0, 7)
            peaks = [early_peak_q_alpha(designer, wind, np.array([r, *rest])) for r in rates]
            assert np.all(np.diff(peaks) > 0) and peaks[0] > limit, k
            assert isinstance(result, NoGo), k
            assert result.reason == NoGoReason.MAX_Q_ALPHA, (k, result)
            assert result.placards["max_q_alpha_Pa_rad"] >= peaks[0] * (1 - 1e-6)
            assert result.values["x1_pitch_over_rate"] == pytest.approx(2.0, abs=1e-4)
        else:
            assert isinstance(result, DayDesign), (k, result)
            flight = designer.fly(result, designer.design_wind(wind), record=False)
            assert flight.propellant_margin_kg == result.margin_kg
            assert flight.placards.max_q_alpha_Pa_rad <= limit * (1 + HELD_TOLERANCE)
            assert flight.placards.max_dynamic_pressure_Pa <= 40000.0 * (1 + HELD_TOLERANCE)
            assert all(r.satisfied for r in trajectory_residuals(flight) if r.kind == "eq")


def test_the_placard_fraction_is_held(plan: LoadedMission, design_wind: WindProfile) -> None:
    """The design wind with its lowest 3 km doubled: held at 0.9 of its limit, q-alpha is
    active at the design (within the stated tolerance, HELD_TOLERANCE = 1e-4 of the
    limit); at the full limit the design flies more q-alpha than 0.9 of it and keeps more
    propellant: the fraction is what the design paid for."""
    wind = low_level_scaled(design_wind, 2.0)
    at_90 = DayOfLaunchDesigner(plan, Q_ALPHA_AT_90).design(wind)
    at_100 = DayOfLaunchDesigner(plan, DesignSettings(placard_fraction=1.0)).design(wind)
    assert isinstance(at_90, DayDesign) and isinstance(at_100, DayDesign)
    limit = 0.9 * Q_ALPHA_LIMIT
    assert at_90.limits["max_q_alpha_Pa_rad"] == pytest.approx(limit)
    assert limit * (1 - 1e-3) < at_90.placards["max_q_alpha_Pa_rad"] <= limit * (
        1 + HELD_TOLERANCE)
    assert at_100.placards["max_q_alpha_Pa_rad"] > limit * 1.005
    assert at_100.margin_kg > at_90.margin_kg + 100.0
    # The fairing jettison is on the heating threshold: that placard stays at its limit.
    assert at_90.limits["max_fairing_heating_W_m2"] == 1135.0


# -- the verdicts ------------------------------------------------------------------------------
def test_a_payload_no_design_lifts_is_a_propellant_no_go(plan: LoadedMission,
                                                         design_wind: WindProfile) -> None:
    """12.3 t more payload than the sample mission's: every placard held, but the final
    stage runs dry (the guided stage's best effort burns past an empty tank in the NLP)."""
    heavy = replace(plan, mission=plan.mission.model_copy(update={"payload_mass_kg": 30000.0}))
    result = DayOfLaunchDesigner(heavy, Q_ALPHA_AT_90).design(design_wind)
    assert isinstance(result, NoGo)
    assert result.reason == NoGoReason.PROPELLANT and result.reason.physical
    assert "more propellant" in result.detail


def test_an_optimiser_failure_is_not_a_physical_no_go(plan: LoadedMission) -> None:
    """With one SLSQP iteration a solve, profile_01's day (where the plan breaks max q by
    8 %) is not designed; with the default iteration limit it is: the first is
    ``not_converged``, which is no verdict on the wind."""
    wind = load_wind_profile(WINDS / "cape_winter_set" / "profile_01.csv")
    failed = DayOfLaunchDesigner(plan, replace(Q_ALPHA_AT_90, max_iterations=1)).design(wind)
    assert isinstance(failed, NoGo)
    assert failed.reason == NoGoReason.NOT_CONVERGED and not failed.reason.physical
    assert isinstance(DayOfLaunchDesigner(plan, Q_ALPHA_AT_90).design(wind), DayDesign)


# -- flying a design ---------------------------------------------------------------------------
def test_the_design_flies_as_its_steering_file_and_in_another_wind(
        plan: LoadedMission, design_wind: WindProfile) -> None:
    """The design's steering document, applied to the plan as `simulate --steering` does
    and flown in the measured wind, is the design's flight. Flown in another wind (the
    launch-time one) and with 100 kg more payload, the guided upper stage still inserts on
    target, and the payload costs at least what the rocket equation asks of the final stage
    alone to keep its mass ratio m0 / mf: 100 kg x (1 - mf / m0)."""
    measured = low_level_scaled(design_wind, 1.5)
    designer = DayOfLaunchDesigner(plan, Q_ALPHA_AT_90)
    result = designer.design(measured)
    assert isinstance(result, DayDesign)
    steering = SteeringFile.model_validate(result.steering)
    steered = replace(plan, mission=apply_steering(plan.mission, steering, Path("day.yaml")))
    replay = fly(*compile_mission(replace(steered, wind=measured)), record=False)
    assert replay.propellant_margin_kg == pytest.approx(result.margin_kg, abs=1e-6)

    launch = design_wind  # the low-level wind changed by a third until launch
    payload = designer.info.mission.payload_mass_kg
    heavier = bind(designer.info.mission, designer.problem, designer.info, "payload_mass_kg",
                   "test", "payload")
    flown = designer.fly(result, launch)
    dispersed = designer.fly(result, launch, [heavier], np.array([payload + 100.0]),
                             record=False)
    for flight in (flown, dispersed):
        assert flight.status == "inserted"
        assert all(r.satisfied for r in trajectory_residuals(flight) if r.kind == "eq")
    assert flown.propellant_margin_kg != result.margin_kg
    mass = flown.history["mass"][flown.history["phase"] == len(plan.mission.phases) - 1]
    final_stage_alone = 100.0 * (1.0 - mass[-1] / mass[0])
    assert final_stage_alone > 40.0
    drop = flown.propellant_margin_kg - dispersed.propellant_margin_kg
    assert drop > final_stage_alone


def test_a_pickled_designer_designs_the_same_bits(plan: LoadedMission,
                                                  design_wind: WindProfile) -> None:
    """What a dispersion worker gets: the designer pickled, the same design to the bit."""
    designer = DayOfLaunchDesigner(plan, replace(Q_ALPHA_AT_90, filter_m=500.0))
    copy = pickle.loads(pickle.dumps(designer))
    wind = low_level_scaled(design_wind, 2.0)
    assert copy.design(wind) == designer.design(wind)

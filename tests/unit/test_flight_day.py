"""The flight-day procedure (dispersions/flight_day.py, docs/flight_day.md): a set of winds
scaled until no design holds q-alpha gives exactly those days no-go, for q-alpha; the
launch-time wind is the measured one plus the sample's own change; the statistics are
conditioned on launch; availability and the paired gain have their known counts; the
default procedure; the block's bad input.

The plan is the sample mission with guided upper stages (missions/heavy_185km_guided.yaml),
flying its own steering (the design wind's optimum): the procedure is built directly, no
plan is optimised.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from launchtool.config.dispersions import FlightDaySettings
from launchtool.config.wind import WindProfile, load_wind_profile
from launchtool.dispersions.flight_day import (
    WIND_CHANGE_SPAWN_KEY,
    FlightDay,
    availability,
    margin_gain,
)
from launchtool.dispersions.inputs import load_inputs
from launchtool.dispersions.run import default_procedure
from launchtool.dispersions.statistics import (
    StatisticsSettings,
    SuccessRule,
    flight_performance_reserve,
    summarise,
)
from launchtool.errors import InputError
from launchtool.optimize.day_of_launch import VERDICTS, NoGoReason
from launchtool.simulation.results import Status
from launchtool.winds.change import launch_time_profile, load_change_model
from launchtool.winds.sets import profile_csv
from tests.conftest import MISSIONS, REPO, WINDS
from tests.day_of_launch_support import q_alpha_threshold

GUIDED = MISSIONS / "heavy_185km_guided.yaml"
HEAVY = MISSIONS / "heavy_185km.yaml"
CHANGE = REPO / "winds" / "cape_canaveral_change" / "cape_canaveral_wind_change.h5"
Q_ALPHA_LIMIT = 1745.0  # the sample mission's placard, Pa rad
# The low-level scales of the design wind in the set: three below the threshold k* (about
# 2.22, found by flights in the test), three above it.
SCALES = (1.0, 1.5, 1.9, 2.6, 3.0, 4.0)


def _scaled_set(folder: Path, lead_time_h: float = 0.0) -> Path:
    """A dispersion file whose only input is the wind: a folder of the design wind scaled
    in its lowest 3 km by each of SCALES, and calm air; q-alpha held at 0.9, max q at its
    limit (the plan rides it)."""
    from tests.day_of_launch_support import low_level_scaled

    winds = folder / "winds"
    winds.mkdir()
    design = load_wind_profile(WINDS / "design_cape_winter_95.csv")
    for k in SCALES:
        profile = low_level_scaled(design, k)
        (winds / f"scaled_{k:.1f}.csv").write_text(profile_csv(
            profile.altitude_m, profile.east_mps, profile.north_mps, [f"design x{k:g} low"]))
    (winds / "zz_calm.csv").write_text((WINDS / "calm.csv").read_text())
    block = {"placard_fractions": {"max_dynamic_pressure_Pa": 1.0},
             "lead_time_h": lead_time_h}
    if lead_time_h:
        block.update(change_model=str(CHANGE), month=1)
    path = folder / "set.yaml"
    path.write_text(yaml.safe_dump({"wind": {"choose_from": "winds"}, "flight_day": block}))
    return path


@pytest.fixture(scope="module")
def scaled(tmp_path_factory: pytest.TempPathFactory) -> FlightDay:
    folder = tmp_path_factory.mktemp("scaled")
    inputs = load_inputs(GUIDED, None, _scaled_set(folder))
    return FlightDay(inputs.planning, "3dof", inputs, 0)


def test_exactly_the_winds_beyond_the_threshold_are_q_alpha_no_go_days(
        scaled: FlightDay) -> None:
    """k* is found apart, by flights alone (tests/day_of_launch_support.py). Every profile
    scaled beyond it is a no-go day for q-alpha, every one below is a go day that flies its
    design in its (unchanged: no lead time) wind within the placards; calm air is a max q
    no-go (the slowest pitch-over still rides above 40 kPa: tests/unit/test_day_of_launch.py)."""
    design = load_wind_profile(WINDS / "design_cape_winter_95.csv")
    threshold = q_alpha_threshold(scaled.designer, design, np.array([-0.5, 0.45]),
                                  0.9 * Q_ALPHA_LIMIT)
    assert SCALES[2] + 0.2 < threshold < SCALES[3] - 0.2
    labels = scaled.inputs[0].labels
    for j, label in enumerate(labels):
        flown = scaled.fly(np.array([float(j)]), j)
        result = flown.result
        if label == "zz_calm.csv":
            assert result.status == Status.NO_GO and not flown.launched
            assert result.no_go_reason == NoGoReason.MAX_DYNAMIC_PRESSURE
            continue
        k = float(label.removeprefix("scaled_").removesuffix(".csv"))
        if k > threshold:
            assert result.status == Status.NO_GO and not result.go, label
            assert result.no_go_reason == NoGoReason.MAX_Q_ALPHA, label
            assert math.isnan(result.propellant_margin_kg)
            assert math.isnan(result.placards.max_q_alpha_Pa_rad)  # not launched
            assert result.design_max_q_alpha_Pa_rad > 0.9 * Q_ALPHA_LIMIT
        else:
            assert result.go and result.status == Status.INSERTED and result.target_met, label
            # No lead time: the launched flight is the design's own flight.
            assert result.propellant_margin_kg == result.design_margin_kg
            assert result.placards.max_q_alpha_Pa_rad <= 0.9 * Q_ALPHA_LIMIT * (1 + 1e-4)
        # The seasonal plan flew the same day, paired.
        assert result.plan_status is not None
        assert result.trajectories > 2


def test_a_row_holds_the_verdict_and_the_paired_plan(scaled: FlightDay) -> None:
    go = scaled.fly(np.array([0.0]), 0).result.row()  # design x1.0: a go day
    assert go["go"] == 1.0 and go["no_go_reason"] == VERDICTS.index("go") == 0
    assert go["plan_status"] == Status.INSERTED.code and np.isfinite(go["plan_margin_kg"])
    assert set(go) >= set(FlightDay.columns)
    no_go = scaled.fly(np.array([5.0]), 5).result.row()  # x4.0
    assert no_go["go"] == 0.0 and no_go["status"] == Status.NO_GO.code
    assert VERDICTS[int(no_go["no_go_reason"])] == NoGoReason.MAX_Q_ALPHA


def test_the_launch_wind_is_the_measured_one_plus_the_samples_own_change(
        tmp_path: Path) -> None:
    """Sample i's change is drawn from SeedSequence(seed, spawn_key=(i, 2)), over the lead
    time: the same profile as launch_time_profile with that generator, another for another
    sample, none for the undispersed sample."""
    inputs = load_inputs(GUIDED, None, _scaled_set(tmp_path, lead_time_h=3.0))
    procedure = FlightDay(inputs.planning, "3dof", inputs, 7)
    measured = load_wind_profile(WINDS / "design_cape_winter_95.csv")
    change = load_change_model(CHANGE, 1)
    expected = launch_time_profile(measured, change, 3.0, np.random.default_rng(
        np.random.SeedSequence(7, spawn_key=(4, *WIND_CHANGE_SPAWN_KEY))))
    got = procedure.launch_wind(measured, 4)
    np.testing.assert_array_equal(got.east_mps, expected.east_mps)
    np.testing.assert_array_equal(got.north_mps, expected.north_mps)
    other = procedure.launch_wind(measured, 5)
    assert not np.array_equal(other.east_mps, got.east_mps)
    assert procedure.launch_wind(measured, None) is measured


def _table(go: list[int], reasons: list[float], margins: list[float],
           plan: list[float]) -> dict[str, np.ndarray]:
    status = [Status.INSERTED.code if g else (
        Status.NOT_CONVERGED.code if r == VERDICTS.index(NoGoReason.NOT_CONVERGED)
        else Status.NO_GO.code) for g, r in zip(go, reasons, strict=True)]
    n = len(go)
    return {"status": np.array(status), "go": np.array(go, dtype=float),
            "no_go_reason": np.array(reasons), "propellant_margin_kg": np.array(margins),
            "plan_margin_kg": np.array(plan),
            "plan_status": np.array([Status.INSERTED.code if np.isfinite(p)
                                     else Status.PROPELLANT_DEPLETED.code for p in plan],
                                    dtype=float),
            "plan_max_q_alpha_Pa_rad": np.linspace(1000.0, 2000.0, n),
            "design_margin_kg": np.where(np.array(go) == 1, np.array(margins), np.nan),
            "target_met": np.array(go, dtype=float), "trajectories": np.ones(n),
            "max_q_alpha_Pa_rad": np.where(np.array(go) == 1, 1500.0, np.nan)}


def test_availability_counts_and_bounds() -> None:
    """go / N, the Clopper-Pearson bounds from the beta quantiles, the physical reasons
    apart from the optimiser's failures."""
    q_alpha = float(VERDICTS.index(NoGoReason.MAX_Q_ALPHA))
    numerical = float(VERDICTS.index(NoGoReason.NOT_CONVERGED))
    go = [1] * 17 + [0] * 3
    reasons = [0.0] * 17 + [q_alpha, q_alpha, numerical]
    block = availability(_table(go, reasons, [1.0] * 20, [1.0] * 20), 0.9)
    assert block["go"] == 17 and block["samples"] == 20 and block["availability"] == 0.85
    assert block["no_go_by_reason"]["max_q_alpha_Pa_rad"] == 2
    assert sum(block["no_go_by_reason"].values()) == 2 and block["not_converged"] == 1
    assert block["main_no_go_reason"] == "max_q_alpha_Pa_rad"
    # The lower bound counts the optimiser's failure as no go, the upper as a possible go.
    assert block["lower_bound"] == pytest.approx(stats.beta.ppf(0.1, 17, 4), rel=1e-12)
    assert block["upper_bound"] == pytest.approx(stats.beta.ppf(0.9, 19, 2), rel=1e-12)


def test_the_gain_is_paired_on_go_days_both_flights_inserted() -> None:
    q_alpha = float(VERDICTS.index(NoGoReason.MAX_Q_ALPHA))
    go = [1, 1, 1, 1, 0]
    table = _table(go, [0.0] * 4 + [q_alpha], [10.0, 20.0, 30.0, 40.0, math.nan],
                   [12.0, 15.0, math.nan, 35.0, 1.0])
    gain = margin_gain(table, 1745.0)
    assert gain["paired_samples"] == 3
    assert gain["gain_kg"]["mean"] == pytest.approx((-2.0 + 5.0 + 5.0) / 3)
    assert gain["design_better_fraction"] == pytest.approx(2 / 3)
    assert gain["plan_failed"] == 1 and gain["plan_failures"] == {"propellant_depleted": 1}
    # plan q-alpha 1000, 1250, 1500, 1750 (exceeds 1745), 2000 (not a go day)
    assert gain["plan_q_alpha_exceeded_on_go_days"] == 1


def test_the_reserve_and_placards_are_conditioned_on_launch() -> None:
    """The FPR over the go rows alone equals the order statistic of those rows; the status
    counts keep every sample."""
    rng = np.random.default_rng(3)
    n = 2500
    go = (rng.random(n) < 0.8).astype(int).tolist()
    margins = np.where(np.array(go) == 1, 1000.0 + 50.0 * rng.standard_normal(n), np.nan)
    reasons = [0.0 if g else float(VERDICTS.index(NoGoReason.MAX_Q_ALPHA)) for g in go]
    table = _table(go, reasons, margins.tolist(), margins.tolist())
    settings = StatisticsSettings(1000.0, 0.99865, 0.9, {"max_q_alpha_Pa_rad": 1745.0},
                                  SuccessRule("inserted", requires_target=True), (), (),
                                  launched_column="go")
    figures = summarise(table, settings)
    launched = np.array(go) == 1
    expected = flight_performance_reserve(margins[launched], 1000.0, 0.99865, 0.9)
    assert figures.flight_performance_reserve_kg == expected and expected["established"]
    assert figures.completed == n
    assert figures.by_status == {"inserted": int(launched.sum()),
                                 "no_go": int((~launched).sum())}
    assert figures.success_probability["samples"] == int(launched.sum())
    assert figures.success_probability["successes"] == int(launched.sum())
    assert figures.placards["max_q_alpha_Pa_rad"]["samples"] == int(launched.sum())
    assert figures.placards["max_q_alpha_Pa_rad"]["count"] == 0


def test_the_default_procedure(tmp_path: Path) -> None:
    """flight_day with a flight_day block (the sample mission); guided without one, the
    upper stages guidable; open_loop with no target to guide to."""
    assert default_procedure(load_inputs(HEAVY, None, None)) == "flight_day"
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump({"entries": [
        {"target": "payload_mass_kg", "perturbation": "additive", "sigma": 10.0}]}))
    assert default_procedure(load_inputs(HEAVY, None, plain)) == "guided"
    mission = yaml.safe_load(HEAVY.read_text())
    del mission["target"], mission["optimization"]
    mission["phases"][-1]["end"] = {"burnout": "core2"}  # no insertion to guide to
    mission["vehicle"] = str(MISSIONS / mission["vehicle"])
    mission["wind"] = str((MISSIONS / mission["wind"]).resolve())
    untargeted = tmp_path / "untargeted.yaml"
    untargeted.write_text(yaml.safe_dump(mission))
    assert default_procedure(load_inputs(untargeted, None, plain)) == "open_loop"


@pytest.mark.parametrize(("block", "message"), [
    ({"lead_time_h": 2.0}, "a lead time needs a wind-change model"),
    ({"placard_fractions": {"max_g": 0.9}}, "placard_fractions"),
    ({"placard_fraction": 1.2}, "placard_fraction"),
    ({"filter_m": -5.0}, "filter_m"),
])
def test_a_bad_block_is_refused(block: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        FlightDaySettings.model_validate(block)


def test_variables_that_are_not_the_first_stages_are_input_errors(tmp_path: Path) -> None:
    """A name the mission does not declare, or one that steers the (guided) upper stage."""
    for name, words in (("no_such_rate", "not a variable"), ("core2_pitch_rate", "upper")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump({
            "wind": {"choose_from": str(WINDS / "cape_winter_set")},
            "flight_day": {"variables": [name]}}))
        inputs = load_inputs(HEAVY, None, path)
        with pytest.raises(InputError, match=words) as raised:
            FlightDay(inputs.planning, "3dof", inputs, 0)
        assert raised.value.file == str(path)
        assert raised.value.field_path == "flight_day.variables"


def test_a_lead_time_past_the_change_models_lags_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump({
        "wind": {"choose_from": str(WINDS / "cape_winter_set")},
        "flight_day": {"lead_time_h": 30.0, "change_model": str(CHANGE), "month": 1}}))
    with pytest.raises(InputError, match="flight_day.lead_time_h: must be within 0 and 24"):
        load_inputs(HEAVY, None, path)


def test_calm_measured_wind_is_designed_as_the_designer_designs_it(scaled: FlightDay) -> None:
    """The procedure's verdict is the designer's on the same measured wind, bit for bit."""
    calm = scaled.inputs[0].labels.index("zz_calm.csv")
    flown = scaled.fly(np.array([float(calm)]), calm).result
    direct = scaled.designer.design(WindProfile.calm())
    assert flown.no_go_reason == direct.reason  # type: ignore[union-attr]
    assert flown.design_max_q_alpha_Pa_rad == direct.placards["max_q_alpha_Pa_rad"]

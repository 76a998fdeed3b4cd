"""Launch availability's own arithmetic (launchtool/dispersions/availability.py): the
months option, the statistics of a month with known answers, the seasonal sentence, the
figure, and that its draws are the dispersions' model draws.

End to end (the verdicts against the designer, workers, Dask, kill -9 and --resume, bad
input): tests/cli/test_availability.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import brentq

from launchtool.dispersions.availability import (
    REASONS,
    AvailabilityFlyer,
    parse_months,
    seasonal_shape,
)
from launchtool.dispersions.drawn_winds import WIND_SPAWN_KEY, ModelWindDraws, WindSummary
from launchtool.dispersions.inputs import load_inputs
from launchtool.dispersions.statistics import BOUNDS_METHOD
from launchtool.dispersions.statistics import launch_availability as month_availability
from launchtool.errors import InputError
from launchtool.optimize.day_of_launch import (
    PHYSICAL_REASONS,
    DayOfLaunchDesigner,
    DesignSettings,
    NoGoReason,
)
from launchtool.outputs.availability_plots import NOT_CONVERGED_COLOUR, availability_figure
from launchtool.simulation.records import wind_record
from launchtool.winds.model import MONTH_LABELS, load_model
from tests.conftest import MISSIONS
from tests.winds_support import CAPE_MODEL

HEAVY = MISSIONS / "heavy_185km.yaml"
CONFIDENCE = 0.9
GO, Q_ALPHA = REASONS.index("go"), REASONS.index(NoGoReason.MAX_Q_ALPHA.value)
MAX_Q, UNSOLVED = (REASONS.index(NoGoReason.MAX_DYNAMIC_PRESSURE.value),
                   REASONS.index(NoGoReason.NOT_CONVERGED.value))


# -- --months ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "months"), [
    ("1-12", tuple(range(1, 13))), ("1,7", (1, 7)), ("6-8", (6, 7, 8)),
    ("12, 1-2", (1, 2, 12)), ("7", (7,)), ("3,3,2-3", (2, 3))])
def test_months_option(text: str, months: tuple[int, ...]) -> None:
    assert parse_months(text) == months


@pytest.mark.parametrize("text", ["0", "13", "3-1", "jan", "", "1,", "1-12-3", "-1"])
def test_bad_months_are_one_input_error(text: str) -> None:
    with pytest.raises(InputError) as caught:
        parse_months(text)
    assert caught.value.one_line().startswith("--months: months 1-12") and repr(text) in str(
        caught.value)


# -- the statistics of a month ----------------------------------------------------------------
def _codes(**counts: int) -> np.ndarray:
    return np.concatenate([np.full(n, REASONS.index(name)) for name, n in counts.items()])


def test_a_month_with_a_known_answer() -> None:
    """20 draws: 17 go, 2 q-alpha no-go days, 1 not converged. Availability 17/20; the
    lower bound is the p at which 17 or more go of 20 has probability 1 - c (found here by
    root-finding the binomial tail, not by the beta quantile the code uses); the upper
    bound counts the unsolved draw as a possible go day: the p at which 18 or fewer has
    probability 1 - c. The main reason is q-alpha; the unsolved draw is no reason."""
    codes = _codes(go=17, max_q_alpha_Pa_rad=2, not_converged=1)
    margins = np.where(codes == GO, np.arange(20.0), np.nan)
    block = month_availability(codes, margins, CONFIDENCE)
    lower = brentq(lambda p: stats.binom.sf(16, 20, p) - (1 - CONFIDENCE), 1e-9, 1 - 1e-9,
                   xtol=1e-14)
    upper = brentq(lambda p: stats.binom.cdf(18, 20, p) - (1 - CONFIDENCE), 1e-9, 1 - 1e-9,
                   xtol=1e-14)
    assert block["samples"] == 20 and block["go"] == 17 and block["no_go"] == 2
    assert block["not_converged"] == 1 and block["availability"] == 0.85
    assert block["lower_bound"] == pytest.approx(lower, abs=1e-10)
    assert block["upper_bound"] == pytest.approx(upper, abs=1e-10)
    assert 0.65 < block["lower_bound"] < 0.85 < 0.9 < block["upper_bound"] < 1.0
    assert block["no_go_by_reason"] == {name: 2 if name == "max_q_alpha_Pa_rad" else 0
                                        for name in PHYSICAL_REASONS}
    assert NoGoReason.NOT_CONVERGED.value not in block["no_go_by_reason"]
    assert block["main_no_go_reason"] == "max_q_alpha_Pa_rad"
    assert block["main_no_go_fraction"] == 0.1
    # The go days' margins alone (0..19 at the go rows, the first 17).
    assert block["go_margin_kg"] == {"median": 8.0, "min": 0.0}


def test_closed_forms_at_the_ends() -> None:
    """Every draw go: the lower bound is (1 - c)^(1/N), the upper 1. No draw go: the upper
    bound is 1 - (1 - c)^(1/N), the lower 0; the margins have no statistic."""
    every = month_availability(_codes(go=30), np.ones(30), CONFIDENCE)
    assert every["lower_bound"] == pytest.approx((1 - CONFIDENCE) ** (1 / 30), rel=1e-12)
    assert every["upper_bound"] == 1.0 and every["main_no_go_reason"] is None
    none = month_availability(_codes(max_dynamic_pressure_Pa=5), np.full(5, np.nan),
                              CONFIDENCE)
    assert none["lower_bound"] == 0.0 and none["availability"] == 0.0
    assert none["upper_bound"] == pytest.approx(1 - (1 - CONFIDENCE) ** (1 / 5), rel=1e-12)
    assert none["main_no_go_reason"] == "max_dynamic_pressure_Pa"
    assert none["go_margin_kg"] == {"median": None, "min": None}
    assert "not_converged" in BOUNDS_METHOD


def test_a_month_of_unsolved_draws_names_no_reason() -> None:
    """Draws whose design did not converge are no verdict: no main no-go reason, and the
    upper bound allows them all to be go days."""
    block = month_availability(_codes(go=8, not_converged=2), np.ones(10), CONFIDENCE)
    assert block["no_go"] == 0 and block["main_no_go_reason"] is None
    assert block["upper_bound"] == 1.0 and block["availability"] == 0.8


def _block(month: int, **counts: int) -> dict:
    codes = _codes(**counts)
    return {"month": month, "month_name": MONTH_LABELS[month],
            **month_availability(codes, np.ones(codes.size), CONFIDENCE)}


def test_the_seasonal_sentence() -> None:
    winter = _block(1, go=180, max_q_alpha_Pa_rad=19, not_converged=1)
    spring = _block(4, go=190, max_dynamic_pressure_Pa=10)
    summer = [_block(m, go=200) for m in (6, 7)]
    shape = seasonal_shape([winter, spring, *summer])
    assert shape["lowest"] == [1] and shape["highest"] == [6, 7]
    assert shape["sentence"] == (
        "Availability is lowest in January (90.0 %; main no-go reason max_q_alpha_Pa_rad) "
        "and highest in June and July (100.0 %). 1 draw did not converge (numerical, no "
        "verdict on the wind): counted as not available, and as possible go days in the "
        "upper bounds.")
    close = seasonal_shape([_block(1, go=19, propellant=1), _block(7, go=20)])
    assert close["sentence"].endswith("Their bounds overlap: at this many draws a month the "
                                      "samples do not tell them apart.")
    assert seasonal_shape(summer)["sentence"] == ("Availability is the same in every month "
                                                  "drawn (100.0 %).")


def test_the_figure_shows_the_bounds_and_the_reasons() -> None:
    """The error bars span each month's bounds; the stacked bars are each reason's share,
    the unsolved draws on top in their own colour."""
    blocks = [_block(1, go=18, max_q_alpha_Pa_rad=1, not_converged=1),
              _block(7, go=16, max_dynamic_pressure_Pa=4)]
    figure = availability_figure(blocks, CONFIDENCE, "test")
    top, bottom = figure.axes
    caps = top.containers[0]
    segments = caps.lines[2][0].get_segments()
    for block, segment in zip(blocks, segments, strict=True):
        assert segment[0][1] == pytest.approx(100 * block["lower_bound"])
        assert segment[1][1] == pytest.approx(100 * block["upper_bound"])
    bars = {container.get_label(): [(p.get_y(), p.get_height()) for p in container.patches]
            for container in bottom.containers}
    assert bars["max_q_alpha_Pa_rad"] == [(0.0, 5.0), (20.0, 0.0)]  # on max q's
    assert bars["max_dynamic_pressure_Pa"] == [(0.0, 0.0), (0.0, 20.0)]
    unsolved = next(c for c in bottom.containers if c.get_label().startswith("not_converged"))
    assert [(p.get_y(), p.get_height()) for p in unsolved.patches] == [(5.0, 5.0), (20.0, 0.0)]
    assert unsolved.patches[0].get_facecolor()[:3] == pytest.approx(
        (float(NOT_CONVERGED_COLOUR),) * 3)
    assert [t.get_text() for t in bottom.get_xticklabels()] == ["Jan", "Jul"]


# -- the draws ----------------------------------------------------------------------------------
def test_the_draws_are_the_dispersions_model_draws() -> None:
    """Run index g is draw g % N of month g // N (month-major), and that draw's wind is
    bit for bit the one a dispersion set drawing from that month at the same seed gives
    its sample of that number (ModelWindDraws, the flight's Wind record)."""
    inputs = load_inputs(HEAVY, None, None)
    designer = DayOfLaunchDesigner(inputs.planning,
                                   DesignSettings.of(inputs.dispersion.flight_day))
    models = {month: load_model(CAPE_MODEL, month) for month in (1, 7)}
    flyer = AvailabilityFlyer(designer, models, 5, 13, inputs.planning.wind,
                              WindSummary(90.0, 10_000.0))
    for index in (0, 4, 5, 9):
        month, number, wind = flyer.draw(index)
        assert (month, number) == ((1, 7)[index // 5], index % 5)
        dispersed = ModelWindDraws(models[month], CAPE_MODEL, "", 13)(number)
        for ours, theirs in zip(wind_record(wind), dispersed, strict=True):
            assert np.array_equal(ours, theirs)
        assert np.array_equal(wind.east_mps,
                              models[month].profile(number, 13, WIND_SPAWN_KEY).east_mps)
    assert not np.array_equal(flyer.draw(0)[2].east_mps, flyer.draw(5)[2].east_mps)

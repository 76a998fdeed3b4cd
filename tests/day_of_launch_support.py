"""Known answers of the day's design shared by its tests: a wind scaled in the layer the
pitch-over flies through, and the scale beyond which no design holds q-alpha, found by
flights alone (tests/unit/test_day_of_launch.py explains why it is the threshold)."""

from __future__ import annotations

import numpy as np

from launchtool.config.wind import WindProfile
from launchtool.optimize.day_of_launch import DayOfLaunchDesigner
from launchtool.simulation.bindings import apply
from launchtool.simulation.records import wind_record
from launchtool.simulation.run import fly

SLOWEST_PITCH_OVER_DEG_S = 2.0  # the guided sample mission's bound on the pitch-over rate


def low_level_scaled(profile: WindProfile, k: float, top_m: float = 3000.0) -> WindProfile:
    """``profile`` with its wind multiplied by ``k`` at the ground, the factor falling
    linearly to 1 at ``top_m``: the layer the pitch-over flies through (0-2 km, 10-25 s).
    Above it the first stage flies at zero angle of attack, where no wind makes q-alpha."""
    factor = 1.0 + (k - 1.0) * np.clip(1.0 - profile.altitude_m / top_m, 0.0, 1.0)
    return WindProfile(f"{profile.source} x{k:g} low", profile.altitude_m,
                       profile.north_mps * factor, profile.east_mps * factor)


def early_peak_q_alpha(designer: DayOfLaunchDesigner, wind: WindProfile, x: np.ndarray
                       ) -> float:
    """The peak q-alpha before srm_late_burn starts (90 s), flown with the first-stage
    values ``x`` (the designer's compiled plan, not its NLP): the pitch-over's, which only
    the pitch-over rate steers."""
    problem, info = designer.problem, designer.info
    case = apply(problem._replace(wind=wind_record(wind)), info,
                 [b.binding for b in designer.bindings], x)
    history = fly(case, info).history
    start = info.mission.phases[4].end.time_s  # load_relief ends where srm_late_burn starts
    return float(np.max(history["q_alpha"][history["time"] < start]))


def q_alpha_threshold(designer: DayOfLaunchDesigner, wind: WindProfile, rest: np.ndarray,
                      limit_Pa_rad: float, low: float = 1.0, high: float = 4.0) -> float:
    """The low-level scale k* of ``wind`` at which the slowest pitch-over's early q-alpha
    peak (the best any design does) reaches ``limit_Pa_rad``: bisection on flights, the
    other first-stage values at ``rest`` (they act later)."""
    def best(k: float) -> float:
        return early_peak_q_alpha(designer, low_level_scaled(wind, k),
                                  np.array([SLOWEST_PITCH_OVER_DEG_S, *rest]))

    assert best(low) < limit_Pa_rad < best(high)
    for _ in range(30):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if best(middle) > limit_Pa_rad else (middle, high)
    return 0.5 * (low + high)

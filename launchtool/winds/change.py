"""The wind-change model: how the wind changes between a measurement and the launch.

Fitted from pairs of soundings of one station a known lag apart (IGRA-2 stations sound at
00 and 12 UTC: a 12 h lag, and 24 h between the same hours of successive days). On the
common altitude grid of the soundings paired, the change of each pair,
``dW = W(t + lag) - W(t)``, is a profile of its own; its stacked vector
``(dU_1..dU_K, dV_1..dV_K)`` is Gaussian with the pairs' sample mean and covariance, the
monthly vector-wind model of :mod:`launchtool.winds.model` applied to the change
(:func:`launchtool.winds.fit.fit_profiles` fits it).

To another lead time ``t`` (docs/winds.md, "Wind change over the lead time") the change
is scaled as a stationary increment whose structure function grows as a power of the lag,

    D(t) = D(lag) (t / lag)^p,   i.e.   F(t) = F(lag) (t / lag)^(p / 2),
    mean(t) = mean(lag) t / lag,

``p`` measured from the same pairs as ``log2`` of the ratio of the summed variances of the
changes over ``2 lag`` and over ``lag`` (the trace ratio, every level and both
components). At ``t = lag`` the model is the fitted one, bit for bit; at ``t = 0`` the
change is zero. The law is used between 0 and ``2 lag``, the lags it was measured over.

A draw takes its normals from the caller's generator (one per sample, as the dispersions
seed theirs), so 1 or N workers give the same profiles bit for bit; the products are
numpy's own fixed-order sums (:func:`launchtool.winds.model._times`), never BLAS.

File: the wind model's HDF5 file (:func:`launchtool.winds.model.write_models`) with the
root ``format`` :data:`CHANGE_FORMAT`, so a change is never read as a wind; each month's
group carries the attributes of :data:`CHANGE_KEYS` besides the model's provenance.
"""

from __future__ import annotations

import datetime
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from launchtool.config.loading import NOT_FOUND, InputFiles, file_problem
from launchtool.config.wind import WindProfile
from launchtool.errors import InputError
from launchtool.outputs.safety import HDF5_SIGNATURE
from launchtool.winds.fit import DEFAULT_STEP_M, MIN_PROFILES, common_grid, fit_profiles, on_grid
from launchtool.winds.model import (
    MONTH_GROUPS,
    ModelFile,
    WindModel,
    _times,
    read_models,
    write_models,
)
from launchtool.winds.soundings import Profile

CHANGE_FORMAT = "launchtool wind-change model"
DEFAULT_LAG_H = 12
SCALING_LAW = "power"
# Every group's change attributes (docs/winds.md, section 1).
CHANGE_KEYS = ("quantity", "lag_h", "check_lag_h", "pairs", "check_pairs", "scaling_law",
               "scaling_exponent", "variance_ratio", "scaling", "years", "pairs_by_hour")
MAX_LAG_H = 1000.0


def nominal_time(profile: Profile) -> datetime.datetime | None:
    """A sounding's nominal time (UTC); None when its hour is missing (IGRA's 99)."""
    h = profile.header
    if h.hour is None:
        return None
    return datetime.datetime(h.year, h.month, h.day, h.hour)


def pair_profiles(profiles: Sequence[Profile], lag_h: float
                  ) -> list[tuple[Profile, Profile]]:
    """Every pair (earlier, later) of ``profiles`` whose nominal times are exactly
    ``lag_h`` apart, by the earlier's time. A sounding may be in two pairs (as the later
    of one, the earlier of the next); of soundings with the same nominal time the first
    in the file is used."""
    by_time: dict[datetime.datetime, Profile] = {}
    for profile in profiles:
        when = nominal_time(profile)
        if when is not None:
            by_time.setdefault(when, profile)
    lag = datetime.timedelta(hours=lag_h)
    return [(profile, by_time[when + lag]) for when, profile in sorted(by_time.items())
            if when + lag in by_time]


def pair_changes(pairs: Sequence[tuple[Profile, Profile]], altitude_m: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The change ``later - earlier`` of each pair on ``altitude_m``, east and north
    (n, K): each sounding interpolated as the loader does (:func:`on_grid`)."""
    earlier = [a.wind_profile("") for a, _ in pairs]
    later = [b.wind_profile("") for _, b in pairs]
    east_a, north_a = on_grid(earlier, altitude_m)
    east_b, north_b = on_grid(later, altitude_m)
    return east_b - east_a, north_b - north_a


def trace_ratio_exponent(ratio: float) -> float:
    """The power-law exponent ``p`` of a doubling of the lag: ``log2(ratio)``."""
    return float(np.log2(ratio))


@dataclass(frozen=True)
class WindChangeModel:
    """The change of the wind over ``lag_h`` (a Gaussian vector-wind model of the change)
    and the power law that scales it to another lead time (see the module's docstring)."""

    change: WindModel  # the change over lag_h
    lag_h: float
    exponent: float  # p of D(t) = D(lag) (t / lag)^p

    @property
    def provenance(self) -> dict[str, Any]:
        """The change's provenance (station, years, pairs, the law)."""
        return self.change.provenance

    @property
    def altitude_m(self) -> np.ndarray:
        """The change's levels."""
        return self.change.altitude_m

    @property
    def month(self) -> int:
        """1-12, or 13 for an annual model."""
        return self.change.month

    @property
    def max_lead_time_h(self) -> float:
        """The longest lead time the law covers: the check lag, ``2 lag``."""
        return float(self.provenance.get("check_lag_h", 2.0 * self.lag_h))

    def scales(self, lead_time_h: float) -> tuple[float, float]:
        """The factors on the mean, ``t / lag``, and on the factor, ``(t / lag)^(p / 2)``;
        InputError outside 0 to :attr:`max_lead_time_h`."""
        lead = float(lead_time_h)
        if not 0.0 <= lead <= self.max_lead_time_h:
            raise InputError(None, "lead_time_h", f"must be within 0 and "
                             f"{self.max_lead_time_h:g} h (the lags the wind change was "
                             f"measured over), got {lead_time_h!r}")
        ratio = lead / self.lag_h
        if ratio == 1.0:
            return 1.0, 1.0
        return ratio, float(ratio ** (0.5 * self.exponent))

    def at_lead_time(self, lead_time_h: float) -> WindModel:
        """The change over ``lead_time_h`` as a model of its own (its moments, its
        statistics; at the lag, the fitted model itself)."""
        mean_scale, sd_scale = self.scales(lead_time_h)
        if (mean_scale, sd_scale) == (1.0, 1.0):
            return self.change
        provenance = {**self.provenance, "lead_time_h": float(lead_time_h)}
        return replace(self.change,
                       mean_east_mps=self.change.mean_east_mps * mean_scale,
                       mean_north_mps=self.change.mean_north_mps * mean_scale,
                       factor_east_mps=self.change.factor_east_mps * sd_scale,
                       factor_north_mps=self.change.factor_north_mps * sd_scale,
                       provenance=provenance, exponential=None)

    def draw_change(self, lead_time_h: float, generator: np.random.Generator
                    ) -> tuple[np.ndarray, np.ndarray]:
        """One change over ``lead_time_h`` on the model's levels, east and north (K,):
        ``rank`` normals from ``generator`` (always that many, whatever the lead time), then
        ``mean (t / lag) + (t / lag)^(p / 2) F z``."""
        mean_scale, sd_scale = self.scales(lead_time_h)
        normals = generator.standard_normal(self.change.rank)[None, :]
        east = _times(self.change.factor_east_mps, normals)[0]
        north = _times(self.change.factor_north_mps, normals)[0]
        if (mean_scale, sd_scale) == (1.0, 1.0):  # the fitted model's own draw, bit for bit
            return self.change.mean_east_mps + east, self.change.mean_north_mps + north
        return (self.change.mean_east_mps * mean_scale + east * sd_scale,
                self.change.mean_north_mps * mean_scale + north * sd_scale)


def launch_time_profile(measured: WindProfile, change: WindChangeModel, lead_time_h: float,
                        generator: np.random.Generator) -> WindProfile:
    """The wind at launch: ``measured`` plus one change over ``lead_time_h`` drawn from
    ``change`` with ``generator`` (a generator of the sample's own: the same generator
    state gives the same profile, bit for bit, in any process).

    Both are piecewise linear in altitude and held beyond their ends (the loader's lookup),
    so their sum is too, with corners at the union of the two sets of levels: the profile
    is given on that union and is the sum exactly at every altitude."""
    east_change, north_change = change.draw_change(lead_time_h, generator)
    levels = np.union1d(measured.altitude_m, change.altitude_m)
    east = np.interp(levels, measured.altitude_m, measured.east_mps) + np.interp(
        levels, change.altitude_m, east_change)
    north = np.interp(levels, measured.altitude_m, measured.north_mps) + np.interp(
        levels, change.altitude_m, north_change)
    source = (f"{measured.source} + wind change over {float(lead_time_h):g} h "
              f"({change.change.source})")
    return WindProfile(source, levels, north, east)


# --- fitting -------------------------------------------------------------------------------


def _hours_text(pairs: Sequence[tuple[Profile, Profile]]) -> str:
    counted = Counter((a.header.hour, b.header.hour) for a, b in pairs)
    return ", ".join(f"{a:02d}->{b:02d} UTC: {n}" for (a, b), n in sorted(counted.items()))


def fit_change(profiles: Sequence[Profile], provenance: dict[str, Any],
               lag_h: float = DEFAULT_LAG_H, step_m: float = DEFAULT_STEP_M,
               altitude_m: np.ndarray | None = None) -> WindChangeModel:
    """The wind-change model of a station's profiles (each with its sounding's header):
    the Gaussian model of the changes of the pairs ``lag_h`` apart on the common grid of
    the soundings paired (or ``altitude_m``), and the exponent of the power law from the
    ratio of the summed variances of the changes over ``2 lag_h`` and ``lag_h``."""
    if not 0.0 < lag_h <= MAX_LAG_H / 2:
        raise InputError(None, "--lag-h", f"must be within 0 and {MAX_LAG_H / 2:g} h, got "
                         f"{lag_h:g}")
    pairs = pair_profiles(profiles, lag_h)
    checks = pair_profiles(profiles, 2 * lag_h)
    for found, lag in ((pairs, lag_h), (checks, 2 * lag_h)):
        if len(found) < MIN_PROFILES:
            raise InputError(None, "profiles", f"{len(found)} pairs of soundings "
                             f"{lag:g} h apart among {len(profiles)} profiles: the wind-change "
                             f"model needs at least {MIN_PROFILES} at {lag_h:g} h and at "
                             f"{2 * lag_h:g} h (the lag that measures its scaling)")
    paired = {id(p): p.wind_profile("") for pair in pairs for p in pair}
    levels = common_grid(list(paired.values()), step_m) if altitude_m is None else altitude_m
    east, north = pair_changes(pairs, levels)
    check_east, check_north = pair_changes(checks, levels)
    variance = float(np.sum(east.var(axis=0, ddof=1)) + np.sum(north.var(axis=0, ddof=1)))
    check_variance = float(np.sum(check_east.var(axis=0, ddof=1))
                           + np.sum(check_north.var(axis=0, ddof=1)))
    if not variance > 0 or not check_variance > variance:
        raise InputError(None, "profiles", f"the changes over {2 * lag_h:g} h (summed "
                         f"variance {check_variance:.4g} m2/s2) are no larger than over "
                         f"{lag_h:g} h ({variance:.4g}): no growth with the lag to scale by")
    ratio = check_variance / variance
    exponent = trace_ratio_exponent(ratio)
    if exponent > 2.0:
        raise InputError(None, "profiles", f"the changes' variance grows {ratio:.4g} times "
                         f"from {lag_h:g} h to {2 * lag_h:g} h, more than the 4 times a "
                         "stationary wind allows: not one station's soundings?")
    changes = [WindProfile("", levels, n, e) for e, n in zip(east, north, strict=True)]
    years = sorted({a.header.year for a, _ in pairs})
    details = {
        **provenance, "quantity": f"wind change over {lag_h:g} h",
        "lag_h": float(lag_h), "check_lag_h": float(2 * lag_h), "pairs": len(pairs),
        "check_pairs": len(checks), "scaling_law": SCALING_LAW,
        "scaling_exponent": exponent, "variance_ratio": ratio,
        "scaling": (f"SD(t) = SD({lag_h:g} h) (t / {lag_h:g} h)^(p/2), mean(t) = "
                    f"mean({lag_h:g} h) t / {lag_h:g} h, p = log2 of the ratio of the summed "
                    f"variances over {2 * lag_h:g} h and {lag_h:g} h = {exponent:.4f}; for "
                    f"0 <= t <= {2 * lag_h:g} h"),
        "years": f"{years[0]}" if years[0] == years[-1] else f"{years[0]}-{years[-1]}",
        "pairs_by_hour": _hours_text(pairs)}
    model = fit_profiles(changes, details, step_m, altitude_m=levels)
    model.provenance.update({
        "inter_level": "sample covariance of the stacked change profile",
        "inter_level_choice": f"measured: the covariance of the changes of {len(pairs)} "
                              f"pairs of soundings {lag_h:g} h apart",
        "profiles": len(pairs)})
    return WindChangeModel(model, float(lag_h), exponent)


def transferred(change: WindChangeModel, source_sd_east_mps: np.ndarray,
                source_sd_north_mps: np.ndarray, target: WindModel,
                provenance: dict[str, Any]) -> WindChangeModel:
    """The change carried to another site's levels and variability: on ``target``'s levels
    (the change interpolated as the loader does, held beyond its ends), each level's east
    and north change stretched by the ratio of the target's SD of the wind to the
    source's (``source_sd_*`` on the change's levels, interpolated likewise), so the change
    keeps the source's size relative to its own variability, level by level (exactly at
    the change's levels and beyond its ends; between its levels the SD of an interpolated
    change is not the interpolated SD). The factor is reduced by its SVD to at most
    ``2 K`` columns (the same covariance)."""
    levels = target.altitude_m

    def rows(values: np.ndarray) -> np.ndarray:  # interpolate (K_source, ...) to levels
        flat = values.reshape(len(change.altitude_m), -1)
        return np.stack([np.interp(levels, change.altitude_m, column) for column in flat.T],
                        axis=-1).reshape(len(levels), *values.shape[1:])

    ratio_east = target.sd_east_mps / rows(source_sd_east_mps)
    ratio_north = target.sd_north_mps / rows(source_sd_north_mps)
    east = rows(change.change.factor_east_mps) * ratio_east[:, None]
    north = rows(change.change.factor_north_mps) * ratio_north[:, None]
    _, singular, basis = np.linalg.svd(np.vstack([east, north]).T, full_matrices=False)
    keep = max(1, int(np.sum(singular > singular[0] * 1e-12)))
    factor = basis[:keep].T * singular[:keep]
    count = len(levels)
    model = WindModel(levels.copy(), rows(change.change.mean_east_mps) * ratio_east,
                      rows(change.change.mean_north_mps) * ratio_north, factor[:count],
                      factor[count:], rows(change.change.observations), {
                          **change.provenance, **provenance}, change.change.source)
    return WindChangeModel(model, change.lag_h, change.exponent)


# --- the file ------------------------------------------------------------------------------


def write_change_models(path: Path, models: Sequence[WindChangeModel], description: str
                        ) -> None:
    """Write one wind-change file holding ``models`` (one per month), atomically."""
    write_models(path, [m.change for m in models], description, file_format=CHANGE_FORMAT)


@dataclass(frozen=True)
class ChangeModelFile:
    """A wind-change model file: its months."""

    path: Path
    description: str
    months: dict[int, WindChangeModel]

    def month(self, month: int | None) -> WindChangeModel:
        """The change model of ``month`` (None: the file's only month); InputError when
        the file has no such month."""
        models = {m: c.change for m, c in self.months.items()}
        chosen = ModelFile(self.path, self.description, models).month(month)
        return self.months[chosen.month]


def _change_of(path: Path, model: WindModel) -> WindChangeModel:
    where = f"months/{MONTH_GROUPS[model.month]}.attrs"
    p = model.provenance
    missing = [key for key in CHANGE_KEYS if key not in p]
    if missing:
        raise InputError(str(path), f"{where}.{missing[0]}", "attribute is missing")
    lag, check = p["lag_h"], p["check_lag_h"]
    if not isinstance(lag, float | int) or not 0 < lag <= MAX_LAG_H / 2:
        raise InputError(str(path), f"{where}.lag_h", f"must be a lag within 0 and "
                         f"{MAX_LAG_H / 2:g} h, got {lag!r}")
    if not isinstance(check, float | int) or not lag < check <= MAX_LAG_H:
        raise InputError(str(path), f"{where}.check_lag_h", f"must be a lag above lag_h "
                         f"({lag:g} h) and within {MAX_LAG_H:g} h, got {check!r}")
    if p["scaling_law"] != SCALING_LAW:
        raise InputError(str(path), f"{where}.scaling_law", f"must be {SCALING_LAW!r}, got "
                         f"{p['scaling_law']!r}")
    exponent = p["scaling_exponent"]
    if not isinstance(exponent, float | int) or not 0 < exponent <= 2:
        raise InputError(str(path), f"{where}.scaling_exponent", f"must be within 0 and 2 "
                         f"(a stationary wind's structure function grows no faster than the "
                         f"lag squared), got {exponent!r}")
    return WindChangeModel(model, float(lag), float(exponent))


def read_change_models(path: Path, files: InputFiles | None = None) -> ChangeModelFile:
    """Read and check a wind-change model file (through ``files`` when given: its bytes
    read once per run); a malformed one is one InputError."""
    problem = file_problem(path)
    if problem is not None:
        raise InputError(str(path), "", "wind-change model not found" if problem == NOT_FOUND
                         else problem)
    data = files.data(path) if files is not None else None
    if not (data[:8] == HDF5_SIGNATURE if data is not None else h5py.is_hdf5(path)):
        raise InputError(str(path), "", "not an HDF5 file (a wind-change model is the HDF5 "
                         "file `launchtool winds fit-change` writes)")
    models = read_models(path, files, file_format=CHANGE_FORMAT)
    return ChangeModelFile(path, models.description,
                           {m: _change_of(path, model) for m, model in models.months.items()})


def load_change_model(path: Path, month: int | None = None,
                      files: InputFiles | None = None) -> WindChangeModel:
    """One month's wind-change model from a file (see :meth:`ChangeModelFile.month`)."""
    return read_change_models(path, files).month(month)


def is_change_file(path: Path) -> bool:
    """Whether ``path`` is an HDF5 file whose root says it is a wind-change model."""
    try:
        if not path.is_file() or not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as h5:
            kind = h5.attrs.get("format")
    except OSError:
        return False
    return (kind.decode() if isinstance(kind, bytes) else kind) == CHANGE_FORMAT

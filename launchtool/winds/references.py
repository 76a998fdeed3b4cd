"""A wind model named in a mission or a dispersion file: its file read and checked, its
month picked, a mean or percentile profile made of it.

A mission's ``wind`` and a dispersion set's ``plan_wind`` may name a model's profile
(:class:`~launchtool.config.wind.ModelWind`); a set's ``wind: {model: FILE, month: M}``
draws from a model's month. Every failure is one InputError at the field of the file that
names the model, saying what is wrong with the model file (and where inside it), so the
user sees both files at once.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from launchtool.config.files import resolve
from launchtool.config.loading import InputFiles
from launchtool.config.wind import ANNUAL_MONTH, ModelWind, WindProfile
from launchtool.errors import InputError
from launchtool.winds.model import ANNUAL, MONTH_GROUPS, MONTH_LABELS, WindModel, read_models


def month_number(month: int | str) -> int:
    """A file's month (1-12 or ``annual``) as the model's number (annual: 13)."""
    return ANNUAL if month == ANNUAL_MONTH else int(month)


def model_month(source: Path, field: str, path: Path, month: int | str,
                files: InputFiles | None = None) -> WindModel:
    """The ``month`` model of the wind model file ``path``, which ``field`` of ``source``
    names (``field.model`` the file, ``field.month`` the month): read through ``files``."""
    try:
        models = read_models(path, files)
    except InputError as error:
        raise InputError(str(source), f"{field}.model", f"wind model file "
                         f"{error.one_line()}") from None
    number = month_number(month)
    if number not in models.months:
        held = ", ".join(MONTH_GROUPS[m] for m in models.months)
        raise InputError(str(source), f"{field}.month", f"the wind model {path} holds no "
                         f"{MONTH_LABELS[number]} model (its months: {held})")
    return models.months[number]


def profile_of(model: WindModel, reference: ModelWind, path: Path) -> WindProfile:
    """The profile ``reference`` names of one month's model (docs/winds.md, "Mean and
    percentile profiles"): its mean; its speed percentile envelope
    (:meth:`WindModel.percentile_profile`); or, given an azimuth, the envelope of a
    percentile of the component from it (:func:`component_percentile_profile`). Labelled
    with the file, the month and which profile it is."""
    if reference.percentile is None:
        profile = model.mean_profile()
    elif reference.azimuth_deg is None:
        profile = model.percentile_profile(reference.percentile)
    else:
        profile = component_percentile_profile(model, reference.percentile,
                                               reference.azimuth_deg)
    label = f"{path}, {MONTH_LABELS[model.month]} {reference.label}"
    return WindProfile(label, profile.altitude_m, profile.north_mps, profile.east_mps,
                       f"a wind model of {model_origin(model)}")


def model_origin(model: WindModel) -> str:
    """Where a model's statistics come from, in words: ``RRA Table I T1cap19.txt, edition
    2019, station 74794 Cape Canaveral Air Force Station``."""
    p = model.provenance
    words = [f"{p.get('source_kind', '')} {p.get('source_file', '')}".strip()]
    if p.get("edition"):
        words.append(f"edition {p['edition']}")
    if p.get("station"):
        words.append(f"station {p['station']} {p.get('station_name', '')}".strip())
    return ", ".join(word for word in words if word)


def read_model_profile(source: Path, field: str, reference: ModelWind,
                       files: InputFiles | None = None) -> WindProfile:
    """The profile a :class:`ModelWind` at ``field`` of ``source`` names (the loaders'
    :data:`~launchtool.config.wind.ModelProfileReader`)."""
    path = resolve(source, reference.model)
    return profile_of(model_month(source, field, path, reference.month, files), reference,
                      path)


def component_percentile_profile(model: WindModel, percent: float, from_deg: float
                                 ) -> WindProfile:
    """At every level the ``percent`` percentile of the wind's component blowing from
    azimuth ``from_deg``, along that line: an envelope (every level at its percentile at
    once) of one direction at every altitude, as a design wind is.

    The component toward ``T = from_deg + 180``, ``c = U sin T + V cos T``, is normal in a
    Gaussian model, with mean ``m_U sin T + m_V cos T`` and SD the row norms of
    ``F_E sin T + F_N cos T``: its percentile is ``m_c + Phi^-1(percent / 100) sd_c``. In a
    kernel mixture it is a mixture of normals, one about each centre's component with the
    kernel's SD: its percentile is found by bisection on that mixture's CDF (exact to the
    bisection's 1e-12 m/s)."""
    from scipy.special import ndtri  # here, not at import: it costs every command 0.1 s

    toward = np.radians(from_deg + 180.0)
    sine, cosine = np.sin(toward), np.cos(toward)
    mixture = model.mixture
    if mixture is None:
        mean = model.mean_east_mps * sine + model.mean_north_mps * cosine
        sd = np.sqrt(np.sum((model.factor_east_mps * sine + model.factor_north_mps * cosine)
                            ** 2, axis=1))
        component = mean + ndtri(percent / 100.0) * sd
    else:
        centres = mixture.centre_east_mps * sine + mixture.centre_north_mps * cosine  # (n, K)
        sd = np.sqrt(np.sum((mixture.kernel_east_mps * sine + mixture.kernel_north_mps
                             * cosine) ** 2, axis=1))  # (K,)
        component = _mixture_percentile(centres, sd, percent / 100.0)
    return WindProfile(f"{model.source} (percentile {percent:g} from {from_deg:g} deg)",
                       model.altitude_m.copy(), component * cosine, component * sine)


def _mixture_percentile(centres: np.ndarray, sd: np.ndarray, fraction: float) -> np.ndarray:
    """Per level (columns of ``centres``, (n, K)) the ``fraction`` quantile of the equal
    mixture of ``N(centres[j, k], sd[k]^2)``, by bisection."""
    from scipy.special import ndtr

    spread = np.where(sd > 0, sd, 1.0)
    lo = centres.min(axis=0) - 12.0 * sd - 1.0
    hi = centres.max(axis=0) + 12.0 * sd + 1.0
    while np.max(hi - lo) > 1e-12 * (1.0 + np.max(np.abs(hi))):
        mid = 0.5 * (lo + hi)
        below = np.where(sd > 0, ndtr((mid - centres) / spread), (centres <= mid) * 1.0)
        low = below.mean(axis=0) < fraction
        lo, hi = np.where(low, mid, lo), np.where(low, hi, mid)
    return 0.5 * (lo + hi)

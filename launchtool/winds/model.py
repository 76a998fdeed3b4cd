"""The monthly vector-wind model of the east (U) and north (V) components, in two forms.

Gaussian (an RRA table's, or a sounding fit's with ``--form gaussian``):

On the model's levels ``z_1 .. z_K`` the stacked profile ``x = (U_1..U_K, V_1..V_K)`` is
normal with mean ``m`` and covariance ``F F^T`` (Adelfang, NASA/CR-1999-209759: the
quadravariate-normal family; every pair of levels is a quadravariate normal in
``(U_i, V_i, U_j, V_j)``). The model stores the factor ``F`` (rows east, then north; r
columns) and draws

    U = m_U + F_E z,   V = m_V + F_N z,   z ~ N(0, I_r),

sample ``i`` of seed ``s`` from ``numpy.random.default_rng(SeedSequence(s, spawn_key=(i,)))``
as the dispersions draw, so any sample can be drawn alone and 1 or N workers give the same
profiles bit for bit. The products ``F z`` are sums in numpy's own fixed order, not BLAS
calls, whose rounding may depend on the batch's shape and the threads.

A kernel mixture (a sounding fit's default, :class:`MixtureForm`): an equal-weight mixture
of n Gaussians, one about each training sounding shrunk toward the mean in the leading EOFs,
with one shared kernel ``G`` (2K, q); sample ``i`` of seed ``s`` takes, from the same
generator, the component ``j = integers(n)`` and then ``z ~ N(0, I_q)``, and is
``c_j + G z``. The shrinkage makes the mixture's mean and covariance the sample's, so
``factor_east_mps`` / ``factor_north_mps`` (a factor of that covariance) give its moments
exactly, while its draws keep each sounding's sharp structure (docs/winds.md, section 2).

A draw becomes a :class:`launchtool.config.wind.WindProfile` on the model's levels, which
the loader interpolates linearly in altitude as any profile.

File (HDF5, ``units`` on every dataset): the root holds ``format``, ``format_version`` and
``tool_version``; each month is a group ``months/01`` .. ``months/12`` (``months/annual``)
with ``altitude_m``, ``mean_east_mps``, ``mean_north_mps``, ``observations``, the
provenance attributes of :data:`PROVENANCE_KEYS` and the inter-level part in one of two
forms (attribute ``form``):

- ``factor``: ``factor_east_mps`` and ``factor_north_mps`` (K, r), a Gaussian sounding fit;
- ``exponential``: ``sd_east_mps``, ``sd_north_mps``, ``correlation_east_north`` and the
  attribute ``correlation_length_m``, from which :func:`exponential_factors` builds the
  factor (an RRA fit: the file then holds the table's own numbers);
- ``mixture``: ``profiles_east_mps`` and ``profiles_north_mps`` (n, K), the training
  soundings on the levels, ``eof_factor_east_mps`` and ``eof_factor_north_mps`` (K, q), their
  leading EOFs times their SDs, and the attribute ``bandwidth``, from which
  :class:`MixtureForm` derives the components and the kernel.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from numpy.polynomial.legendre import leggauss

from launchtool.config.loading import NOT_FOUND, InputFiles, file_problem
from launchtool.config.wind import WindProfile
from launchtool.errors import InputError
from launchtool.outputs.h5file import atomic_h5

FORMAT = "launchtool wind model"
FORMAT_VERSION = 1
ANNUAL = 13
MONTH_GROUPS = {**{m: f"{m:02d}" for m in range(1, 13)}, ANNUAL: "annual"}
MONTH_LABELS = {**dict(zip(range(1, 13), ("January", "February", "March", "April", "May",
                                          "June", "July", "August", "September", "October",
                                          "November", "December"), strict=True)),
                ANNUAL: "annual"}
COMMON_DATASETS = {"altitude_m": "m", "mean_east_mps": "m/s", "mean_north_mps": "m/s",
                   "observations": "1"}
FORM_DATASETS = {
    "factor": {"factor_east_mps": "m/s", "factor_north_mps": "m/s"},
    "exponential": {"sd_east_mps": "m/s", "sd_north_mps": "m/s",
                    "correlation_east_north": "1"},
    "mixture": {"profiles_east_mps": "m/s", "profiles_north_mps": "m/s",
                "eof_factor_east_mps": "m/s", "eof_factor_north_mps": "m/s"}}
CORRELATION_LENGTH_M = (100.0, 1e6)  # bounds of an exponential model's length
# Provenance attributes of every month's group (docs/winds.md).
PROVENANCE_KEYS = ("source_file", "source_kind", "edition", "station", "station_name",
                   "latitude_deg", "longitude_deg", "month", "month_name", "selection",
                   "inter_level", "inter_level_choice", "covariance")
MAX_LEVELS = 10_000
MAX_WIND_MPS = 1000.0  # a mean or a factor entry beyond this is not a wind
COMPRESS_ABOVE = 4096  # values
DRAW_BLOCK_VALUES = 2**21  # the product's temporary (samples x K x r): 16 MB at most
SPEED_QUADRATURE_NODES = 160  # Gauss-Legendre nodes of the speed CDF (docs/winds.md)
# A mixture's speed percentiles: each component equally often, with kernel offsets of its
# own, at least this many values a level (docs/winds.md: the 95th percentile to about
# 0.1 m/s rms over the levels).
MIXTURE_SPEED_VALUES = 50_000
MIXTURE_SPEED_SEED = 0
ORTHOGONAL_TOLERANCE = 1e-9  # of a mixture's EOFs, normalised: |W^T W - I|


def sample_generator(seed: int, index: int, spawn_key: Sequence[int] = ()
                     ) -> np.random.Generator:
    """Sample ``index``'s generator:
    ``default_rng(SeedSequence(seed, spawn_key=(index, *spawn_key)))``."""
    sequence = np.random.SeedSequence(seed, spawn_key=(int(index), *spawn_key))
    return np.random.default_rng(sequence)


def seeded_normals(seed: int, index: int, count: int,
                   spawn_key: Sequence[int] = ()) -> np.ndarray:
    """Sample ``index``'s ``count`` standard normals (:func:`sample_generator`)."""
    return sample_generator(seed, index, spawn_key).standard_normal(count)


def _times(factor: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``normals @ factor.T`` row by row, each element summed over the factor's columns
    in numpy's fixed pairwise order (the same bits for one row or many)."""
    out = np.empty((len(normals), factor.shape[0]))
    rows = max(1, DRAW_BLOCK_VALUES // factor.size)
    for start in range(0, len(normals), rows):
        block = normals[start:start + rows]
        # C order: each sum runs along contiguous memory, so its order (and its bits) does
        # not depend on how the factor happens to be laid out.
        product = np.multiply(block[:, None, :], factor[None, :, :], order="C")
        out[start:start + len(block)] = np.sum(product, axis=2)
    return out


@dataclass(frozen=True)
class ExponentialForm:
    """The numbers an exponential model's factor is built from (an RRA table's)."""

    sd_east_mps: np.ndarray
    sd_north_mps: np.ndarray
    correlation_east_north: np.ndarray
    correlation_length_m: float

    def factors(self, altitude_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The east and north factors (:func:`exponential_factors`)."""
        return exponential_factors(altitude_m, self.sd_east_mps, self.sd_north_mps,
                                   self.correlation_east_north, self.correlation_length_m)


@dataclass(frozen=True)
class MixtureForm:
    """The numbers a kernel mixture is built from (docs/winds.md, section 2): the n
    training profiles on the model's levels, their leading q EOFs times their SDs
    (``F_q``: ``F_q F_q^T`` is the sample covariance's part in those EOFs) and the
    bandwidth h. With ``m`` the sample mean, ``P`` the projection onto the EOFs,
    ``a = sqrt((1 - h^2) n / (n - 1))`` and ``b = sqrt(n / (n - 1))``, component ``i`` is
    ``N(c_i, h^2 F_q F_q^T)`` about

        c_i = m + a P (x_i - m) + b (I - P) (x_i - m),

    so the mixture's mean is ``m`` and its covariance the sample's (with n - 1): the
    shrinkage ``a`` makes room for the kernel in the EOFs, ``b`` undoes the 1/n of a
    resampled sample's covariance."""

    profiles_east_mps: np.ndarray  # (n, K)
    profiles_north_mps: np.ndarray  # (n, K)
    eof_factor_east_mps: np.ndarray  # (K, q)
    eof_factor_north_mps: np.ndarray  # (K, q)
    bandwidth: float
    centre_east_mps: np.ndarray = field(init=False, repr=False)  # (n, K): the c_i
    centre_north_mps: np.ndarray = field(init=False, repr=False)
    kernel_east_mps: np.ndarray = field(init=False, repr=False)  # (K, q): h F_q
    kernel_north_mps: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("profiles_east_mps", "profiles_north_mps", "eof_factor_east_mps",
                     "eof_factor_north_mps"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name),
                                                                dtype=float))
        count, levels = self.profiles_east_mps.shape
        stacked = np.hstack([self.profiles_east_mps, self.profiles_north_mps])
        factor = np.vstack([self.eof_factor_east_mps, self.eof_factor_north_mps])
        anomaly = stacked - stacked.mean(axis=0)
        # The EOFs as unit vectors; products in numpy's fixed order (_times), so a file's
        # components are the same bits in every process that reads it.
        eofs = np.ascontiguousarray(factor / np.sqrt(np.sum(factor**2, axis=0)))
        projection = _times(eofs, _times(np.ascontiguousarray(eofs.T), anomaly))
        h = float(self.bandwidth)
        a = math.sqrt((1.0 - h * h) * count / (count - 1))
        b = math.sqrt(count / (count - 1))
        centre = stacked.mean(axis=0) + b * (anomaly - projection) + a * projection
        kernel = h * factor
        for name, value in (("centre_east_mps", centre[:, :levels]),
                            ("centre_north_mps", centre[:, levels:]),
                            ("kernel_east_mps", kernel[:levels]),
                            ("kernel_north_mps", kernel[levels:])):
            object.__setattr__(self, name, np.ascontiguousarray(value))

    @property
    def count(self) -> int:
        """The training profiles (the mixture's components)."""
        return int(self.profiles_east_mps.shape[0])

    @property
    def rank(self) -> int:
        """The kernel's normals (q, the EOFs it perturbs)."""
        return int(self.eof_factor_east_mps.shape[1])

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """Every array held (for the memory in bytes)."""
        return (self.profiles_east_mps, self.profiles_north_mps, self.eof_factor_east_mps,
                self.eof_factor_north_mps, self.centre_east_mps, self.centre_north_mps,
                self.kernel_east_mps, self.kernel_north_mps)

    def mean(self) -> tuple[np.ndarray, np.ndarray]:
        """The mixture's mean, east and north (the centres' mean: the sample's)."""
        return self.centre_east_mps.mean(axis=0), self.centre_north_mps.mean(axis=0)

    def factors(self) -> tuple[np.ndarray, np.ndarray]:
        """East and north factors (K, r) of the mixture's covariance, by the law of total
        covariance: the centres' spread (1/n) plus the kernel's, ``C = [D; G^T]^T [D; G^T]``
        with ``D = (c_i - c̄) / sqrt(n)``, reduced by its SVD to at most 2K columns."""
        levels = self.centre_east_mps.shape[1]
        centre = np.hstack([self.centre_east_mps, self.centre_north_mps])
        kernel = np.vstack([self.kernel_east_mps, self.kernel_north_mps])
        stacked = np.vstack([(centre - centre.mean(axis=0)) / math.sqrt(self.count),
                             kernel.T])
        _, singular, rows = np.linalg.svd(stacked, full_matrices=False)
        keep = max(1, int(np.sum(singular > singular[0] * 1e-12)))
        factor = rows[:keep].T * singular[:keep]
        return factor[:levels], factor[levels:]

    def draw(self, indices: Sequence[int], seed: int, spawn_key: Sequence[int] = ()
             ) -> tuple[np.ndarray, np.ndarray]:
        """East and north (len(indices), K): sample i takes from its generator the
        component ``integers(n)`` and then q normals, and is ``c_j + G z``."""
        picks = np.empty(len(indices), dtype=np.intp)
        normals = np.empty((len(indices), self.rank))
        for k, i in enumerate(indices):
            generator = sample_generator(seed, i, spawn_key)
            picks[k] = generator.integers(self.count)
            normals[k] = generator.standard_normal(self.rank)
        east = self.centre_east_mps[picks] + _times(self.kernel_east_mps, normals)
        north = self.centre_north_mps[picks] + _times(self.kernel_north_mps, normals)
        return east, north

    def speed_percentiles(self, percents: Sequence[float]) -> np.ndarray:
        """(K, len(percents)) percentiles of the scalar speed at each level, of a sample
        stratified by component: each component M times (M n >= :data:`MIXTURE_SPEED_VALUES`)
        with kernel offsets of its own (seed :data:`MIXTURE_SPEED_SEED`), so the components
        are weighted exactly and only the kernel is sampled."""
        repeats = -(-MIXTURE_SPEED_VALUES // self.count)
        picks = np.repeat(np.arange(self.count), repeats)
        normals = np.random.default_rng(MIXTURE_SPEED_SEED).standard_normal(
            (len(picks), self.rank))
        levels = self.centre_east_mps.shape[1]
        out = np.empty((levels, len(percents)))
        step = max(1, DRAW_BLOCK_VALUES // (8 * len(picks)))  # levels a block: <= 2 MB each
        for first in range(0, levels, step):
            chosen = slice(first, min(levels, first + step))
            east = self.centre_east_mps[picks, chosen] + _times(
                self.kernel_east_mps[chosen], normals)
            north = self.centre_north_mps[picks, chosen] + _times(
                self.kernel_north_mps[chosen], normals)
            out[chosen] = np.percentile(np.hypot(east, north), percents, axis=0).T
        return out


@dataclass(frozen=True)
class WindModel:
    """One month of the vector-wind model (see the module's docstring)."""

    altitude_m: np.ndarray  # (K,) strictly increasing
    mean_east_mps: np.ndarray  # (K,)
    mean_north_mps: np.ndarray  # (K,)
    factor_east_mps: np.ndarray  # (K, r)
    factor_north_mps: np.ndarray  # (K, r)
    observations: np.ndarray  # (K,) soundings behind each level (RRA NOBS)
    provenance: dict[str, Any] = field(default_factory=dict)
    source: str = "wind model"  # the file it was read from
    # Set when the factor is exponential_factors(*exponential): the file stores those.
    exponential: ExponentialForm | None = None
    # Set for a kernel mixture: it draws; the factor is then its covariance's
    # (MixtureForm.factors), for the moments.
    mixture: MixtureForm | None = None

    def __post_init__(self) -> None:
        for name in ("altitude_m", "mean_east_mps", "mean_north_mps", "factor_east_mps",
                     "factor_north_mps", "observations"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name),
                                                                dtype=float))

    @property
    def month(self) -> int:
        """1-12, or 13 for an annual model."""
        return int(self.provenance.get("month", 0))

    @property
    def form(self) -> str:
        """``gaussian`` or ``mixture``."""
        return "gaussian" if self.mixture is None else "mixture"

    @property
    def rank(self) -> int:
        """The number of independent normals of a draw (the factor's columns; a mixture's
        kernel's)."""
        if self.mixture is not None:
            return self.mixture.rank
        return int(self.factor_east_mps.shape[1])

    @property
    def nbytes(self) -> int:
        """The model's arrays in memory, bytes."""
        arrays = (self.altitude_m, self.mean_east_mps, self.mean_north_mps,
                  self.factor_east_mps, self.factor_north_mps, self.observations)
        if self.mixture is not None:
            arrays += self.mixture.arrays
        return sum(int(a.nbytes) for a in arrays)

    # --- moments --------------------------------------------------------------------

    @property
    def sd_east_mps(self) -> np.ndarray:
        """Per-level standard deviation of U."""
        return np.sqrt(np.sum(self.factor_east_mps**2, axis=1))

    @property
    def sd_north_mps(self) -> np.ndarray:
        """Per-level standard deviation of V."""
        return np.sqrt(np.sum(self.factor_north_mps**2, axis=1))

    @property
    def correlation_east_north(self) -> np.ndarray:
        """Per-level correlation R(U, V)."""
        covariance = np.sum(self.factor_east_mps * self.factor_north_mps, axis=1)
        scale = self.sd_east_mps * self.sd_north_mps
        return np.divide(covariance, scale, out=np.zeros_like(scale), where=scale > 0)

    def covariance(self) -> np.ndarray:
        """The (2K, 2K) covariance of the stacked profile (U_1..U_K, V_1..V_K)."""
        stacked = np.vstack([self.factor_east_mps, self.factor_north_mps])
        return stacked @ stacked.T

    # --- draws ----------------------------------------------------------------------

    def draw_components(self, indices: Sequence[int], seed: int,
                        spawn_key: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray]:
        """East and north components (len(indices), K) of samples ``indices`` of ``seed``;
        ``spawn_key`` extends each sample's key (``(i, *spawn_key)``) for a stream of its
        own beside other draws of the same seed."""
        if self.mixture is not None:
            return self.mixture.draw(indices, seed, spawn_key)
        normals = np.array([seeded_normals(seed, i, self.rank, spawn_key) for i in indices]
                           ).reshape(len(indices), self.rank)
        east = self.mean_east_mps + _times(self.factor_east_mps, normals)
        north = self.mean_north_mps + _times(self.factor_north_mps, normals)
        return east, north

    def profile(self, index: int, seed: int, spawn_key: Sequence[int] = ()) -> WindProfile:
        """Sample ``index`` of ``seed`` as a profile."""
        return self.draws([index], seed, spawn_key)[0]

    def draws(self, indices: Sequence[int], seed: int,
              spawn_key: Sequence[int] = ()) -> list[WindProfile]:
        """Samples ``indices`` of ``seed`` as profiles (each the same bits as drawn alone)."""
        east, north = self.draw_components(indices, seed, spawn_key)
        return [WindProfile(f"{self.source} (sample {i} of seed {seed})", self.altitude_m.copy(),
                            north[k], east[k]) for k, i in enumerate(indices)]

    def mean_profile(self) -> WindProfile:
        """The mean vector at every level."""
        return WindProfile(f"{self.source} (mean)", self.altitude_m.copy(),
                           self.mean_north_mps.copy(), self.mean_east_mps.copy())

    def speed_percentiles(self, percents: Sequence[float]) -> np.ndarray:
        """(K, len(percents)) percentiles of the scalar speed at each level (exact for the
        level's bivariate normal, to the quadrature's accuracy; a mixture's by
        :meth:`MixtureForm.speed_percentiles`; docs/winds.md)."""
        if self.mixture is not None:
            return self.mixture.speed_percentiles(percents)
        return speed_percentiles(self.mean_east_mps, self.mean_north_mps,
                                 self.factor_east_mps, self.factor_north_mps, percents)

    def percentile_profile(self, percent: float) -> WindProfile:
        """At every level the ``percent`` percentile of the scalar speed, blowing along
        the level's mean vector: an envelope (each level at its own percentile at once),
        not a profile the model draws."""
        speed = self.speed_percentiles([percent])[:, 0]
        norm = np.hypot(self.mean_east_mps, self.mean_north_mps)
        safe = np.where(norm > 0, norm, 1.0)
        east = np.where(norm > 0, self.mean_east_mps / safe, 0.0) * speed
        north = np.where(norm > 0, self.mean_north_mps / safe, 0.0) * speed
        return WindProfile(f"{self.source} ({percent:g}th percentile speed)",
                           self.altitude_m.copy(), north, east)


def exponential_factor(altitude_m: np.ndarray, length_m: float) -> np.ndarray:
    """The lower-triangular Cholesky factor of ``exp(-|z_i - z_j| / L)``, in closed form
    (a first-order autoregression along the levels): ``L_ij = exp(-(z_i - z_j) / L) g_j``
    for ``j <= i``, ``g_1 = 1``, ``g_j = sqrt(1 - exp(-2 (z_j - z_(j-1)) / L))``."""
    decay = np.exp(-np.subtract.outer(altitude_m, altitude_m) / length_m)
    gain = np.ones(len(altitude_m))
    gain[1:] = np.sqrt(-np.expm1(-2.0 * np.diff(altitude_m) / length_m))
    return np.tril(decay) * gain[None, :]


def exponential_factors(altitude_m: np.ndarray, sd_east_mps: np.ndarray,
                        sd_north_mps: np.ndarray, correlation_east_north: np.ndarray,
                        length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """East and north factors (K, 2K) of per-level SDs and R(U, V) with the standardised
    anomalies correlated as ``exp(-|dz| / L)`` between levels:
    ``u_i = c_i a_i + s_i b_i``, ``v_i = s_i a_i + c_i b_i`` with ``a``, ``b`` independent
    unit processes of that correlation and ``c_i, s_i = (sqrt(1 + R_i) +- sqrt(1 - R_i)) / 2``
    (the symmetric square root of the level's 2 x 2 correlation: ``c^2 + s^2 = 1``,
    ``2 c s = R``), so each level's SDs and R are reproduced exactly."""
    r = correlation_east_north
    c = 0.5 * (np.sqrt(1.0 + r) + np.sqrt(1.0 - r))
    s = 0.5 * (np.sqrt(1.0 + r) - np.sqrt(1.0 - r))
    chol = exponential_factor(altitude_m, length_m)
    east = np.hstack([(sd_east_mps * c)[:, None] * chol, (sd_east_mps * s)[:, None] * chol])
    north = np.hstack([(sd_north_mps * s)[:, None] * chol, (sd_north_mps * c)[:, None] * chol])
    return east, north


def speed_percentiles(mean_east: np.ndarray, mean_north: np.ndarray, factor_east: np.ndarray,
                      factor_north: np.ndarray, percents: Sequence[float]) -> np.ndarray:
    """Percentiles of ``|W|`` for ``W ~ N(m, Σ)`` at each level (Σ from the factor rows).

    In the principal axes of Σ (SDs σ1 >= σ2, mean (m1, m2)),

        P(|W| <= s) = ∫ φ((s sin θ - m1) / σ1) / σ1
                        [Φ((s cos θ - m2) / σ2) - Φ((-s cos θ - m2) / σ2)] s cos θ dθ

    over θ in [-π/2, π/2] (the chord of the disc |W| <= s at x = s sin θ), a smooth
    integrand summed by Gauss-Legendre; each percentile is then found by bisection.
    """
    from scipy.special import ndtr  # here, not at import: it costs every command 0.1 s

    see = np.sum(factor_east**2, axis=1)
    snn = np.sum(factor_north**2, axis=1)
    sen = np.sum(factor_east * factor_north, axis=1)
    covariance = np.stack([np.stack([see, sen], -1), np.stack([sen, snn], -1)], -2)
    values, vectors = np.linalg.eigh(covariance)  # ascending
    sigma1 = np.sqrt(np.clip(values[:, 1], 0.0, None))[:, None]
    sigma2 = np.sqrt(np.clip(values[:, 0], 0.0, None))[:, None]
    mean = np.stack([mean_east, mean_north], -1)
    m1 = np.sum(mean * vectors[:, :, 1], axis=1)[:, None]
    m2 = np.sum(mean * vectors[:, :, 0], axis=1)[:, None]
    nodes, weights = leggauss(SPEED_QUADRATURE_NODES)
    theta, weights = nodes * (np.pi / 2), weights * (np.pi / 2)
    sine, cosine = np.sin(theta)[None, :], np.cos(theta)[None, :]
    spread = sigma1[:, 0] > 1e-12 * (1.0 + np.hypot(mean_east, mean_north))
    safe1 = np.where(sigma1 > 0, sigma1, 1.0)
    safe2 = np.where(sigma2 > 0, sigma2, 1.0)

    def cdf(speed: np.ndarray) -> np.ndarray:  # (K,) -> P(|W| <= speed) per level
        s = speed[:, None]
        outer = np.exp(-0.5 * ((s * sine - m1) / safe1) ** 2) / (safe1 * np.sqrt(2 * np.pi))
        half = s * cosine
        inner = np.where(sigma2 > 0, ndtr((half - m2) / safe2) - ndtr((-half - m2) / safe2),
                         (np.abs(m2) <= half).astype(float))
        return np.sum(outer * inner * half * weights[None, :], axis=1)

    norm = np.hypot(mean_east, mean_north)
    top = norm + 12.0 * np.hypot(sigma1[:, 0], sigma2[:, 0]) + 1.0
    target = np.asarray(percents, dtype=float) / 100.0
    lo = np.zeros((len(norm), len(target)))
    hi = np.repeat(top[:, None], len(target), axis=1)
    for _ in range(48):  # 2^-48 of the bracket: below 1e-12 m/s
        mid = 0.5 * (lo + hi)
        below = np.stack([cdf(mid[:, k]) for k in range(len(target))], axis=1) < target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return np.where(spread[:, None], 0.5 * (lo + hi), norm[:, None])  # no spread: |m|


# --- the file ----------------------------------------------------------------------------


def write_models(path: Path, models: Sequence[WindModel], description: str,
                 file_format: str = FORMAT) -> None:
    """Write one file holding ``models`` (one per month), atomically; ``file_format`` is
    the root ``format`` (a wind-change model's file is this file under another name)."""
    with atomic_h5(path) as h5:
        h5.attrs["format"] = file_format
        h5.attrs["format_version"] = FORMAT_VERSION
        h5.attrs["description"] = description
        months = h5.create_group("months")
        for model in models:
            group = months.create_group(MONTH_GROUPS[model.month])
            for key in PROVENANCE_KEYS:
                value = model.provenance.get(key, "")
                group.attrs[key] = value if value is not None else ""
            for key, value in model.provenance.items():
                if key not in PROVENANCE_KEYS and value is not None:
                    group.attrs[key] = value
            source: Any = model
            form = "factor"
            if model.exponential is not None:
                form, source = "exponential", model.exponential
                group.attrs["correlation_length_m"] = float(
                    model.exponential.correlation_length_m)
            elif model.mixture is not None:
                form, source = "mixture", model.mixture
                group.attrs["bandwidth"] = float(model.mixture.bandwidth)
            group.attrs["form"] = form
            for name, unit in {**COMMON_DATASETS, **FORM_DATASETS[form]}.items():
                data = np.asarray(getattr(model if name in COMMON_DATASETS else source, name))
                # Compressed chunks only pay for themselves on a factor (a small dataset's
                # chunk index outweighs it).
                packed = {"compression": "gzip", "compression_opts": 9, "shuffle": True
                          } if data.size > COMPRESS_ABOVE else {}
                dataset = group.create_dataset(name, data=data, **packed)
                dataset.attrs["units"] = unit


def _problem(path: Path, where: str, text: str) -> InputError:
    return InputError(str(path), where, text)


def _attributes(group: h5py.Group) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in group.attrs.items():
        out[key] = value.decode() if isinstance(value, bytes) else (
            value.item() if isinstance(value, np.generic) else value)
    return out


def _datasets(path: Path, group: h5py.Group, where: str, wanted: dict[str, str]
              ) -> dict[str, np.ndarray]:
    arrays: dict[str, np.ndarray] = {}
    for name, unit in wanted.items():
        if name not in group or not isinstance(group[name], h5py.Dataset):
            raise _problem(path, f"{where}/{name}", "dataset is missing")
        dataset = group[name]
        units = dataset.attrs.get("units")
        if isinstance(units, bytes):
            units = units.decode()
        if units != unit:
            raise _problem(path, f"{where}/{name}", f"units must be {unit!r}, got {units!r}")
        if dataset.dtype.kind not in "fiu":
            raise _problem(path, f"{where}/{name}", f"must be numbers, got {dataset.dtype}")
        if dataset.size > 2 * MAX_LEVELS * MAX_LEVELS:
            raise _problem(path, f"{where}/{name}", f"holds {dataset.size} values, more than "
                           "a wind model has")
        values = np.asarray(dataset[()], dtype=float)
        if not np.all(np.isfinite(values)):
            raise _problem(path, f"{where}/{name}", "holds NaN or infinite values")
        arrays[name] = values
    return arrays


def _read_month(path: Path, group: h5py.Group, month: int) -> WindModel:
    where = group.name.lstrip("/")
    provenance = _attributes(group)
    if provenance.get("month") != month:
        raise _problem(path, f"{where}.attrs.month", f"must be {month} for group "
                       f"{MONTH_GROUPS[month]!r}, got {provenance.get('month')!r}")
    form = provenance.get("form")
    if form not in FORM_DATASETS:
        raise _problem(path, f"{where}.attrs.form", f"must be factor, exponential or mixture, "
                       f"got {form!r}")
    arrays = _datasets(path, group, where, {**COMMON_DATASETS, **FORM_DATASETS[form]})
    altitude = arrays["altitude_m"]
    if altitude.ndim != 1 or not 2 <= len(altitude) <= MAX_LEVELS:
        raise _problem(path, f"{where}/altitude_m", f"must be 2 to {MAX_LEVELS} levels, got "
                       f"shape {altitude.shape}")
    levels = len(altitude)
    if np.any(np.diff(altitude) <= 0) or np.any(np.abs(altitude) > 1e6):
        raise _problem(path, f"{where}/altitude_m", "altitudes must increase (and lie within "
                       "1000 km)")
    per_level = [*COMMON_DATASETS, *(FORM_DATASETS[form] if form == "exponential" else ())]
    for name in per_level:
        if arrays[name].shape != (levels,):
            raise _problem(path, f"{where}/{name}", f"shape {arrays[name].shape} does not "
                           f"match the {levels} levels")
    for name, values in arrays.items():
        if name.endswith("_mps") and np.max(np.abs(values)) > MAX_WIND_MPS:
            raise _problem(path, f"{where}/{name}", f"values beyond {MAX_WIND_MPS:g} m/s")
    exponential = mixture = None
    if form == "mixture":
        mixture = _read_mixture(path, where, arrays, provenance)
        east, north = mixture.factors()
    elif form == "exponential":
        length = provenance.get("correlation_length_m")
        if not isinstance(length, float | int) or not (
                CORRELATION_LENGTH_M[0] <= length <= CORRELATION_LENGTH_M[1]):
            raise _problem(path, f"{where}.attrs.correlation_length_m", f"must be a length "
                           f"within {CORRELATION_LENGTH_M[0]:g} and {CORRELATION_LENGTH_M[1]:g}"
                           f" m, got {length!r}")
        for name in ("sd_east_mps", "sd_north_mps"):
            if np.any(arrays[name] <= 0):
                raise _problem(path, f"{where}/{name}", "standard deviations must be positive")
        if np.any(np.abs(arrays["correlation_east_north"]) >= 1):
            raise _problem(path, f"{where}/correlation_east_north", "must lie within -1 and 1")
        exponential = ExponentialForm(arrays["sd_east_mps"], arrays["sd_north_mps"],
                                      arrays["correlation_east_north"], float(length))
        east, north = exponential.factors(altitude)
    else:
        east, north = arrays["factor_east_mps"], arrays["factor_north_mps"]
        for name, factor in (("factor_east_mps", east), ("factor_north_mps", north)):
            if factor.ndim != 2 or factor.shape[0] != levels or not (
                    1 <= factor.shape[1] <= 2 * levels):
                raise _problem(path, f"{where}/{name}", f"shape {factor.shape} must be "
                               f"({levels}, r) with 1 <= r <= {2 * levels}")
        if east.shape != north.shape:
            raise _problem(path, f"{where}/factor_north_mps", f"shape {north.shape} differs "
                           f"from factor_east_mps {east.shape}")
    return WindModel(altitude, arrays["mean_east_mps"], arrays["mean_north_mps"], east, north,
                     arrays["observations"], provenance, str(path), exponential, mixture)


def _read_mixture(path: Path, where: str, arrays: dict[str, np.ndarray],
                  provenance: dict[str, Any]) -> MixtureForm:
    """A mixture group's form, checked: shapes, orthogonal EOFs, the bandwidth, and the
    stored mean the profiles' own."""
    levels = len(arrays["altitude_m"])
    profiles = arrays["profiles_east_mps"]
    if profiles.ndim != 2 or profiles.shape[1] != levels or profiles.shape[0] < 2:
        raise _problem(path, f"{where}/profiles_east_mps", f"shape {profiles.shape} must be "
                       f"(n, {levels}) with n >= 2 profiles")
    count = profiles.shape[0]
    if arrays["profiles_north_mps"].shape != profiles.shape:
        raise _problem(path, f"{where}/profiles_north_mps", f"shape "
                       f"{arrays['profiles_north_mps'].shape} differs from profiles_east_mps "
                       f"{profiles.shape}")
    east, north = arrays["eof_factor_east_mps"], arrays["eof_factor_north_mps"]
    most = min(count - 1, 2 * levels)
    if east.ndim != 2 or east.shape[0] != levels or not 1 <= east.shape[1] <= most:
        raise _problem(path, f"{where}/eof_factor_east_mps", f"shape {east.shape} must be "
                       f"({levels}, q) with 1 <= q <= {most}")
    if north.shape != east.shape:
        raise _problem(path, f"{where}/eof_factor_north_mps", f"shape {north.shape} differs "
                       f"from eof_factor_east_mps {east.shape}")
    factor = np.vstack([east, north])
    norms = np.sqrt(np.sum(factor**2, axis=0))
    if np.any(norms <= 0) or np.max(np.abs((factor / norms).T @ (factor / norms) - np.eye(
            len(norms)))) > ORTHOGONAL_TOLERANCE:
        raise _problem(path, f"{where}/eof_factor_north_mps", "the columns of the EOF factors "
                       "(east above north) must be orthogonal and non-zero")
    bandwidth = provenance.get("bandwidth")
    if not isinstance(bandwidth, float | int) or not 0 < bandwidth <= 1:
        raise _problem(path, f"{where}.attrs.bandwidth", f"must be a number in (0, 1], got "
                       f"{bandwidth!r}")
    for side in ("east", "north"):
        mean = arrays[f"profiles_{side}_mps"].mean(axis=0)
        stored = arrays[f"mean_{side}_mps"]
        if np.max(np.abs(mean - stored)) > 1e-9 * (1.0 + np.max(np.abs(mean))):
            raise _problem(path, f"{where}/mean_{side}_mps", f"is not the mean of "
                           f"profiles_{side}_mps (a mixture's mean is its profiles')")
    return MixtureForm(profiles, arrays["profiles_north_mps"], east, north, float(bandwidth))


@dataclass(frozen=True)
class ModelFile:
    """A model file: its months."""

    path: Path
    description: str
    months: dict[int, WindModel]

    def month(self, month: int | None) -> WindModel:
        """The model of ``month`` (None: the file's only month); InputError when the file
        has no such month."""
        if month is None:
            if len(self.months) == 1:
                return next(iter(self.months.values()))
            raise InputError(str(self.path), "", "holds months "
                             f"{', '.join(MONTH_GROUPS[m] for m in self.months)}: give --month")
        if month not in self.months:
            raise InputError(str(self.path), "", f"holds no {MONTH_LABELS[month]} model (it "
                             f"has {', '.join(MONTH_GROUPS[m] for m in self.months)})")
        return self.months[month]


def read_models(path: Path, files: InputFiles | None = None, file_format: str = FORMAT
                ) -> ModelFile:
    """Read and check a wind model file (root ``format`` ``file_format``; through ``files``
    when given: its bytes read once per run, within the input size limit); a malformed one
    is one InputError."""
    problem = file_problem(path)
    if problem is not None:
        raise InputError(str(path), "", "wind model not found" if problem == NOT_FOUND
                         else problem)
    try:
        h5 = h5py.File(io.BytesIO(files.data(path)) if files is not None else path, "r")
    except OSError:
        raise InputError(str(path), "", "not an HDF5 file (a wind model is the HDF5 file "
                         "`launchtool winds fit` writes)") from None
    try:
        with h5:
            return _read_file(path, h5, file_format)
    except (OSError, KeyError, ValueError, RuntimeError, TypeError) as exc:
        # A damaged file: h5py raises these from a corrupt chunk or header.
        raise InputError(str(path), "", f"a damaged HDF5 file ({exc})") from None


def _read_file(path: Path, h5: h5py.File, file_format: str = FORMAT) -> ModelFile:
    """The wind model of an open file (see :func:`read_models`)."""
    kind = h5.attrs.get("format")
    kind = kind.decode() if isinstance(kind, bytes) else kind
    if kind != file_format:
        raise InputError(str(path), "format", f"not a {file_format.removeprefix('launchtool ')}"
                         f" (format {kind!r}, expected {file_format!r})")
    version = h5.attrs.get("format_version")
    if version != FORMAT_VERSION:
        raise InputError(str(path), "format_version", f"version {version!r} is not "
                         f"{FORMAT_VERSION}, the one this launchtool reads")
    if "months" not in h5 or not isinstance(h5["months"], h5py.Group) or not len(
            h5["months"]):
        raise InputError(str(path), "months", "no month groups")
    names = {name: month for month, name in MONTH_GROUPS.items()}
    months: dict[int, WindModel] = {}
    for name, group in h5["months"].items():
        if name not in names or not isinstance(group, h5py.Group):
            raise InputError(str(path), f"months/{name}",
                             "a month group is named 01-12 or annual")
        months[names[name]] = _read_month(path, group, names[name])
    description = h5.attrs.get("description", "")
    description = description.decode() if isinstance(description, bytes) else str(
        description)
    return ModelFile(path, description, dict(sorted(months.items())))


def load_model(path: Path, month: int | None = None) -> WindModel:
    """One month's model from a model file (see :meth:`ModelFile.month`)."""
    return read_models(path).month(month)

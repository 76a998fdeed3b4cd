"""Draws of a dispersion set: unit-cube points, correlation, marginal distributions.

Every draw starts as a point u of the unit cube, one coordinate per input:

- ``random``: sample i's coordinates come from its own generator,
  ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i,)))``, so any sample can be
  drawn alone and no sample depends on how many there are or who computes it;
- ``lhs`` / ``sobol``: a Latin hypercube or scrambled Sobol design of the whole set (seeded),
  whose row i is sample i (a row then depends on the set's size, not on the workers).

Correlated groups go through a Gaussian copula (z = L Phi^-1(u), u' = Phi(z), L the Cholesky
factor of the group's matrix); each coordinate is then mapped through its marginal's inverse
CDF. A discrete choice takes the first category whose cumulative weight exceeds u.

A wind model's draw is not a coordinate of the cube: its value is the sample's index, the
number of the draw it flies, which the sample's own stream gives
(``launchtool.dispersions.drawn_winds``), whatever the sampling.

:class:`SampleDraws` is that chain for one set: sample indices in, flown values out, the
same for every procedure.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import ndtr, ndtri

from launchtool.config.dispersions import DispersionEntry, DispersionSet

if TYPE_CHECKING:
    from launchtool.dispersions.inputs import DispersedInput

SAMPLINGS = ("random", "lhs", "sobol")
# Keep u off 0 and 1 (a random draw of exactly 0 has the inverse normal CDF at -inf).
U_FLOOR = 2.0**-60


def unit_draws(dimensions: int, sampling: str, seed: int, indices: Sequence[int],
               total: int) -> np.ndarray:
    """Points of the unit cube, one row per sample index of ``indices`` (of ``total``)."""
    indices = np.asarray(indices, dtype=np.int64)
    if dimensions == 0:  # every input drawn alone (a set of a model's winds only)
        return np.empty((len(indices), 0))
    if sampling == "random":
        rows = [np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(int(i),)))
                .random(dimensions) for i in indices]
        units = np.array(rows).reshape(len(indices), dimensions)
    elif sampling in ("lhs", "sobol"):
        from scipy.stats import qmc  # here: scipy.stats costs every worker ~0.5 s to import

        engine = (qmc.LatinHypercube(dimensions, seed=seed) if sampling == "lhs"
                  else qmc.Sobol(dimensions, scramble=True, seed=seed))
        with warnings.catch_warnings():  # Sobol's balance warning for non-powers of 2
            warnings.simplefilter("ignore")
            design = engine.random(total)
        units = design[indices]
    else:
        raise ValueError(f"unknown sampling {sampling!r}")
    return np.clip(units, U_FLOOR, 1.0 - U_FLOOR)


def correlate(units: np.ndarray, columns: list[str], dispersion: DispersionSet) -> np.ndarray:
    """Apply each correlation group's Gaussian copula to its columns of ``units``."""
    out = units.copy()
    for group in dispersion.correlations:
        where = [columns.index(name) for name in group.entries]
        factor = np.linalg.cholesky(np.array(group.matrix, dtype=float))
        z = ndtri(units[:, where]) @ factor.T
        out[:, where] = np.clip(ndtr(z), U_FLOOR, 1.0 - U_FLOOR)
    return out


def perturbation(entry: DispersionEntry, u: np.ndarray) -> np.ndarray:
    """The entry's perturbation d at unit-cube coordinates ``u`` (inverse CDF)."""
    if entry.distribution == "normal":
        return entry.mean + entry.sigma_value * ndtri(u)
    assert entry.lower is not None and entry.upper is not None
    if entry.distribution == "uniform":
        return entry.lower + u * (entry.upper - entry.lower)
    from scipy.stats import truncnorm  # here: see unit_draws

    sigma = entry.sigma_value
    a, b = (entry.lower - entry.mean) / sigma, (entry.upper - entry.mean) / sigma
    return truncnorm.ppf(u, a, b, loc=entry.mean, scale=sigma)


def choice(weights: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Index of the category whose cumulative weight first exceeds ``u``."""
    cumulative = np.cumsum(weights) / np.sum(weights)
    return np.minimum(np.searchsorted(cumulative, u, side="right"), len(weights) - 1)


def flown_value(entry: DispersionEntry, nominal: float, d: np.ndarray) -> np.ndarray:
    """The value flown for perturbation ``d`` of a nominal value."""
    return nominal * (1.0 + d) if entry.perturbation == "multiplicative" else nominal + d


@dataclass(frozen=True)
class SampleDraws:
    """The draws of a set: for sample indices, the flown value of every input (file units;
    a choice as its category's index), one row per index."""

    inputs: tuple[DispersedInput, ...]
    dispersion: DispersionSet  # its correlation groups
    sampling: str
    seed: int
    samples: int  # the set's size (lhs and sobol design the whole set)

    @property
    def columns(self) -> list[str]:
        """The inputs' column names, in draw order."""
        return [item.column for item in self.inputs]

    def values(self, indices: Sequence[int]) -> np.ndarray:
        """The flown values of samples ``indices`` (rows) for every input (columns)."""
        cube = [item for item in self.inputs if not item.drawn_alone]
        units = unit_draws(len(cube), self.sampling, self.seed, indices, self.samples)
        units = correlate(units, [item.column for item in cube], self.dispersion)
        values = np.empty((len(units), len(self.inputs)))
        coordinate = iter(units.T)
        for j, item in enumerate(self.inputs):
            if item.drawn_alone:
                values[:, j] = np.asarray(indices, dtype=float)
                continue
            u = next(coordinate)
            if item.entry is None:
                assert item.weights is not None
                values[:, j] = choice(item.weights, u)
            else:
                values[:, j] = flown_value(item.entry, item.nominal,
                                           perturbation(item.entry, u))
        return values

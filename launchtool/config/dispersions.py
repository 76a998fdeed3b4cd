"""The dispersion file: what a Monte Carlo set perturbs, and how (docs/dispersions.md).

A ``dispersions:`` block of the mission, or a separate YAML file (the same block, at top level
or under a ``dispersions:`` key). Each entry names a mission path (the bindings of
:mod:`launchtool.simulation.bindings`) and a distribution of its perturbation; the wind is a
discrete choice among the profiles of a folder, or one draw per sample of a month of a
monthly vector-wind model.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from launchtool.config.base import (
    MAX_COEFFICIENT,
    MAX_MASS_KG,
    MAX_SEED,
    WHOLE_FLOAT,
    Coefficient,
    FieldValueError,
    Length,
    Whole,
)
from launchtool.config.vehicle import Strict
from launchtool.config.wind import Month, NamedWind

# Perturbations are in the target's own unit (kg, deg, m) or relative: a draw bounded like a
# mass keeps nominal * (1 + d) and nominal + d finite.
Perturbation = Annotated[float, Field(ge=-MAX_MASS_KG, le=MAX_MASS_KG)]


class DensityProfile(Strict):
    """Weights of a density multiplier against altitude: the multiplier at altitude h is
    ``1 + (m - 1) w(h)`` for a draw m (linear in between, constant beyond the ends)."""

    altitude_m: list[Length] = Field(
        min_length=1, description="altitudes of the nodes, increasing (m)")
    weight: list[Coefficient] = Field(
        min_length=1, description="weight w of the draw at each node (dimensionless)")

    @model_validator(mode="after")
    def _rows(self) -> DensityProfile:
        if len(self.altitude_m) != len(self.weight):
            raise ValueError("altitude_m and weight need the same length")
        if any(b <= a for a, b in zip(self.altitude_m, self.altitude_m[1:], strict=False)):
            raise ValueError("altitude_m must increase")
        return self


class DispersionEntry(Strict):
    """One dispersed input: a mission value perturbed by a draw d of its distribution."""

    target: str = Field(
        description="the mission path of the dispersed value (elements.NAME.thrust_scale, "
        "payload_mass_kg, atmosphere.density_scale, ...: docs/dispersions.md, Targets)")
    name: str | None = Field(
        default=None,
        description="the input's column name in the outputs, unique in the set (absent: the "
        "target path)")
    perturbation: Literal["multiplicative", "additive"] = Field(
        description="how d perturbs the value: nominal * (1 + d), or nominal + d in the "
        "target's own unit")
    distribution: Literal["normal", "truncated_normal", "uniform"] = Field(
        default="normal", description="the distribution d is drawn from")
    mean: Perturbation = Field(
        default=0.0,
        description="mean of d, a bias (relative when multiplicative, else the target's "
        "unit)")
    sigma: float | None = Field(
        default=None, gt=0, le=MAX_MASS_KG,
        description="standard deviation of d (normal forms; exactly one of sigma and "
        "three_sigma)")
    three_sigma: float | None = Field(
        default=None, gt=0, le=3 * MAX_MASS_KG,
        description="three standard deviations of d (normal forms; exactly one of sigma and "
        "three_sigma)")
    lower: Perturbation | None = Field(
        default=None,
        description="lower bound of d (uniform and truncated_normal only)")
    upper: Perturbation | None = Field(
        default=None,
        description="upper bound of d (uniform and truncated_normal only)")
    profile: DensityProfile | None = Field(
        default=None,
        description="target atmosphere.density_scale only: the draw m weighted against "
        "altitude (absent: m at every altitude)")

    @property
    def column(self) -> str:
        """The name of this input in the outputs."""
        return self.name or self.target

    @property
    def sigma_value(self) -> float:
        """The standard deviation (normal forms)."""
        return self.sigma if self.sigma is not None else float(self.three_sigma or 0.0) / 3.0

    @model_validator(mode="after")
    def _parameters(self) -> DispersionEntry:
        spread = (self.sigma is not None) + (self.three_sigma is not None)
        if self.distribution in ("normal", "truncated_normal") and spread != 1:
            raise ValueError(f"a {self.distribution} entry needs exactly one of sigma and "
                             "three_sigma")
        if self.distribution == "uniform" and spread:
            raise ValueError("a uniform entry takes lower and upper, not sigma")
        bounded = self.distribution in ("uniform", "truncated_normal")
        if bounded and (self.lower is None or self.upper is None or self.upper <= self.lower):
            raise ValueError(f"a {self.distribution} entry needs lower < upper")
        if not bounded and (self.lower is not None or self.upper is not None):
            raise ValueError("lower and upper belong to uniform and truncated_normal entries")
        if (self.distribution == "truncated_normal"
                and not self.lower < self.mean < self.upper):  # type: ignore[operator]
            raise ValueError("a truncated normal's mean must lie between lower and upper")
        if self.profile is not None and self.target != "atmosphere.density_scale":
            raise ValueError("a profile belongs to target atmosphere.density_scale")
        return self


class WindChoice(Strict):
    """The wind of each sample: one profile of a wind set (``choose_from``), uniformly or
    with weights by file name, or one draw of a wind model's month (``model``, ``month``)
    from the sample's own seed."""

    choose_from: str | None = Field(
        default=None,
        description="a folder of wind profiles, relative to the file that names it "
        "(exactly one of choose_from and model)")
    # A negative weight is refused where the names are matched to the folder's files
    # (launchtool/dispersions/inputs.py).
    weights: dict[str, Annotated[float, Field(le=MAX_COEFFICIENT)]] | None = Field(
        default=None,
        description="choose_from only: relative weight per profile file name, with or "
        "without suffix; a profile not named weighs 0 (absent: every profile equally likely)")
    model: str | None = Field(
        default=None,
        description="a wind model file (HDF5, as `launchtool winds fit` writes it), "
        "relative to the file that names it: each sample flies one draw of its month "
        "(exactly one of choose_from and model)")
    month: Month | None = Field(
        default=None,
        description="model only: the month drawn from, 1-12 or annual")
    name: str | None = Field(
        default=None,
        description="column name of the wind's identifier in the outputs (absent: "
        "wind_profile, the chosen profile's index; wind_draw for a model, the draw's "
        "number)")

    @model_validator(mode="after")
    def _source(self) -> WindChoice:
        if (self.choose_from is None) == (self.model is None):
            raise ValueError("give exactly one of choose_from (a wind set folder) and model "
                             "(a wind model file)")
        if self.model is not None and self.month is None:
            raise FieldValueError(("month",), "a wind model is drawn in one month: give "
                                  "month (1-12 or annual)")
        if self.model is None and self.month is not None:
            raise FieldValueError(("month",), "belongs to model, not choose_from")
        if self.model is not None and self.weights is not None:
            raise FieldValueError(("weights",), "belong to choose_from, not model")
        return self

    @property
    def column(self) -> str:
        """The wind's column name in the outputs."""
        return self.name or ("wind_profile" if self.model is None else "wind_draw")


class Correlation(Strict):
    """Inputs drawn together through a Gaussian copula with this correlation matrix."""

    entries: list[str] = Field(
        min_length=2,
        description="the dispersed entries of the group, by their column names")
    matrix: list[list[float]] = Field(
        description="correlation matrix, one row per entry in that order: symmetric, unit "
        "diagonal, positive definite")

    @model_validator(mode="after")
    def _matrix(self) -> Correlation:
        n = len(self.entries)
        if len(set(self.entries)) != n:
            raise ValueError("a correlation group names each entry once")
        matrix = np.array(self.matrix, dtype=float)
        if matrix.shape != (n, n):
            raise ValueError(f"matrix must be {n} x {n} for {n} entries")
        if not np.allclose(matrix, matrix.T, atol=1e-12) or not np.allclose(np.diag(matrix), 1):
            raise ValueError("matrix must be symmetric with a unit diagonal")
        if np.any(np.abs(matrix) > 1.0):
            raise ValueError("correlations lie in [-1, 1]")
        try:
            np.linalg.cholesky(matrix)
        except np.linalg.LinAlgError:
            raise ValueError("matrix is not positive definite") from None
        return self


class RetargetSettings(Strict):
    """The per-sample upper-stage re-optimisation (mode retarget)."""

    max_iterations: Whole = Field(
        default=40, ge=1, le=1000, description="iteration limit of each sample's re-solve")
    tolerance: float = Field(
        default=1e-6, gt=0, lt=1,
        description="stopping tolerance of each sample's re-solve, in place of the "
        "mission's optimization.optimizer.tolerance")


#: The placards the day's design holds, by their field in a mission's ``placards`` block.
PlacardName = Literal["max_dynamic_pressure_Pa", "max_q_alpha_Pa_rad",
                      "max_fairing_heating_W_m2"]
Fraction = Annotated[float, Field(gt=0, le=1)]


class FlightDaySettings(Strict):
    """The flight-day procedure (``--procedure flight_day``; docs/flight_day.md): each
    sample's first stage is re-designed in its measured wind, a day no design flies within
    the placards is a no-go, and a go day flies its design in the launch-time wind (the
    measured one plus a drawn wind change over the lead time), upper stages guided."""

    variables: list[str] | None = Field(
        default=None, min_length=1,
        description="the mission's optimisation variables the day's design shapes, by name "
        "(absent: every first-stage one with optimize: true)")
    placard_fraction: Fraction = Field(
        default=0.9,
        description="each placard the design holds is held at this fraction of its limit: "
        "the margin left for the wind change until launch")
    placard_fractions: dict[PlacardName, Fraction] = Field(
        default_factory=dict,
        description="per placard, by its field in the mission's placards block, a fraction "
        "in place of placard_fraction (default: none, every placard at placard_fraction)")
    filter_m: float | None = Field(
        default=None, gt=0, le=100_000.0,
        description="length of the vertical running mean applied to the measured wind for "
        "the design (m; absent: the wind as measured)")
    lead_time_h: float = Field(
        default=0.0, ge=0, le=48.0,
        description="hours from the measurement to launch: the launch-time wind is the "
        "measured one plus a change drawn over this lead time (0: the measured wind)")
    change_model: str | None = Field(
        default=None, min_length=1,
        description="a wind-change model file (HDF5, as `launchtool winds fit-change` "
        "writes it), relative to the file that names it; needed when lead_time_h > 0")
    month: Month | None = Field(
        default=None,
        description="the change model's month (absent: the set's wind model month, else the "
        "file's only month)")
    max_iterations: Whole = Field(
        default=30, ge=1, le=1000, description="iteration limit of each design's solve")
    tolerance: float = Field(
        default=1e-5, gt=0, lt=1, description="stopping tolerance of each design's solve")

    @model_validator(mode="after")
    def _change(self) -> FlightDaySettings:
        if self.lead_time_h > 0 and self.change_model is None:
            raise FieldValueError(("change_model",), "a lead time needs a wind-change model "
                                  "to draw the change from (or set lead_time_h: 0)")
        return self


class DispersionSet(Strict):
    """A Monte Carlo dispersion set."""

    samples: Annotated[int, Field(ge=1, le=10_000_000), WHOLE_FLOAT] | None = Field(
        default=None,
        description="number of samples (absent: 2000; --samples overrides)")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED), WHOLE_FLOAT] | None = Field(
        default=None, description="seed of the draws (absent: 0; --seed overrides)")
    entries: list[DispersionEntry] = Field(
        default_factory=list, description="the dispersed inputs (default: none)")
    wind: WindChoice | None = Field(
        default=None,
        description="the wind of each sample: a profile of a wind set, or a draw of a wind "
        "model's month (absent: every sample flies the plan's wind)")
    plan_wind: NamedWind | None = Field(
        default=None,
        description="the wind the nominal plan is optimised and flown in: a wind file, "
        "relative to the file that names it, or a wind model's profile {model: FILE, month: "
        "M, profile: mean} (absent: the mission's wind): plan on the season's mean, "
        "disperse over its winds")
    correlations: list[Correlation] = Field(
        default_factory=list,
        description="groups of entries drawn together through a Gaussian copula (default: "
        "none)")
    probability: float = Field(
        default=0.99865, gt=0, lt=1,
        description="flight performance reserve: the fraction of flights that must keep "
        "more margin than its bound")
    confidence: float = Field(
        default=0.90, gt=0, lt=1,
        description="confidence of the reserve's bound and of the success probability's "
        "lower bound")
    retarget: RetargetSettings = Field(
        default=RetargetSettings(),
        description="the per-sample upper-stage re-optimisation of procedure retarget")
    flight_day: FlightDaySettings | None = Field(
        default=None,
        description="the flight-day procedure: each sample's first stage designed in its "
        "measured wind (present: the default procedure)")

    @model_validator(mode="after")
    def _names(self) -> DispersionSet:
        columns = [e.column for e in self.entries]
        if self.wind is not None:
            columns.append(self.wind.column)
        duplicates = sorted({c for c in columns if columns.count(c) > 1})
        if duplicates:
            raise ValueError(f"input names must be unique: {duplicates} repeat (give a name)")
        if not columns:
            raise ValueError("the set disperses nothing: give entries or a wind choice")
        grouped: list[str] = []
        for group in self.correlations:
            for name in group.entries:
                if name not in columns or name == (self.wind.column if self.wind else None):
                    raise ValueError(f"correlation entry {name!r} is not a dispersed entry")
            grouped += group.entries
        if len(set(grouped)) != len(grouped):
            raise ValueError("an entry may belong to one correlation group only")
        return self


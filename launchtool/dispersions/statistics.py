"""Statistics over Monte-Carlo dispersion samples.

Pure functions over numpy arrays, returning plain Python values (JSON-ready):

* exact (Clopper-Pearson) one-sided bounds on a binomial proportion;
* the non-parametric order-statistic tolerance bound of Hanson & Beard, "Applying Monte Carlo
  Simulation to Launch Vehicle Design and Requirements Verification", NASA/TP-2010-216447, and
  the flight performance reserve (FPR) derived from it;
* summaries of margins, exceedance probabilities, input sensitivities and insertion errors;
* :func:`summarise`: all of these for a set's table of samples (its columns, one value per
  sample) and the plain settings they need (:class:`StatisticsSettings`), as a
  :class:`DispersionStatistics` the reports render; :func:`envelope_band`: the percentile
  band of a per-sample time history (the q-alpha envelope), read in blocks.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from launchtool.dispersions.samples import STATUSES
from launchtool.simulation.results import CUTOFF_CODES, Status

#: Percentiles reported by :func:`margin_summary` (keys are the percentile as printed).
SUMMARY_PERCENTILES: dict[str, float] = {
    "0.135": 0.135, "1": 1.0, "5": 5.0, "50": 50.0, "95": 95.0, "99": 99.0,
}

#: Multiple of the sample standard deviation used for the Gaussian ("3-sigma") comparison figure.
GAUSSIAN_SIGMAS = 3.0


def _check_fraction(name: str, value: float) -> None:
    if not 0.0 < value < 1.0:
        raise ValueError(f"{name} must lie strictly between 0 and 1, got {value!r}")


def _stats():
    """scipy.stats, imported on first use: the sample workers import this module (the
    procedures' success rules) but compute no statistics, and scipy.stats costs a worker
    process ~0.5 s to import."""
    from scipy import stats

    return stats


def _check_binomial(successes: int, trials: int, confidence: float) -> None:
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials!r}")
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must lie in [0, trials={trials}], got {successes!r}")
    _check_fraction("confidence", confidence)


def _as_float_array(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=float).ravel()


def clopper_pearson_lower(successes: int, trials: int, confidence: float) -> float:
    """One-sided exact (Clopper-Pearson) lower confidence bound on a binomial proportion.

    Returns the ``p_L`` with ``P(p >= p_L) >= confidence`` given ``successes`` out of
    ``trials``: ``beta.ppf(1 - confidence, k, n - k + 1)``, and 0 when ``k == 0``.
    """
    _check_binomial(successes, trials, confidence)
    if successes == 0:
        return 0.0
    return float(_stats().beta.ppf(1.0 - confidence, successes, trials - successes + 1))


def clopper_pearson_upper(successes: int, trials: int, confidence: float) -> float:
    """One-sided exact (Clopper-Pearson) upper confidence bound on a binomial proportion.

    Returns the ``p_U`` with ``P(p <= p_U) >= confidence`` given ``successes`` out of
    ``trials``: ``beta.ppf(confidence, k + 1, n - k)``, and 1 when ``k == n``.
    """
    _check_binomial(successes, trials, confidence)
    if successes == trials:
        return 1.0
    return float(_stats().beta.ppf(confidence, successes + 1, trials - successes))


def _rank_covers(k: int, n: int, probability: float, confidence: float) -> bool:
    # The k-th smallest of n continuous samples is below the (1 - p) quantile exactly when at
    # least k samples fall below it: P(Binomial(n, 1 - p) >= k).
    return bool(_stats().binom.sf(k - 1, n, 1.0 - probability) >= confidence)


def order_statistic_index(n: int, probability: float, confidence: float) -> int | None:
    """1-based rank of the order statistic that is a lower tolerance bound (Hanson & Beard).

    The largest ``k`` such that the ``k``-th smallest of ``n`` samples lies below the
    population's ``(1 - probability)`` quantile with probability at least ``confidence``,
    i.e. ``P(Binomial(n, 1 - probability) >= k) >= confidence``. ``None`` when even the
    smallest sample (``k = 1``) does not reach that confidence: too few samples.
    """
    _check_fraction("probability", probability)
    _check_fraction("confidence", confidence)
    if n < 0:
        raise ValueError(f"n must be non-negative, got {n!r}")
    if n == 0:
        return None
    # The binomial quantile gives the answer up to float rounding; the coverage is monotone
    # decreasing in k, so walk from there to the exact boundary.
    k = int(_stats().binom.ppf(1.0 - confidence, n, 1.0 - probability)) + 1
    k = min(max(k, 1), n)
    while k >= 1 and not _rank_covers(k, n, probability, confidence):
        k -= 1
    if k == 0:
        return None
    while k < n and _rank_covers(k + 1, n, probability, confidence):
        k += 1
    return k


def minimum_samples(probability: float, confidence: float) -> int:
    """Smallest sample count for which :func:`order_statistic_index` returns a rank.

    ``ceil(ln(1 - confidence) / ln(probability))``, corrected by the binomial criterion itself
    so that the result agrees exactly with :func:`order_statistic_index`.
    """
    _check_fraction("probability", probability)
    _check_fraction("confidence", confidence)
    n = max(1, math.ceil(math.log1p(-confidence) / math.log(probability)))
    while not _rank_covers(1, n, probability, confidence):
        n += 1
    while n > 1 and _rank_covers(1, n - 1, probability, confidence):
        n -= 1
    return n


def flight_performance_reserve(
    margins_kg: np.ndarray,
    nominal_margin_kg: float,
    probability: float = 0.99865,
    confidence: float = 0.90,
) -> dict:
    """Flight performance reserve from dispersed propellant (or payload) margins.

    The margin bound is the order statistic of :func:`order_statistic_index`: with
    ``confidence``, at least ``probability`` of flights have a margin above it. The FPR is
    ``nominal_margin_kg - bound``. Failed samples may be given as ``-inf`` or ``nan``; both
    count as below any margin. The Gaussian figures (``3`` sample standard deviations of the
    finite margins) are reported alongside for comparison only.

    Returns a dict with ``probability``, ``confidence``, ``samples``, ``order_statistic_rank``,
    ``margin_bound_kg``, ``fpr_kg``, ``established``, ``minimum_samples``, ``gaussian_fpr_kg``,
    ``gaussian_margin_bound_kg`` and ``note``; unavailable values are ``None``.
    """
    margins = _as_float_array(margins_kg)
    margins = np.where(np.isnan(margins), -np.inf, margins)
    n = int(margins.size)
    n_min = minimum_samples(probability, confidence)
    rank = order_statistic_index(n, probability, confidence)
    failures = int(np.count_nonzero(margins == -np.inf))

    bound: float | None = None
    fpr: float | None = None
    if rank is None:
        note = (f"Not established: {n} samples, at least {n_min} are needed for "
                f"P={probability:g} at C={confidence:g}.")
    else:
        kth = float(np.partition(margins, rank - 1)[rank - 1])
        if math.isfinite(kth):
            bound = kth
            fpr = float(nominal_margin_kg) - kth
            note = (f"Established: margin bound is rank {rank} (ascending) of {n} samples "
                    f"(P={probability:g}, C={confidence:g}).")
        else:
            # A failure at the bounding rank: the vehicle itself misses P at C, no reserve
            # can be quoted.
            note = (f"Not established: {failures} of {n} samples failed, so the margin at rank "
                    f"{rank} (ascending) is a failure (P={probability:g}, C={confidence:g}).")

    finite = margins[np.isfinite(margins)]
    gaussian_fpr: float | None = None
    gaussian_bound: float | None = None
    if finite.size >= 2:
        sigma = float(np.std(finite, ddof=1))
        gaussian_fpr = GAUSSIAN_SIGMAS * sigma
        gaussian_bound = float(np.mean(finite)) - GAUSSIAN_SIGMAS * sigma

    return {
        "probability": float(probability),
        "confidence": float(confidence),
        "samples": n,
        "order_statistic_rank": rank,
        "margin_bound_kg": bound,
        "fpr_kg": fpr,
        "established": bound is not None,
        "minimum_samples": n_min,
        "gaussian_fpr_kg": gaussian_fpr,
        "gaussian_margin_bound_kg": gaussian_bound,
        "note": note,
    }


def margin_summary(margins_kg: np.ndarray) -> dict:
    """Count, mean, standard deviation (ddof=1), extremes and percentiles of the finite margins.

    ``percentiles`` maps the keys of :data:`SUMMARY_PERCENTILES` to numpy's linear
    percentiles. Values are ``None`` when there are no finite margins (``std`` also when
    there is only one).
    """
    values = _as_float_array(margins_kg)
    finite = values[np.isfinite(values)]
    count = int(finite.size)
    if count == 0:
        return {"count": 0, "mean": None, "std": None, "min": None, "max": None,
                "percentiles": dict.fromkeys(SUMMARY_PERCENTILES)}
    pct = np.percentile(finite, list(SUMMARY_PERCENTILES.values()), method="linear")
    return {
        "count": count,
        "mean": float(np.mean(finite)),
        "std": float(np.std(finite, ddof=1)) if count >= 2 else None,
        "min": float(np.min(finite)),
        "max": float(np.max(finite)),
        "percentiles": {key: float(v) for key, v in zip(SUMMARY_PERCENTILES, pct, strict=True)},
    }


def exceedance(values: np.ndarray, limit: float, confidence: float = 0.90) -> dict:
    """Probability that a dispersed quantity exceeds ``limit``, with an exact upper bound.

    Every sample counts: ``nan`` (a failed sample) counts as exceeding, ``+inf`` exceeds and
    ``-inf`` does not. Returns ``probability`` (fraction exceeding), ``count`` (number
    exceeding), ``samples``, ``upper_bound`` (one-sided Clopper-Pearson upper bound at
    ``confidence``), and ``max``, ``p99``, ``p50`` of the finite values (``None`` if none).
    """
    data = _as_float_array(values)
    n = int(data.size)
    count = int(np.count_nonzero(np.isnan(data) | (data > limit)))
    finite = data[np.isfinite(data)]
    if finite.size:
        p99, p50 = np.percentile(finite, [99.0, 50.0])
        vmax: float | None = float(np.max(finite))
        p99_f: float | None = float(p99)
        p50_f: float | None = float(p50)
    else:
        vmax = p99_f = p50_f = None
    return {
        "probability": count / n if n else None,
        "count": count,
        "samples": n,
        "upper_bound": clopper_pearson_upper(count, n, confidence) if n else None,
        "max": vmax,
        "p99": p99_f,
        "p50": p50_f,
    }


def _standardise(x: np.ndarray) -> np.ndarray:
    return (x - x.mean()) / x.std(ddof=1)


def sensitivity(inputs: dict[str, np.ndarray], output: np.ndarray) -> list[dict]:
    """Sensitivity of a dispersed output to each dispersed input.

    Uses the samples where the output and every input are finite. For each input: ``name``,
    ``spearman`` and ``pearson`` correlation with the output, ``standardised_coefficient``
    (SRC: coefficient of a least-squares fit of the standardised output on all standardised
    inputs), ``variance_share`` (``SRC**2 / sum(SRC**2) * R**2``, the part of the output
    variance the linear model attributes to the input) and the fit's ``r_squared``. Constant
    inputs get zeros. With fewer than ``len(inputs) + 2`` samples, or a constant output, the
    regression values are ``None``. Sorted by ``variance_share`` (else ``|spearman|``)
    descending.
    """
    y = _as_float_array(output)
    names = list(inputs)
    if not names:
        return []
    columns = [_as_float_array(inputs[name]) for name in names]
    for name, col in zip(names, columns, strict=True):
        if col.size != y.size:
            raise ValueError(f"input {name!r} has {col.size} samples, output has {y.size}")
    mask = np.isfinite(y)
    for col in columns:
        mask &= np.isfinite(col)
    y = y[mask]
    columns = [col[mask] for col in columns]
    n = int(y.size)

    y_varies = n >= 2 and bool(np.ptp(y) > 0.0)
    varies = [n >= 2 and bool(np.ptp(col) > 0.0) for col in columns]
    rows = []
    for name, col, col_varies in zip(names, columns, varies, strict=True):
        if n < 2:
            spearman = pearson = None
        elif not (col_varies and y_varies):
            # Correlation is undefined (scipy returns nan); no co-variation means 0.
            spearman = pearson = 0.0
        else:
            spearman = float(_stats().spearmanr(col, y).statistic)
            pearson = float(np.corrcoef(col, y)[0, 1])
        rows.append({"name": name, "spearman": spearman, "pearson": pearson,
                     "standardised_coefficient": None, "variance_share": None,
                     "r_squared": None})

    if n >= len(names) + 2 and y_varies:
        used = [i for i, v in enumerate(varies) if v]
        z = _standardise(y)
        src = np.zeros(len(names))
        r_squared = 0.0
        if used:
            design = np.column_stack([_standardise(columns[i]) for i in used])
            coef, *_ = np.linalg.lstsq(design, z, rcond=None)
            src[used] = coef
            residual = z - design @ coef
            r_squared = float(1.0 - residual @ residual / (z @ z))
        total = float(src @ src)
        for row, s in zip(rows, src, strict=True):
            row["standardised_coefficient"] = float(s)
            row["variance_share"] = float(s * s / total * r_squared) if total > 0.0 else 0.0
            row["r_squared"] = r_squared
        rows.sort(key=lambda r: r["variance_share"], reverse=True)
    else:
        rows.sort(key=lambda r: abs(r["spearman"] or 0.0), reverse=True)
    return rows


def insertion_error_summary(values: dict[str, np.ndarray], targets: dict[str, float]) -> dict:
    """Mean and standard deviation (ddof=1) of ``value - target`` per orbital element.

    Only names present in both ``values`` and ``targets`` are reported, over their finite
    values: ``{name: {"mean_error", "std_error", "count"}}``; ``None`` where undefined.
    """
    errors: dict[str, dict] = {}
    for name, raw in values.items():
        if name not in targets:
            continue
        err = _as_float_array(raw) - float(targets[name])
        err = err[np.isfinite(err)]
        count = int(err.size)
        errors[name] = {
            "mean_error": float(np.mean(err)) if count else None,
            "std_error": float(np.std(err, ddof=1)) if count >= 2 else None,
            "count": count,
        }
    return errors


def correlation_ratio(categories: np.ndarray, output: np.ndarray) -> float | None:
    """Share of the output's variance between the categories of a discrete input (eta^2 =
    SS_between / SS_total over the finite outputs): the sensitivity of a choice, such as a
    wind profile, whose index has no order to regress on. None when undefined."""
    categories = np.asarray(categories)
    output = _as_float_array(output)
    keep = np.isfinite(output)
    categories, output = categories[keep], output[keep]
    if output.size < 2:
        return None
    total = float(np.sum((output - output.mean()) ** 2))
    if total == 0.0:
        return None
    between = sum(float(np.sum(output[categories == c])) ** 2 / int(np.sum(categories == c))
                  for c in np.unique(categories)) - float(output.sum()) ** 2 / output.size
    return between / total


# -- a set's table of samples --------------------------------------------------------------
Table = dict[str, np.ndarray]  # column name -> one value per sample
PLACARD_PRECISION = 1e-9  # relative: a placard counts as exceeded beyond this


@dataclass(frozen=True)
class SuccessRule:
    """What counts as a success of a procedure: inserted with propellant left, and, if it
    steers to the target, every target condition within tolerance."""

    definition: str  # in words, for the report
    requires_target: bool
    # A procedure's own column whose 1 a success needs as well (None: none).
    requires_column: str | None = None

    def holds(self, table: Table) -> np.ndarray:
        """Which samples succeeded."""
        success = table["status"] == Status.INSERTED.code
        if self.requires_target:
            success &= table["target_met"] == 1.0
        if self.requires_column is not None:
            success &= table[self.requires_column] == 1.0
        return success


@dataclass(frozen=True)
class StatisticsSettings:
    """What the statistics need beside the table."""

    nominal_margin_kg: float  # the undispersed sample's, the FPR's reference
    probability: float  # FPR: the margin exceeded with this probability...
    confidence: float  # ... at this confidence (also that of every bound)
    placard_limits: dict[str, float]  # column -> the limit it must stay below
    success: SuccessRule
    continuous_inputs: tuple[str, ...]  # input columns regressed on (sensitivity)
    choice_inputs: tuple[str, ...]  # discrete choices (the wind profile): eta^2
    wind_columns: tuple[str, ...] = ()  # the summary of each sample's wind, if they differ
    # A column whose 1 marks the launched samples (a flight day's go days): the margin,
    # success, reserve, placard and sensitivity figures are over those alone, conditioned
    # on launch (Hanson & Beard); None: every sample was launched.
    launched_column: str | None = None


@dataclass(frozen=True)
class DispersionStatistics:
    """The figures of a set (each block JSON-ready, as report.json holds it)."""

    completed: int
    by_status: dict[str, int]  # in status-code order, statuses that occurred
    success_probability: dict[str, Any]
    propellant_margin_kg: dict[str, Any]
    flight_performance_reserve_kg: dict[str, Any]
    placards: dict[str, dict[str, Any]]
    sensitivity: list[dict[str, Any]]
    trajectories_per_sample: float  # mean flights per sample (a re-plan's included)
    winds: dict[str, Any] | None = None  # the samples' winds by outcome (None: one wind)


def launched(table: Table, settings: StatisticsSettings) -> Table:
    """The rows of the samples that were launched (every row, unless the settings name a
    launched column)."""
    if settings.launched_column is None:
        return table
    rows = table[settings.launched_column] == 1.0
    return {name: column[rows] for name, column in table.items()}


def summarise(table: Table, settings: StatisticsSettings) -> DispersionStatistics:
    """Every statistic of a set's table: the status counts and the winds of every sample,
    the rest over the launched ones (:func:`launched`)."""
    every = table
    table = launched(table, settings)
    status = table["status"]
    n = int(status.size)
    # Flights whose final stage burned to its cutoff (into an orbit or not) or ran dry:
    # their propellant margin is a figure.
    reached = np.isin(status, [*CUTOFF_CODES, Status.PROPELLANT_DEPLETED.code])
    margins = np.where(reached, table["propellant_margin_kg"], -np.inf)
    successes = int(np.sum(settings.success.holds(table)))
    return DispersionStatistics(
        completed=int(every["status"].size),
        by_status={str(s): int(np.sum(every["status"] == s.code)) for s in STATUSES
                   if np.any(every["status"] == s.code)},
        success_probability={
            "estimate": successes / n if n else None,
            "successes": successes,
            "samples": n,
            "confidence": settings.confidence,
            "lower_bound": clopper_pearson_lower(successes, n, settings.confidence) if n
            else None,
            "method": "Clopper-Pearson, one-sided",
            "definition": settings.success.definition,
        },
        propellant_margin_kg=margin_summary(table["propellant_margin_kg"]),
        flight_performance_reserve_kg=flight_performance_reserve(
            margins, settings.nominal_margin_kg, settings.probability, settings.confidence),
        placards=placard_exceedances(table, settings.placard_limits, settings.confidence),
        sensitivity=margin_drivers(table, settings.continuous_inputs, settings.choice_inputs),
        trajectories_per_sample=float(np.mean(table["trajectories"])),
        winds=(wind_outcomes(every, settings.success.holds(every), settings.wind_columns)
               if settings.wind_columns else None),
    )


FAILED_WINDS_LISTED = 20  # failed samples whose winds the report lists, by index


def _spread(values: np.ndarray) -> dict[str, float | None]:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return {"median": None, "min": None, "max": None}
    return {"median": float(np.median(finite)), "min": float(finite.min()),
            "max": float(finite.max())}


def wind_outcomes(table: Table, success: np.ndarray, columns: tuple[str, ...]
                  ) -> dict[str, Any]:
    """Which winds failed: for the samples that succeeded and those that failed, the count
    and the median, least and largest of each wind summary column; and the first
    FAILED_WINDS_LISTED failed samples, each with its status and wind."""
    blocks = {}
    for outcome, which in (("succeeded", success), ("failed", ~success)):
        blocks[outcome] = {"samples": int(np.sum(which)),
                           **{name: _spread(table[name][which]) for name in columns}}
    failed = np.flatnonzero(~success)[:FAILED_WINDS_LISTED]
    blocks["failed_samples"] = [
        {"index": int(table["index"][k]),
         "status": str(Status.from_code(int(table["status"][k]))),
         **{name: (float(table[name][k]) if np.isfinite(table[name][k]) else None)
            for name in columns}} for k in failed]
    return blocks


def placard_exceedances(table: Table, limits: dict[str, float], confidence: float
                        ) -> dict[str, dict[str, Any]]:
    """Per placard column, its limit and :func:`exceedance` above it by more than the event
    locator's precision: a placard met by construction (the fairing goes at the heating
    threshold) sits on its limit to ~1e-12."""
    return {name: {"limit": limit, **exceedance(table[name], limit * (1.0 + PLACARD_PRECISION),
                                                confidence)}
            for name, limit in limits.items()}


def margin_drivers(table: Table, continuous: tuple[str, ...], choices: tuple[str, ...]
                   ) -> list[dict[str, Any]]:
    """What drives the margin: :func:`sensitivity` on the continuous inputs; a choice, whose
    index has no order, by its correlation ratio eta^2 alone. Sorted by variance share."""
    margin = table["propellant_margin_kg"]
    drivers = sensitivity({name: table[name] for name in continuous}, margin)
    drivers += [{"name": name, "spearman": None, "pearson": None,
                 "standardised_coefficient": None, "r_squared": None,
                 "variance_share": correlation_ratio(table[name], margin)} for name in choices]
    drivers.sort(key=lambda row: -(row["variance_share"] or 0.0))
    return drivers


def guided_misses(table: Table) -> dict[str, int]:
    """Why guided samples missed: out of propellant (the guidance's best effort to the last
    kilogram), or cut off (inserted or suborbital) off target with the guidance not
    converged, or (never expected) off target with it converged; and flights that ended
    before the guidance could act."""
    status = table["status"]
    inserted = np.isin(status, CUTOFF_CODES)
    depleted = status == Status.PROPELLANT_DEPLETED.code
    off_target = inserted & (table["target_met"] != 1.0)
    converged = table["guidance_converged"] == 1.0
    return {"propellant_depleted": int(np.sum(depleted)),
            "off_target_guidance_not_converged": int(np.sum(off_target & ~converged)),
            "off_target_guidance_converged": int(np.sum(off_target & converged)),
            "ended_before_guidance": int(np.sum(~(inserted | depleted)))}


# -- launch availability (the flight day's verdicts) ---------------------------------
BOUNDS_METHOD = ("one-sided exact (Clopper-Pearson) bounds at the set's confidence: the lower "
                 "bound on go / N counts every not_converged draw as not available (no design "
                 "was found), the upper bound counts them as possible go days (no verdict "
                 "was found either); with no not_converged draw they are the two bounds of "
                 "go / N")


def launch_availability(reasons: np.ndarray, margins_kg: np.ndarray, confidence: float
                        ) -> dict[str, Any]:
    """Launch availability of a set of days (their verdict codes, ``VERDICTS`` of
    optimize/day_of_launch.py, and margins): go / N with its bounds (:data:`BOUNDS_METHOD`),
    the no-go days by physical reason, the main one, the not_converged days apart, the go
    days' margins."""
    from launchtool.optimize.day_of_launch import PHYSICAL_REASONS, VERDICTS, NoGoReason

    reasons = np.asarray(reasons)
    n = int(reasons.size)
    counts = {name: int(np.sum(reasons == code)) for code, name in enumerate(VERDICTS)}
    go, unsolved = counts["go"], counts[NoGoReason.NOT_CONVERGED.value]
    by_reason = {name: counts[name] for name in PHYSICAL_REASONS}
    no_go = sum(by_reason.values())
    main = max(by_reason, key=lambda name: by_reason[name]) if no_go else None
    margins = np.asarray(margins_kg, dtype=float)[reasons == 0]
    return {
        "samples": n, "go": go, "no_go": no_go, "not_converged": unsolved,
        "availability": go / n if n else None,
        "lower_bound": clopper_pearson_lower(go, n, confidence) if n else None,
        "upper_bound": clopper_pearson_upper(go + unsolved, n, confidence) if n else None,
        "confidence": confidence, "method": BOUNDS_METHOD,
        "no_go_by_reason": by_reason,
        "main_no_go_reason": main,
        "main_no_go_fraction": by_reason[main] / n if main is not None else 0.0,
        "go_margin_kg": {"median": float(np.median(margins)), "min": float(np.min(margins))}
        if margins.size else {"median": None, "min": None},
    }


# -- a per-sample time history -------------------------------------------------------------
BAND_BLOCK_BYTES = 16 * 2**20  # of an (N, T) history held at once for the band
BAND = ("min", "p5", "p50", "p95", "max")


def band_block_columns(samples: int) -> int:
    """Time points per block of :func:`envelope_band` for ``samples`` samples: as many as
    fit in BAND_BLOCK_BYTES (all of them, below some 10^4 samples)."""
    return max(1, BAND_BLOCK_BYTES // (8 * max(samples, 1)))


def envelope_band(read: Callable[[slice], np.ndarray], times: int, block_columns: int
                  ) -> dict[str, np.ndarray]:
    """Min, 5th, 50th and 95th percentile and max over the samples at each of ``times``
    time points of an (N, T) history, NaN where no sample is still flying. ``read(columns)``
    gives the (N, k) block of those time points: at most ``block_columns`` are read at a
    time, so a set of 10^5 samples never sits whole in memory (each time point's figures
    are those of its own column, whatever the block)."""
    band = {name: np.full(times, np.nan) for name in BAND}
    for start in range(0, times, block_columns):
        columns = slice(start, min(start + block_columns, times))
        block = np.asarray(read(columns), dtype=float)
        valid = np.isfinite(block).any(axis=0)
        if not valid.any():
            continue
        where = np.arange(columns.start, columns.stop)[valid]
        flying = block[:, valid]
        band["min"][where] = np.nanmin(flying, axis=0)
        band["max"][where] = np.nanmax(flying, axis=0)
        band["p5"][where], band["p50"][where], band["p95"][where] = np.nanpercentile(
            flying, [5.0, 50.0, 95.0], axis=0)
    return band

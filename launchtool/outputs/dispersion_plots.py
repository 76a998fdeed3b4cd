"""PNG plots of Monte Carlo dispersion results (matplotlib, no display needed).

Every ``plot_*`` function writes one PNG at ``path`` (dpi 110, 8 x 4.5 in) through
:func:`launchtool.outputs.atomic.atomic_path`, so an interrupted write never leaves a
half-written figure under the final name. The ``*_figure`` functions build the same
figures without writing them (:mod:`launchtool.outputs.figures`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on batch machines
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from launchtool.outputs.figures import new_figure, save_png  # noqa: E402


def _given(value: float | None) -> bool:
    """True when an optional reference value is present and finite."""
    return value is not None and math.isfinite(value)


def _empty(axes, message: str) -> None:
    """Mark an axes that has nothing to show."""
    axes.text(0.5, 0.5, message, transform=axes.transAxes, ha="center", va="center",
              color="0.4", bbox={"facecolor": "white", "edgecolor": "none"}, zorder=5)


def _legend_if_any(axes, **kwargs) -> None:
    """Draw a legend only when some artist carries a label."""
    handles, _ = axes.get_legend_handles_labels()
    if handles:
        axes.legend(**kwargs)


def plot_margin_distribution(margins_kg: np.ndarray, path: Path,
                             nominal_margin_kg: float | None = None,
                             margin_bound_kg: float | None = None,
                             fpr_kg: float | None = None,
                             gaussian_bound_kg: float | None = None) -> None:
    """Write :func:`margin_distribution_figure` of these margins as a PNG at ``path``."""
    save_png(margin_distribution_figure(margins_kg, nominal_margin_kg, margin_bound_kg,
                                        fpr_kg, gaussian_bound_kg), path)


def margin_distribution_figure(margins_kg: np.ndarray,
                               nominal_margin_kg: float | None = None,
                               margin_bound_kg: float | None = None,
                               fpr_kg: float | None = None,
                               gaussian_bound_kg: float | None = None) -> Figure:
    """Histogram and empirical CDF of the dispersed propellant margins.

    Non-finite margins (failed samples) are left out; their count is given in the title.
    Vertical lines mark the nominal margin, the order-statistic margin bound and the
    Gaussian mean - 3 sigma bound, each only when given and finite. If ``fpr_kg`` is given
    the bound is labelled as ``nominal - FPR``; if the bound itself is missing but the
    nominal margin and the FPR are given, the bound is drawn at ``nominal - FPR``.
    """
    margins = np.asarray(margins_kg, dtype=float).ravel()
    finite = margins[np.isfinite(margins)]
    n_failed = margins.size - finite.size

    if not _given(margin_bound_kg) and _given(fpr_kg) and _given(nominal_margin_kg):
        margin_bound_kg = nominal_margin_kg - fpr_kg

    references = []  # (value, label, colour, line style)
    if _given(nominal_margin_kg):
        references.append((nominal_margin_kg, f"nominal = {nominal_margin_kg:.1f} kg",
                           "black", "-"))
    if _given(margin_bound_kg):
        if _given(fpr_kg):
            label = f"FPR bound: nominal - FPR = {margin_bound_kg:.1f} kg"
        else:
            label = f"order-statistic bound = {margin_bound_kg:.1f} kg"
        references.append((margin_bound_kg, label, "tab:red", "--"))
    if _given(gaussian_bound_kg):
        references.append((gaussian_bound_kg,
                           f"Gaussian mean - 3 sigma = {gaussian_bound_kg:.1f} kg",
                           "tab:purple", ":"))

    figure = new_figure()
    hist_axes, cdf_axes = figure.subplots(1, 2)
    if finite.size:
        bins = int(np.clip(np.sqrt(finite.size), 1, 50))
        hist_axes.hist(finite, bins=bins, color="tab:blue", alpha=0.7, edgecolor="white")
        ordered = np.sort(finite)
        probability = np.arange(1, ordered.size + 1) / ordered.size
        cdf_axes.step(ordered, probability, where="post", color="tab:blue", linewidth=1.2,
                      marker="." if ordered.size < 30 else None)
        cdf_axes.set_ylim(0.0, 1.02)
    else:
        _empty(hist_axes, "no finite margins")
        _empty(cdf_axes, "no finite margins")

    for value, label, colour, style in references:
        hist_axes.axvline(value, color=colour, linestyle=style, linewidth=1.2, label=label)
        cdf_axes.axvline(value, color=colour, linestyle=style, linewidth=1.2)

    hist_axes.set_xlabel("propellant margin (kg)")
    hist_axes.set_ylabel("samples")
    hist_axes.set_title("Histogram")
    cdf_axes.set_xlabel("propellant margin (kg)")
    cdf_axes.set_ylabel("cumulative probability")
    cdf_axes.set_title("Empirical CDF")
    for axes in (hist_axes, cdf_axes):
        axes.grid(True, alpha=0.3)
    _legend_if_any(hist_axes, fontsize="small")

    title = f"Propellant margin, {finite.size} of {margins.size} samples"
    if n_failed:
        title += f" ({n_failed} failed samples not shown)"
    figure.suptitle(title)
    return figure


ENVELOPE_BAND = ("min", "p5", "p50", "p95", "max")


def plot_q_alpha_envelope(time_s: np.ndarray, band: Mapping[str, np.ndarray], samples: int,
                          path: Path, placard_Pa_rad: float | None = None,
                          nominal: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Write :func:`q_alpha_envelope_figure` of this band as a PNG at ``path``."""
    save_png(q_alpha_envelope_figure(time_s, band, samples, placard_Pa_rad, nominal), path)


def q_alpha_envelope_figure(time_s: np.ndarray, band: Mapping[str, np.ndarray], samples: int,
                            placard_Pa_rad: float | None = None,
                            nominal: tuple[np.ndarray, np.ndarray] | None = None) -> Figure:
    """Envelope of the dispersed q-alpha histories on a common time grid.

    ``band`` holds, over the ``samples`` samples still flying at each point of ``time_s``
    (T,), the ``min``, ``p5``, ``p50``, ``p95`` and ``max`` (T,) arrays, NaN where no sample
    is flying. Draws the min-max envelope, the 5-95 % band and the median; time points with
    no finite value are left blank. ``nominal`` is an optional ``(time_s, q_alpha_Pa_rad)``
    pair, ``placard_Pa_rad`` an optional horizontal limit line.
    """
    time = np.asarray(time_s, dtype=float).ravel()
    missing = [name for name in ENVELOPE_BAND if name not in band]
    if missing:
        raise ValueError(f"band lacks {', '.join(missing)}; expected {', '.join(ENVELOPE_BAND)}")
    envelope = {name: np.asarray(band[name], dtype=float).ravel() for name in ENVELOPE_BAND}
    for name, values in envelope.items():
        if values.size != time.size:
            raise ValueError(f"band {name} has {values.size} points; expected {time.size} "
                             "to match time_s")
    valid = np.isfinite(envelope["max"])

    figure = new_figure()
    axes = figure.subplots()
    if valid.any():
        def filled(values: np.ndarray) -> np.ndarray:
            return np.where(valid, values, 0.0)

        axes.fill_between(time, filled(envelope["min"]), filled(envelope["max"]), where=valid,
                          color="tab:blue", alpha=0.15, linewidth=0, label="min-max envelope")
        axes.fill_between(time, filled(envelope["p5"]), filled(envelope["p95"]), where=valid,
                          color="tab:blue", alpha=0.35, linewidth=0, label="5-95 % band")
        axes.plot(time, envelope["p50"], color="tab:blue", linewidth=1.4, label="median")
    else:
        _empty(axes, "no finite q-alpha")
    if nominal is not None:
        nominal_time = np.asarray(nominal[0], dtype=float)
        nominal_q = np.asarray(nominal[1], dtype=float)
        shown = nominal_time <= time_s[-1]  # the envelope's window only
        axes.plot(nominal_time[shown], nominal_q[shown], color="black", linewidth=1.2,
                  linestyle="--", label="nominal")
    peak = float(np.nanmax(envelope["max"])) if valid.any() else 0.0
    note = ""
    if _given(placard_Pa_rad) and placard_Pa_rad <= 3.0 * peak:
        axes.axhline(placard_Pa_rad, color="tab:red", linewidth=1.2,
                     label=f"placard = {placard_Pa_rad:.0f} Pa rad")
    elif _given(placard_Pa_rad):  # far above the data: say so rather than flatten the plot
        note = (f"\nplacard {placard_Pa_rad:.0f} Pa rad is off scale "
                f"({placard_Pa_rad / max(peak, 1e-300):.0f} x the largest value)")

    axes.set_xlabel("time (s)")
    axes.set_ylabel("q-alpha (Pa rad)")
    axes.set_title(f"q-alpha dispersion, {samples} samples{note}")
    axes.grid(True, alpha=0.3)
    _legend_if_any(axes, fontsize="small")
    return figure


def plot_insertion_scatter(altitude_error_m: np.ndarray, flight_path_angle_error_deg: np.ndarray,
                           path: Path, tolerance_altitude_m: float | None = None,
                           tolerance_flight_path_angle_deg: float | None = None,
                           status: np.ndarray | None = None) -> None:
    """Write :func:`insertion_scatter_figure` of these errors as a PNG at ``path``."""
    save_png(insertion_scatter_figure(altitude_error_m, flight_path_angle_error_deg,
                                      tolerance_altitude_m, tolerance_flight_path_angle_deg,
                                      status), path)


def insertion_scatter_figure(altitude_error_m: np.ndarray,
                             flight_path_angle_error_deg: np.ndarray,
                             tolerance_altitude_m: float | None = None,
                             tolerance_flight_path_angle_deg: float | None = None,
                             status: np.ndarray | None = None) -> Figure:
    """Scatter of the insertion altitude error (km) against the flight-path-angle error (deg).

    A dashed box marks +-tolerance when both tolerances are given (a pair of dashed lines
    when only one is). With ``status`` (one string per sample) the points are coloured by
    status with a legend giving each status's count. Samples with a non-finite error are
    left out and counted in the title.
    """
    altitude_km = np.asarray(altitude_error_m, dtype=float).ravel() / 1e3
    fpa_deg = np.asarray(flight_path_angle_error_deg, dtype=float).ravel()
    if altitude_km.size != fpa_deg.size:
        raise ValueError(f"{altitude_km.size} altitude errors but {fpa_deg.size} "
                         "flight-path-angle errors")
    labels = None
    if status is not None:
        labels = np.asarray(status).astype(str).ravel()
        if labels.size != altitude_km.size:
            raise ValueError(f"{labels.size} status values for {altitude_km.size} samples")
    shown = np.isfinite(altitude_km) & np.isfinite(fpa_deg)
    n_hidden = int(shown.size - shown.sum())

    figure = new_figure()
    axes = figure.subplots()
    if not shown.any():
        _empty(axes, "no finite insertion errors")
    elif labels is None:
        axes.scatter(altitude_km[shown], fpa_deg[shown], s=12, color="tab:blue", alpha=0.7,
                     linewidths=0)
    else:
        for index, name in enumerate(np.unique(labels[shown])):
            members = shown & (labels == name)
            axes.scatter(altitude_km[members], fpa_deg[members], s=12, alpha=0.7,
                         linewidths=0, color=f"C{index % 10}",
                         label=f"{name} ({int(members.sum())})")

    box_style = {"color": "black", "linestyle": "--", "linewidth": 1.0}
    has_altitude = _given(tolerance_altitude_m)
    has_fpa = _given(tolerance_flight_path_angle_deg)
    if has_altitude and has_fpa:
        half_km = abs(tolerance_altitude_m) / 1e3
        half_deg = abs(tolerance_flight_path_angle_deg)
        axes.add_patch(Rectangle((-half_km, -half_deg), 2 * half_km, 2 * half_deg, fill=False,
                                 label="tolerance", **box_style))
    elif has_altitude:
        half_km = abs(tolerance_altitude_m) / 1e3
        axes.axvline(-half_km, label="altitude tolerance", **box_style)
        axes.axvline(half_km, **box_style)
    elif has_fpa:
        half_deg = abs(tolerance_flight_path_angle_deg)
        axes.axhline(-half_deg, label="flight-path-angle tolerance", **box_style)
        axes.axhline(half_deg, **box_style)
    axes.axhline(0.0, color="0.5", linewidth=0.6)
    axes.axvline(0.0, color="0.5", linewidth=0.6)

    axes.set_xlabel("insertion altitude error (km)")
    axes.set_ylabel("flight-path-angle error (deg)")
    title = f"Insertion dispersion, {int(shown.sum())} samples"
    if n_hidden:
        title += f" ({n_hidden} without a finite insertion not shown)"
    axes.set_title(title)
    axes.grid(True, alpha=0.3)
    _legend_if_any(axes, fontsize="small")
    return figure


def plot_sensitivity(rows: list[dict], path: Path, top: int = 15) -> None:
    """Write :func:`sensitivity_figure` of these rows as a PNG at ``path``."""
    save_png(sensitivity_figure(rows, top), path)


def sensitivity_figure(rows: list[dict], top: int = 15) -> Figure:
    """Horizontal bars of the leading dispersion sensitivities, first row at the top.

    Each row is ``{"name": str, "spearman": float, "variance_share": float | None}``, in
    the order to show (at most ``top`` rows). The bars give the variance share in percent
    when every shown row has one, otherwise |Spearman| for all rows (one unit per chart);
    each bar is annotated with the signed Spearman rank correlation and coloured by its sign.
    """
    if top < 1:
        raise ValueError(f"top must be at least 1, got {top}")
    shown = rows[:top]
    spearman = np.array([math.nan if row.get("spearman") is None else float(row["spearman"])
                         for row in shown], dtype=float)
    shares = [row.get("variance_share") for row in shown]
    use_share = bool(shown) and all(share is not None and math.isfinite(share)
                                    for share in shares)
    if use_share:
        values = np.array([100.0 * float(share) for share in shares])
        xlabel = "share of margin variance (%)"
    else:
        values = np.abs(spearman)
        xlabel = "|Spearman rank correlation|"
    values = np.where(np.isfinite(values), values, 0.0)

    figure = new_figure()
    axes = figure.subplots()
    if shown:
        positions = np.arange(len(shown))
        colours = ["tab:red" if s < 0 else "tab:blue" for s in spearman]
        axes.barh(positions, values, color=colours, alpha=0.8)
        axes.set_yticks(positions, [str(row.get("name", "?")) for row in shown],
                        fontsize="small")
        axes.invert_yaxis()
        extent = float(values.max()) if values.max() > 0 else 1.0
        for y, value, rho in zip(positions, values, spearman, strict=True):
            text = f"ρ = {rho:+.2f}" if math.isfinite(rho) else "ρ = n/a"
            axes.text(value + 0.01 * extent, y, text, va="center", fontsize="x-small")
        axes.set_xlim(0.0, 1.2 * extent)
    else:
        _empty(axes, "no sensitivity rows")
    axes.set_xlabel(xlabel)
    axes.set_title("Margin sensitivity (blue: positive, red: negative correlation)")
    axes.grid(True, axis="x", alpha=0.3)
    return figure


def plot_paired_margins(plan_margin_kg: np.ndarray, design_margin_kg: np.ndarray, path: Path
                        ) -> None:
    """Write :func:`paired_margins_figure` as a PNG at ``path``."""
    save_png(paired_margins_figure(plan_margin_kg, design_margin_kg), path)


def paired_margins_figure(plan_margin_kg: np.ndarray, design_margin_kg: np.ndarray) -> Figure:
    """The day's design's margin against the seasonal plan's, one point per go day (the
    same vehicle in the same launch-time wind), with the line of equal margins: points
    above it are days the design kept more. A day on which the plan failed (no margin) is
    left out and counted in the title."""
    plan = np.asarray(plan_margin_kg, dtype=float).ravel()
    design = np.asarray(design_margin_kg, dtype=float).ravel()
    if plan.size != design.size:
        raise ValueError(f"{plan.size} plan margins but {design.size} design margins")
    both = np.isfinite(plan) & np.isfinite(design)
    figure = new_figure()
    axes = figure.subplots()
    if not both.any():
        _empty(axes, "no go day on which both flights inserted")
    else:
        axes.scatter(plan[both], design[both], s=10, color="tab:blue", alpha=0.6)
        low = float(min(plan[both].min(), design[both].min()))
        high = float(max(plan[both].max(), design[both].max()))
        axes.plot([low, high], [low, high], color="0.4", linestyle="--", linewidth=1,
                  label="equal margins")
        _legend_if_any(axes, loc="lower right")
    axes.set_xlabel("seasonal plan: propellant margin (kg)")
    axes.set_ylabel("the day's design: propellant margin (kg)")
    hidden = int(np.sum(np.isfinite(design) & ~np.isfinite(plan)))
    axes.set_title(f"Go days, paired: {int(both.sum())} shown"
                   + (f", {hidden} on which the plan failed" if hidden else ""))
    return figure

"""The PNG of `launchtool availability`: availability by month with its bounds, and the
no-go draws of each month by reason (matplotlib, no display needed).

:func:`availability_figure` builds the figure from the report's month blocks (the tests
read its artists); :func:`plot_availability` writes it through
:func:`launchtool.outputs.figures.save_png`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: no display on batch machines
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from launchtool.outputs.figures import FIGSIZE_IN, save_png  # noqa: E402

#: Each physical no-go reason's colour; the optimiser's failures are grey and hatched.
REASON_COLOURS = {"max_dynamic_pressure_Pa": "tab:orange", "max_q_alpha_Pa_rad": "tab:red",
                  "max_fairing_heating_W_m2": "tab:purple", "propellant": "tab:brown"}
NOT_CONVERGED_COLOUR = "0.75"


def plot_availability(blocks: Sequence[dict[str, Any]], confidence: float, title: str,
                      path: Path) -> None:
    """Write :func:`availability_figure` as a PNG at ``path``."""
    save_png(availability_figure(blocks, confidence, title), path)


def availability_figure(blocks: Sequence[dict[str, Any]], confidence: float, title: str
                        ) -> Figure:
    """Top: each month's availability (go / N, %) with its one-sided bounds at
    ``confidence`` as error bars. Bottom: each month's no-go draws (% of its draws) stacked
    by physical reason, the draws that did not converge on top, apart (grey, hatched).
    ``blocks``: the report's ``by_month`` entries."""
    figure = Figure(figsize=(FIGSIZE_IN[0], FIGSIZE_IN[1] * 1.4))
    top, bottom = figure.subplots(2, 1, sharex=True)
    x = np.arange(len(blocks))
    value = np.array([100.0 * block["availability"] for block in blocks])
    lower = np.array([100.0 * block["lower_bound"] for block in blocks])
    upper = np.array([100.0 * block["upper_bound"] for block in blocks])
    top.errorbar(x, value, yerr=[value - lower, upper - value], fmt="o", capsize=4,
                 color="tab:blue", label=f"go / N, one-sided Clopper-Pearson bounds at "
                 f"{confidence:.0%}")
    top.set_ylabel("availability (%)")
    top.set_ylim(max(0.0, float(np.min(lower)) - 5.0), 101.0)
    top.grid(True, alpha=0.3)
    top.legend(fontsize=8, loc="lower left")
    top.set_title(title, fontsize=9)
    stacked = np.zeros(len(blocks))
    for reason, colour in REASON_COLOURS.items():
        share = np.array([100.0 * block["no_go_by_reason"][reason] / block["samples"]
                          for block in blocks])
        if np.any(share > 0):
            bottom.bar(x, share, bottom=stacked, color=colour, label=reason)
            stacked += share
    unsolved = np.array([100.0 * block["not_converged"] / block["samples"]
                         for block in blocks])
    if np.any(unsolved > 0):
        bottom.bar(x, unsolved, bottom=stacked, color=NOT_CONVERGED_COLOUR, hatch="//",
                   edgecolor="0.4", label="not_converged (numerical, no verdict)")
        stacked += unsolved
    if not np.any(stacked > 0):
        bottom.text(0.5, 0.5, "no no-go draw", transform=bottom.transAxes, ha="center",
                    va="center", color="0.4")
        bottom.set_ylim(0.0, 1.0)
    else:
        bottom.legend(fontsize=8)
    bottom.set_ylabel("no-go draws (%)")
    bottom.set_xticks(x, [block["month_name"][:3] for block in blocks])
    bottom.grid(True, axis="y", alpha=0.3)
    return figure

"""The PNG of `launchtool performance`: payload against orbit altitude, one line per
inclination (matplotlib, no display needed). Only converged points are drawn."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on batch machines
from matplotlib.figure import Figure  # noqa: E402

from launchtool.outputs.figures import FIGSIZE_IN, save_png  # noqa: E402


def plot_payload(curves: Sequence[tuple[str, Sequence[float], Sequence[float]]], title: str,
                 path: Path) -> None:
    """Write :func:`payload_figure` as a PNG at ``path``."""
    save_png(payload_figure(curves, title), path)


def payload_figure(curves: Sequence[tuple[str, Sequence[float], Sequence[float]]],
                   title: str) -> Figure:
    """Payload (t) against altitude (km): one marked line per ``(label, altitudes_km,
    payloads_kg)``, the converged points of one inclination."""
    figure = Figure(figsize=FIGSIZE_IN)
    axes = figure.add_subplot()
    for label, altitudes, payloads in curves:
        axes.plot(altitudes, [p / 1e3 for p in payloads], marker="o", label=label)
    axes.set_xlabel("circular orbit altitude (km)")
    axes.set_ylabel("payload (t)")
    axes.set_title(title)
    axes.grid(True, alpha=0.3)
    axes.legend(title="inclination")
    return figure

"""JSON and Markdown reports."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from launchtool import __version__
from launchtool.outputs.atomic import write_text_atomic
from launchtool.simulation.run import Trajectory


def finite_or_none(value: float) -> float | None:
    """JSON has no NaN: non-finite numbers become null."""
    return float(value) if math.isfinite(value) else None


def insertion_summary(trajectory: Trajectory) -> dict[str, float | None]:
    """The insertion block of a report."""
    ins = trajectory.insertion()
    keys = ("altitude_m", "speed_mps", "flight_path_angle_deg", "inclination_deg",
            "perigee_altitude_m", "apogee_altitude_m", "eccentricity", "raan_deg",
            "argument_of_perigee_deg")
    block: dict[str, float | None] = {"time_s": trajectory.time_s}
    block.update({key: finite_or_none(ins[key]) for key in keys})
    return block


def altitude_reference(trajectory: Trajectory) -> dict[str, str]:
    """A report's ``altitude_reference``: what each altitude of its insertion blocks is
    measured from (``altitude_m`` geodetic; perigee and apogee above the equatorial
    radius)."""
    from launchtool.simulation.orbit import altitude_references

    return altitude_references(trajectory.info.mission.environment.earth)


def write_json(path: Path, document: dict[str, Any]) -> None:
    """Write a JSON report atomically (NaN-free)."""
    document = {"tool_version": __version__, **document}
    write_text_atomic(path, json.dumps(document, indent=2, allow_nan=False) + "\n")


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-style Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def fmt(value: float | None, digits: int = 4) -> str:
    """A number for a table; '-' for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}" if abs(value) < 1e-3 or abs(value) >= 1e6 else (
        f"{value:.{digits}f}".rstrip("0").rstrip(".") or "0")

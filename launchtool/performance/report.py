"""The files of `launchtool performance`: the table of the points as report.json,
report.md, performance.csv and performance.h5, the plot payload.png, and the terminal's
lines.

The JSON document is built once from the run's table; the Markdown, the CSV, the plot and
the terminal render it. A point that did not converge is a row marked so, with its
payload null: it is left out of the curve, never drawn as a result.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from launchtool import __version__
from launchtool.dispersions.report import TerminalSummary
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.h5file import atomic_h5
from launchtool.outputs.performance_plots import plot_payload
from launchtool.outputs.reports import finite_or_none, fmt, markdown_table, write_json
from launchtool.performance.sweep import (
    ENHANCED_UNITS,
    POINT_UNITS,
    TEXT_COLUMNS,
    PerformanceRun,
)

FILES = ("report.json", "report.md", "performance.csv", "performance.h5", "payload.png")
CONVERGENCE = ("A point is converged when SLSQP stopped on its KKT test and the replayed "
               "flight, at the mission's own step sizing, inserted with every target "
               "condition, placard and the reserve within its tolerance. Its payload is "
               "then a result; a point that is not converged keeps its last iterate "
               "(last_point_payload_kg) and is left out of the curve.")


def _line_label(inclination_deg: float | None, azimuth: float | None) -> str:
    if inclination_deg is None:
        return f"the mission's azimuth ({fmt(azimuth, 4)} deg)"
    return f"{fmt(inclination_deg, 4)} deg"


def report_document(run: PerformanceRun) -> dict[str, Any]:
    """The content of report.json: the grid, the reserve, one entry a point."""
    table, settings = run.table, run.settings
    reserve = run.inputs.reserve
    points = []
    for k in range(len(table["index"])):
        point: dict[str, Any] = {}
        for name in (*POINT_UNITS, *ENHANCED_UNITS, *TEXT_COLUMNS):
            if name not in table:
                continue
            value = table[name][k]
            if name in TEXT_COLUMNS:
                point[name] = str(value)
            elif name in ("converged", "plain_converged"):
                point[name] = bool(value)
            elif np.issubdtype(table[name].dtype, np.integer):
                point[name] = int(value)
            else:
                point[name] = finite_or_none(float(value))
        point["active_constraints"] = [a for a in point["active_constraints"].split(", ") if a]
        points.append(point)
    converged = sum(p["converged"] for p in points)
    mission = run.inputs.loaded.mission
    return {
        "mission": mission.name,
        "model": settings.model,
        "objective": "payload",
        "reserve_kg": reserve.kg,
        "reserve_source": ("--reserve-kg" if reserve.source == "--reserve-kg" else
                           "optimization.reserve_kg" if reserve.report is None else
                           f"flight performance reserve of {reserve.report}"),
        "altitudes_km": list(settings.altitudes_km),
        "inclinations_deg": [finite_or_none(i) for i in settings.inclinations_deg],
        "inclination_note": ("null: the mission's own launch azimuth, the inclination free"
                             if any(math.isnan(i) for i in settings.inclinations_deg) else
                             "each held as an equality, the launch azimuth a variable"),
        "input_hash": run.input_hash,
        "convergence": CONVERGENCE,
        "points_converged": converged,
        "points_not_converged": len(points) - converged,
        "points": points,
        "run": {"wall_s": run.wall_s, "flown_points": run.flown_points},
    }


def write_performance(run: PerformanceRun, out_dir: Path) -> dict[str, Any]:
    """Write the table (JSON, Markdown, CSV, HDF5) and the plot; return the JSON. The
    committed lines are removed last: a failed write keeps them for --resume."""
    document = report_document(run)
    write_json(out_dir / "report.json", document)
    write_text_atomic(out_dir / "report.md", report_markdown(document))
    write_text_atomic(out_dir / "performance.csv", table_csv(run))
    write_performance_h5(out_dir / "performance.h5", run, document)
    plot_payload(curves(document), f"Payload of {document['mission']} ({document['model']}), "
                 f"reserve {document['reserve_kg']:.0f} kg held", out_dir / "payload.png")
    run.store.remove()
    return document


def curves(document: dict[str, Any]) -> list[tuple[str, list[float], list[float]]]:
    """One (label, altitudes, payloads) a line, its converged points only."""
    out = []
    for inclination in document["inclinations_deg"]:
        line = [p for p in document["points"] if p["inclination_deg"] == inclination]
        label = _line_label(inclination, line[0]["launch_azimuth_deg"] if line else None)
        kept = [p for p in line if p["converged"]]
        out.append((label, [p["altitude_km"] for p in kept], [p["payload_kg"] for p in kept]))
    return out


def table_csv(run: PerformanceRun) -> str:
    """performance.csv: one row a point, every column, the units in the header."""
    table = run.table
    names = [n for n in (*POINT_UNITS, *ENHANCED_UNITS, *TEXT_COLUMNS) if n in table]
    units = {**POINT_UNITS, **ENHANCED_UNITS}
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([f"{n} [{units[n]}]" if n in units else n for n in names])
    for k in range(len(table["index"])):
        writer.writerow([_csv_value(table[n][k]) for n in names])
    return f"# written by launchtool {__version__}: performance table\n" + buffer.getvalue()


def _csv_value(value: Any) -> str:
    if isinstance(value, (np.floating, float)):
        return "" if not math.isfinite(value) else repr(float(value))
    return str(value)


def write_performance_h5(path: Path, run: PerformanceRun, document: dict[str, Any]) -> None:
    """performance.h5: /points (one row a point, inclination-major, every column with
    units) and /payload_kg (inclinations x altitudes, NaN where a point did not converge),
    with /altitude_km and /inclination_deg beside it; attributes: the objective, the
    reserve held and where it came from, the model, the input hash."""
    table = run.table
    with atomic_h5(path) as h5:
        h5.attrs.update({"mission": document["mission"], "model": document["model"],
                         "objective": "payload", "reserve_kg": document["reserve_kg"],
                         "reserve_source": document["reserve_source"],
                         "input_hash": run.input_hash})
        points = h5.create_group("points")
        for name, unit in {**POINT_UNITS, **ENHANCED_UNITS}.items():
            if name in table:
                points.create_dataset(name, data=table[name]).attrs["units"] = unit
        for name in TEXT_COLUMNS:
            points.create_dataset(name, data=[str(v).encode() for v in table[name]])
            points[name].attrs["units"] = "text"
        altitudes = np.array(run.settings.altitudes_km)
        inclinations = np.array(run.settings.inclinations_deg)
        shape = (len(inclinations), len(altitudes))
        h5.create_dataset("altitude_km", data=altitudes).attrs["units"] = "km"
        h5.create_dataset("inclination_deg", data=inclinations).attrs.update(
            {"units": "deg", "description": "NaN: the mission's own launch azimuth"})
        grid = h5.create_dataset("payload_kg", data=table["payload_kg"].reshape(shape))
        grid.attrs.update({"units": "kg", "dimensions": ["inclination_deg", "altitude_km"],
                           "description": "payload with the reserve held; NaN: the point "
                           "did not converge"})
        if "overstated_payload_kg" in table:
            over = h5.create_dataset("overstated_payload_kg",
                                     data=table["overstated_payload_kg"].reshape(shape))
            over.attrs.update({"units": "kg", "dimensions": ["inclination_deg", "altitude_km"],
                               "description": "plain 3DOF payload less the enhanced 3DOF's"})


def report_markdown(document: dict[str, Any]) -> str:
    """report.md: the grid as a table, the convergence note."""
    enhanced = document["model"] == "enhanced"
    header = ["inclination", "altitude km", "payload kg", "converged", "optimality",
              "iterations", "azimuth deg", "active placards"]
    if enhanced:
        header[3:3] = ["plain 3DOF kg", "overstated kg", "margin component kg"]
    rows = []
    for p in document["points"]:
        placards = [a for a in p["active_constraints"] if a.startswith("max_")
                    or a.startswith("fairing") or a.startswith("bound")]
        row = [_line_label(p["inclination_deg"], p["launch_azimuth_deg"]),
               fmt(p["altitude_km"], 1), fmt(p["payload_kg"], 1),
               "yes" if p["converged"] else f"**no** ({p['status']})",
               fmt(p["first_order_optimality"], 2), str(p["iterations"]),
               fmt(p["launch_azimuth_deg"], 3), ", ".join(placards) or "-"]
        if enhanced:
            row[3:3] = [fmt(p["plain_payload_kg"], 1), fmt(p["overstated_payload_kg"], 1),
                        fmt(p["margin_component_kg"], 1)]
        rows.append(row)
    lines = [
        f"# Performance of `{document['mission']}` ({document['model']})", "",
        f"Payload to circular orbits with the propellant margin at insertion held at "
        f"**{document['reserve_kg']:.1f} kg** ({document['reserve_source']}); "
        f"{document['points_converged']} of {len(document['points'])} points converged, "
        f"{document['run']['wall_s']:.1f} s.", "",
        markdown_table(header, rows), "", document["convergence"],
    ]
    if enhanced:
        lines += ["", "Overstated: the plain 3DOF's payload less the enhanced 3DOF's at the "
                  "same orbit, each optimised in its own model (the paper's margin component "
                  "expressed as payload). Margin component: the reserve less the margin the "
                  "plain 3DOF's optimum (its steering and payload) keeps when its first stage "
                  "is flown in the enhanced 3DOF and its upper stage re-optimised from there, "
                  "as `compare` measures it."]
    lines += ["", "Files: `performance.csv`, `performance.h5` (`/points`, `/payload_kg`), "
              "`payload.png`, `report.json`."]
    return "\n".join(lines) + "\n"


def terminal_summary(document: dict[str, Any], out_dir: Path) -> TerminalSummary:
    """The grid as payload by altitude, one column a line; non-converged points marked."""
    blocks = curves(document)
    points = document["points"]
    enhanced = document["model"] == "enhanced"
    note = "; in brackets what the plain 3DOF overstates" if enhanced else ""
    lines = [f"payload of {document['mission']} ({document['model']}), reserve "
             f"{document['reserve_kg']:.1f} kg held; kg by altitude and inclination "
             f"(* not converged{note}):"]
    labels = [label for label, _, _ in blocks]
    lines.append(f"{'km':>7}  " + "  ".join(f"{label:>20}" for label in labels))
    for altitude in document["altitudes_km"]:
        cells = []
        for inclination in document["inclinations_deg"]:
            p = next(q for q in points if q["altitude_km"] == altitude
                     and q["inclination_deg"] == inclination)
            cell = (f"{p['payload_kg']:.1f}" if p["converged"]
                    else f"*{p['last_point_payload_kg'] or math.nan:.1f}")
            if enhanced and p.get("overstated_payload_kg") is not None:
                cell += f" (+{p['overstated_payload_kg']:.1f})"
            cells.append(f"{cell:>20}")
        lines.append(f"{altitude:>7g}  " + "  ".join(cells))
    run = document["run"]
    lines.append(f"{document['points_converged']} of {len(points)} points converged; "
                 f"{run['flown_points']} solved in {run['wall_s']:.1f} s")
    lines.append(f"  report: {out_dir / 'report.md'}  table: {out_dir / 'performance.csv'}")
    headline = (f"payload of {document['mission']} ({document['model']}): "
                f"{document['points_converged']} of {len(points)} points converged, reserve "
                f"{document['reserve_kg']:.1f} kg; {run['wall_s']:.1f} s")
    return TerminalSummary(headline, lines)

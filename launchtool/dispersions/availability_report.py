"""The files of `launchtool availability`: report.json, report.md, availability.h5 and
availability.png, and the terminal's table.

The figures are the statistics of the run's table (``launchtool.dispersions.availability``:
:func:`by_month`, :func:`seasonal_shape`); the JSON document is built from them once, and
the Markdown, the plot and the terminal lines render that document.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from launchtool import __version__
from launchtool.dispersions.availability import (
    DRAW_UNITS,
    NOT_CONVERGED,
    PEAKS,
    REASONS,
    AvailabilityRun,
    by_month,
    pooled,
    seasonal_shape,
)
from launchtool.dispersions.drawn_winds import WIND_SPAWN_KEY
from launchtool.dispersions.report import TerminalSummary
from launchtool.dispersions.statistics import BOUNDS_METHOD
from launchtool.optimize.day_of_launch import PHYSICAL_REASONS, DayDesign
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.availability_plots import plot_availability
from launchtool.outputs.h5file import atomic_h5, attach_along, dimension
from launchtool.outputs.reports import finite_or_none, fmt, markdown_table, write_json
from launchtool.winds.references import model_origin

FILES = ("availability.h5", "report.json", "report.md", "availability.png")
NO_GO_DRAWS_LISTED = 200  # the report lists the no-go draws up to this many
RESERVE = ("A no-go day is not launched: it counts against availability, not against the "
           "flight performance reserve, which is taken over the days that launch (the go "
           "days) with the placards held by each day's design")
SPAWN_KEY = f"(index, {', '.join(map(str, WIND_SPAWN_KEY))})"
#: What each column of /draws holds (beside its unit).
DRAW_DESCRIPTIONS = {
    "month": "the calendar month the wind is drawn from (1-12)",
    "index": "the draw's number within its month: the sample index of a flight-day "
             "dispersion set drawing from that month at this seed",
    "go": "1: the day's design holds every placard with propellant left; 0: a no-go day",
    "reason": "0 go, else the no-go reason's code (reason_names)",
    "propellant_margin_kg": "the day's design's propellant margin (NaN on a no-go day)",
    "iterations": "SLSQP iterations of the design",
    "trajectories": "trajectories flown for the design (restorations and the replay "
                    "included)",
    **{name: "peak of the design's flight (go), or of the closest approach (no-go)"
       for name in PEAKS},
}
#: The per-month datasets of /months (name -> unit).
MONTH_UNITS = {"month": "1", "samples": "1", "go": "1", "no_go": "1", "not_converged": "1",
               "availability": "1", "lower_bound": "1", "upper_bound": "1",
               "main_no_go_fraction": "1",
               **{f"no_go_{reason}": "1" for reason in PHYSICAL_REASONS}}


def write_availability(run: AvailabilityRun, out_dir: Path) -> dict[str, Any]:
    """Write report.json, report.md, availability.h5 and availability.png; return the JSON.
    The chunks are removed last: a failed write keeps them, so --resume writes the files
    without designing again."""
    document = report_document(run)
    write_json(out_dir / "report.json", document)
    write_text_atomic(out_dir / "report.md", report_markdown(document))
    write_availability_h5(out_dir / "availability.h5", run, document)
    plot_availability(document["by_month"], document["confidence"],
                      f"Launch availability of {document['mission']}: "
                      f"{document['samples_per_month']} measured winds a month of "
                      f"{document['wind_model']['file']}, seed {document['seed']}",
                      out_dir / "availability.png")
    run.store.remove()
    return document


def report_document(run: AvailabilityRun) -> dict[str, Any]:
    """The content of report.json."""
    settings, designer, table = run.settings, run.designer, run.table
    blocks = by_month(run)
    design_settings = designer.settings
    model = next(iter(run.inputs.models.values()))
    plan_design = run.plan_wind_design
    no_go = [k for k in range(len(table["reason"])) if table["reason"][k] != 0]
    return {
        "mission": designer.info.mission.name,
        "months": list(settings.months),
        "samples_per_month": settings.samples,
        "seed": settings.seed,
        "confidence": run.confidence,
        "plan": run.plan_source,
        "input_hash": run.input_hash,
        "wind_model": {
            "file": run.inputs.model_path.name, "sha256": run.inputs.model_sha256,
            "about": model_origin(model), "spawn_key": SPAWN_KEY,
            "draws": f"draw i of month m is sample i of seed {settings.seed} of the month's "
                     f"model on the spawn key {SPAWN_KEY}: the measured wind of sample i of "
                     "a flight-day dispersion set drawing from month m"},
        "design": {
            "variables": [b.variable.name for b in designer.bindings],
            "placard_limits": designer.limits,
            "placard_fraction": design_settings.placard_fraction,
            "placard_fractions": dict(design_settings.placard_fractions),
            "filter_m": design_settings.filter_m,
            "tolerance": design_settings.tolerance,
            "max_iterations": design_settings.max_iterations,
            "vehicle": "undispersed; upper stage guided; the plan is the warm start"},
        "nominal_propellant_margin_kg": finite_or_none(run.nominal.propellant_margin_kg),
        "plan_wind_design": {
            "wind": run.flyer.plan_wind.source, "go": plan_design.go,
            "propellant_margin_kg": plan_design.margin_kg
            if isinstance(plan_design, DayDesign) else None,
            "reason": None if isinstance(plan_design, DayDesign)
            else plan_design.reason.value},
        "bounds_method": BOUNDS_METHOD,
        "by_month": blocks,
        "all_months": pooled(blocks, run.confidence),
        "seasonal_shape": seasonal_shape(blocks),
        "availability_and_reserve": RESERVE,
        "no_go_draws": [
            {"month": int(table["month"][k]), "index": int(table["draw"][k]),
             "reason": REASONS[int(table["reason"][k])],
             **{name: finite_or_none(float(table[name][k])) for name in PEAKS},
             "wind_tailwind_mps": finite_or_none(float(table["wind_tailwind_mps"][k]))}
            for k in no_go[:NO_GO_DRAWS_LISTED]],
        "run": {"wall_s": run.wall_s, "flown_draws": run.flown_draws,
                "designs_per_s": run.flown_draws / run.flown_s if run.flown_s > 0 else None},
    }


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100.0 * value:.1f} %"


def report_markdown(document: dict[str, Any]) -> str:
    """report.md: the same for a planner."""
    wind, design = document["wind_model"], document["design"]
    confidence = document["confidence"]
    limits = ", ".join(f"{name} {fmt(value, 5)}" for name, value in
                       design["placard_limits"].items())
    blocks = document["by_month"]
    plan = document["plan_wind_design"]
    plan_line = (f"In the plan's own wind the day's design keeps "
                 f"{fmt(plan['propellant_margin_kg'], 1)} kg." if plan["go"] else
                 f"In the plan's own wind the day is a no-go ({plan['reason']}).")
    lines = [
        f"# Launch availability of `{document['mission']}`",
        "",
        f"Measured winds: {document['samples_per_month']} draws a month of `{wind['file']}` "
        f"({wind['about']}), seed {document['seed']}; {wind['draws']}. Plan: "
        f"{document['plan']}. Each draw is the day's first-stage design "
        f"({', '.join(design['variables'])}; {design['vehicle']}), the placards held at "
        f"{limits}. {plan_line}",
        "",
        "## By month",
        "",
        markdown_table(
            ["month", "draws", "go", "availability", f"lower ({confidence:.0%})",
             f"upper ({confidence:.0%})", "no-go", "main no-go reason", "not converged",
             "median margin kg"],
            [[block["month_name"], str(block["samples"]), str(block["go"]),
              _percent(block["availability"]), _percent(block["lower_bound"]),
              _percent(block["upper_bound"]), str(block["no_go"]),
              (f"{block['main_no_go_reason']} ({_percent(block['main_no_go_fraction'])})"
               if block["main_no_go_reason"] else "-"), str(block["not_converged"]),
              fmt(block["go_margin_kg"]["median"], 1)] for block in blocks]),
        "",
        document["seasonal_shape"]["sentence"],
        "",
        "## No-go draws by reason",
        "",
        "Physical reasons (a verdict on the day's wind), then the draws whose design did not "
        "converge (numerical: no verdict).",
        "",
        markdown_table(
            ["month", *PHYSICAL_REASONS, f"{NOT_CONVERGED} (numerical)"],
            [[block["month_name"], *[str(block["no_go_by_reason"][name])
                                     for name in PHYSICAL_REASONS],
              str(block["not_converged"])] for block in blocks]),
        "",
        _all_months(document["all_months"], confidence),
        "",
        f"Bounds: {document['bounds_method']}.",
        "",
        f"{document['availability_and_reserve']} (docs/flight_day.md, \"Launch "
        "availability\").",
        "",
        "Files: `availability.h5` (`/draws`: one row per draw; `/months`), "
        "`availability.png`, `report.json` (`no_go_draws` lists the no-go draws).",
    ]
    return "\n".join(lines) + "\n"


def _all_months(pool: dict[str, Any], confidence: float) -> str:
    return (f"All months drawn together: {pool['go']} go of {pool['samples']} "
            f"({_percent(pool['availability'])}; {_percent(pool['lower_bound'])} to "
            f"{_percent(pool['upper_bound'])} at {confidence:.0%}), {pool['no_go']} no-go, "
            f"{pool['not_converged']} not converged.")


def write_availability_h5(path: Path, run: AvailabilityRun, document: dict[str, Any]) -> None:
    """availability.h5: /draws (one row per draw, month-major, every column with units),
    /months (one row per month); attributes: mission, input hash, tool version, seed, the
    model file and the spawn key."""
    table, summary = run.table, run.flyer.wind_summary
    wind = document["wind_model"]
    with atomic_h5(path) as h5:
        h5.attrs.update({"mission": document["mission"], "input_hash": run.input_hash,
                         "tool_version": __version__, "seed": run.settings.seed,
                         "samples_per_month": run.settings.samples,
                         "months": list(run.settings.months), "confidence": run.confidence,
                         "model_file": wind["file"], "model_sha256": wind["sha256"],
                         "spawn_key": SPAWN_KEY})
        draws = h5.create_group("draws")
        for name, unit in DRAW_UNITS.items():
            stored = "index" if name == "draw" else name
            dataset = draws.create_dataset(stored, data=table[name])
            dataset.attrs["units"] = unit
            if stored in DRAW_DESCRIPTIONS:
                dataset.attrs["description"] = DRAW_DESCRIPTIONS[stored]
        draws["reason"].attrs["reason_names"] = list(REASONS)
        draws["wind_tailwind_mps"].attrs.update({
            "azimuth_deg": summary.azimuth_deg, "top_m": summary.top_m,
            "description": summary.describe()})
        months = h5.create_group("months")
        blocks = document["by_month"]
        for name, unit in MONTH_UNITS.items():
            reason = name.removeprefix("no_go_")
            values = [block["no_go_by_reason"][reason] if reason in PHYSICAL_REASONS
                      else block[name] for block in blocks]
            months.create_dataset(name, data=values).attrs["units"] = unit
        months["main_no_go_reason"] = [block["main_no_go_reason"] or "" for block in blocks]
        months["main_no_go_reason"].attrs["units"] = "name"
        # Named dimensions for netCDF readers (xarray): a draw's row, and the month.
        dimension(draws, "draw", np.arange(draws["index"].shape[0]),
                  "the draw's row (month-major: month, then index)")
        attach_along(draws, "draw")
        dimension(months, "month")
        attach_along(months, "month")


def terminal_summary(document: dict[str, Any], out_dir: Path) -> TerminalSummary:
    """A short table: each month's go count, availability and bounds, its no-go days and
    their main reason, the draws that did not converge apart; the seasonal sentence."""
    blocks, confidence = document["by_month"], document["confidence"]
    header = (f"{'month':<10} {'go':>9} {'availability':>12}  "
              f"{f'bounds at {confidence:.0%}':<17} {'no-go':>5}  {'main no-go reason':<26} "
              f"{'not converged':>13}")
    rows = []
    for block in blocks:
        go = f"{block['go']}/{block['samples']}"
        bounds = f"{_percent(block['lower_bound'])} - {_percent(block['upper_bound'])}"
        main = (f"{block['main_no_go_reason']} {_percent(block['main_no_go_fraction'])}"
                if block["main_no_go_reason"] else "-")
        rows.append(f"{block['month_name']:<10} {go:>9} {_percent(block['availability']):>12}"
                    f"  {bounds:<17} {block['no_go']:>5}  {main:<26} "
                    f"{block['not_converged']:>13}")
    shape = document["seasonal_shape"]
    run = document["run"]
    rate = run["designs_per_s"]
    timing = (f"{run['flown_draws']} designs in {run['wall_s']:.1f} s"
              + (f" ({rate:.1f} designs/s)" if rate else ""))
    lines = [f"launch availability of {document['mission']} ({document['samples_per_month']} "
             f"measured winds a month of {document['wind_model']['file']}, seed "
             f"{document['seed']}):", header, *rows, shape["sentence"], timing,
             f"  report: {out_dir / 'report.md'}  draws: {out_dir / 'availability.h5'}"]

    def months(numbers: list[int]) -> str:
        named = [block for block in blocks if block["month"] in numbers]
        return (f"{', '.join(block['month_name'] for block in named)} "
                f"{_percent(named[0]['availability'])}")

    headline = (f"launch availability of {document['mission']} ({len(blocks)} months x "
                f"{document['samples_per_month']} draws): lowest {months(shape['lowest'])}, "
                f"highest {months(shape['highest'])}; {shape['not_converged']} not "
                f"converged; {run['wall_s']:.1f} s")
    return TerminalSummary(headline, lines)

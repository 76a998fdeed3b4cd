"""The margin report of a dispersion set, rendered: report.json's document, report.md and
the terminal's summary.

Renderers only: the figures are the statistics of the set's table
(:func:`launchtool.dispersions.statistics.summarise`) and the procedure's own blocks; the
JSON document is built from them once, and the Markdown and the terminal lines render that
document. ``launchtool.dispersions.writer`` writes the files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from launchtool.config.wind import ModelWind, WindProfile
from launchtool.dispersions.inputs import DispersedInput
from launchtool.dispersions.procedures import Procedure
from launchtool.dispersions.run import DispersionRun
from launchtool.dispersions.statistics import DispersionStatistics, Table
from launchtool.outputs.reports import finite_or_none, fmt, markdown_table
from launchtool.simulation.orbit import altitude_references
from launchtool.simulation.problem import ProblemInfo
from launchtool.simulation.results import Status
from launchtool.winds.model import MONTH_LABELS
from launchtool.winds.references import month_number

PLOTS = ("margin_distribution.png", "q_alpha_envelope.png", "sensitivity.png")
SENSITIVITY_METHOD = ("standardised regression coefficients of the margin on the continuous "
                      "inputs (variance share = SRC^2 / sum SRC^2 x R^2), with Spearman rank "
                      "correlation; a discrete choice (the wind profile) by its correlation "
                      "ratio eta^2 (variance between profiles over total)")


def report_document(run: DispersionRun, statistics: DispersionStatistics,
                    blocks: dict[str, Any]) -> dict[str, Any]:
    """The content of report.json: the run, its statistics, the procedure's ``blocks``."""
    settings, procedure = run.settings, run.procedure
    samples_per_s = run.flown_samples / run.flown_s if run.flown_s > 0 else None
    return {
        "mission": procedure.info.mission.name,
        "model": settings.model,
        "procedure": settings.procedure,
        "procedure_description": procedure.description,
        "sampling": settings.sampling,
        "seed": settings.seed,
        "plan": run.job.plan_source,
        "input_hash": run.input_hash,
        "samples": {"requested": settings.samples, "completed": statistics.completed,
                    "by_status": statistics.by_status},
        "success_probability": statistics.success_probability,
        "nominal_propellant_margin_kg": finite_or_none(run.job.nominal_margin_kg),
        "propellant_margin_kg": statistics.propellant_margin_kg,
        "flight_performance_reserve_kg": statistics.flight_performance_reserve_kg,
        "placards": statistics.placards,
        "sensitivity_method": SENSITIVITY_METHOD,
        "sensitivity": statistics.sensitivity,
        "wall_s": run.wall_s,
        "samples_per_s": samples_per_s,
        # Retarget samples fly their re-optimisation's trajectories too.
        "trajectories_per_s": (samples_per_s * statistics.trajectories_per_sample
                               if samples_per_s is not None else None),
        "inputs": [{"name": i.column, "target": i.binding.path, "unit": i.unit,
                    **_input_source(i)} for i in procedure.inputs],
        **({"winds": winds_block(run, statistics.winds)} if statistics.winds else {}),
        **blocks,
        # The samples' altitude_m (the table's and the insertion errors') is geodetic.
        "altitude_reference": {"altitude_m": sample_altitude_reference(procedure.info)},
    }


def sample_altitude_reference(info: ProblemInfo) -> str:
    """What a sample's ``altitude_m`` (insertion altitude) is measured from."""
    return altitude_references(info.mission.environment.earth)["altitude_m"]


def _input_source(item: DispersedInput) -> dict[str, Any]:
    """How an input is drawn: its perturbation and distribution, or the wind's source."""
    if item.entry is not None:
        return {"perturbation": item.entry.perturbation,
                "distribution": item.entry.distribution}
    if item.draws is not None:
        return {"draws": item.draws.identifier(), "about": item.about}
    return {"choose_from": list(item.labels), "about": item.about}


def _wind_name(wind: str | ModelWind | None, profile: WindProfile) -> dict[str, Any]:
    """A wind as a mission names it, by file name (the report names no folder: it reads
    the same wherever the files lie), and what the file says it is."""
    if wind is None:
        what, file = "calm", None
    elif isinstance(wind, str):
        what, file = "profile file", Path(wind).name
    else:
        month = MONTH_LABELS[month_number(wind.month)]
        what, file = f"the {month} {wind.label} of the wind model", Path(wind.model).name
    return {"file": file, "what": what, "about": profile.headline}


def winds_block(run: DispersionRun, outcomes: dict[str, Any]) -> dict[str, Any]:
    """The winds of the set: the plan's, the samples' source, and the samples' winds by
    outcome (which winds failed)."""
    sources = [_input_source(i) for i in run.procedure.inputs if i.entry is None]
    return {"plan_wind": _wind_name(run.procedure.info.mission.wind, run.job.plan_wind),
            "samples": sources[0] if sources else {"scaled": "the plan wind, by "
                                                   "wind.speed_scale"},
            "summaries": run.flyer.wind_summary.describe() if run.flyer.wind_summary
            else None,
            **outcomes}


def report_markdown(document: dict[str, Any], procedure: Procedure) -> str:
    """report.md: the same for a planner, with the procedure's own lines."""
    own = procedure.markdown(document)
    fpr = document["flight_performance_reserve_kg"]
    margin = document["propellant_margin_kg"]
    success = document["success_probability"]
    samples = document["samples"]
    lines = [
        f"# Dispersions of `{document['mission']}` ({document['model']}, {document['procedure']})",
        "",
        f"Procedure: {document['procedure_description']}. Plan: {document['plan']}. Sampling "
        f"{document['sampling']}, seed {document['seed']}; {samples['completed']} of "
        f"{samples['requested']} samples; {document['wall_s']:.1f} s "
        f"({fmt(document['samples_per_s'], 3)} samples/s).",
        "",
        "Samples by status: " + ", ".join(f"{k} {v}" for k, v in
                                          samples["by_status"].items()) + ".",
        "",
        *own.after_counts,
        f"Success probability ({success['definition']}): **{fmt(success['estimate'], 4)}**, "
        f"lower bound {fmt(success['lower_bound'], 4)} at {success['confidence']:.0%} "
        f"confidence ({success['method']}).",
        "",
        "## Propellant margin",
        "",
        f"Nominal {fmt(document['nominal_propellant_margin_kg'], 1)} kg; mean "
        f"{fmt(margin['mean'], 1)} kg, std {fmt(margin['std'], 1)} kg, min "
        f"{fmt(margin['min'], 1)} kg.",
        "",
        markdown_table(["percentile", *margin["percentiles"]],
                       [["margin kg", *[fmt(v, 1) for v in margin["percentiles"].values()]]]),
        "",
        "## Flight performance reserve",
        "",
        _reserve_markdown(fpr),
        "",
        f"Gaussian estimate beside it: 3 sigma = {fmt(fpr['gaussian_fpr_kg'], 1)} kg "
        f"(margin bound {fmt(fpr['gaussian_margin_bound_kg'], 1)} kg).",
        "",
        "## Placards",
        "",
        markdown_table(["placard", "limit", "P(exceed)", "upper bound", "median", "p99", "max"],
                       [[name, fmt(block["limit"], 5), fmt(block["probability"], 4),
                         fmt(block["upper_bound"], 4), fmt(block["p50"], 5),
                         fmt(block["p99"], 5), fmt(block["max"], 5)]
                        for name, block in document["placards"].items()]),
        *_winds_markdown(document.get("winds")),
        *own.sections,
        "",
        "## What drives the margin",
        "",
        document["sensitivity_method"] + ".",
        "",
        markdown_table(["input", "variance share", "SRC", "Spearman"],
                       [[r["name"], fmt(r["variance_share"], 3),
                         fmt(r["standardised_coefficient"], 3), fmt(r["spearman"], 3)]
                        for r in document["sensitivity"]]),
        "",
        "Files: `dispersions.h5` (`/samples`, `/nominal`, `/q_alpha_envelope`), "
        + ", ".join(f"`{p}`" for p in PLOTS) + ".",
    ]
    return "\n".join(lines) + "\n"


def _winds_markdown(winds: dict[str, Any] | None) -> list[str]:
    """The samples' winds: their source, and which winds failed."""
    if winds is None:
        return []
    samples = winds["samples"]
    if "draws" in samples:
        draws = samples["draws"]
        source = (f"one draw per sample of the {draws['month_name']} model of "
                  f"`{draws['model_file']}` ({samples['about']}), from seed {draws['seed']} "
                  f"on the spawn key {draws['spawn_key']}")
    elif "choose_from" in samples:
        source = (f"one of the {len(samples['choose_from'])} profiles of a wind set per sample"
                  + (f" ({samples['about']})" if samples["about"] else ""))
    else:
        source = samples["scaled"]
    plan = winds["plan_wind"]
    columns = [name for name in winds["succeeded"] if name != "samples"]

    def spread(block: dict[str, Any]) -> str:
        return (f"{fmt(block['median'], 4)} ({fmt(block['min'], 4)} to "
                f"{fmt(block['max'], 4)})")

    lines = ["", "## Winds", "",
             f"Samples: {source}. Plan: {plan['what']} `{plan['file']}`"
             + (f" ({plan['about']})" if plan["about"] else "")
             + f". Each sample's wind is summarised ({winds['summaries']}): median (least to "
             "largest).", "",
             markdown_table(["samples", "count", *columns],
                            [[outcome, str(winds[outcome]["samples"]),
                              *[spread(winds[outcome][name]) for name in columns]]
                             for outcome in ("succeeded", "failed")])]
    if winds["failed_samples"]:
        lines += ["", f"Failed samples (the first {len(winds['failed_samples'])}, by index):",
                  "", markdown_table(["index", "status", *columns],
                                     [[str(row["index"]), row["status"],
                                       *[fmt(row[name], 4) for name in columns]]
                                      for row in winds["failed_samples"]])]
    return lines


def _reserve_markdown(fpr: dict[str, Any]) -> str:
    if not fpr["established"]:
        return f"FPR {fpr['note'][0].lower()}{fpr['note'][1:]}"
    return (f"**FPR {fmt(fpr['fpr_kg'], 1)} kg**: with {fpr['confidence']:.0%} confidence at "
            f"least {fpr['probability']:.5f} of flights keep more than "
            f"{fmt(fpr['margin_bound_kg'], 1)} kg (order statistic rank "
            f"{fpr['order_statistic_rank']} of {fpr['samples']}, Hanson & Beard, "
            "NASA/TP-2010-216447).")


@dataclass(frozen=True)
class TerminalSummary:
    """What the command prints: its one line (``--quiet``), the full result, and the
    ``--verbose`` lines."""

    headline: str
    lines: list[str]
    details: list[str] = field(default_factory=list)


def _kg(value: float | None) -> str:
    """A statistic of too few samples is None."""
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.1f}"


def terminal_summary(document: dict[str, Any], out_dir: Path) -> TerminalSummary:
    """The set's result in a few lines: counts, margin, reserve, success; every placard and
    the three largest drivers in detail."""
    margin = document["propellant_margin_kg"]
    fpr = document["flight_performance_reserve_kg"]
    success = document["success_probability"]
    by_status = ", ".join(f"{k} {v}" for k, v in document["samples"]["by_status"].items())
    counts = (f"{document['samples']['completed']} samples ({document['procedure']}, "
              f"{document['model']}): {by_status}")
    reserve = f"{fpr['fpr_kg']:.1f} kg" if fpr["established"] else "not established"
    success_text = (f"success probability {success['estimate']:.4f} (lower bound "
                    f"{success['lower_bound']:.4f} at {success['confidence']:.0%})")
    gaussian = f"3-sigma Gaussian {_kg(fpr['gaussian_fpr_kg'])} kg"
    launched = []
    if "availability" in document:  # a flight day: the figures below are over go days
        block = document["availability"]
        numerical = (f"; {block['not_converged']} designs not converged (numerical)"
                     if block["not_converged"] else "")
        reasons = ", ".join(f"{k} {v}" for k, v in block["no_go_by_reason"].items()
                            if v) or "none"
        launched = [f"launch availability {block['go']} of {block['samples']} "
                    f"({100 * (block['availability'] or 0.0):.1f} %, bounds "
                    f"{100 * block['lower_bound']:.1f}-{100 * block['upper_bound']:.1f} % at "
                    f"{block['confidence']:.0%}); no-go: {reasons}{numerical}; the margin, "
                    f"reserve and success below are over the go days"]
    lines = [counts, *launched,
             f"propellant margin: nominal {_kg(document['nominal_propellant_margin_kg'])} kg, "
             f"mean {_kg(margin['mean'])} kg, std {_kg(margin['std'])} kg, "
             f"min {_kg(margin['min'])} kg",
             (f"flight performance reserve: {reserve} (p {fpr['probability']}, "
              f"confidence {fpr['confidence']}); {gaussian}") if fpr["established"]
             else f"flight performance reserve: {fpr['note']} {gaussian}",
             f"{success_text}; {document['samples_per_s']:.1f} samples/s, "
             f"{document['wall_s']:.1f} s",
             f"  report: {out_dir / 'report.md'}  samples: {out_dir / 'dispersions.h5'}"]
    details = [f"  placard {name}: limit {block['limit']:.6g}, P(exceed) "
               f"{block['probability']:.4g} (upper bound {block['upper_bound']:.4g}), "
               f"max {block['max']:.6g}" for name, block in document["placards"].items()]
    for row in document["sensitivity"][:3]:
        share = row["variance_share"]
        details.append(f"  driver {row['name']}: variance share "
                       f"{'n/a' if share is None else f'{share:.3f}'}")
    headline = (f"{counts}; mean margin {_kg(margin['mean'])} kg, std {_kg(margin['std'])} "
                f"kg; flight performance reserve {reserve}; {success_text}")
    return TerminalSummary(headline, lines, details)


def sample_summary(index: int, table: Table, history: Path) -> TerminalSummary:
    """``--only I``: the sample's status and margin, then every value of its row to the
    last bit."""
    row = {name: column[0] for name, column in table.items()}
    status = Status.from_code(int(row["status"]))
    lines = [f"sample {index}: {status}, propellant margin "
             f"{row['propellant_margin_kg']:.3f} kg"]
    lines += [f"  {key} = {float(value)!r}" for key, value in row.items()
              if key not in ("status", "index")]
    lines.append(f"  history: {history}")
    return TerminalSummary(lines[0], lines)

"""compare.json and compare.md."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from launchtool.compare.run import MODELS, CompareOutcome
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.reports import (
    altitude_reference,
    finite_or_none,
    fmt,
    insertion_summary,
    markdown_table,
)
from launchtool.outputs.reports import write_json as write_json_report

CLAIM_RATIO = 3.0  # the paper's claim as the issue states it: enhanced >= 3x closer


def closeness_ratio(pair: dict[str, float]) -> float | None:
    """How many times closer the enhanced model is to the 6DOF than the plain 3DOF."""
    plain = abs(pair["3dof_vs_6dof"])
    enhanced = abs(pair["enhanced_vs_6dof"])
    if enhanced == 0.0:
        return None if plain == 0.0 else math.inf
    return plain / enhanced


def compare_document(outcome: CompareOutcome) -> dict[str, Any]:
    """The content of compare.json."""
    mission = outcome.runs["3dof"].trajectory.info.mission
    models = {}
    for model in MODELS:
        run = outcome.runs[model]
        t = run.trajectory
        models[model] = {
            "status": t.status,
            "propellant_margin_kg": finite_or_none(t.propellant_margin_kg),
            "insertion": insertion_summary(t),
            "max_dynamic_pressure_Pa": t.placards.max_dynamic_pressure_Pa,
            "max_q_alpha_Pa_rad": t.placards.max_q_alpha_Pa_rad,
            "upper_stage_optimizer_converged": bool(run.upper.success) if run.upper else None,
            "upper_stage_optimizer_message": run.upper.message if run.upper else None,
            "converged": run.converged,
            "steering_file": run.steering_path.name,
        }
    first_stage = {k: {p: finite_or_none(v) for p, v in pair.items()}
                   for k, pair in outcome.metrics.items()}
    component = {k: finite_or_none(v) for k, v in outcome.margin_component_kg.items()}
    ratios = {k: closeness_ratio(v) for k, v in outcome.metrics.items()}
    ratios["margin_component"] = closeness_ratio(outcome.margin_component_kg)
    return {
        "mission": mission.name,
        "steering": str(outcome.steering_path),
        "six_dof_command": "commanded attitude history of the enhanced 3DOF flying the steering",
        "upper_stage": ("guided from each model's own hand-over (no re-optimisation)"
                        if all(r.upper is None for r in outcome.runs.values())
                        else "re-optimised from each model's own hand-over state"),
        "first_stage_window_s": list(outcome.window_s),
        "models": models,
        "altitude_reference": altitude_reference(outcome.runs["3dof"].trajectory),
        "first_stage": first_stage,
        "margin_component_kg": component,
        "enhanced_closeness_ratio": {k: (None if v is None or math.isinf(v) else v)
                                     for k, v in ratios.items()},
        **claim(outcome, ratios),
    }


def claim(outcome: CompareOutcome, ratios: dict[str, float | None]) -> dict[str, Any]:
    """The paper's claim, or no verdict at all when a model's margin is not an optimum."""
    unconverged = [m for m in MODELS if not outcome.runs[m].converged]
    if unconverged:
        reasons = "; ".join(
            f"{m}: {outcome.runs[m].upper.message if outcome.runs[m].upper else 'guided'}"
            f" (status {outcome.runs[m].trajectory.status})" for m in unconverged)
        what = ("the upper-stage re-optimisation did not converge"
                if any(outcome.runs[m].upper for m in unconverged)
                else "the guided upper stages missed the target")
        return {"claim_met": None,
                "claim_reason": f"no verdict: {what} for {', '.join(unconverged)} "
                                f"({reasons}); its margin is not a result, nor the margin "
                                "component"}
    checked = {k: v for k, v in ratios.items() if k != "max_abs_alpha_deg"}
    met = all(v is not None and v >= CLAIM_RATIO for v in checked.values())
    short = [k for k, v in checked.items() if v is None or v < CLAIM_RATIO]
    return {"claim_met": met,
            "claim_reason": (f"every ratio is at least {CLAIM_RATIO:g}" if met else
                             f"below {CLAIM_RATIO:g}: {', '.join(short)}")}


def compare_markdown(document: dict[str, Any]) -> str:
    """compare.md: the same for a person."""
    models = document["models"]
    window = document["first_stage_window_s"]
    lines = [
        f"# 3DOF vs enhanced 3DOF vs 6DOF: `{document['mission']}`",
        "",
        f"Steering: `{document['steering']}`. The 6DOF flies the {document['six_dof_command']}; "
        "after first-stage separation every model continues as the optimisable 3DOF, its upper "
        f"stage {document['upper_stage']}.",
        "",
        "## Margins and placards",
        "",
        markdown_table(
            ["model", "status", "propellant margin (kg)", "max q (kPa)", "max q-alpha (kPa deg)"],
            [[m, v["status"], fmt(v["propellant_margin_kg"], 1),
              f"{v['max_dynamic_pressure_Pa'] / 1e3:.2f}",
              f"{math.degrees(v['max_q_alpha_Pa_rad']) / 1e3:.2f}"] for m, v in models.items()],
        ),
        "",
        "## Against the 6DOF",
        "",
        f"First-stage window {window[0]:.1f}-{window[1]:.1f} s (pitch-over to separation).",
        "",
    ]
    rows = []
    names = {"attitude_rms_deg": "pitch attitude RMS difference (deg)",
             "alpha_rms_deg": "angle-of-attack RMS difference (deg)",
             "max_abs_alpha_deg": "largest angle-of-attack difference (deg)"}
    for key, label in names.items():
        pair = document["first_stage"][key]
        ratio = document["enhanced_closeness_ratio"][key]
        rows.append([label, fmt(pair["3dof_vs_6dof"], 4), fmt(pair["enhanced_vs_6dof"], 4),
                     "-" if ratio is None else f"{ratio:.1f}x"])
    component = document["margin_component_kg"]
    ratio = document["enhanced_closeness_ratio"]["margin_component"]
    rows.append(["margin component (kg): margin(model) - margin(6dof)",
                 fmt(component["3dof_vs_6dof"], 1), fmt(component["enhanced_vs_6dof"], 1),
                 "-" if ratio is None else f"{ratio:.1f}x"])
    lines.append(markdown_table(["quantity", "3dof vs 6dof", "enhanced vs 6dof",
                                 "enhanced closer by"], rows))
    verdict = {True: "met", False: "NOT met", None: "no verdict"}[document["claim_met"]]
    lines += ["", f"The paper's claim (enhanced at least {CLAIM_RATIO:g}x closer to the 6DOF "
              f"in attitude RMS, alpha RMS and margin component): **{verdict}** "
              f"({document['claim_reason']}).", "",
              "Plots: `pitch_attitude.png`, `alpha.png`, `q_alpha.png`, `gimbal.png`, "
              "`attitude_difference.png`. Time histories: `compare.h5` (`/3dof`, `/enhanced`, "
              "`/6dof`)."]
    return "\n".join(lines) + "\n"


def write_compare_reports(outcome: CompareOutcome, out_dir: Path) -> dict[str, Any]:
    """Write compare.json and compare.md; return the JSON document."""
    document = compare_document(outcome)
    write_json_report(out_dir / "compare.json", document)
    write_text_atomic(out_dir / "compare.md", compare_markdown(document))
    return document

"""Reports of an optimisation: report.json and report.md."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from launchtool.optimize.run import OptimizeOutcome
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.manifest import sha256_file
from launchtool.outputs.reports import (
    altitude_reference,
    finite_or_none,
    fmt,
    insertion_summary,
    markdown_table,
    write_json,
)


def report_document(outcome: OptimizeOutcome) -> dict[str, Any]:
    """The content of report.json."""
    final = outcome.final
    result = outcome.result
    settings = final.info.mission.optimization
    assert settings is not None
    initial_margin = outcome.initial.propellant_margin_kg
    return {
        "mission": final.info.mission.name,
        "model": final.model,
        "objective": outcome.objective,
        **objective_block(outcome),
        "converged": outcome.converged,
        "status": final.status,
        "optimizer": settings.optimizer.method,
        "optimizer_message": result.message,
        "iterations": result.iterations,
        "first_order_optimality": finite_or_none(result.optimality),
        "first_order_optimality_note": "largest gradient component of the Lagrangian over "
        "the free scaled variables (objective -margin/margin_scale_kg); near 0 at a KKT point",
        "active_constraints": result.active,
        # Every local solve of a multi-start; the result is the best converged one.
        "local_solves": [{**solve, "first_order_optimality":
                          finite_or_none(solve["first_order_optimality"])}
                         for solve in result.starts or []],
        "function_evaluations": result.trajectories,
        "wall_s": result.wall_s,
        # A figure from a non-converged optimisation is not a result.
        "propellant_margin_kg": finite_or_none(final.propellant_margin_kg)
        if outcome.converged else None,
        "last_point_propellant_remaining_kg": finite_or_none(final.propellant_remaining_kg),
        "initial_propellant_margin_kg": finite_or_none(initial_margin),
        "initial_status": outcome.initial.status,
        "variables": {b.variable.name: float(x) for b, x in zip(outcome.bindings, result.x,
                                                                strict=True)},
        "variable_details": [
            {"name": b.variable.name, "target": b.variable.target, "value": float(x),
             "initial": b.initial, "lower": b.variable.lower, "upper": b.variable.upper,
             "optimized": b.variable.optimize,
             "at_bound": bool(math.isclose(x, b.variable.lower, abs_tol=1e-9)
                              or math.isclose(x, b.variable.upper, abs_tol=1e-9))}
            for b, x in zip(outcome.bindings, result.x, strict=True)
        ],
        "constraints": [
            {"name": r.name, "kind": r.kind, "value": finite_or_none(r.value_near_target),
             ("target" if r.kind == "eq" else "bound"): r.target,
             "tolerance": r.tolerance, "satisfied": r.satisfied}
            for r in outcome.residuals
        ],
        "insertion": insertion_summary(final),
        "altitude_reference": altitude_reference(final),
        "max_dynamic_pressure_Pa": final.placards.max_dynamic_pressure_Pa,
        "max_q_alpha_Pa_rad": final.placards.max_q_alpha_Pa_rad,
        "steering_file": outcome.steering_path.name,
        # The steering's bytes as written: a report beside another run's steering file
        # (an interrupted optimisation) does not vouch for it.
        "steering_sha256": sha256_file(outcome.steering_path),
    }


def altitude_lines(document: dict[str, Any]) -> list[str]:
    """What the altitudes of a report are measured from, a line each (Markdown)."""
    return [f"- `{key}`: {text}" for key, text in document.get("altitude_reference", {}).items()]


def objective_block(outcome: OptimizeOutcome) -> dict[str, Any]:
    """Objective payload: the payload found (null unless converged) and the reserve held
    with its source; nothing under objective margin."""
    reserve = outcome.reserve
    if reserve is None:
        return {}
    return {"payload_mass_kg": outcome.payload_kg if outcome.converged else None,
            "last_point_payload_mass_kg": outcome.payload_kg,
            "reserve_kg": reserve.kg,
            "reserve_source": "optimization.reserve_kg" if reserve.report is None
            else f"flight performance reserve of {reserve.report}"}


def objective_attributes(outcome: OptimizeOutcome) -> dict[str, Any]:
    """What trajectory.h5 says of the objective (objective payload only)."""
    block = objective_block(outcome)
    if not block:
        return {}
    return {"objective": "payload", "payload_mass_kg": outcome.payload_kg,
            "reserve_kg": block["reserve_kg"], "reserve_source": block["reserve_source"]}


def report_markdown(document: dict[str, Any], extra: str = "") -> str:
    """report.md: the same for a person."""
    verdict = "converged" if document["converged"] else "NOT converged"
    margin = document["propellant_margin_kg"]
    initial = document["initial_propellant_margin_kg"]
    lines = [
        f"# Optimisation of `{document['mission']}` ({document['model']})",
        "",
        f"**{verdict}** ({document['optimizer']}: {document['optimizer_message']}); "
        f"{document['iterations']} iterations, {document['function_evaluations']} "
        f"trajectories, {document['wall_s']:.2f} s. First-order optimality (largest "
        f"scaled Lagrangian gradient component, near 0 at an optimum): "
        f"{fmt(document['first_order_optimality'], 3)}.",
        "",
        f"Propellant margin at insertion: **{fmt(margin, 1)} kg** "
        f"(initial guess: {fmt(initial, 1)} kg, {document['initial_status']}).",
    ]
    if document.get("objective") == "payload":
        lines[-1:] = [f"Objective **payload**: payload **{fmt(document['payload_mass_kg'], 1)} "
                      f"kg** with the propellant margin at insertion held at the reserve "
                      f"{fmt(document['reserve_kg'], 1)} kg ({document['reserve_source']}); "
                      f"margin flown {fmt(margin, 1)} kg."]
    if margin is not None and initial is not None and document.get("objective") != "payload":
        lines.append(f"Margin gained over the initial guess: **{margin - initial:+.1f} kg**.")
    solves = document.get("local_solves") or []
    if len(solves) > 1:
        lines += ["", "## Local solves", "",
                  "The best converged local optimum is the result (docs/optimization.md). A "
                  "negative margin is a stationary point that inserts only by burning past "
                  "an empty tank: not a flight.", "",
                  markdown_table(["start", "converged", "margin kg", "iterations", "message"],
                                 [[s["start"], "yes" if s["converged"] else "no",
                                   fmt(s["margin_kg"], 1), str(s["iterations"]), s["message"]]
                                  for s in solves])]
    lines += ["", "## Variables", ""]
    rows = [[v["name"], f"`{v['target']}`", fmt(v["initial"], 5), fmt(v["value"], 5),
             f"[{fmt(v['lower'])}, {fmt(v['upper'])}]",
             ("at bound" if v["at_bound"] else "") + ("" if v["optimized"] else "fixed")]
            for v in document["variable_details"]]
    lines.append(markdown_table(["name", "target", "initial", "optimum", "bounds", "note"], rows))
    lines += ["", "## Constraints", ""]
    rows = []
    for c in document["constraints"]:
        limit = c.get("target", c.get("bound"))
        relation = "=" if c["kind"] == "eq" else "<="
        rows.append([c["name"], fmt(c["value"], 6), f"{relation} {fmt(limit, 6)}",
                     fmt(c["tolerance"]) if c["kind"] == "eq" else "",
                     "ok" if c["satisfied"] else "**violated**"])
    lines.append(markdown_table(["constraint", "value", "target", "tolerance", "status"], rows))
    ins = document["insertion"]
    lines += ["", "## Insertion", "",
              markdown_table(["quantity", "value"],
                             [[k, fmt(v, 6)] for k, v in ins.items()]),
              "", *altitude_lines(document),
              "", f"Max dynamic pressure {document['max_dynamic_pressure_Pa'] / 1e3:.2f} kPa; "
              f"max q-alpha {document['max_q_alpha_Pa_rad']:.0f} Pa rad.",
              "", f"Replay: `launchtool simulate MISSION --steering {document['steering_file']}`."]
    if extra:
        lines += ["", extra]
    return "\n".join(lines) + "\n"


def write_reports(outcome: OptimizeOutcome, out_dir: Path, extra_markdown: str = "",
                  extra_json: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write report.json and report.md; return the JSON document."""
    document = report_document(outcome)
    if extra_json:
        document.update(extra_json)
    write_json(out_dir / "report.json", document)
    write_text_atomic(out_dir / "report.md", report_markdown(document, extra_markdown))
    return document


def plain_comparison(outcome: OptimizeOutcome, plain: OptimizeOutcome
                     ) -> tuple[dict[str, Any], str]:
    """JSON fields and a Markdown section setting a model's optimum beside the plain 3DOF's."""
    margin = outcome.final.propellant_margin_kg
    plain_margin = plain.final.propellant_margin_kg
    fields = {"plain_3dof_propellant_margin_kg": finite_or_none(plain_margin),
              "plain_3dof_converged": plain.converged}
    state = "converged" if plain.converged else "not converged"
    text = "\n".join([
        "## Beside the plain 3DOF",
        "",
        f"Plain 3DOF optimum of the same mission: **{fmt(plain_margin, 1)} kg** ({state}). "
        f"{outcome.final.model} optimum: **{fmt(margin, 1)} kg**; difference "
        f"{margin - plain_margin:+.1f} kg. The plain run's files are in `plain_3dof/`.",
    ])
    return fields, text

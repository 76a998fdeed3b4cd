"""`launchtool compare`: one steering flown in the plain 3DOF, the enhanced 3DOF and the 6DOF.

The planners' procedure: shape the steering in the optimisable 3DOF, fly it in the 6DOF.
Each model flies the same first-stage steering; the 6DOF flies the commanded attitude
history that steering produces in the enhanced 3DOF (the 3DOF steering laws evaluated
along that flight), through its sampled autopilot. After first-stage separation every model
continues as the optimisable 3DOF, and the upper-stage variables are re-optimised from each
model's own hand-over state, so each model's margin is what it can deliver to the same
target. The 3DOF-to-6DOF margin component is margin(3dof) - margin(6dof). When the upper
stages are guided (`law: guided`), the guidance steers each model's upper stages from its
own hand-over instead, and each model's flight is its result.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from launchtool.config.files import LoadedMission, load_mission
from launchtool.config.loading import read_yaml_mapping
from launchtool.config.wind import ModelProfileReader
from launchtool.errors import InputError, ResultError
from launchtool.optimize.driver import OptimizationResult, ProgressCallback, optimize
from launchtool.optimize.run import check_optimisable, run_optimize
from launchtool.optimize.upper_stage import first_open_phase, upper_stage_nlp
from launchtool.optimize.variables import (
    CaseBuilder,
    VariableBinding,
    steering_document,
)
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.safety import marked_yaml
from launchtool.simulation.problem import Problem, ProblemInfo, compile_mission
from launchtool.simulation.results import Status
from launchtool.simulation.run import (
    Trajectory,
    attitude_command_history,
    fly,
    resample_history,
)
from launchtool.simulation.targets import trajectory_residuals

MODELS = ("3dof", "enhanced", "6dof")
# The upper-stage NLPs are small (a few variables, the margin flat along the constraint
# manifold): converge them tightly so the models' margins differ by physics, not by where
# the optimiser happened to stop. SLSQP's ftol bounds both the change of the scaled
# objective (1e-8 x margin_scale_kg = 10 mg) and the sum of the scaled constraint
# violations (1e-8 of the target tolerances: 10 um of altitude). The evaluation noise is
# ~1e-11 in the scaled constraints and ~1e-13 in the objective; ftol must sit well above
# it (1e-12 does not: SLSQP then stops on its iteration limit or on noise).
UPPER_STAGE_TOLERANCE = 1e-8


@dataclass
class ModelRun:
    """One model's flight and its upper-stage re-optimisation."""

    model: str
    trajectory: Trajectory
    upper: OptimizationResult | None
    steering_path: Path
    converged: bool = True  # the re-optimisation converged and its flight meets the target


@dataclass
class CompareOutcome:
    """Everything `compare` computed."""

    runs: dict[str, ModelRun]
    steering_path: Path
    first_open_phase: int
    window_s: tuple[float, float]
    metrics: dict[str, dict[str, float]]
    margin_component_kg: dict[str, float]


def first_stage_metrics(runs: dict[str, Trajectory], window_s: tuple[float, float],
                        first_open: int) -> dict[str, dict[str, float]]:
    """RMS attitude and alpha differences, and the largest alpha difference, of each model
    against the 6DOF over the first-stage window (on the 6DOF's time grid), from the
    recorded rows of the first-stage phases (before ``first_open``) only: at the hand-over
    a guided upper stage's attitude jumps to the guidance's direction, and a row from there
    would bend the last interval."""
    six = _first_stage_rows(runs["6dof"].history, first_open)
    t = six["time"]
    mask = (t >= window_s[0]) & (t <= window_s[1])
    times = t[mask]
    reference_pitch = six["pitch_attitude"][mask]
    reference_alpha = six["alpha"][mask]
    metrics: dict[str, dict[str, float]] = {"attitude_rms_deg": {}, "alpha_rms_deg": {},
                                            "max_abs_alpha_deg": {}}
    for model in ("3dof", "enhanced"):
        h = _first_stage_rows(runs[model].history, first_open)
        pitch = np.degrees(resample_history(h, "pitch_attitude", times) - reference_pitch)
        alpha = np.degrees(resample_history(h, "alpha", times) - reference_alpha)
        key = f"{model}_vs_6dof"
        metrics["attitude_rms_deg"][key] = float(np.sqrt(np.mean(pitch**2)))
        metrics["alpha_rms_deg"][key] = float(np.sqrt(np.mean(alpha**2)))
        metrics["max_abs_alpha_deg"][key] = float(np.max(np.abs(alpha)))
    return metrics


def _first_stage_rows(history: dict[str, np.ndarray], first_open: int
                      ) -> dict[str, np.ndarray]:
    rows = history["phase"] < first_open
    return {name: history[name][rows] for name in ("time", "pitch_attitude", "alpha")}


@dataclass
class Plan:
    """The first-stage steering every model flies: the mission (with any steering file)
    and the optimised values on top."""

    loaded: LoadedMission
    bindings: list[VariableBinding]
    x: np.ndarray
    document: dict

    def problem(self, model: str, command=None) -> tuple[Problem, ProblemInfo]:
        """The plan compiled for a model."""
        problem, info = compile_mission(self.loaded, model, command)
        if self.bindings:
            problem = CaseBuilder(problem, info, self.bindings).case(self.x)
        return problem, info


def _reoptimise_upper_stage(plan: Plan, trajectory: Trajectory, phase: int, out_path: Path,
                            progress: ProgressCallback | None = None
                            ) -> tuple[OptimizationResult, list[VariableBinding]]:
    """Re-optimise the variables of phases from ``phase`` on, in the 3DOF, from the state the
    trajectory hands over there; write the combined steering file. ``progress`` hears of
    each iteration."""
    problem, info = plan.problem("3dof")
    current = {b.binding.path: x for b, x in zip(plan.bindings, plan.x, strict=True)}
    nlp, bindings = upper_stage_nlp(problem, info, trajectory, phase, current)
    assert info.mission.optimization is not None
    settings = info.mission.optimization.optimizer
    result = optimize(nlp, settings.model_copy(update={"tolerance": UPPER_STAGE_TOLERANCE}),
                      progress)
    upper = steering_document(info.mission, bindings, result.x)
    document = dict(plan.document)
    phases = dict(document.get("phases", {}))
    for name, fields in upper["phases"].items():  # type: ignore[union-attr]
        phases[name] = {**phases.get(name, {}), **fields}
    document["phases"] = phases
    write_text_atomic(out_path, marked_yaml(yaml.safe_dump(document, sort_keys=False),
                                            f"compare, {info.mission.name}: {out_path.stem}"))
    return result, bindings


def run_compare(mission_path: Path, out_dir: Path, steering_path: Path | None = None,
                progress: ProgressCallback | None = None,
                say=lambda text: None,
                models: ModelProfileReader | None = None) -> CompareOutcome:
    """Fly one steering in the three models and measure how far each is from the 6DOF.
    ``progress`` hears of each iteration of every optimisation (the plan's, then each
    model's upper stage), which ``say`` announces; ``models`` reads a wind named as a wind
    model's profile."""
    loaded = load_mission(mission_path, steering_path, models=models)
    check_optimisable(loaded.mission, mission_path)
    phase = first_open_phase(loaded.mission)
    if steering_path is None:
        say("optimising the plain 3DOF (the planners' procedure)")
        planned = run_optimize(loaded, out_dir / "plan_3dof", model="3dof",
                               progress=progress, prepared=compile_mission(loaded, "3dof"))
        from launchtool.optimize.report import write_reports

        # The plan's reports, converged or not: the evidence when it failed, and never an
        # earlier run's reports beside this plan's steering.
        write_reports(planned, out_dir / "plan_3dof")
        if not planned.converged:
            raise ResultError(f"the plain-3DOF optimisation did not converge "
                              f"({planned.result.message}); see "
                              f"{out_dir / 'plan_3dof' / 'report.md'}")
        steering_path = planned.steering_path
        plan = Plan(loaded, planned.bindings, planned.result.x,
                    steering_document(loaded.mission, planned.bindings, planned.result.x))
    else:
        plan = Plan(loaded, [], np.zeros(0), read_yaml_mapping(steering_path))
    say("flying the first stage in 3dof, enhanced and 6dof")
    first = {
        "3dof": fly(*plan.problem("3dof"), model="3dof"),
        "enhanced": fly(*plan.problem("enhanced"), model="enhanced"),
    }
    command = attitude_command_history(first["enhanced"])
    first["6dof"] = fly(*plan.problem("6dof", command), model="6dof")
    runs: dict[str, ModelRun] = {}
    guided = loaded.mission.phases[phase].steering.law == "guided"
    for model in MODELS:
        if first[model].status not in (Status.INSERTED, Status.SUBORBITAL,
                                       Status.PROPELLANT_DEPLETED, Status.TIME_LIMIT):
            raise InputError(str(mission_path), "phases",
                             f"the {model} first stage ended in {first[model].status}")
        if guided:
            # The upper stages steer themselves from each model's hand-over: the flight is
            # the result, no re-optimisation (docs/guidance.md).
            trajectory = first[model]
            converged = (trajectory.status.cut_off
                         and all(r.satisfied for r in trajectory_residuals(trajectory)))
            runs[model] = ModelRun(model, trajectory, None, steering_path, converged)
            continue
        say(f"re-optimising the upper stage after the {model} first stage")
        path = out_dir / f"steering_{model}.yaml"
        result, upper = _reoptimise_upper_stage(plan, first[model], phase, path, progress)
        problem, info = plan.problem(model, command if model == "6dof" else None)
        problem = CaseBuilder(problem, info, upper).case(result.x)
        trajectory = fly(problem, info, model=model)
        converged = (result.success and trajectory.status.cut_off
                     and all(r.satisfied for r in trajectory_residuals(trajectory)))
        runs[model] = ModelRun(model, trajectory, result, path, converged)
    mission = loaded.mission
    start = next((record.start_s
                  for record, ph in zip(first["3dof"].phases, mission.phases, strict=True)
                  if ph.steering.law == "pitch_over"), 0.0)
    window = (start, runs["6dof"].trajectory.phases[phase].start_s)
    metrics = first_stage_metrics({m: r.trajectory for m, r in runs.items()}, window, phase)
    margins = {m: r.trajectory.propellant_margin_kg for m, r in runs.items()}
    component = {"3dof_vs_6dof": margins["3dof"] - margins["6dof"],
                 "enhanced_vs_6dof": margins["enhanced"] - margins["6dof"]}
    return CompareOutcome(runs, steering_path, phase, window, metrics, component)

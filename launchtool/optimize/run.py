"""`launchtool optimize`: shape the steering, replay the optimum, write the results."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from launchtool.config.files import LoadedMission, load_mission
from launchtool.errors import InputError
from launchtool.optimize.driver import OptimizationResult, ProgressCallback, optimize
from launchtool.optimize.nlp import TrajectoryNLP, reserve_residual
from launchtool.optimize.reserve import Reserve, held_reserve
from launchtool.optimize.variables import (
    CaseBuilder,
    VariableBinding,
    bind_variables,
    payload_variable,
    steering_document,
)
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.safety import marked_yaml
from launchtool.simulation.problem import Problem, ProblemInfo, compile_mission
from launchtool.simulation.run import Trajectory, fly
from launchtool.simulation.targets import Residual, trajectory_residuals


@dataclass
class OptimizeOutcome:
    """Everything `optimize` produced."""

    result: OptimizationResult
    bindings: list[VariableBinding]
    initial: Trajectory
    final: Trajectory
    residuals: list[Residual]
    converged: bool
    steering_path: Path
    # What steering_path holds, as `simulate --steering` reads it (apply it in memory).
    steering: dict[str, object] = field(default_factory=dict)
    reserve: Reserve | None = None  # objective payload: the margin held (None: margin)

    @property
    def objective(self) -> str:
        """The objective solved: margin or payload."""
        return "margin" if self.reserve is None else "payload"

    @property
    def payload_kg(self) -> float:
        """The payload flown at the result (the mission's under objective margin)."""
        return self.final.info.mission.payload_mass_kg if self.reserve is None else float(
            self.result.x[-1])


def check_optimisable(info_mission, mission_path: Path) -> None:
    """The mission must declare variables and end at insertion on a target."""
    file = str(mission_path)
    if info_mission.optimization is None:
        raise InputError(file, "optimization", "the mission declares no optimisation variables")
    if info_mission.target is None or not info_mission.phases[-1].end.insertion:
        raise InputError(file, "target", "optimize needs a target and a last phase that ends "
                         "at insertion")
    if not any(v.optimize for v in info_mission.optimization.variables):
        raise InputError(file, "optimization.variables", "no variable has optimize: true")


def run_optimize(loaded: LoadedMission | Path, out_dir: Path, model: str = "3dof",
                 progress: ProgressCallback | None = None,
                 prepared: tuple[Problem, ProblemInfo] | None = None,
                 starts: int | None = None,
                 log: Callable[[str], None] | None = None) -> OptimizeOutcome:
    """Optimise a mission's steering and write the initial and optimised steering to
    out_dir.

    ``loaded`` is the mission as loaded (as its files gave it, or changed in memory, such
    as a dispersion set's plan wind), or a mission file, loaded here. ``prepared`` is the
    mission already compiled for ``model``; ``starts`` overrides the mission's
    ``optimization.optimizer.starts``; ``log`` receives one line per further local solve of
    a multi-start.
    """
    mission_path = loaded if isinstance(loaded, Path) else loaded.mission_path
    if prepared is None:
        prepared = compile_mission(load_mission(loaded) if isinstance(loaded, Path) else loaded,
                                   model)
    problem, info = prepared
    mission = info.mission
    check_optimisable(mission, mission_path)
    bindings = bind_variables(mission, problem, info)
    assert mission.optimization is not None
    settings = mission.optimization.optimizer
    reserve = held_reserve(mission, mission_path)
    if reserve is not None:  # objective payload: the payload is the last variable
        bindings.append(payload_variable(mission, problem, info,
                                         scale_kg=settings.margin_scale_kg))
    builder = CaseBuilder(problem, info, bindings)
    initial_x = np.array([b.initial for b in bindings])
    write_text_atomic(out_dir / "initial_steering.yaml",
                      marked_yaml(yaml.safe_dump(steering_document(mission, bindings, initial_x),
                                                 sort_keys=False),
                                  f"optimize {model}, {mission.name}: the initial guess"))
    initial = fly(builder.case(initial_x), info, record=False, model=model)
    nlp = TrajectoryNLP(problem, info, bindings,
                        reserve_kg=None if reserve is None else reserve.kg)
    if starts is not None:
        settings = settings.model_copy(update={"starts": starts})
    result = optimize(nlp, settings, progress, log)
    steering_path = out_dir / "optimized_steering.yaml"
    steering = steering_document(mission, bindings, result.x)
    if reserve is not None:  # the file says what it is the optimum of
        steering = {**steering, "objective": "payload", "reserve_kg": reserve.kg}
    write_text_atomic(steering_path,
                      marked_yaml(yaml.safe_dump(steering, sort_keys=False),
                                  f"optimize {model}, {mission.name}: the optimised steering"))
    # The reported optimum is the flight `simulate --steering` replays: the mission's own
    # step sizing with the optimised values (bindings write what the file's values compile to).
    final = fly(builder.case(result.x), info, record=True, model=model)
    residuals = trajectory_residuals(final)
    if reserve is not None:  # the payload's equality, reported beside the target's
        residuals.append(reserve_residual(final.propellant_margin_kg, reserve.kg))
    converged = (result.success and final.status.cut_off  # the target says if it is an orbit
                 and all(r.satisfied for r in residuals))
    if result.success and final.status == "propellant_depleted" and result.evaluation.margin_kg < 0:
        # A KKT point of the NLP, whose margin continues below zero past an empty tank.
        result.message = (
            f"a local optimum that needs {-result.evaluation.margin_kg:.1f} kg more propellant "
            f"than the final stage holds: other steering does better; search more starts "
            f"(--starts 4, docs/optimization.md) or start closer [{result.message}]")
    return OptimizeOutcome(result, bindings, initial, final, residuals, converged,
                           steering_path, steering, reserve)

"""The upper-stage NLP: re-optimise the steering of the phases after first-stage flight from
the state a flight hands over there (`compare` per model, `dispersions --mode retarget` per
sample)."""

from __future__ import annotations

from launchtool.errors import InputError
from launchtool.optimize.nlp import TrajectoryNLP
from launchtool.optimize.variables import VariableBinding, bind_variables
from launchtool.simulation.problem import Problem, ProblemInfo
from launchtool.simulation.run import Trajectory, handover_at


def first_open_phase(mission) -> int:
    """Index of the first phase after first-stage (closed-loop) flight."""
    closed = [phase.closed_loop for phase in mission.phases]
    if not any(closed) or all(closed):
        raise InputError(None, "phases", "the upper-stage re-optimisation needs closed_loop "
                         "first-stage phases followed by open-loop phases")
    return closed.index(False)


def upper_stage_nlp(problem: Problem, info: ProblemInfo, trajectory: Trajectory, phase: int,
                    current: dict[str, float]) -> tuple[TrajectoryNLP, list[VariableBinding]]:
    """The NLP over the variables of phases from ``phase`` on, flown in ``problem`` (a
    point-mass model) from where ``trajectory`` starts that phase, each variable started
    from ``current`` (by target path; the mission's value where absent)."""
    handover, theta, psi = handover_at(trajectory, phase, problem)
    problem = problem._replace(steering=problem.steering._replace(theta0_rad=theta,
                                                                  psi0_rad=psi))
    bindings = [b for b in bind_variables(info.mission, problem, info, from_current=True)
                if b.kind != "azimuth" and b.phase >= phase]
    if not bindings:
        raise InputError(str(info.mission_path), "optimization.variables",
                         "the upper stage is re-optimised, but no variable steers a phase "
                         "after first-stage flight")
    bindings = [VariableBinding(b.variable, b.binding, current.get(b.binding.path, b.initial))
                for b in bindings]
    return TrajectoryNLP(problem, info, bindings, handover=handover), bindings

"""One point of a performance sweep: the mission re-targeted to a circular orbit of one
altitude and inclination, its payload maximised with the reserve held (objective payload of
``launchtool.optimize``, docs/performance.md).

A point is solved from a warm start, the converged solution of its neighbour (the same
variables by their mission paths, the payload too), else from the mission's own values. Its
convergence is the optimiser's (SLSQP's KKT test) and the replayed flight's: inserted, every
target condition, placard and the reserve within its tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from launchtool.config.files import LoadedMission
from launchtool.config.mission import Mission, OptimizationVariable
from launchtool.errors import InputError
from launchtool.optimize.driver import optimize
from launchtool.optimize.nlp import TrajectoryNLP, reserve_residual
from launchtool.optimize.upper_stage import first_open_phase, upper_stage_nlp
from launchtool.optimize.variables import (
    CaseBuilder,
    VariableBinding,
    bind_variables,
    payload_variable,
)
from launchtool.performance.grid import launch_azimuth_deg
from launchtool.simulation.bindings import AZIMUTH, apply, bind
from launchtool.simulation.problem import Problem, ProblemInfo, compile_mission
from launchtool.simulation.results import Status
from launchtool.simulation.run import fly
from launchtool.simulation.targets import trajectory_residuals

AZIMUTH_SPAN_DEG = 10.0  # the azimuth variable's bounds: this either side of the estimate
AZIMUTH_VARIABLE = "launch_azimuth"


def check_sweepable(mission: Mission, source: str) -> None:
    """A sweep re-targets the altitude of a circular orbit, from a launch site: the mission
    needs a launch site, a target by altitude (not by the orbit's elements) and steering
    variables."""
    target = mission.target
    if mission.launch_site is None:
        raise InputError(source, "launch_site", "performance sweeps launches: the mission "
                         "starts from initial_state")
    if target is None or not mission.phases[-1].end.insertion or target.altitude_m is None:
        raise InputError(source, "target", "performance re-targets a circular orbit's "
                         "altitude: give target.altitude_m and a last phase that ends at "
                         "insertion")
    if target.cutoff() == "energy" or target.inertial_speed_mps is not None:
        raise InputError(source, "target", "performance flies circular orbits (cut off at "
                         "the local circular speed): drop the orbit's size and "
                         "inertial_speed_mps from the target")
    if mission.optimization is None or not any(v.optimize for v in
                                               mission.optimization.variables):
        raise InputError(source, "optimization.variables", "performance optimises the "
                         "steering: the mission declares no variable with optimize: true")


@dataclass(frozen=True)
class Orbit:
    """A point of the grid: a circular orbit."""

    altitude_km: float
    inclination_deg: float  # NaN: the mission's own launch azimuth, the inclination free

    @property
    def held_inclination(self) -> bool:
        """The inclination is a target (else the launch azimuth is the mission's)."""
        return not math.isnan(self.inclination_deg)


@dataclass
class PointSolution:
    """What one point's solve found."""

    converged: bool
    payload_kg: float  # the last point's payload (a result only when converged)
    margin_kg: float  # propellant margin flown at insertion (the reserve when converged)
    optimality: float
    active: list[str]
    iterations: int
    trajectories: int
    message: str
    status: str
    azimuth_deg: float
    inclination_flown_deg: float
    altitude_flown_km: float
    max_dynamic_pressure_Pa: float
    max_q_alpha_Pa_rad: float
    values: dict[str, float] = field(default_factory=dict)  # every variable by mission path


def point_mission(mission: Mission, orbit: Orbit, azimuth_deg: float | None) -> Mission:
    """The mission aimed at ``orbit``: the target's altitude (and inclination), the launch
    azimuth ``azimuth_deg`` (None: the mission's)."""
    assert mission.target is not None and mission.launch_site is not None
    target = mission.target.model_copy(update={
        "altitude_m": orbit.altitude_km * 1e3,
        **({"inclination_deg": orbit.inclination_deg} if orbit.held_inclination else {})})
    site = mission.launch_site
    if azimuth_deg is not None:
        site = site.model_copy(update={"azimuth_deg": azimuth_deg})
    return mission.model_copy(update={"target": target, "launch_site": site})


def estimated_azimuth_deg(loaded: LoadedMission, orbit: Orbit, model: str) -> float:
    """The launch azimuth that reaches the orbit's inclination, estimated before any flight
    (:func:`~launchtool.performance.grid.launch_azimuth_deg` with the mission's Earth)."""
    site = loaded.mission.launch_site
    assert site is not None
    problem, _ = compile_mission(loaded, model)
    earth = problem.earth
    radius = earth.radius_m + orbit.altitude_km * 1e3
    site_speed = earth.rotation_rate_rad_s * (earth.radius_m + site.altitude_m) * math.cos(
        math.radians(site.latitude_deg))
    return launch_azimuth_deg(orbit.inclination_deg, site.latitude_deg,
                              math.sqrt(earth.mu_m3_s2 / radius), site_speed)


AIM_ITERATIONS = 8  # secant steps of the azimuth's aim, at most (a flight each)
AIM_TOLERANCE_DEG = 0.05  # the aim stops this close to the inclination


def aimed(problem: Problem, info: ProblemInfo, bindings: list[VariableBinding],
          inclination_deg: float, model: str) -> list[VariableBinding]:
    """The bindings with the launch azimuth's start (and bounds, AZIMUTH_SPAN_DEG either
    side) moved to where the start's own steering flies to ``inclination_deg``: secant steps
    on the inclination flown. The spherical estimate misses by several degrees (the first
    stage flies the air-relative velocity, the rotating air's), far enough for the NLP to
    stall on a start that dives or runs dry."""
    k = next(j for j, b in enumerate(bindings) if b.kind == "azimuth")
    builder = CaseBuilder(problem, info, bindings)
    x = np.array([b.initial for b in bindings])

    def miss(azimuth: float) -> float:
        x[k] = azimuth
        flown = fly(builder.case(x), info, record=False, model=model)
        return float(flown.insertion()["inclination_deg"]) - inclination_deg

    a0, a1 = x[k], x[k] + 1.0
    m0, m1 = miss(a0), miss(a1)
    for _ in range(AIM_ITERATIONS):
        if not (math.isfinite(m0) and math.isfinite(m1)) or m1 == m0:
            break
        if abs(m1) < AIM_TOLERANCE_DEG:
            break
        step = -m1 * (a1 - a0) / (m1 - m0)
        a0, m0 = a1, m1
        a1 = a1 + float(np.clip(step, -10.0, 10.0))  # a far step is a poor secant's
        m1 = miss(a1)
    best = a1 if math.isfinite(m1) and (not math.isfinite(m0) or abs(m1) <= abs(m0)) else a0
    if not 0.0 < best < 180.0 or not (math.isfinite(m0) or math.isfinite(m1)):
        return bindings
    binding = bindings[k]
    lower = max(binding.variable.lower, best - AZIMUTH_SPAN_DEG) \
        if binding.variable.name != AZIMUTH_VARIABLE else best - AZIMUTH_SPAN_DEG
    upper = min(binding.variable.upper, best + AZIMUTH_SPAN_DEG) \
        if binding.variable.name != AZIMUTH_VARIABLE else best + AZIMUTH_SPAN_DEG
    variable = binding.variable.model_copy(update={"lower": lower, "upper": upper})
    return [*bindings[:k], replace(binding, variable=variable, initial=float(best)),
            *bindings[k + 1:]]


def solve_point(loaded: LoadedMission, model: str, orbit: Orbit, reserve_kg: float,
                warm: PointSolution | None, azimuth_deg: float | None) -> PointSolution:
    """Maximise the payload to ``orbit`` with the margin held at ``reserve_kg``, from
    ``warm`` (a neighbour's solution) or the mission's values; ``azimuth_deg`` is the
    estimated launch azimuth of a held inclination (None: the mission's azimuth, fixed)."""
    mission = point_mission(loaded.mission, orbit, azimuth_deg)
    point = replace(loaded, mission=mission)
    problem, info = compile_mission(point, model)
    bindings = bind_variables(mission, problem, info)
    source = str(loaded.mission_path)
    if orbit.held_inclination and not any(b.kind == "azimuth" for b in bindings):
        assert azimuth_deg is not None
        variable = OptimizationVariable(name=AZIMUTH_VARIABLE, target=AZIMUTH,
                                        lower=azimuth_deg - AZIMUTH_SPAN_DEG,
                                        upper=azimuth_deg + AZIMUTH_SPAN_DEG)
        bindings.append(VariableBinding(variable, bind(mission, problem, info, AZIMUTH,
                                                       source, "launch_site.azimuth_deg"),
                                        azimuth_deg))
    assert mission.optimization is not None
    settings = mission.optimization.optimizer.model_copy(update={"starts": 1})
    bindings.append(payload_variable(mission, problem, info,
                                     scale_kg=settings.margin_scale_kg))
    if warm is not None:
        bindings = [replace(b, initial=float(np.clip(warm.values.get(b.binding.path,
                                                                     b.initial),
                                                     b.variable.lower, b.variable.upper)))
                    for b in bindings]
    if orbit.held_inclination:
        bindings = aimed(problem, info, bindings, orbit.inclination_deg, model)
    nlp = TrajectoryNLP(problem, info, bindings, reserve_kg=reserve_kg)
    result = optimize(nlp, settings)
    iterations = result.iterations
    if not result.success and not result.interrupted and result.evaluation.status.cut_off:
        # Stopped short of the KKT test on a flight (the iteration limit, a line search in
        # noise): once more from there, the step counts frozen at that flight.
        result = optimize(nlp.restarted(result.x), settings)
        iterations += result.iterations
    final = fly(CaseBuilder(problem, info, bindings).case(result.x), info, record=False,
                model=model)
    residuals = trajectory_residuals(final)
    residuals.append(reserve_residual(final.propellant_margin_kg, reserve_kg))
    converged = (result.success and not result.interrupted and final.status == Status.INSERTED
                 and all(r.satisfied for r in residuals))
    insertion = final.insertion()
    values = {b.binding.path: float(x) for b, x in zip(bindings, result.x, strict=True)}
    return PointSolution(
        converged=converged, payload_kg=float(result.x[-1]),
        margin_kg=float(final.propellant_margin_kg), optimality=float(result.optimality),
        active=list(result.active or []), iterations=iterations,
        trajectories=result.trajectories, message=result.message, status=str(final.status),
        azimuth_deg=values.get(AZIMUTH, mission.launch_site.azimuth_deg),
        inclination_flown_deg=float(insertion["inclination_deg"]),
        altitude_flown_km=float(insertion["altitude_m"]) / 1e3,
        max_dynamic_pressure_Pa=float(final.placards.max_dynamic_pressure_Pa),
        max_q_alpha_Pa_rad=float(final.placards.max_q_alpha_Pa_rad), values=values)


def margin_flown_in(loaded: LoadedMission, model: str, orbit: Orbit,
                    solution: PointSolution) -> float:
    """The propellant margin a point's plain-3DOF solution (its steering, launch azimuth and
    payload) keeps when its first stage is flown in ``model`` and its upper stage is
    re-optimised from there, as `compare` does (NaN unless that converges): the reserve
    less it is the paper's margin component. Flown unchanged, the plain optimum's upper
    stage does not reach the orbit behind the pitch loop's lofted first stage."""
    mission = point_mission(loaded.mission, orbit, solution.azimuth_deg)
    point = replace(loaded, mission=mission)
    paths = [path for path in solution.values if path != AZIMUTH]
    values = np.array([solution.values[p] for p in paths])
    source = str(loaded.mission_path)

    def flown_plan(name: str) -> tuple[Problem, ProblemInfo]:
        problem, info = compile_mission(point, name)
        bindings = [bind(mission, problem, info, path, source, path) for path in paths]
        return apply(problem, info, bindings, values), info

    problem, info = flown_plan(model)
    first_stage = fly(problem, info, model=model)
    plain, plain_info = flown_plan("3dof")
    nlp, upper = upper_stage_nlp(plain, plain_info, first_stage, first_open_phase(mission),
                                 solution.values)
    assert mission.optimization is not None
    result = optimize(nlp, mission.optimization.optimizer.model_copy(update={"starts": 1}))
    flown = fly(CaseBuilder(problem, info, upper).case(result.x), info, record=False,
                model=model)
    if not (result.success and flown.status == Status.INSERTED
            and all(r.satisfied for r in trajectory_residuals(flown))):
        return math.nan
    return float(flown.propellant_margin_kg)

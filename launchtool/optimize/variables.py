"""Optimisation variables: each one a binding of a mission path to a record field.

A variable's ``target`` names a mission value (``PHASE.FIELD``, ``PHASE.FIELD[i]`` or
``launch_site.azimuth_deg``, see :mod:`launchtool.simulation.bindings`); applying a vector x
to a case is a few array writes on a copy of the problem.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from launchtool.config.mission import Mission, OptimizationVariable
from launchtool.errors import InputError
from launchtool.simulation.bindings import Binding, apply, bind
from launchtool.simulation.problem import Problem, ProblemInfo

STEERING_KINDS = ("law", "table", "azimuth")


@dataclass(frozen=True)
class VariableBinding:
    """One optimisation variable and where it lives."""

    variable: OptimizationVariable
    binding: Binding
    initial: float

    @property
    def kind(self) -> str:
        """law, table or azimuth."""
        return self.binding.kind

    @property
    def phase(self) -> int:
        """The phase it steers (-1 for the azimuth)."""
        return self.binding.phase


def bind_variables(mission: Mission, problem: Problem, info: ProblemInfo,
                   from_current: bool = False, names: Collection[str] | None = None
                   ) -> list[VariableBinding]:
    """Resolve every variable the mission declares (or those named in ``names``, in the
    mission's order); bad targets are input errors.

    ``from_current`` starts every variable from the value the mission (with any steering
    file applied) holds, ignoring the declared ``initial`` values.
    """
    assert mission.optimization is not None
    file = str(info.mission_path)
    bound = []
    for k, variable in enumerate(mission.optimization.variables):
        if names is not None and variable.name not in names:
            continue
        where = f"optimization.variables[{k}].target"
        binding = bind(mission, problem, info, variable.target, file, where)
        if binding.kind not in STEERING_KINDS:
            raise InputError(file, where, "optimisation variables steer: a steering-law "
                             "field, an attitude-table node or the launch azimuth")
        bound.append(VariableBinding(variable, binding,
                                     _initial(variable, binding.current, file, k,
                                              from_current)))
    return bound


def _initial(variable: OptimizationVariable, current: float, file: str, k: int,
             from_current: bool = False) -> float:
    value = variable.initial if variable.initial is not None and not from_current else current
    if not variable.lower <= value <= variable.upper:
        raise InputError(file, f"optimization.variables[{k}]",
                         f"initial value {value} lies outside [{variable.lower}, "
                         f"{variable.upper}]")
    return float(value)


PAYLOAD_VARIABLE = "payload_mass_kg"


def payload_variable(mission: Mission, problem: Problem, info: ProblemInfo,
                     initial_kg: float | None = None, scale_kg: float = 1000.0
                     ) -> VariableBinding:
    """The payload as a variable of the NLP (objective payload): from ``initial_kg`` (else
    the mission's payload), between zero and the mission's payload plus every element's
    propellant (no heavier payload can be carried), seen by the NLP in ``scale_kg``."""
    start = mission.payload_mass_kg if initial_kg is None else float(initial_kg)
    upper = mission.payload_mass_kg + sum(e.propellant_mass_kg for e in info.vehicle.elements)
    variable = OptimizationVariable(name=PAYLOAD_VARIABLE, target=PAYLOAD_VARIABLE,
                                    lower=0.0, upper=max(upper, start + 1.0), scale=scale_kg)
    binding = bind(mission, problem, info, PAYLOAD_VARIABLE, str(info.mission_path),
                   "payload_mass_kg")
    return VariableBinding(variable, binding, start)


class CaseBuilder:
    """Writes vectors of variable values (physical units) into per-case problems."""

    def __init__(self, problem: Problem, info: ProblemInfo, bindings: list[VariableBinding]):
        self.problem = problem
        self.info = info
        self.bindings = [b.binding for b in bindings]

    def case(self, x: np.ndarray) -> Problem:
        """The problem with the variables at ``x``."""
        return apply(self.problem, self.info, self.bindings, x)

    def cases(self, xs: np.ndarray) -> list[Problem]:
        """One problem per row of ``xs``."""
        return [self.case(x) for x in xs]


def steering_document(mission: Mission, bindings: list[VariableBinding], x: np.ndarray
                      ) -> dict[str, object]:
    """The optimised values in the form `simulate --steering` reads."""
    phases: dict[str, dict[str, object]] = {}
    document: dict[str, object] = {"mission": mission.name}
    by_name = {p.name: p for p in mission.phases}
    for bound, value in zip(bindings, x, strict=True):
        binding = bound.binding
        if binding.kind == "azimuth":
            document["launch_azimuth_deg"] = float(value)
            continue
        if binding.kind == "payload":
            document["payload_mass_kg"] = float(value)
            continue
        entry = phases.setdefault(binding.phase_name, {})
        if binding.kind == "table":
            field = binding.field.split("[")[0]
            index = int(binding.field.split("[")[1].rstrip("]"))
            if field not in entry:
                entry[field] = list(getattr(by_name[binding.phase_name].steering, field))
            entry[field][index] = float(value)  # type: ignore[index]
        else:
            entry[binding.field] = float(value)
    document["phases"] = phases
    return document

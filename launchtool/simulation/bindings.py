"""Bindings: a path in the mission file -> a field of a record of the compiled problem.

A binding is resolved once (and checked against the mission); applying a value is then a
copy of the one array it lives in and a write, with no YAML round trip and no
re-compilation. The optimiser's variables and the dispersions' draws both go through here.

Paths:

- ``PHASE.FIELD`` of a phase's steering law (``pitch_over.rate_deg_s``), and
  ``PHASE.pitch_deg[i]`` / ``PHASE.yaw_deg[i]`` of an attitude table;
- ``launch_site.azimuth_deg``;
- ``payload_mass_kg``;
- ``elements.NAME.FIELD`` of a vehicle element: ``dry_mass_kg``, ``propellant_mass_kg``, and
  the multipliers ``thrust_scale`` and ``flow_scale`` of its thrust and mass flow.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from launchtool.config.mission import Mission
from launchtool.errors import InputError
from launchtool.guidance.steering import SP_A, SP_B, SP_YAW, SP_YAW_GIVEN, ST_PITCH, ST_YAW
from launchtool.simulation.problem import Problem, ProblemInfo
from launchtool.simulation.records import launch_frame
from launchtool.vehicle.propulsion import (
    CURVE_MDOT,
    CURVE_THRUST,
    EL_DRY,
    EL_KIND,
    EL_MDOT,
    EL_PROP0,
    EL_TAB_COUNT,
    EL_TAB_START,
    EL_THRUST_VAC,
    KIND_SOLID,
)

PHASE_PATH = re.compile(r"^(?P<phase>[^.\[\]]+)\.(?P<field>[A-Za-z_0-9]+)(\[(?P<index>\d+)\])?$")
ELEMENT_PATH = re.compile(r"^elements\.(?P<element>[^.]+)\.(?P<field>[A-Za-z_]+)$")
AZIMUTH = "launch_site.azimuth_deg"
PAYLOAD = "payload_mass_kg"
DEG = math.pi / 180

# (law, field) -> (column of Steering.parameters, factor to SI, sets the yaw-given flag)
LAW_FIELDS: dict[tuple[str, str], tuple[int, float, bool]] = {
    ("pitch_over", "rate_deg_s"): (SP_A, DEG, False),
    ("pitch_over", "ramp_coefficient"): (SP_B, 1.0, False),
    ("pitch_rate", "rate_deg_s"): (SP_A, DEG, False),
    ("pitch_rate", "yaw_rate_deg_s"): (SP_B, DEG, False),
    ("pitch_rate", "yaw_deg"): (SP_YAW, DEG, True),
    ("linear_tangent", "tan_pitch_start"): (SP_A, 1.0, False),
    ("linear_tangent", "tan_pitch_rate_per_s"): (SP_B, 1.0, False),
    ("linear_tangent", "yaw_deg"): (SP_YAW, DEG, True),
}
TABLE_FIELDS = ("pitch_deg", "yaw_deg")
ELEMENT_FIELDS = ("dry_mass_kg", "propellant_mass_kg", "thrust_scale", "flow_scale")


@dataclass(frozen=True)
class Binding:
    """Where one mission value lives in the records."""

    path: str
    kind: str  # law, table, azimuth, payload, element
    phase: int  # phase index (law, table), element index (element), -1 otherwise
    index: int  # column (law), node (table) or field position (element)
    factor: float  # file unit -> SI
    current: float  # the value the mission holds, in the file's unit
    phase_name: str = ""
    field: str = ""


def bind(mission: Mission, problem: Problem, info: ProblemInfo, path: str, file: str,
         where: str) -> Binding:
    """Resolve a mission path; an unknown or unsupported path is an input error at
    ``where`` of ``file``."""
    if path == AZIMUTH:
        if mission.launch_site is None:
            raise InputError(file, where, "the mission has no launch_site")
        return Binding(path, "azimuth", -1, -1, DEG, mission.launch_site.azimuth_deg,
                       "launch_site", "azimuth_deg")
    if path == PAYLOAD:
        return Binding(path, "payload", -1, -1, 1.0, mission.payload_mass_kg)
    element = ELEMENT_PATH.match(path)
    if element is not None:
        name, field = element["element"], element["field"]
        if name not in info.element_names:
            raise InputError(file, where, f"{name!r} is not an element of the vehicle")
        if field not in ELEMENT_FIELDS:
            raise InputError(file, where, f"element fields are {list(ELEMENT_FIELDS)}")
        e = info.element_names.index(name)
        vehicle_element = info.vehicle.elements[e]
        current = getattr(vehicle_element, field, 1.0)
        return Binding(path, "element", e, ELEMENT_FIELDS.index(field), 1.0, float(current),
                       name, field)
    match = PHASE_PATH.match(path)
    names = info.phase_names
    if match is None or match["phase"] not in names:
        raise InputError(file, where, f"{path!r} is not PHASE.FIELD of a phase of this "
                         f"mission, {AZIMUTH}, {PAYLOAD} or elements.NAME.FIELD")
    p = names.index(match["phase"])
    law = mission.phases[p].steering
    field = match["field"]
    if law.law == "attitude_table" and field in TABLE_FIELDS:
        values = getattr(law, field)
        index = match["index"]
        if index is None or values is None or int(index) >= len(values):
            raise InputError(file, where, f"{field} needs an index below "
                             f"{len(values or [])}, e.g. {field}[0]")
        node = int(problem.steering.table_start[p]) + int(index)
        return Binding(path, "table", p, node, DEG, float(values[int(index)]),
                       match["phase"], f"{field}[{index}]")
    if (law.law, field) not in LAW_FIELDS or match["index"] is not None:
        allowed = sorted(f for (lw, f) in LAW_FIELDS if lw == law.law)
        if law.law == "attitude_table":
            allowed = ["pitch_deg[i]", "yaw_deg[i]"]
        raise InputError(file, where, f"phase {match['phase']!r} flies law {law.law!r}, "
                         f"whose optimisable fields are {allowed or 'none'}")
    column, factor, _ = LAW_FIELDS[(law.law, field)]
    current = getattr(law, field)
    return Binding(path, "law", p, column, factor, 0.0 if current is None else float(current),
                   match["phase"], field)


def apply(problem: Problem, info: ProblemInfo, bindings: list[Binding],
          values: np.ndarray) -> Problem:
    """A copy of ``problem`` with each binding set to its value (in the file's units); the
    arrays no binding touches are shared with ``problem``."""
    steering = problem.steering
    parameters = table = frame = None
    propulsion = problem.propulsion
    elements = inert = curves = None
    y0 = None
    for binding, value in zip(bindings, values, strict=True):
        si = float(value) * binding.factor
        if binding.kind == "law":
            parameters = steering.parameters.copy() if parameters is None else parameters
            parameters[binding.phase, binding.index] = si
            if LAW_FIELDS[(info.mission.phases[binding.phase].steering.law,
                           binding.field)][2]:
                parameters[binding.phase, SP_YAW_GIVEN] = 1.0
        elif binding.kind == "table":
            table = steering.table.copy() if table is None else table
            row = ST_PITCH if binding.field.startswith("pitch") else ST_YAW
            table[row, binding.index] = si
        elif binding.kind == "azimuth":
            site = info.mission.launch_site
            assert site is not None
            frame = launch_frame(site.latitude_deg, site.longitude_deg, si)
        elif binding.kind == "payload":
            inert = propulsion.inert_mass_kg.copy() if inert is None else inert
            inert += si - info.mission.payload_mass_kg
        else:
            elements = propulsion.elements.copy() if elements is None else elements
            e = binding.phase
            field = ELEMENT_FIELDS[binding.index]
            if field == "dry_mass_kg":
                inert = propulsion.inert_mass_kg.copy() if inert is None else inert
                inert[propulsion.attached[:, e]] += si - elements[e, EL_DRY]
                elements[e, EL_DRY] = si
            elif field == "propellant_mass_kg":
                y0 = problem.initial_state.copy() if y0 is None else y0
                if elements[e, EL_KIND] == KIND_SOLID:
                    # A solid's curve burns exactly its load: the flow scales with it (the
                    # burn time and thrust stay, as for a grain of the same shape).
                    curves = propulsion.curves.copy() if curves is None else curves
                    start = int(elements[e, EL_TAB_START])
                    columns = slice(start, start + int(elements[e, EL_TAB_COUNT]))
                    curves[CURVE_MDOT, columns] *= si / elements[e, EL_PROP0]
                elements[e, EL_PROP0] = si
                y0[problem.layout.propellant + e] = si
            elif elements[e, EL_KIND] == KIND_SOLID:
                curves = propulsion.curves.copy() if curves is None else curves
                start = int(elements[e, EL_TAB_START])
                columns = slice(start, start + int(elements[e, EL_TAB_COUNT]))
                row = CURVE_THRUST if field == "thrust_scale" else CURVE_MDOT
                original = problem.propulsion.curves[row, columns]
                curves[row, columns] = original * si
            else:
                column = EL_THRUST_VAC if field == "thrust_scale" else EL_MDOT
                elements[e, column] = problem.propulsion.elements[e, column] * si
    if parameters is not None or table is not None or frame is not None:
        steering = steering._replace(
            parameters=steering.parameters if parameters is None else parameters,
            table=steering.table if table is None else table,
            frame=steering.frame if frame is None else frame)
    if elements is not None or inert is not None or curves is not None:
        propulsion = propulsion._replace(
            elements=propulsion.elements if elements is None else elements,
            inert_mass_kg=propulsion.inert_mass_kg if inert is None else inert,
            curves=propulsion.curves if curves is None else curves)
    return problem._replace(steering=steering, propulsion=propulsion,
                            initial_state=problem.initial_state if y0 is None else y0)

"""Shared pieces of the file schemas: the strict base model and the resource limits.

Every numeric field has a finite bound. The bounds are far outside any launch vehicle (so
they never get in the way of a real case) but small enough that the products and squares
the simulation forms from a few of them stay far from the float range (1.8e308): a payload
of 1e308 kg used to overflow in the lift-off check, a ``max_time_s`` of 1e9 s to ask for a
record of two billion rows. They are stated in the Field (so in the JSON Schema) and
reported as ``FIELD: Input should be less than or equal to LIMIT``.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

# Physical magnitudes, SI. Masses, forces and areas "of the order of 1e9": the heaviest
# vehicle flown is 3e6 kg with 3.5e7 N of thrust and 1e2 m2 of reference area.
MAX_MASS_KG = 1e9
MAX_FORCE_N = 1e9
MAX_AREA_M2 = 1e9
MAX_LENGTH_M = 1e9  # altitudes, radii, lengths: 2.6 times the Moon's distance
MAX_SPEED_MPS = 1e5  # nine times Earth's escape speed; winds and velocities
MAX_TIME_S = 1e7  # 116 days: any mission or phase time
MAX_FLOW_KG_S = 1e9
MAX_ISP_S = 1e10  # the test vehicles use 1e9 s for "burns no propellant"
MAX_INERTIA_KG_M2 = 1e15
MAX_COEFFICIENT = 1e6  # dimensionless coefficients, gains, transfer-function coefficients
MAX_ANGLE_DEG = 360.0  # angles of attitude tables and initial attitudes
MAX_RATE_DEG_S = 1e4  # body rates and actuator rate limits
MAX_SEED = 2**63 - 1  # seeds are stored as int64 (numpy, HDF5)

# Sizes. The record holds max_time_s / step_s rows (plus every phase's explicit steps) of
# about 420 bytes each in the 3DOF, so 2e6 rows are some 0.8 GB.
MAX_RECORD_STEPS = 2_000_000
MAX_PHASES = 1000
MAX_ELEMENTS = 64  # each propulsion element is one more state in every recorded row
MAX_BLOCK_COEFFICIENTS = 11  # transfer functions up to order 10

Length = Annotated[float, Field(ge=-MAX_LENGTH_M, le=MAX_LENGTH_M)]
Coefficient = Annotated[float, Field(ge=-MAX_COEFFICIENT, le=MAX_COEFFICIENT)]
Angle = Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]
TimeOfFlight = Annotated[float, Field(ge=0, le=MAX_TIME_S)]
Mass = Annotated[float, Field(ge=0, le=MAX_MASS_KG)]
Force = Annotated[float, Field(ge=0, le=MAX_FORCE_N)]
Flow = Annotated[float, Field(ge=0, le=MAX_FLOW_KG_S)]
Inertia = Annotated[float, Field(le=MAX_INERTIA_KG_M2)]  # positivity: the table's validator
Rate = Annotated[float, Field(ge=-MAX_RATE_DEG_S, le=MAX_RATE_DEG_S)]
Speed = Annotated[float, Field(ge=-MAX_SPEED_MPS, le=MAX_SPEED_MPS)]


def _whole_float_as_int(value: Any) -> Any:
    # YAML reads 1e4 as a float: a whole float is the count it writes; 60.5, true and "60"
    # go on to the strict int check and are refused.
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


WHOLE_FLOAT = BeforeValidator(_whole_float_as_int)
Whole = Annotated[int, WHOLE_FLOAT]  # counts and seeds
# An optional count takes its bounds inside (Annotated[int, Field(...), WHOLE_FLOAT] | None):
# bounds on the field of "Whole | None" would not reach the JSON Schema's minimum/maximum.


class Strict(BaseModel):
    """Base for every file model: unknown keys, NaN/inf, and booleans or strings where a
    number is expected are errors.

    pydantic's strict mode: ``yes`` is not 1.0 and ``"12e3"`` (quoted) is not 12000; an int
    is accepted for a float. Tuple fields need ``Field(strict=False)`` (YAML gives lists;
    their items stay strict).
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)


class FieldValueError(ValueError):
    """A model validator's error about one field below the model: ``location`` is appended
    to the model's place in the error path (pydantic alone would name only the model)."""

    def __init__(self, location: tuple[str | int, ...], message: str) -> None:
        super().__init__(message)
        self.location = location

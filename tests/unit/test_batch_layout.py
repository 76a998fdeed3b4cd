"""The threaded batch's inputs and outputs: cases sent as one problem and stacked arrays,
built into the same typed list as cases appended from Python, flown bit for bit as single
flights; and the batch's status read in one vectorised pass, code for code as a single
flight's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from launchtool.environment.earth import compile_earth
from launchtool.optimize.variables import CaseBuilder, bind_variables
from launchtool.simulation import propagator
from launchtool.simulation.batch import (
    FieldPath,
    propagate_cases,
    typed_cases,
    varying_arrays,
)
from launchtool.simulation.bindings import apply, bind
from launchtool.simulation.records import wind_record
from launchtool.simulation.results import STATUS_NAMES, Status, cutoff_code, cutoff_codes
from launchtool.simulation.run import fly, prepare
from tests.conftest import MISSIONS

HEAVY = MISSIONS / "heavy_185km.yaml"
MU = 3.986004418e14
RADIUS_M = 6378137.0


def _steered_cases(count: int, spread: float = 0.01):
    """Cases of the sample mission with every optimisation variable and the payload
    dispersed (steering parameters, the attitude table if bound, the azimuth's frame, the
    inert masses): what the optimiser's batches look like."""
    problem, info, _ = prepare(HEAVY)
    bindings = bind_variables(info.mission, problem, info)
    x0 = np.array([b.initial for b in bindings])
    rng = np.random.default_rng(3)
    xs = x0 * (1.0 + spread * rng.standard_normal((count, x0.size)))
    cases = CaseBuilder(problem, info, bindings).cases(xs)
    payload = bind(info.mission, problem, info, "payload_mass_kg", "test", "payload")
    masses = info.mission.payload_mass_kg + 500.0 * rng.standard_normal(count)
    cases = [apply(case, info, [payload], np.array([m])) for case, m in zip(cases, masses,
                                                                              strict=True)]
    return problem, info, cases


def test_cases_that_differ_in_arrays_travel_as_stacks() -> None:
    problem, info, cases = _steered_cases(5)
    varying = varying_arrays(cases)
    assert varying is not None
    fields = {(problem._fields[p.record],
               problem[p.record]._fields[p.field] if p.field >= 0 else None)
              for p in varying.paths}
    assert ("steering", "parameters") in fields
    assert ("propulsion", "inert_mass_kg") in fields
    for path, stack in zip(varying.paths, varying.stacks, strict=True):
        for k, case in enumerate(cases):
            leaf = case[path.record] if path.field < 0 else case[path.record][path.field]
            assert np.array_equal(stack[k], leaf)
    # The typed list built from the stacks holds the cases themselves, field by field.
    typed = typed_cases(cases)
    assert len(typed) == len(cases)
    for built, case in zip(typed, cases, strict=True):
        for record, (a, b) in enumerate(zip(built, case, strict=True)):
            if isinstance(b, tuple):
                for x, y in zip(a, b, strict=True):
                    assert np.array_equal(x, y), problem._fields[record]
            else:
                assert np.array_equal(a, b), problem._fields[record]
    # A problem's own array field (the initial state) is a path of the problem itself.
    moved = [case._replace(initial_state=case.initial_state + 1.0) for case in cases[:2]]
    assert FieldPath(problem._fields.index("initial_state"), -1) in varying_arrays(
        moved).paths


def test_cases_with_records_of_other_shapes_are_appended_one_by_one() -> None:
    """Winds of different lengths cannot be stacked; the same problem twice has nothing
    to stack."""
    from launchtool.config.wind import WindProfile

    problem, _, _ = prepare(HEAVY)
    shear = wind_record(WindProfile("shear", np.array([0.0, 5e3, 12e3]),
                                    np.array([0.0, 10.0, 40.0]), np.array([0.0, -5.0, 20.0])))
    assert varying_arrays([problem, problem._replace(wind=shear)]) is None
    assert varying_arrays([problem, problem]).paths == ()
    assert len(typed_cases([problem, problem._replace(wind=shear)])) == 2


def test_a_stacked_threaded_batch_flies_bit_for_bit_as_single_flights() -> None:
    _, info, cases = _steered_cases(70, spread=0.03)
    assert varying_arrays(cases) is not None
    singles = [fly(case, info, record=False) for case in cases]
    batch = propagate_cases(cases, threads=True)
    serial = propagate_cases(cases, threads=False)
    for k, single in enumerate(singles):
        assert batch.status(k) == single.status == serial.status(k)
        assert batch.time_s[k] == single.time_s
        assert np.array_equal(batch.state[k], single.state)
        assert np.array_equal(batch.state[k], serial.state[k])
        assert batch.placards(k) == single.placards
        assert np.array_equal(batch.steps[k], [r.steps for r in single.phases])
    assert np.array_equal(batch.summary, serial.summary)
    assert np.array_equal(batch.phase_ps, serial.phase_ps)
    assert np.array_equal(batch.events, serial.events, equal_nan=True)
    # The spread reaches more than one end (the vectorised status has work to do).
    assert len({s.status for s in singles}) > 1


def _horizontal(speed_mps: float, up_mps: float = 0.0) -> np.ndarray:
    return np.array([RADIUS_M + 185e3, 0.0, 0.0, up_mps, speed_mps, 0.0, 1234.0])


def test_the_vectorised_status_is_the_single_flights_code_for_code() -> None:
    """Every kernel code at states short of orbit, in orbit, on the edge, escaping, falling
    back and not finite; with one Earth and with an Earth a flight."""
    earth = compile_earth(MU, 0.0, RADIUS_M, RADIUS_M, 0.0, 0.0, False)
    circular = math.sqrt(MU / (RADIUS_M + 185e3))
    r = RADIUS_M + 185e3
    edge = math.sqrt(2.0 * MU * RADIUS_M / (r * (r + RADIUS_M)))
    states = [_horizontal(0.985 * circular), _horizontal(circular),
              _horizontal(edge * (1 + 1e-6)), _horizontal(edge * (1 - 1e-6)),
              _horizontal(0.0, 1.5 * circular), _horizontal(0.0, -1.5 * circular),
              _horizontal(np.nan), _horizontal(np.inf), _horizontal(1e200, 1e200)]
    rng = np.random.default_rng(1)
    for _ in range(200):
        state = _horizontal(circular * rng.uniform(0.9, 1.5), circular * rng.normal(0, 0.05))
        state[:3] *= rng.uniform(0.98, 1.1)
        states.append(state)
    kernel_codes = sorted({Status[name.upper()].code for name in STATUS_NAMES
                           if Status[name.upper()].code <= propagator.STATUS_TUMBLING})
    codes = np.array([kernel_codes[k % len(kernel_codes)] for k in range(len(states))])
    codes[:len(states) // 2] = propagator.STATUS_INSERTED
    states = np.array(states)
    with np.errstate(all="ignore"):
        expected = [cutoff_code(int(c), s, earth) for c, s in zip(codes, states, strict=True)]
    got = cutoff_codes(codes, states, MU, RADIUS_M)
    assert got.tolist() == expected
    assert Status.SUBORBITAL.code in expected and propagator.STATUS_INSERTED in expected
    # Per-flight Earths: a smaller Earth turns some suborbital ends into insertions.
    radius = np.where(np.arange(len(states)) % 2 == 0, RADIUS_M, 0.9 * RADIUS_M)
    small = compile_earth(MU, 0.0, 0.9 * RADIUS_M, 0.9 * RADIUS_M, 0.0, 0.0, False)
    with np.errstate(all="ignore"):
        expected = [cutoff_code(int(c), s, earth if k % 2 == 0 else small)
                    for k, (c, s) in enumerate(zip(codes, states, strict=True))]
    assert cutoff_codes(codes, states, np.full(len(states), MU), radius).tolist() == expected


@pytest.mark.parametrize("code", [propagator.STATUS_IMPACT, propagator.STATUS_DEPLETED])
def test_no_insertion_keeps_the_kernels_codes(code: int) -> None:
    states = np.array([_horizontal(1000.0), _horizontal(7000.0)])
    assert cutoff_codes(np.array([code, code]), states, MU, RADIUS_M).tolist() == [code, code]

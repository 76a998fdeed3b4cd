"""The derivative's shortcuts give the values of the long way, bit for bit: the yaw's
cosine and sine kept between evaluations, the brackets walked from the last one in the
short tables (aerodynamics, mass properties, gain schedule), and the command's axis left
out where a closed loop does not read it (but never from what is recorded)."""

from __future__ import annotations

import numpy as np
from numba import njit

from launchtool.guidance.enhanced import scheduled_coefficients, scheduled_gains
from launchtool.guidance.steering import axis_from_angles, yaw_trig
from launchtool.numerics import bracket
from launchtool.simulation.run import fly, prepare
from launchtool.vehicle.aerodynamics import AE_COUNT, AE_START, aero_bracket
from launchtool.vehicle.mass_properties import MP_IYY, MP_XCG, cg_and_pitch_inertia
from tests.conftest import MISSIONS

HEAVY = MISSIONS / "heavy_185km.yaml"


@njit
def _yaw_pairs(yaws: np.ndarray, memory: np.ndarray) -> np.ndarray:
    out = np.zeros((yaws.shape[0], 2))
    for i in range(yaws.shape[0]):
        out[i, 0], out[i, 1] = yaw_trig(yaws[i], memory)
    return out


def test_the_kept_yaw_trig_is_the_yaws_own() -> None:
    """Held, changing and zero yaws, from a zeroed memory (which holds no pair: a yaw of 0
    must not read (0, 0) from it)."""
    yaws = np.array([0.0, 0.0, 1.2, 1.2, 1.2, -0.4, 0.0, 3.0, 3.0])
    pairs = _yaw_pairs(yaws, np.zeros(3))
    assert np.array_equal(pairs[:, 0], np.cos(yaws))
    assert np.array_equal(pairs[:, 1], np.sin(yaws))


@njit
def _aero_walk(aero, sets: np.ndarray, machs: np.ndarray, memory: np.ndarray) -> np.ndarray:
    out = np.zeros((machs.shape[0], 3))
    for i in range(machs.shape[0]):
        lo, hi, w = aero_bracket(aero, sets[i], machs[i], memory, 0)
        out[i, 0], out[i, 1], out[i, 2] = lo, hi, w
    return out


@njit
def _aero_bisect(aero, sets: np.ndarray, machs: np.ndarray) -> np.ndarray:
    out = np.zeros((machs.shape[0], 3))
    for i in range(machs.shape[0]):
        start = int(aero.sets[sets[i], AE_START])
        lo, hi, w = bracket(machs[i], aero.curves, start, int(aero.sets[sets[i], AE_COUNT]))
        out[i, 0], out[i, 1], out[i, 2] = lo, hi, w
    return out


def test_walked_aero_brackets_are_the_bisections() -> None:
    """Mach up and down, jumps, NaN and beyond both ends, across the sets' windows."""
    problem, _, _ = prepare(HEAVY, model="enhanced")
    aero = problem.aero
    n_sets = aero.sets.shape[0]
    rng = np.random.default_rng(2)
    machs = np.concatenate([np.linspace(-1.0, 30.0, 400), np.linspace(30.0, 0.0, 300),
                            rng.uniform(0.0, 12.0, 300), [np.nan, 0.0, 1e9]])
    sets = np.repeat(np.arange(n_sets), len(machs) // n_sets + 1)[:len(machs)]
    rng.shuffle(sets[700:])
    walked = _aero_walk(aero, sets, machs, np.zeros(3))
    assert np.array_equal(walked, _aero_bisect(aero, sets, machs), equal_nan=True)


@njit
def _mass_and_gains(problem, propellant: np.ndarray, times: np.ndarray, near: bool
                    ) -> np.ndarray:
    memory = np.zeros(3)
    loop = problem.pitch_loop
    out = np.zeros((propellant.shape[0], 6))
    for i in range(propellant.shape[0]):
        if near:
            out[i, 0], out[i, 1] = cg_and_pitch_inertia(problem.mass_properties, propellant[i],
                                                        memory, 1)
            out[i, 2:] = scheduled_gains(loop, times[i], memory, 2)
        else:
            table = problem.mass_properties.table
            lo, hi, w = bracket(propellant[i], table, 0, table.shape[1])
            out[i, 0] = table[MP_XCG, lo] + w * (table[MP_XCG, hi] - table[MP_XCG, lo])
            out[i, 1] = table[MP_IYY, lo] + w * (table[MP_IYY, hi] - table[MP_IYY, lo])
            g1, g2, g3, g4 = scheduled_coefficients(loop, times[i])
            out[i, 2:] = g1 * loop.h1, g2 * loop.h2, g3 * loop.h3, g4 * loop.h4
    return out


def test_walked_mass_and_gain_lookups_are_the_bisections() -> None:
    problem, _, _ = prepare(HEAVY, model="enhanced")
    table = problem.mass_properties.table
    full = float(table[0, -1])
    propellant = np.concatenate([np.linspace(full * 1.1, -1.0, 500),
                                 np.random.default_rng(0).uniform(0.0, full, 200)])
    times = np.concatenate([np.linspace(-5.0, 200.0, 500),
                            np.random.default_rng(1).uniform(0.0, 150.0, 200)])
    walked = _mass_and_gains(problem, propellant, times, True)
    assert np.array_equal(walked, _mass_and_gains(problem, propellant, times, False))


def test_a_closed_loop_records_the_command_it_would_fly() -> None:
    """The enhanced 3DOF's unrecorded evaluations leave the command's axis out; every
    recorded row still holds the axis of the recorded command angles (a stale axis from an
    earlier evaluation would not be), and the unrecorded flight ends bit for bit where the
    recorded one does."""
    problem, info, _ = prepare(HEAVY, model="enhanced")
    recorded = fly(problem, info, model="enhanced")
    alone = fly(problem, info, record=False, model="enhanced")
    assert np.array_equal(recorded.state, alone.state) and recorded.time_s == alone.time_s
    h = recorded.history
    expected = np.zeros((len(h["time"]), 3))
    for row, (theta, psi) in enumerate(zip(h["pitch_attitude_command"], h["yaw_attitude"],
                                           strict=True)):
        axis_from_angles(theta, psi, problem.steering.frame, expected[row])
    np.testing.assert_allclose(h["thrust_direction_command"], expected, atol=1e-9)

"""The compiled core's structure: records, per-case
batches and bindings (the import layering: tests/unit/test_layering.py).

Each test states a property that a regression would break: a state offset written as a
literal, the private numba option silently ignored, a batch case that differs from its
single flight, a binding that writes something other than what the file compiles to.

(The reference-count-free hot path: tests/validation/test_compiled_hot_path.py.)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from numba import njit

from launchtool.config.wind import WindProfile
from launchtool.dynamics import channels
from launchtool.numerics import HOT_OPTIONS, HotDispatcher, cold, hot
from launchtool.optimize.variables import CaseBuilder, bind_variables, steering_document
from launchtool.simulation import propagator
from launchtool.simulation.batch import propagate_cases
from launchtool.simulation.bindings import apply, bind
from launchtool.simulation.phases import END_HEATING_BELOW
from launchtool.simulation.records import wind_record
from launchtool.simulation.run import Q_ALPHA, fly, prepare
from tests.conftest import MISSIONS, REPO

PACKAGE = REPO / "launchtool"
HEAVY = MISSIONS / "heavy_185km.yaml"


def test_no_state_offsets_outside_the_layout() -> None:
    """Offsets into the state vector come from StateLayout, not from literals."""
    for source in PACKAGE.rglob("*.py"):
        if source.name == "state.py":
            continue
        text = source.read_text(encoding="utf-8")
        for pattern in ("[6 + ", "[8 + ", "(6 + ", "q0 + 4", "q0 + 11"):
            assert pattern not in text, f"{source}: {pattern}"


def test_one_channel_table_drives_history_and_units() -> None:
    from launchtool.outputs.hdf5 import UNITS

    assert set(UNITS) == {c.name for c in channels.CHANNELS}
    problem, info, _ = prepare(HEAVY, model="enhanced")
    history = fly(problem, info, model="enhanced").history
    assert set(history) == {c.name for c in channels.recorded_channels("enhanced")}
    # The kernels write each quantity where the table says: derived channels agree with
    # what follows from the state and from other channels.
    speed = np.linalg.norm(history["velocity_eci"], axis=1)
    np.testing.assert_allclose(history["inertial_speed"], speed, rtol=1e-12)
    np.testing.assert_allclose(history["q_alpha"],
                               history["dynamic_pressure"] * history["alpha_total"], rtol=1e-12)
    ned = np.linalg.norm(history["velocity_ned"], axis=1)
    np.testing.assert_allclose(history["speed_relative"], ned, rtol=1e-9)


def test_batch_cases_differ_in_any_field_and_match_single_flights() -> None:
    """Cases with different winds (of different lengths), payloads and steering fly in one
    batch, serial or threaded, with the same numbers as each case flown alone."""
    problem, info, _ = prepare(HEAVY)
    mission = info.mission
    calm = wind_record(WindProfile.calm())
    shear = wind_record(WindProfile("shear", np.array([0.0, 5e3, 12e3, 20e3]),
                                    np.array([0.0, 10.0, 40.0, 5.0]),
                                    np.array([0.0, -5.0, 20.0, 0.0])))
    payload = bind(mission, problem, info, "payload_mass_kg", "test", "payload")
    rate = bind(mission, problem, info, "pitch_over.rate_deg_s", "test", "rate")
    cases = [problem, problem._replace(wind=calm), problem._replace(wind=shear),
             apply(problem, info, [payload], np.array([mission.payload_mass_kg + 800.0])),
             apply(problem, info, [rate], np.array([3.2]))]
    singles = [fly(case, info, record=False) for case in cases]
    for threads in (False, True):
        batch = propagate_cases(cases, threads=threads)
        for k, single in enumerate(singles):
            # The batch calls the same propagator from compiled code: equal to the last
            # digits (bit for bit here; LLVM may contract differently after inlining).
            assert batch.status(k) == single.status
            assert batch.time_s[k] == pytest.approx(single.time_s, rel=1e-12)
            np.testing.assert_allclose(batch.state[k], single.state, rtol=1e-12, atol=1e-9)
            # The typed records read the same from a batch as from a single flight.
            placards, alone = batch.placards(k), single.placards
            assert placards.max_q_alpha_Pa_rad == pytest.approx(alone.max_q_alpha_Pa_rad,
                                                                rel=1e-12)
            assert placards.time_max_dynamic_pressure_s == pytest.approx(
                alone.time_max_dynamic_pressure_s, rel=1e-12)
            phases = batch.phases(k, info.phase_names)
            assert [(r.name, r.flown, r.steps) for r in phases] == [
                (r.name, r.flown, r.steps) for r in single.phases]
            np.testing.assert_allclose([r.heating_at_start_W_m2 for r in phases],
                                       [r.heating_at_start_W_m2 for r in single.phases],
                                       rtol=1e-12)
    ends = [(s.status, s.time_s, float(s.state[0])) for s in singles]
    assert len(set(ends)) == len(ends)  # every field change mattered
    margins = [s.propellant_margin_kg for s in singles]
    # 800 kg more payload costs propellant margin, of the order of the payload itself.
    assert 200.0 < margins[0] - margins[3] < 5000.0


def test_bindings_write_what_the_steering_file_compiles_to(tmp_path: Path) -> None:
    """Applying x through the bindings and compiling the steering file that x writes give
    the same flight, bit for bit (optimize reports the first, simulate replays the second)."""
    problem, info, _ = prepare(HEAVY)
    bindings = bind_variables(info.mission, problem, info)
    x = np.array([b.initial for b in bindings]) * 1.07 + 0.013
    in_memory = fly(CaseBuilder(problem, info, bindings).case(x), info, record=False)
    steering = tmp_path / "steering.yaml"
    steering.write_text(yaml.safe_dump(steering_document(info.mission, bindings, x)))
    replayed = fly(*prepare(HEAVY, steering)[:2], record=False)
    assert in_memory.status == replayed.status
    assert in_memory.time_s == replayed.time_s
    assert np.array_equal(in_memory.state, replayed.state)


def test_event_phases_cost_one_flight_plus_bracketing() -> None:
    """The insertion burn (60 equal steps after a march at 4 max_duration / 60) is flown once:
    the trajectory's evaluations are four per step of every phase plus the march, the
    in-step root and the landing, not the repeated phase integrations of a secant search."""
    problem, info, _ = prepare(HEAVY)
    trajectory = fly(problem, info, record=False)
    flown = sum(record.steps for record in trajectory.phases)
    march = 0
    for p, kind in enumerate(problem.phases.end_kind):
        if kind >= END_HEATING_BELOW:  # state-event phases
            length = trajectory.phases[p].duration_s
            coarse = 4 * problem.integration.step_s
            if problem.phases.steps[p] > 0:
                coarse = 4 * max(problem.integration.step_s,
                                 problem.phases.max_duration_s[p] / problem.phases.steps[p])
            march += math.ceil(length / coarse) + 1
    n_event = int(np.sum(problem.phases.end_kind >= END_HEATING_BELOW))
    # per phase: the boundary and the end evaluation; per event phase: the march's first
    # evaluation, at most 60 Illinois trials and 4 evaluations per landing step
    bound = (4 * flown + 2 * len(trajectory.phases) + 4 * march
             + n_event * (1 + 60 + 4 * propagator.MAX_REFINEMENTS))
    assert trajectory.evaluations <= bound
    assert trajectory.evaluations >= 4 * flown


def test_solid_load_binding_keeps_the_burn_exact() -> None:
    """A dispersed solid load scales the motor's flow with it: at burnout the motor is
    empty, neither short nor over (the curve's burn time stays)."""
    problem, info, _ = prepare(HEAVY)
    load = bind(info.mission, problem, info, "elements.srm.propellant_mass_kg", "test", "load")
    case = apply(problem, info, [load], np.array([0.98 * load.current]))
    history = fly(case, info).history
    burnout_phase = info.phase_names.index("core1_ignition")  # ends at the srm's burnout
    row = int(np.flatnonzero(history["phase"] == burnout_phase)[-1])
    left = history["propellant_remaining"][row, info.element_names.index("srm")]
    assert abs(left) < 1e-6 * load.current
    nominal = fly(problem, info).history
    assert nominal["time"][row] == pytest.approx(history["time"][row], abs=1e-9)


def _scaled_plain(x: float, k: int) -> float:
    return x * k


# Not cached: a caller loaded from numba's cache leaves its callees' signatures empty.
_scaled_hot = HotDispatcher(py_func=_scaled_plain, locals={},
                            targetoptions={"nopython": True, **HOT_OPTIONS})
_scaled_njit = njit(_scaled_plain)


@njit
def _call_with_constant_and_variable(x: float, k: int) -> float:
    return _scaled_hot(x, 0) + _scaled_hot(x, k) + _scaled_njit(x, 0) + _scaled_njit(x, k)


def test_hot_functions_compile_once_for_integer_constants() -> None:
    """A hot function called from compiled code with an integer constant and with an integer
    variable compiles one specialisation (int64), where numba's own dispatcher (the control)
    compiles one for the constant and one for the variable."""
    assert _call_with_constant_and_variable(2.0, 3) == 12.0
    assert [str(s) for s in _scaled_hot.signatures] == ["(float64, int64)"]
    assert len(_scaled_njit.signatures) == 2, "the control compiled once: the check is blind"


def _chosen_plain(x: float, flag: bool) -> float:
    return x if flag else -x


_chosen_hot = HotDispatcher(py_func=_chosen_plain, locals={},
                            targetoptions={"nopython": True, **HOT_OPTIONS})
_chosen_njit = njit(_chosen_plain)


@njit
def _call_with_boolean_constants(x: float) -> float:
    return _chosen_hot(x, True) + _chosen_hot(x, False) + _chosen_njit(x, True) + _chosen_njit(
        x, False)


def test_hot_functions_compile_once_for_boolean_constants() -> None:
    """Called with True and with False (the derivative's ``full``), a hot function compiles
    one specialisation (bool), where numba's own dispatcher compiles one per constant."""
    assert _call_with_boolean_constants(2.0) == 0.0
    assert [str(s) for s in _chosen_hot.signatures] == ["(float64, bool)"]
    assert len(_chosen_njit.signatures) == 2, "the control compiled once: the check is blind"


@njit
def _leaf(x: float) -> float:
    return 2.0 * x + 1.0


@njit
def _linked_cold(x: float) -> float:
    return _leaf(x) - _leaf(-x)


@njit
def _linked_warm(x: float) -> float:
    return _leaf(x) - _leaf(-x)


cold(_linked_cold)


def _calls_in(dispatcher, callee: str) -> int:
    """Calls to ``callee`` in the body of ``dispatcher``'s own compiled function (not its
    Python wrapper)."""
    own = dispatcher.py_func.__qualname__
    calls, inside = 0, False
    for line in dispatcher.inspect_llvm(dispatcher.signatures[0]).splitlines():
        if line.startswith("define "):
            name = line.split("@", 1)[1].split("(", 1)[0]
            inside = own in name and not name.startswith("_ZN7cpython")
        elif inside and " call " in line and callee in line:
            calls += 1
    return calls


def test_a_cold_function_is_optimised_before_its_callees_are_linked() -> None:
    """numerics.cold: the module of a function marked cold is optimised alone, so LLVM does
    not inline the functions linked into it afterwards (the call stays), where numba's own
    finalisation (the control, the same source unmarked) inlines the small callee. Both
    give the same answer."""
    assert _linked_cold(1.5) == _linked_warm(1.5) == 6.0
    assert _calls_in(_linked_cold, "_leaf") == 2
    assert _calls_in(_linked_warm, "_leaf") == 0, "the control kept its calls: the check is blind"


@hot
def _hot_leaf(x: float) -> float:
    return 3.0 * x - 1.0


@njit
def _calls_hot_leaf(x: float) -> float:
    return _hot_leaf(x) + _hot_leaf(2.0 * x)


def test_a_hot_function_makes_no_machine_code_of_its_own_until_called_from_python() -> None:
    """numerics.hot (linked only): compiled without numba's Python wrapper, and its machine
    code not made while only compiled code calls it (its caller runs the copy linked into
    its own); called from Python, it still answers (a twin with a wrapper)."""
    from launchtool import numerics

    assert _calls_hot_leaf(1.0) == 2.0 + 5.0
    (leaf,) = _hot_leaf.overloads.values()
    assert numerics._pending(leaf.library), "the leaf's machine code was made"
    assert not any(f.name.startswith("_ZN7cpython") for f in leaf.library._final_module.functions)
    (caller,) = _calls_hot_leaf.overloads.values()
    assert not numerics._pending(caller.library), "the control made none: the check is blind"
    assert _hot_leaf(2.0) == 5.0 and _hot_leaf(0.5) == 0.5
    assert numerics._pending(leaf.library)  # the twin answered


def test_compiled_functions_make_their_cache_when_first_used() -> None:
    """numerics: every cached compiled function of the package makes its numba cache (a
    folder probed with a file) when first compiled or loaded, not at import; the cache then
    works as numba's (a second dispatcher of the same function loads the first's code)."""
    from numba.core.caching import FunctionCache
    from numba.core.dispatcher import Dispatcher

    import launchtool.dispersions.worker  # noqa: F401  (imports the compiled core)
    import launchtool.numerics as numerics

    compiled = [(module.__name__, name, value) for module in list(sys.modules.values())
                if getattr(module, "__name__", "").startswith("launchtool.")
                for name, value in vars(module).items() if isinstance(value, Dispatcher)]
    assert len(compiled) > 100
    eager = [f"{module}.{name}" for module, name, value in compiled
             if isinstance(value._cache, FunctionCache)]
    assert not eager, f"cache made at import: {eager}"

    def cubed(x: float) -> float:
        return x * x * x

    first = njit(cache=True)(cubed)
    assert isinstance(first._cache, numerics._CacheOnFirstUse) and first._cache._cache is None
    assert first(2.0) == 8.0
    assert isinstance(first._cache._cache, FunctionCache)
    again = njit(cache=True)(cubed)
    assert again(3.0) == 27.0
    assert again.stats.cache_hits, "the deferred cache did not load what it saved"


def test_only_a_mission_with_a_guided_phase_carries_the_guidance() -> None:
    """The guidance target is in the problem's type only when a phase is guided: the sample
    mission carries the NoGuidance marker (its propagator leaves the guided code out), the
    guided variant a GuidanceTarget, and each flies to its documented end."""
    from launchtool.guidance.peg import GuidanceTarget, NoGuidance
    from launchtool.simulation.results import Status

    plain, plain_info, _ = prepare(HEAVY)
    guided, guided_info, _ = prepare(MISSIONS / "heavy_185km_guided.yaml")
    assert isinstance(plain.steering.guidance, NoGuidance)
    assert isinstance(guided.steering.guidance, GuidanceTarget)
    assert fly(plain, plain_info, record=False).status == Status.INSERTED
    assert fly(guided, guided_info, record=False).status == Status.INSERTED


def test_bracket_near_finds_the_bisection_interval() -> None:
    """The wind lookup's walk from the last bracket finds bisection's interval and weight
    to the bit, from any remembered bracket (stale, at either end, out of range), on the
    sample mission's non-uniform 632-level profile, at its nodes, between them and beyond
    its ends; and it remembers the interval it found."""
    from launchtool.numerics import bracket, bracket_near

    problem, _, _ = prepare(HEAVY)
    table = problem.wind.table
    n = table.shape[1]
    rng = np.random.default_rng(7)
    altitudes = np.concatenate([rng.uniform(-500.0, table[0, -1] + 500.0, 400),
                                table[0, rng.integers(0, n, 100)], [table[0, 0], table[0, -1]]])
    memory = np.zeros(3)
    walked = 0
    for x in altitudes:
        for hint in (0, n - 1, int(rng.integers(0, n)), -5, n + 9):
            memory[1] = hint
            near = bracket_near(x, table, 0, n, memory, 1)
            assert near == bracket(x, table, 0, n), (x, hint)
            if near[0] != near[1]:  # inside the table: remembered
                assert memory[1] == near[0]
                walked += 1
    assert walked > 1000
    # A window of a longer table (a configuration among several back to back).
    lo, hi, w = bracket_near(table[0, 20] + 1.0, table, 10, 30, memory, 1)
    assert (lo, hi, w) == bracket(table[0, 20] + 1.0, table, 10, 30)


def test_unrecorded_flights_fly_the_recorded_flights() -> None:
    """A flight that records nothing derives only the channels it reads at its step starts;
    it flies the recorded flight exactly: the same state, margin, placards, phase starts
    and evaluations, in each point-mass model, with and without guidance."""
    for mission, model in ((HEAVY, "3dof"), (HEAVY, "enhanced"),
                           (MISSIONS / "heavy_185km_guided.yaml", "3dof")):
        problem, info, _ = prepare(mission, model=model)
        recorded = fly(problem, info, model=model)
        bare = fly(problem, info, record=False, model=model)
        assert bare.status == recorded.status
        assert bare.evaluations == recorded.evaluations
        np.testing.assert_array_equal(bare.state, recorded.state)
        assert bare.placards == recorded.placards
        assert bare.propellant_margin_kg == recorded.propellant_margin_kg
        for a, b in zip(bare.phases, recorded.phases, strict=True):
            assert (a.start_s, a.end_s, a.heating_at_start_W_m2, a.pitch_start_rad) == (
                b.start_s, b.end_s, b.heating_at_start_W_m2, b.pitch_start_rad)
        # The placards are the recorded history's maxima at the step starts.
        assert recorded.placards.max_q_alpha_Pa_rad == np.max(recorded.history["q_alpha"])


def test_q_alpha_recorder_keeps_the_whole_records_rows() -> None:
    """A flight that records its q-alpha alone (run.Q_ALPHA, what a dispersed sample's
    envelope is taken from) keeps the time, phase and q-alpha of every row a whole record
    has, to the bit, and flies the same flight, at the unrecorded flight's evaluations."""
    for mission, model in ((HEAVY, "3dof"), (HEAVY, "enhanced"),
                           (MISSIONS / "heavy_185km_guided.yaml", "3dof")):
        problem, info, _ = prepare(mission, model=model)
        whole = fly(problem, info, model=model)
        q_alpha = fly(problem, info, record=Q_ALPHA, model=model)
        assert set(q_alpha.history) == {"time", "phase", "q_alpha"}
        for name in q_alpha.history:
            assert q_alpha.history[name].tobytes() == whole.history[name].tobytes(), name
        assert q_alpha.history["time"].size > 100  # a row per step, not a summary
        np.testing.assert_array_equal(q_alpha.state, whole.state)
        assert q_alpha.placards == whole.placards
        assert q_alpha.evaluations == fly(problem, info, record=False,
                                          model=model).evaluations

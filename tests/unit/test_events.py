"""Mission events: fired once by their own criterion wherever the flight is, located exactly,
in every model; phase ends that take the first of several criteria; bad event input."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from launchtool.errors import InputError
from launchtool.optimize.nlp import TrajectoryNLP
from launchtool.optimize.variables import bind_variables
from launchtool.simulation.bindings import apply, bind
from launchtool.simulation.problem import phase_configuration
from launchtool.simulation.results import Status, Trajectory, unfired_events
from launchtool.simulation.run import attitude_command_history, fly, prepare
from tests.conftest import MISSIONS

SMALL = MISSIONS / "small_185km.yaml"
HEAVY = MISSIONS / "heavy_185km.yaml"
FAIRING_KG = 400.0  # the small vehicle's


def write_mission(tmp_path: Path, source: Path, change: Callable[[dict[str, Any]], None],
                  name: str = "case") -> Path:
    """A copy of a repository mission, changed, its vehicle and wind by absolute path."""
    data = yaml.safe_load(source.read_text())
    data["vehicle"] = str((source.parent / data["vehicle"]).resolve())
    if isinstance(data.get("wind"), str):
        data["wind"] = str((source.parent / data["wind"]).resolve())
    change(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def fairing_by_event(when: dict[str, Any], payload_kg: float = 1200.0
                     ) -> Callable[[dict[str, Any]], None]:
    """The small mission with its fairing dropped by an event instead of at staging."""
    def change(data: dict[str, Any]) -> None:
        data["payload_mass_kg"] = payload_kg
        data["phases"][-1]["jettison"] = ["stage1"]
        data["events"] = [{"name": "fairing_jettison", "when": when, "jettison": ["fairing"]}]
    return change


def phase_of(trajectory: Trajectory, time_s: float) -> str:
    """The phase flying at ``time_s`` (inside it, not at its ends)."""
    return next(record.name for record in trajectory.phases
                if record.start_s < time_s < record.end_s)


def test_the_fairing_goes_in_the_upper_stage_and_the_margin_is_continuous(tmp_path):
    """The heating falls below the event's threshold after first-stage burnout when the
    pitch-over is gentler: the fairing then rides into the stage-2 burn and goes there.
    Scanned across the switch of order, the margin has no jump (its slope changes: the
    fairing's mass is carried by another stage)."""
    mission = write_mission(tmp_path, SMALL, fairing_by_event({"heating_below_W_m2": 30000.0}))
    problem, info, _ = prepare(mission)
    binding = bind(info.mission, problem, info, "pitch_over.rate_deg_s", str(mission), "x")
    rates = np.linspace(0.58, 0.598, 37)
    margins, times, where = [], [], []
    for rate in rates:
        flight = fly(apply(problem, info, [binding], np.array([rate])), info, record=False)
        assert flight.status.cut_off  # (some of the scan's cutoffs are short of orbit)
        event = flight.mission_events[0]
        assert event.fired
        assert flight.fairing_heating_W_m2() == pytest.approx(30000.0, rel=1e-9)
        margins.append(flight.propellant_margin_kg)
        times.append(event.time_s)
        where.append(phase_of(flight, event.time_s))
    burnout = flight.phases[3].end_s  # gravity_turn ends at stage-1 burnout
    assert where[0] == "gravity_turn" and where[-1] == "stage2_burn"
    assert times[0] < burnout < times[-1]
    # Continuous: no jump across the switch (a jump shows as one large second difference).
    slope = np.diff(margins)
    assert np.all(slope > 0.0)
    assert np.max(np.abs(np.diff(slope))) < 0.05 * np.median(slope)
    assert np.all(np.diff(times) > 0.0)


def test_a_time_event_fires_at_its_time_with_its_mass_drop(tmp_path):
    mission = write_mission(tmp_path, SMALL, fairing_by_event({"time_s": 60.3}))
    flight = fly(*prepare(mission)[:2])
    assert flight.mission_events[0].time_s == 60.3
    h = flight.history
    rows = np.flatnonzero(h["time"] == 60.3)
    assert len(rows) == 2  # before and after, as at a phase boundary
    assert h["mass"][rows[0]] - h["mass"][rows[1]] == pytest.approx(FAIRING_KG, abs=1e-6)
    assert ("jettison fairing", 60.3) in flight.events


def test_the_configuration_after_events_is_what_the_propagator_flies(tmp_path):
    """The optimiser's depletion surrogate reads the last phase's mass with the fired
    events applied: the fairing's mass is gone once its event fired, not before."""
    mission = write_mission(tmp_path, SMALL, fairing_by_event({"time_s": 60.3}))
    problem, info, _ = prepare(mission)
    flight = fly(problem, info, record=False)
    last = len(flight.phases) - 1
    before, attached = phase_configuration(problem, last, unfired_events(1))
    rows = np.array([[e.time_s, e.heating_W_m2] for e in flight.mission_events])
    after, attached_after = phase_configuration(problem, last, rows)
    assert before - after == pytest.approx(FAIRING_KG, abs=1e-9)
    assert list(attached) == list(attached_after) == list(problem.propulsion.attached[last])


def test_state_events_are_located_exactly_and_converge_with_the_step(tmp_path):
    """A heating event lands on its threshold; an altitude event on its altitude; halving
    the step moves the event time by the integrator's fourth-order error only."""
    times = []
    for step in (0.5, 0.25, 0.125):
        def change(data, step=step):
            fairing_by_event({"heating_below_W_m2": 30000.0})(data)
            data["integration"]["step_s"] = step
            data["phases"][-1]["steps"] = int(200 * 0.5 / step)
        flight = fly(*prepare(write_mission(tmp_path, SMALL, change))[:2], record=False)
        assert flight.fairing_heating_W_m2() == pytest.approx(30000.0, rel=1e-10)
        times.append(flight.mission_events[0].time_s)
    first, second = abs(times[0] - times[1]), abs(times[1] - times[2])
    assert first < 1e-3
    assert second < first / 8.0  # fourth order: 16 ideally
    altitude = write_mission(tmp_path, SMALL, fairing_by_event({"altitude_above_m": 90000.0}))
    flight = fly(*prepare(altitude)[:2])
    t_event = flight.mission_events[0].time_s
    row = np.flatnonzero(flight.history["time"] == t_event)[0]
    assert flight.history["altitude"][row] == pytest.approx(90000.0, abs=1e-5)


def test_staging_by_events_flies_as_the_phase_order_does(tmp_path):
    """Stage 1 dropped and stage 2 lit by an event on stage-1 burnout, not by the phase
    order: the same flight (the same masses, the same ignition time)."""
    def change(data):
        data["phases"][-1]["jettison"] = ["fairing"]
        data["phases"][-1].pop("ignite")
        data["events"] = [{"name": "staging", "when": {"burnout": "stage1"},
                           "jettison": ["stage1"], "ignite": ["stage2"]}]
    by_phase = fly(*prepare(SMALL)[:2], record=False)
    by_event = fly(*prepare(write_mission(tmp_path, SMALL, change))[:2], record=False)
    assert by_event.status == by_phase.status == Status.INSERTED
    assert by_event.mission_events[0].time_s == pytest.approx(by_phase.phases[4].start_s,
                                                               abs=1e-9)
    assert by_event.propellant_margin_kg == pytest.approx(by_phase.propellant_margin_kg,
                                                          abs=1e-6)
    assert by_event.time_s == pytest.approx(by_phase.time_s, abs=1e-9)


def test_a_cut_off_engine_stops_burning(tmp_path):
    def change(data):
        data["target"] = None
        data["phases"][-1]["end"] = {"duration_s": 100.0}
        data["events"] = [{"name": "shutdown", "when": {"time_s": 200.0}, "cutoff": ["stage2"]}]
    flight = fly(*prepare(write_mission(tmp_path, SMALL, change))[:2])
    assert flight.status == Status.COMPLETED
    h = flight.history
    after = h["time"] > 200.0
    assert np.all(h["thrust"][after] == 0.0)
    assert np.all(h["thrust"][(h["time"] > 150.0) & (h["time"] < 200.0)] > 0.0)
    left = h["propellant_remaining"][:, -1]
    assert np.all(left[after] == left[-1])


def test_a_first_of_phase_ends_at_its_first_criterion(tmp_path):
    def change(data, first):
        data["phases"][3]["end"] = {"first_of": [{"burnout": "stage1"}, {"time_s": first}]}
    early = fly(*prepare(write_mission(tmp_path, SMALL, lambda d: change(d, 100.0)))[:2],
                record=False)
    assert early.phases[3].end_s == pytest.approx(100.0, abs=1e-12)
    late = fly(*prepare(write_mission(tmp_path, SMALL, lambda d: change(d, 400.0)))[:2],
               record=False)
    nominal = fly(*prepare(SMALL)[:2], record=False)
    assert late.phases[3].end_s == nominal.phases[3].end_s
    assert late.propellant_margin_kg == nominal.propellant_margin_kg


def test_a_phase_that_waits_for_its_heating_past_burnout_is_a_smooth_continuation(tmp_path):
    """Stage 1 flies on until the heating falls below 30 kW/m^2 (an end without a first_of
    fallback). With a gentler pitch-over it burns out first: the flight ends depleted, but
    the optimiser's continuation burns on past empty to the event and charges the margin
    what it did not have, so the NLP sees the margin run smoothly through the point where
    the order switches instead of falling off a cliff."""
    def change(data):
        data["payload_mass_kg"] = 1200.0
        turn = data["phases"][3]
        turn["end"] = {"heating_below_W_m2": 30000.0}
        turn["max_duration_s"] = 400.0
        data["phases"].insert(4, {"name": "stage1_rest", "end": {"burnout": "stage1"},
                                  "steering": {"law": "zero_alpha"}})
        data["optimization"] = {"variables": [
            {"name": "kick", "target": "pitch_over.rate_deg_s", "lower": 0.3, "upper": 1.2}]}
    mission = write_mission(tmp_path, SMALL, change)
    problem, info, _ = prepare(mission)
    nlp = TrajectoryNLP(problem, info, bind_variables(info.mission, problem, info),
                        freeze_steps=False)
    rates = np.linspace(0.578, 0.598, 41)
    margins = np.array([e.margin_kg for e in nlp.evaluate(rates[:, None])])
    binding = bind(info.mission, problem, info, "pitch_over.rate_deg_s", str(mission), "x")
    flights = [fly(apply(problem, info, [binding], np.array([r])), info, record=False)
               for r in rates]
    inserted = np.array([f.status.cut_off for f in flights])
    # A real flight depletes on one side of the switch (stage 1 runs dry before its event);
    # where it inserts, the continuation changes nothing.
    assert inserted[0] and not inserted[-1]
    assert all(f.status == Status.PROPELLANT_DEPLETED for f in np.array(flights)[~inserted])
    np.testing.assert_allclose(margins[inserted],
                               [f.propellant_margin_kg for f in np.array(flights)[inserted]],
                               rtol=0, atol=1e-9)
    # Continuous through the switch: about 1.5 kg a step before it and -9.5 kg after (the
    # margin peaks where the order switches); a depleted flight's surrogate would be below
    # minus the stage's load (tonnes).
    assert np.all(np.abs(np.diff(margins)) < 12.0)
    assert np.all(margins > 0.0)


def _heavy_with_events(data: dict[str, Any], vehicle: Path) -> None:
    """The sample mission with its SRMs dropped at their burnout by an event, and a cover
    (a new jettison item) dropped past max q, during first-stage (closed-loop) flight."""
    data["vehicle"] = str(vehicle)
    data["phases"][7]["jettison"] = []
    data["events"] += [
        {"name": "srm_separation", "when": {"burnout": "srm"}, "jettison": ["srm"]},
        {"name": "cover", "when": {"dynamic_pressure_below_Pa": 20000.0},
         "jettison": ["cover"]},
    ]


def test_every_model_flies_the_events(tmp_path, compiled_core):
    vehicle_data = yaml.safe_load((MISSIONS / "vehicles" / "heavy_titan4_class.yaml")
                                  .read_text())
    vehicle_data["jettison_items"].append({"name": "cover", "mass_kg": 150.0})
    vehicle = tmp_path / "vehicle.yaml"
    vehicle.write_text(yaml.safe_dump(vehicle_data, sort_keys=False))
    mission = write_mission(tmp_path, HEAVY, lambda d: _heavy_with_events(d, vehicle))
    flights = {"3dof": fly(*prepare(mission)[:2])}
    flights["enhanced"] = fly(*prepare(mission, model="enhanced")[:2], model="enhanced")
    command = attitude_command_history(flights["enhanced"])
    flights["6dof"] = fly(*prepare(mission, model="6dof", command=command)[:2],
                          model="6dof")
    for model, flight in flights.items():
        assert flight.status.cut_off, model
        fairing, srm, cover = flight.mission_events
        assert all(e.fired for e in flight.mission_events), model
        # The SRM separation at their burnout: the end of core1_ignition.
        assert srm.time_s == pytest.approx(flight.phases[6].end_s, abs=1e-9), model
        assert phase_of(flight, cover.time_s) == "load_relief", model
        assert flight.fairing_heating_W_m2() == pytest.approx(1135.0, rel=1e-6), model
        h = flight.history
        row = np.flatnonzero(h["time"] == cover.time_s)
        assert len(row) >= 1, model
        assert h["dynamic_pressure"][row[0]] == pytest.approx(20000.0, rel=1e-4), model
        assert cover.heating_W_m2 > 1135.0  # (heating is still high past max q)
    assert flights["6dof"].mission_events[2].time_s == pytest.approx(
        flights["enhanced"].mission_events[2].time_s, abs=1.0)
    guided = fly(*prepare(MISSIONS / "heavy_185km_guided.yaml")[:2])
    assert guided.status == Status.INSERTED
    assert guided.fairing_heating_W_m2() == pytest.approx(1135.0, rel=1e-6)
    assert phase_of(guided, guided.mission_events[0].time_s + 1.0) == "core1_burn"


def _edit(data: dict[str, Any], path: list[Any], value: Any) -> None:
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


BAD_EVENTS = {
    "jettisoned_by_a_phase_too": (["events", 0, "jettison"], ["srm"],
                                  "events[0].jettison[0]", "also jettisoned by a phase"),
    "unknown_item": (["events", 0, "jettison"], ["fairingg"], "events[0].jettison[0]",
                     "not an element or jettison item"),
    "ignited_by_a_phase_too": (["events", 0, "ignite"], ["core2"], "events[0].ignite[0]",
                               "also ignited by a phase"),
    "cut_off_a_solid": (["events", 0, "cutoff"], ["srm"], "events[0].cutoff[0]", "solid"),
    "burnout_of_an_unknown": (["events", 0, "when"], {"burnout": "core3"},
                              "events[0].when.burnout", "not an element"),
    "no_action": (["events", 0], {"name": "x", "when": {"time_s": 10.0}}, "events[0]",
                  "at least one action"),
    "two_criteria": (["events", 0, "when"], {"time_s": 10.0, "heating_below_W_m2": 5.0},
                     "events[0].when", "exactly one"),
    "first_of_two_states": (["phases", 7, "end"],
                            {"first_of": [{"heating_below_W_m2": 1135.0},
                                          {"altitude_m": 100000.0}]},
                            "phases[7].end.first_of[1]", "at most one state criterion"),
    "first_of_burnout_not_burning": (["phases", 7, "end"],
                                     {"first_of": [{"heating_below_W_m2": 1135.0},
                                                   {"burnout": "core2"}]},
                                     "phases[7].end.first_of[1].burnout", "not an element "
                                     "burning here"),
}


@pytest.mark.parametrize("case", sorted(BAD_EVENTS))
def test_bad_event_input_names_the_field(case, tmp_path):
    path, value, field, words = BAD_EVENTS[case]
    mission = write_mission(tmp_path, HEAVY, lambda d: _edit(d, path, value))
    with pytest.raises(InputError) as raised:
        prepare(mission)
    message = raised.value.one_line()
    assert str(mission) in message and field in message and words in message, message
    assert "\n" not in message

"""Many trajectories at once: every case is a whole problem of its own (compiled).

Cases may differ in any field of any record (steering, masses, thrust, aerodynamics, wind
profiles of different lengths). Small batches run serially, one compiled call per case
(the optimiser's batches: no list to build). Large ones travel as a ``numba.typed.List``
of problems into a threaded loop; the typed list's own methods compile once per process
(about 2 s), which only a large batch repays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numba.typed import List

from launchtool.guidance.phase_start import PS_IGNITION
from launchtool.simulation.problem import Problem
from launchtool.simulation.propagator import SU_SIZE, propagate
from launchtool.simulation.results import (
    EventRecord,
    PhaseRecord,
    Placards,
    Status,
    cutoff_code,
    event_records,
    phase_records,
    unfired_events,
)
from launchtool.simulation.run import Handover

THREADED_MIN_CASES = 64  # below this the typed list and threads cost more than they save


@dataclass
class BatchResult:
    """Per-case outputs, the case first.

    The layers above read a case through :meth:`status`, :meth:`placards` and
    :meth:`phases` (the records a single flight's :class:`Trajectory` carries); the arrays
    are the propagator's own outputs."""

    status_codes: np.ndarray  # (N,) the end code of each case (the kernel's, cutoff_code's)
    time_s: np.ndarray  # (N,) when each case ended
    state: np.ndarray  # (N, n_state) where
    summary: np.ndarray  # (N, SU_SIZE) the propagator's placard summary
    phase_times: np.ndarray  # (N, P, 2) start and end of each phase; NaN if never reached
    steps: np.ndarray  # (N, P) steps each phase took (0 if never reached)
    phase_ps: np.ndarray  # (N, P, PS_IGNITION + n_elements) each phase's start values
    events: np.ndarray  # (N, n_events, 2) when each mission event fired, the heating there

    def status(self, k: int) -> Status:
        """How case ``k`` ended."""
        return Status.from_code(self.status_codes[k])

    def placards(self, k: int) -> Placards:
        """The placard maxima of case ``k``."""
        return Placards.from_summary(self.summary[k])

    def phases(self, k: int, names: Sequence[str]) -> tuple[PhaseRecord, ...]:
        """The phases of case ``k`` as flown, named ``names`` (the problem's phase names)."""
        return phase_records(names, self.phase_times[k], self.steps[k], self.phase_ps[k])

    def event_records(self, k: int, names: Sequence[str]) -> tuple[EventRecord, ...]:
        """The mission events of case ``k`` as flown, named ``names``."""
        return event_records(names, self.events[k])


def _no_record(n_state: int) -> tuple[np.ndarray, ...]:
    """The recorder's arrays of a flight that records nothing."""
    return (np.zeros(0), np.zeros((0, n_state)), np.zeros((0, 1)),
            np.zeros(0, dtype=np.int64))


@njit(cache=True, parallel=True)
def _threaded(cases, y0s, t0, first_phase, ign0, status, t_end, y_end, summary, phase_times,
              steps, phase_ps, events):
    # propagate itself, called with the arrays a single flight takes: the specialisation
    # of a single flight, linked here once (no per-case function between them to compile
    # and link everything again).
    n_state = y0s.shape[1]
    for i in prange(status.shape[0]):
        k = np.int64(i)  # prange counts unsigned; the typed list indexes signed
        s, t, y, _ = propagate(
            cases[k], y0s[k], t0, first_phase, ign0, events[k], steps[k], phase_times[k],
            phase_ps[k], summary[k], np.zeros(0), np.zeros((0, n_state)), np.zeros((0, 1)),
            np.zeros(0, dtype=np.int64))
        status[k] = s
        t_end[k] = t
        y_end[k] = y


def propagate_cases(cases: list[Problem], start: Handover | None = None,
                    threads: bool | None = None) -> BatchResult:
    """Fly every case from its own initial state, or all from one hand-over ``start``.

    ``threads`` None chooses: threads for batches of ``THREADED_MIN_CASES`` or more.
    """
    n = len(cases)
    first = cases[0]
    n_phases = first.phases.end_kind.shape[0]
    n_elements = first.layout.n_elements
    fired = unfired_events(first.events.kind.shape[0])
    if start is not None and start.events is not None:
        fired = start.events
    if start is None:
        y0s = np.array([case.initial_state for case in cases])
        t0, first_phase, ign0 = 0.0, 0, np.zeros(n_elements)
    else:
        y0s = np.repeat(start.state[None], n, axis=0)
        t0, first_phase, ign0 = start.time_s, start.phase, start.ignition_times
    result = BatchResult(
        np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros((n, y0s.shape[1])),
        np.zeros((n, SU_SIZE)), np.full((n, n_phases, 2), np.nan),
        np.zeros((n, n_phases), dtype=np.int64),
        np.zeros((n, n_phases, PS_IGNITION + n_elements)),
        np.repeat(fired[None], n, axis=0))
    outputs = (result.status_codes, result.time_s, result.state, result.summary,
               result.phase_times, result.steps, result.phase_ps, result.events)
    ign0 = np.asarray(ign0, dtype=np.float64)
    if threads if threads is not None else n >= THREADED_MIN_CASES:
        typed = List()
        for case in cases:
            typed.append(case)
        _threaded(typed, y0s, float(t0), int(first_phase), ign0, *outputs)
    else:
        no_record = _no_record(y0s.shape[1])
        for k, case in enumerate(cases):
            s, t, y, _ = propagate(case, y0s[k], float(t0), int(first_phase), ign0,
                                   result.events[k], result.steps[k], result.phase_times[k],
                                   result.phase_ps[k], result.summary[k], *no_record)
            result.status_codes[k], result.time_s[k], result.state[k] = s, t, y
    for k, case in enumerate(cases):
        result.status_codes[k] = cutoff_code(int(result.status_codes[k]), result.state[k],
                                             case.earth)
    return result

"""Many trajectories at once: every case is a whole problem of its own (compiled).

Cases may differ in any field of any record (steering, masses, thrust, aerodynamics, wind
profiles of different lengths). Small batches run serially, one compiled call per case
(the optimiser's batches: no list to build). Large ones travel as a ``numba.typed.List``
of problems into a threaded loop; the typed list's own methods compile once per process
(about 2 s), which only a large batch repays.

Appending a problem to a typed list from Python unboxes every array of it (~20-50 us a
case, serial). Cases made from one problem by changing a few of its arrays (what
:func:`launchtool.simulation.bindings.apply` hands out: the arrays no binding touches are
shared) are therefore sent as the first case and each changed array stacked over the
cases (:func:`varying_arrays`): the list is built in compiled code, each case the first
with its own rows of the stacks in place, and is the same list, of the same type, as one
built in Python. Any other set of cases is appended from Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit, prange, typeof
from numba.core import errors, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import (
    NativeValue,
    intrinsic,
    models,
    overload,
    register_model,
    typeof_impl,
    unbox,
)
from numba.typed import List

from launchtool.dynamics.state import MODEL_6DOF
from launchtool.guidance.phase_start import PS_IGNITION
from launchtool.guidance.steering import LAW_GUIDED
from launchtool.simulation.phases import END_INSERTION
from launchtool.simulation.problem import Problem
from launchtool.simulation.propagator import SU_SIZE, PhaseStarts, phase_starts, propagate
from launchtool.simulation.results import (
    EventRecord,
    PhaseRecord,
    Placards,
    Status,
    cutoff_code,
    cutoff_codes,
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
    starts: PhaseStarts | None = None  # (N, P, ...) what each case held at each phase start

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


@dataclass(frozen=True)
class FieldPath:
    """Where an array lives in a :class:`Problem`: the record's index in the problem and
    the array's index in that record, or ``field`` -1 for an array field of the problem
    itself. Compiled code sees the two indices in the argument's type (a case's record is
    a heterogeneous tuple: its index must be a constant), so a list builder specialises
    on the paths, as on any type, at no cost per call."""

    record: int
    field: int


class FieldPathType(types.Type):
    """Numba's type of a :class:`FieldPath`: the path itself; the value carries nothing."""

    def __init__(self, record: int, field: int):
        self.record = record
        self.field = field
        super().__init__(name=f"FieldPath({record}, {field})")


@typeof_impl.register(FieldPath)
def _typeof_field_path(value: FieldPath, context: object) -> FieldPathType:
    return FieldPathType(value.record, value.field)


register_model(FieldPathType)(models.OpaqueModel)


@unbox(FieldPathType)
def _unbox_field_path(typ, obj, c):
    return NativeValue(c.context.get_dummy_value())


@dataclass(frozen=True)
class VaryingArrays:
    """Where a set of cases differs from its first: the arrays at ``paths``, each with the
    cases' arrays stacked case first in ``stacks``."""

    paths: tuple[FieldPath, ...]
    stacks: tuple[np.ndarray, ...]


def varying_arrays(cases: Sequence[Problem]) -> VaryingArrays | None:
    """The arrays in which ``cases`` differ from the first case, stacked, when the cases
    share (by identity) every other field with it and each differing field is an array of
    one shape and numba type in every case; else None (the cases are appended from
    Python)."""
    first = cases[0]
    rest = cases[1:]
    paths: list[FieldPath] = []
    for r, value in enumerate(first):
        if all(case[r] is value for case in rest):
            continue
        if isinstance(value, np.ndarray):
            paths.append(FieldPath(r, -1))
            continue
        if not isinstance(value, tuple):  # a scalar field of the problem (its model)
            return None
        for f, leaf in enumerate(value):
            if all(case[r][f] is leaf for case in rest):
                continue
            if not isinstance(leaf, np.ndarray):
                return None
            paths.append(FieldPath(r, f))
    stacks = []
    for path in paths:
        r, f = path.record, path.field
        arrays = [case[r] if f < 0 else case[r][f] for case in cases]
        leaf = arrays[0]
        if any(not isinstance(a, np.ndarray) or a.shape != leaf.shape or a.dtype != leaf.dtype
               for a in arrays):
            return None
        stack = np.stack(arrays)
        if typeof(stack[0]) != typeof(leaf):  # (e.g. a Fortran-ordered or read-only leaf)
            return None
        stacks.append(stack)
    return VaryingArrays(tuple(paths), tuple(stacks))


@intrinsic
def _with_field(typingctx, record, index, value):
    """A copy of the tuple ``record`` with its field ``index`` (a constant) set to
    ``value``, of that field's type."""
    if not isinstance(index, types.IntegerLiteral):
        raise errors.RequireLiteralValue(index)
    i = index.literal_value
    if not isinstance(record, types.BaseTuple) or not 0 <= i < len(record) or (
            record[i] != value):
        return None

    def codegen(context, builder, signature, args):
        copy = builder.insert_value(args[0], args[2], i)
        # The copy holds a reference to each member, as a tuple built here would.
        return impl_ret_borrowed(context, builder, signature.return_type, copy)

    return record(record, index, value), codegen


def _case_at(base, stacks, k, paths):
    """``base`` with row ``k`` of each stack at its path (compiled only)."""


@overload(_case_at)
def _case_at_overload(base, stacks, k, paths):
    # The chain of field replacements the paths' types spell, written out for numba (a
    # record's index into a heterogeneous tuple must be a constant).
    lines = ["def impl(base, stacks, k, paths):", "    case = base"]
    for j, path in enumerate(paths.types):
        record, field = path.record, path.field
        if field < 0:
            lines.append(f"    case = _with_field(case, {record}, stacks[{j}][k])")
        else:
            lines.append(f"    case = _with_field(case, {record}, _with_field("
                         f"case[{record}], {field}, stacks[{j}][k]))")
    lines.append("    return case")
    namespace: dict[str, object] = {"_with_field": _with_field}
    exec("\n".join(lines), namespace)  # noqa: S102 (source built from integers above)
    return namespace["impl"]


@njit(cache=True)
def _stacked_list(base, stacks, n, paths):
    # Specialised on the paths (cheap: no flight in it); _threaded is not, as the list
    # has the type of one appended from Python.
    cases = List()
    for k in range(n):
        cases.append(_case_at(base, stacks, k, paths))
    return cases


def typed_cases(cases: Sequence[Problem]) -> List:
    """The cases as a ``numba.typed.List``: built in compiled code from the first case
    and the stacked arrays the cases differ in (:func:`varying_arrays`), else appended
    one by one."""
    varying = varying_arrays(cases)
    if varying is not None:
        return _stacked_list(cases[0], varying.stacks, len(cases), varying.paths)
    typed = List()
    for case in cases:
        typed.append(case)
    return typed


def _no_record(n_state: int) -> tuple[np.ndarray, ...]:
    """The recorder's arrays of a flight that records nothing."""
    return (np.zeros(0), np.zeros((0, n_state)), np.zeros((0, 1)),
            np.zeros(0, dtype=np.int64))


@dataclass(frozen=True)
class Resume:
    """Cases flown on from a base flight's phase starts (:class:`PhaseStarts`): case ``k``
    from phase ``phases[k]`` of row ``row`` of ``base`` (None: of the batch itself, the
    base row flown before), its rows before that phase the base's. A case is resumed only
    where it flies the base's phases before that phase to the bit (the caller's promise:
    the cases differ there in nothing those phases read) and the base reached it; a phase
    at or before the hand-over's is flown in full."""

    base: BatchResult | None
    row: int
    phases: Sequence[int]


def resumable_phases(problem: Problem, first_phase: int) -> np.ndarray:
    """Which phases of ``problem``, handed over at ``first_phase``, a flight may be resumed
    at (:func:`propagate`'s ``start_phase``) and fly on to the bit as the whole flight
    does: those after the first, in a point-mass model (the 6DOF flight computer's memory
    is not kept), after no guided phase (nor its guidance's memory) and no insertion (after
    which the flight's status is no longer running)."""
    n_phases = problem.phases.end_kind.shape[0]
    resumable = np.zeros(n_phases, dtype=bool)
    if problem.model == MODEL_6DOF:
        return resumable
    for p in range(first_phase + 1, n_phases):
        before = slice(first_phase, p)
        resumable[p] = not (np.any(problem.steering.laws[before] == LAW_GUIDED)
                            or np.any(problem.phases.end_kind[before] == END_INSERTION))
    return resumable


@njit(cache=True, parallel=True)
def _threaded(cases, y0s, t0, first_phase, ign0, status, t_end, y_end, summary, phase_times,
              steps, phase_ps, events, starts):
    # propagate itself, called with the arrays a single flight takes: the specialisation
    # of a single flight, linked here once (no per-case function between them to compile
    # and link everything again).
    n_state = y0s.shape[1]
    for i in prange(status.shape[0]):
        k = np.int64(i)  # prange counts unsigned; the typed list indexes signed
        s, t, y, _ = propagate(
            cases[k], y0s[k], t0, first_phase, first_phase, ign0, events[k], steps[k],
            phase_times[k], phase_ps[k], summary[k],
            PhaseStarts(starts.state[k], starts.summary[k], starts.events[k]), np.zeros(0),
            np.zeros((0, n_state)), np.zeros((0, 1)), np.zeros(0, dtype=np.int64))
        status[k] = s
        t_end[k] = t
        y_end[k] = y


def propagate_cases(cases: list[Problem], start: Handover | None = None,
                    threads: bool | None = None, keep_starts: bool = False,
                    resume: Resume | None = None) -> BatchResult:
    """Fly every case from its own initial state, or all from one hand-over ``start``.

    ``threads`` None chooses: threads for batches of ``THREADED_MIN_CASES`` or more.
    ``keep_starts``: the result keeps what each case held at each phase start
    (:attr:`BatchResult.starts`). ``resume``: cases flown on from a base flight's phase
    (:class:`Resume`; the serial loop only: threaded, every case is flown in full).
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
    starts = phase_starts(n_phases if keep_starts else 0, y0s.shape[1], fired.shape[0], n)
    result = BatchResult(
        np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros((n, y0s.shape[1])),
        np.zeros((n, SU_SIZE)), np.full((n, n_phases, 2), np.nan),
        np.zeros((n, n_phases), dtype=np.int64),
        np.zeros((n, n_phases, PS_IGNITION + n_elements)),
        np.repeat(fired[None], n, axis=0), starts if keep_starts else None)
    outputs = (result.status_codes, result.time_s, result.state, result.summary,
               result.phase_times, result.steps, result.phase_ps, result.events, starts)
    ign0 = np.asarray(ign0, dtype=np.float64)
    t0, first_phase = float(t0), int(first_phase)
    if not (threads if threads is not None else n >= THREADED_MIN_CASES):
        # Each case's status read as it lands (cutoff_code: what cutoff_codes does for a
        # batch, on Python floats: ~2 us a case against ~25 us of array passes a batch,
        # which the optimiser's batches of one to a few cases pay every iteration).
        no_record = _no_record(y0s.shape[1])
        for k, case in enumerate(cases):
            y0, t_start, p = y0s[k], t0, first_phase
            if resume is not None:
                y0, t_start, p = _resumed_from(result, k, resume, first_phase, y0, t0)
            s, t, y, _ = propagate(case, y0, t_start, first_phase, p, ign0, result.events[k],
                                   result.steps[k], result.phase_times[k], result.phase_ps[k],
                                   result.summary[k], PhaseStarts(*(a[k] for a in starts)),
                                   *no_record)
            result.time_s[k], result.state[k] = t, y
            result.status_codes[k] = cutoff_code(s, result.state[k], case.earth)
        return result
    _threaded(typed_cases(cases), y0s, t0, first_phase, ign0, *outputs)
    if all(case.earth is first.earth for case in cases):
        mu, radius = first.earth.mu_m3_s2, first.earth.radius_m
    else:
        mu = np.array([case.earth.mu_m3_s2 for case in cases])
        radius = np.array([case.earth.radius_m for case in cases])
    result.status_codes[:] = cutoff_codes(result.status_codes, result.state, mu, radius)
    return result


def _resumed_from(result: BatchResult, k: int, resume: Resume, first_phase: int,
                  y0: np.ndarray, t0: float) -> tuple[np.ndarray, float, int]:
    """Where case ``k`` of ``result`` starts (state, time, phase) under ``resume``: at its
    phase of the base flight, with its rows before that phase (and the events, the summary
    and the starts kept there) the base's; else ``(y0, t0, first_phase)``."""
    p = resume.phases[k]
    base = result if resume.base is None else resume.base
    row = resume.row
    if p <= first_phase or (base is result and row >= k) or base.starts is None or (
            np.isnan(base.phase_times[row, p, 0])):
        return y0, t0, first_phase
    result.phase_times[k, :p] = base.phase_times[row, :p]
    result.steps[k, :p] = base.steps[row, :p]
    result.phase_ps[k, :p] = base.phase_ps[row, :p]
    kept = base.starts
    result.events[k] = kept.events[row, p]
    result.summary[k] = kept.summary[row, p]
    if result.starts is not None:
        for mine, theirs in zip(result.starts, kept, strict=True):
            mine[k, :p] = theirs[row, :p]
    return kept.state[row, p], float(base.phase_times[row, p, 0]), p

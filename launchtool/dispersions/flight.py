"""A chunk of dispersed samples flown: indices -> draws -> the procedure -> a table.

:class:`SampleFlyer` is the job as every worker holds it (pickled once, see
``launchtool.dispersions.worker``): the set's draws, the procedure, and the time grids its
per-sample arrays are kept on. It knows nothing of modes: the procedure flies each sample
and hands back a typed result, which becomes the sample's row; the flyer adds the
sample's index, seed and drawn inputs, the summary of its wind when the set disperses the
wind (``launchtool.dispersions.drawn_winds``), its q-alpha envelope and, with
``--histories``, its decimated history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import launchtool.interruption as interruption
from launchtool.config.wind import WindProfile
from launchtool.dispersions.drawn_winds import SUMMARY_UNITS, WindSummary
from launchtool.dispersions.histories import decimated, history_columns, history_times
from launchtool.dispersions.procedures import Procedure, SampleFlight
from launchtool.dispersions.samples import SampleResult
from launchtool.dispersions.sampling import SampleDraws
from launchtool.dispersions.statistics import Table
from launchtool.simulation.run import Q_ALPHA, Trajectory, fly, resample_history

ENVELOPE_STEP_S = 1.0


@dataclass(frozen=True)
class MeasuredSample:
    """A flown sample reduced to what its row keeps."""

    result: SampleResult
    envelope: np.ndarray  # q-alpha on the envelope's grid, NaN after the flight's end
    history: np.ndarray | None  # decimated (--histories), else None
    wind: WindProfile | None  # the wind it flew, when the set's winds differ


class SampleFlyer:
    """A job's flying state: draws, procedure, grids. Built once, copied to each worker."""

    def __init__(self, draws: SampleDraws, procedure: Procedure, envelope_end_s: float,
                 history_end_s: float = 0.0, wind_summary: WindSummary | None = None) -> None:
        self.draws = draws
        self.procedure = procedure
        self.envelope_time_s = np.arange(0.0, envelope_end_s + 1e-9, ENVELOPE_STEP_S)
        # --histories: the decimated grid (empty: no histories)
        self.history_time_s = history_times(history_end_s)
        # What each chunk's flights record: q-alpha alone (the envelope) unless the
        # histories are kept.
        self.record = True if self.history_time_s.size else Q_ALPHA
        # The summary of each sample's wind, when the winds differ (name -> unit).
        self.wind_summary = wind_summary
        self.wind_columns = dict(SUMMARY_UNITS) if wind_summary is not None else {}

    @property
    def scalar_columns(self) -> int:
        """Columns of one value per sample: index, seed, inputs, outputs, wind summary."""
        return 2 + len(self.draws.columns) + len(self.procedure.output_units) + len(
            self.wind_columns)

    def bytes_per_sample(self) -> int:
        """What one sample keeps, uncompressed: its scalars (8 bytes each), its q-alpha
        envelope (8 bytes a point) and its decimated history (float32 a channel a
        point)."""
        from launchtool.dispersions.histories import HISTORY_CHANNELS, HISTORY_DTYPE

        history = len(HISTORY_CHANNELS) * self.history_time_s.size * np.dtype(
            HISTORY_DTYPE).itemsize
        return 8 * (self.scalar_columns + self.envelope_time_s.size) + history

    def warm(self) -> SampleResult:
        """Fly the undispersed sample: its result (the nominal as the procedure measures
        it), and every compiled function the procedure uses loaded (or compiled) in this
        process."""
        return self.procedure.fly(None).result

    def fly_chunk(self, indices: np.ndarray) -> Table:
        """Fly the samples ``indices``: a table of columns (inputs, outputs, the q-alpha
        envelope rows, the histories)."""
        indices = np.asarray(indices, dtype=np.int64)
        values = self.draws.values(indices)
        flown = []
        for k in range(len(indices)):
            interruption.check()  # a signal stops between samples (the chunk is dropped)
            flown.append(self._measure(self.procedure.fly(values[k], int(indices[k]),
                                                          self.record), values[k]))
        # A signal during the last sample may have cut its re-optimisation short (the
        # driver stops at an iteration boundary): that row is not the sample's, so the
        # chunk is dropped too, never committed.
        interruption.check()
        return self._table(indices, values, flown)

    def fly_one(self, index: int) -> tuple[Table, Trajectory]:
        """Fly sample ``index`` alone: its table (one row) and its recorded flight."""
        indices = np.array([index], dtype=np.int64)
        values = self.draws.values(indices)
        sample = self.procedure.fly(values[0], index)
        return self._table(indices, values, [self._measure(sample, values[0])]), sample.flight

    def _measure(self, sample: SampleFlight, values: np.ndarray) -> MeasuredSample:
        """The result, the recorded flight on the grids and, when the winds differ, the
        wind it flew (taken right after the flight: a model's draw is still at hand)."""
        history = sample.flight.history
        times = self.envelope_time_s
        # A sample not launched has no envelope and no history: NaN throughout, as after a
        # flight's end.
        if sample.launched:
            envelope = np.where(times <= history["time"][-1],
                                resample_history(history, "q_alpha", times), math.nan)
        else:
            envelope = np.full(times.shape, math.nan)
        kept = None
        if self.history_time_s.size:
            kept = decimated(history, self.history_time_s)
            if not sample.launched:
                kept[:] = math.nan
        wind = self.procedure.flown_wind(values) if self.wind_summary is not None else None
        return MeasuredSample(sample.result, envelope, kept, wind)

    def _table(self, indices: np.ndarray, values: np.ndarray, flown: list[MeasuredSample]
               ) -> Table:
        """The columns of flown samples: index, seed, inputs, outputs, per-sample arrays."""
        table: Table = {"index": indices, "seed": np.full(len(indices), self.draws.seed)}
        for j, column in enumerate(self.draws.columns):
            table[column] = values[:, j]
        rows = [sample.result.row() for sample in flown]
        for name in self.procedure.output_units:
            table[name] = np.array([row[name] for row in rows],
                                   dtype=np.int64 if name == "status" else np.float64)
        if self.wind_summary is not None:
            table.update(self.wind_summary.of_many([sample.wind for sample in flown
                                                    if sample.wind is not None]))
        table["q_alpha_envelope"] = np.array([sample.envelope for sample in flown])
        histories = [sample.history for sample in flown if sample.history is not None]
        if histories:
            table.update(history_columns(histories))
        return table


class PlanningWarmUp:
    """What the local pool's processes warm while the parent makes the plan and prepares
    the job: the procedure prepared from the planning mission, whose undispersed case they
    fly, recorded and not (the same compiled functions as the job's samples; the job's own
    warm-up then only flies its undispersed sample once)."""

    def __init__(self, procedure: Procedure) -> None:
        self.procedure = procedure

    def warm(self) -> Trajectory:
        """Load every compiled function of the procedure's flights into this process."""
        procedure = self.procedure
        case = procedure.case(None)
        fly(case, procedure.info, record=False, model=procedure.model)
        return fly(case, procedure.info, record=True, model=procedure.model)

    def fly_chunk(self, indices: np.ndarray) -> Table:
        """Never called: a warm-up flies no chunk."""
        raise NotImplementedError("the planning warm-up flies no chunk")

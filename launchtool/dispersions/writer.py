"""A dispersion run's files: report.json, report.md, dispersions.h5 and the plots.

Everything is written from what the run holds: the table of one value per sample in
memory, the per-sample arrays (q-alpha envelopes, histories) from the chunk store, one
chunk in memory at a time. That one pass also copies the envelopes time-major to a
scratch file of the store, from which the q-alpha band (percentiles over the samples at
each time) is computed a block of time points at a time: memory stays bounded at any
sample count, and no output is read back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np

from launchtool import __version__
from launchtool.dispersions.executor import TimeMajorCopy
from launchtool.dispersions.histories import HISTORY_CHANNELS, HISTORY_STEP_S, PREFIX
from launchtool.dispersions.report import (
    PLOTS,
    report_document,
    report_markdown,
    sample_altitude_reference,
)
from launchtool.dispersions.run import DispersionRun
from launchtool.dispersions.samples import STATUSES
from launchtool.dispersions.statistics import band_block_columns, envelope_band, summarise
from launchtool.errors import ResultError
from launchtool.outputs.atomic import write_text_atomic
from launchtool.outputs.dispersion_plots import (
    plot_margin_distribution,
    plot_q_alpha_envelope,
    plot_sensitivity,
)
from launchtool.outputs.h5file import attach_along, attach_dimensions, dimension
from launchtool.outputs.hdf5 import DESCRIPTIONS, UNITS, atomic_h5, write_group
from launchtool.outputs.reports import write_json

SAMPLES_PER_H5_CHUNK = 1024  # rows of one compressed chunk of a per-sample array
TIMES_PER_H5_CHUNK = 16  # its time points: a sample's row or a time's column reads few chunks


def write_report(run: DispersionRun, out_dir: Path) -> dict[str, Any]:
    """Write report.json, report.md, dispersions.h5 and the plots; return the JSON.

    The small reports first: a failure writing the large HDF5 loses only the HDF5."""
    statistics = summarise(run.table, run.statistics_settings)
    document = report_document(run, statistics, run.procedure.report_blocks(run.table))
    write_json(out_dir / "report.json", document)
    write_text_atomic(out_dir / "report.md", report_markdown(document, run.procedure))
    assert run.store is not None
    q_alpha = run.store.time_major("q_alpha_envelope", run.settings.samples,
                                   run.flyer.envelope_time_s.size)
    write_samples_h5(out_dir / "dispersions.h5", run, q_alpha)
    write_plots(run, document, out_dir, q_alpha)
    return document


def write_plots(run: DispersionRun, document: dict[str, Any], out_dir: Path,
                q_alpha: TimeMajorCopy) -> None:
    """The margin distribution, the q-alpha band (of the envelopes' time-major copy), the
    drivers, and the procedure's own."""
    table, flyer = run.table, run.flyer
    fpr = document["flight_performance_reserve_kg"]
    plot_margin_distribution(table["propellant_margin_kg"], out_dir / PLOTS[0],
                             run.job.nominal_margin_kg, fpr["margin_bound_kg"], fpr["fpr_kg"],
                             fpr["gaussian_margin_bound_kg"])
    samples = run.settings.samples
    band = envelope_band(q_alpha.read, flyer.envelope_time_s.size, band_block_columns(samples))
    nominal = run.job.nominal.history
    plot_q_alpha_envelope(flyer.envelope_time_s, band, samples, out_dir / PLOTS[1],
                          run.procedure.info.mission.placards.max_q_alpha_Pa_rad,
                          (nominal["time"], nominal["q_alpha"]))
    plot_sensitivity(document["sensitivity"], out_dir / PLOTS[2])
    run.procedure.plot(table, out_dir)


def write_samples_h5(path: Path, run: DispersionRun, q_alpha: TimeMajorCopy) -> None:
    """dispersions.h5: /samples (one row per sample, every column with units), /nominal,
    /q_alpha_envelope, and with --histories /histories; attributes: mission, input hash,
    tool version, seed. The per-sample arrays stream from the committed chunks into
    datasets sized for every sample, one chunk in memory at a time, the q-alpha envelopes
    into ``q_alpha`` too; /samples is the run's table of one value per sample, already in
    memory."""
    table, flyer, store, n = run.table, run.flyer, run.store, run.settings.samples
    inputs = run.procedure.inputs
    assert store is not None and len(table["index"]) == n
    units = {"index": "1", "seed": "1", **{i.column: i.unit for i in inputs},
             **run.procedure.output_units, **flyer.wind_columns}
    with atomic_h5(path, on_disk=True) as h5:
        h5.attrs.update({"mission": run.procedure.info.mission.name,
                         "input_hash": run.input_hash, "tool_version": __version__,
                         "seed": run.settings.seed, "procedure": run.settings.procedure,
                         "model": run.settings.model, "sampling": run.settings.sampling})
        samples = h5.create_group("samples")
        for name, unit in units.items():
            dataset = samples.create_dataset(name, data=table[name])
            dataset.attrs["units"] = unit
        samples["status"].attrs["status_names"] = [str(status) for status in STATUSES]
        samples["altitude_m"].attrs["altitude_reference"] = sample_altitude_reference(
            run.procedure.info)
        for column, attributes in run.procedure.column_attributes().items():
            samples[column].attrs.update(attributes)
        for item in inputs:
            samples[item.column].attrs["target"] = item.binding.path
            if item.labels:
                samples[item.column].attrs["profiles"] = list(item.labels)
            if item.draws is not None:  # the draw's number is the sample's index
                samples[item.column].attrs.update(item.draws.identifier())
        if flyer.wind_summary is not None:
            samples["wind_tailwind_mps"].attrs.update({
                "azimuth_deg": flyer.wind_summary.azimuth_deg,
                "top_m": flyer.wind_summary.top_m,
                "description": flyer.wind_summary.describe()})
        envelope = h5.create_group("q_alpha_envelope")
        envelope.create_dataset("time", data=flyer.envelope_time_s).attrs["units"] = "s"
        groups = {"q_alpha_envelope": (envelope, "q_alpha", "Pa rad")}
        if flyer.history_time_s.size:
            histories = h5.create_group("histories")
            histories.attrs["step_s"] = HISTORY_STEP_S
            histories.create_dataset("time", data=flyer.history_time_s).attrs["units"] = "s"
            groups.update({PREFIX + channel: (histories, channel, UNITS[channel])
                           for channel in HISTORY_CHANNELS})
        arrays: dict[str, h5py.Dataset] = {}
        written = 0
        for chunk in store.tables():
            first = int(chunk["index"][0])
            rows = slice(first, first + len(chunk["index"]))  # a chunk: consecutive samples
            for name, (group, key, unit) in groups.items():
                if name not in arrays:
                    arrays[name] = _per_sample_array(group, key, n, chunk[name], unit)
                arrays[name][rows] = chunk[name]
            q_alpha.write(chunk["q_alpha_envelope"])
            written += rows.stop - rows.start
        if written != n:
            raise ResultError(f"{store.folder} holds {written} of {n} samples")
        q_alpha.finish()
        write_group(h5.create_group("nominal"), run.job.nominal)
        _name_dimensions(h5, table["index"])


SAMPLE_DESCRIPTION = "the sample's number (its index)"


def _name_dimensions(h5: h5py.File, index: np.ndarray) -> None:
    """Each group's dimensions: ``sample`` (a coordinate of the samples' numbers) in
    /samples and beside the per-sample arrays, which also run along their group's
    ``time`` (netCDF readers, xarray, name the axes so)."""
    dimension(h5["samples"], "sample", index, SAMPLE_DESCRIPTION)
    attach_along(h5["samples"], "sample")
    for name in ("q_alpha_envelope", "histories"):
        if name not in h5:
            continue
        group = h5[name]
        dimension(group, "time")
        dimension(group, "sample", index, SAMPLE_DESCRIPTION)
        for dataset in group.values():
            if dataset.ndim == 2:
                attach_dimensions(dataset, "sample", "time")


def _per_sample_array(group: h5py.Group, name: str, n: int, column: np.ndarray,
                      unit: str) -> h5py.Dataset:
    """An (n, T) dataset for one array per sample: compressed, in chunks of
    SAMPLES_PER_H5_CHUNK rows and at most TIMES_PER_H5_CHUNK time points."""
    width = column.shape[1]
    dataset = group.create_dataset(name, shape=(n, width), dtype=column.dtype,
                                   chunks=(min(n, SAMPLES_PER_H5_CHUNK),
                                           min(width, TIMES_PER_H5_CHUNK)),
                                   compression="gzip", shuffle=True)
    dataset.attrs["units"] = unit
    if name in DESCRIPTIONS:
        dataset.attrs["description"] = DESCRIPTIONS[name]
    return dataset

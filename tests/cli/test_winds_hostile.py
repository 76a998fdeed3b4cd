"""Hostile input to the winds commands: one line, exit 2, nothing written, for every case
a user's files bring (issue 23): binary, empty, oversized (plain and as a decompression
bomb), one endless line, soundings with every level missing, a month or years the file
lacks, RRA tables with a month or a level missing or a correlation outside [-1, 1], and
model files edited by hand (a wrong shape, NaN, a correlation or SD out of range)."""

from __future__ import annotations

import gzip
import shutil
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.winds_support import CAPE_MODEL, CAPE_TABLE, FULL_FORMAT, refused


def _import(source: Path, out: Path, *extra: str) -> tuple[str, ...]:
    return ("winds", "import", str(source), "--month", "1", *extra, "--out", str(out))


def test_binary_empty_and_endless_files(tmp_path: Path) -> None:
    out = tmp_path / "set"
    binary = tmp_path / "binary.txt"
    binary.write_bytes(bytes(range(256)) * 40)
    refused(*_import(binary, out), out=out, message="not text (a byte that is not UTF-8)")
    empty = tmp_path / "empty.txt"
    empty.write_bytes(b"")
    refused(*_import(empty, out), out=out, message=f"{empty}: no soundings")
    refused("winds", "fit", str(empty), "--month", "1", "--out", str(tmp_path / "m.h5"),
            out=tmp_path / "m.h5", message="neither an RRA Table I file nor an IGRA-2")
    endless = tmp_path / "endless.txt"  # 9 MB of one line: never held whole
    endless.write_bytes(b"#" + b"7" * 9_000_000)
    refused(*_import(endless, out), out=out,
            message=f"{endless}: line 1: longer than 65536 bytes: not a line of a text data file")


def test_a_file_over_the_size_limit_is_refused_before_reading(tmp_path: Path,
                                                              monkeypatch) -> None:
    """Plain: told from its size before a byte is read (a sparse 3 GB file, over the 2 GB
    default). Compressed: counted as it decompresses (a small gzip file of 50 MB of
    text, over a 10 MB limit: a decompression bomb)."""
    out = tmp_path / "set"
    sparse = tmp_path / "sparse.txt"
    with open(sparse, "wb") as handle:
        handle.seek(3 * 10**9)
        handle.write(b"\n")
    refused(*_import(sparse, out), out=out, message=f"{sparse}: is more than 2000000000 bytes "
            "of text, the limit of a data file (set LAUNCHTOOL_MAX_DATA_BYTES to change it)")
    bomb = tmp_path / "bomb.txt.gz"
    with gzip.open(bomb, "wb") as handle:
        handle.write(FULL_FORMAT.read_bytes() * 40_000)
    assert bomb.stat().st_size < 1_000_000
    monkeypatch.setenv("LAUNCHTOOL_MAX_DATA_BYTES", "10_000_000")
    refused(*_import(bomb, out), out=out, message=f"{bomb}: decompresses to more than "
            "10000000 bytes of text")
    monkeypatch.setenv("LAUNCHTOOL_MAX_DATA_BYTES", "ten")
    refused(*_import(FULL_FORMAT, out), out=out,
            message="error: LAUNCHTOOL_MAX_DATA_BYTES: must be a positive whole number")


def test_soundings_with_every_level_missing_or_outside_the_selection(tmp_path: Path) -> None:
    out = tmp_path / "set"
    missing = tmp_path / "missing.txt"  # every wind direction and speed -9999
    missing.write_text("\n".join(line if line.startswith("#") else line[:40] + "-9999 -9999"
                                 for line in FULL_FORMAT.read_text().splitlines()) + "\n")
    refused(*_import(missing, out), out=out,
            message="none of the 2 soundings of month 1 passes the checks")
    refused(*_import(missing, out), out=out, message="dropped 2 (no wind)")
    refused(*_import(FULL_FORMAT, out, "--years", "1990-1995"), out=out,
            message=f"{FULL_FORMAT}: no sounding of month 1, years 1990-1995 (the file has 3)")
    refused("winds", "import", str(FULL_FORMAT), "--month", "6", "--out", str(out), out=out,
            message="no sounding of month 6 (the file has 3)")


def test_rra_tables_with_a_month_or_a_level_missing_or_a_bad_correlation(
        tmp_path: Path) -> None:
    lines = CAPE_TABLE.read_text().splitlines()
    heads = [i for i, line in enumerate(lines) if "T A B L E  I" in line]
    out = tmp_path / "m.h5"
    no_february = tmp_path / "no_february.txt"
    no_february.write_text("\n".join(lines[:heads[1] - 1] + lines[heads[2] - 1:]) + "\n")
    refused("winds", "fit", str(no_february), "--month", "all", "--out", str(out), out=out,
            message="table 3 where table 2 of 13 belongs")
    level = next(i for i, line in enumerate(lines) if line.startswith("  1.000 "))
    no_level = tmp_path / "no_level.txt"
    no_level.write_text("\n".join(lines[:level] + lines[level + 1:]) + "\n")
    refused("winds", "fit", str(no_level), "--month", "1", "--out", str(out), out=out,
            message="table 2 (February) has other levels than table 1")
    correlated = list(lines)
    correlated[level] = correlated[level][:24] + " 1.5000" + correlated[level][31:]
    bad = tmp_path / "correlation.txt"
    bad.write_text("\n".join(correlated) + "\n")
    refused("winds", "fit", str(bad), "--month", "1", "--out", str(out), out=out,
            message=f"line {level + 1}: R(U,V) must be within -1 and 1, got 1.5")


def _edited(tmp_path: Path, name: str, edit: Callable[[h5py.Group], None]) -> Path:
    path = tmp_path / f"{name}.h5"
    shutil.copy(CAPE_MODEL, path)
    with h5py.File(path, "r+") as h5:
        edit(h5["months/01"])
    return path


def _shortened(group: h5py.Group) -> None:
    data, attributes = group["sd_east_mps"][:], dict(group["sd_east_mps"].attrs)
    del group["sd_east_mps"]
    group["sd_east_mps"] = data[:-3]
    group["sd_east_mps"].attrs.update(attributes)


def _set(name: str, value: float) -> Callable[[h5py.Group], None]:
    def edit(group: h5py.Group) -> None:
        data = group[name][:]
        data[5] = value
        group[name][...] = data
    return edit


@pytest.mark.parametrize(("name", "edit", "message"), [
    ("shape", _shortened, "months/01/sd_east_mps: shape (58,) does not match the 61 levels"),
    ("correlation", _set("correlation_east_north", 1.5),
     "months/01/correlation_east_north: must lie within -1 and 1"),
    ("sd", _set("sd_north_mps", -2.0), "months/01/sd_north_mps: standard deviations must be "
     "positive"),
    ("nan", _set("mean_east_mps", np.nan), "months/01/mean_east_mps: holds NaN"),
    ("levels", _set("altitude_m", 0.0), "months/01/altitude_m: altitudes must increase"),
])
def test_a_model_edited_by_hand_is_refused(tmp_path: Path, name: str,
                                           edit: Callable[[h5py.Group], None],
                                           message: str) -> None:
    model = _edited(tmp_path, name, edit)
    for command in (("sample", "--count", "2", "--seed", "1"), ("stats",)):
        out = tmp_path / f"out_{command[0]}"
        refused("winds", command[0], str(model), "--month", "1", *command[1:], "--out",
                str(out), out=out, message=f"{model}: {message}")

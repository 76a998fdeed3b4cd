"""A mission's ``wind`` (and a set's ``plan_wind``) naming a wind model's profile through
the commands, and ``launchtool validate`` on every way a named model can be wrong (what the
loader makes of the profiles: tests/unit/test_model_wind_profiles.py).

The profiles (docs/winds.md, "Mean and percentile profiles"): ``profile: mean`` is the
model's mean vector at every level; ``profile: percentile, percentile: P`` is, at every
level, the P-th percentile of the scalar speed, blowing along the level's mean wind; with
``azimuth_deg: A``, the P-th percentile of the component blowing from A, along it. Bad
input anywhere (a mission's wind, a set's wind or plan wind, in the mission or in a file of
its own) is one line naming the file, the field and what is wrong, exit status 2, nothing
written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import pytest
import yaml

from launchtool.winds.model import load_model, write_models
from tests.conftest import MISSIONS, run_cli_in_process
from tests.winds_support import CAPE_MODEL, MEAN, MODEL, mission_with


@pytest.mark.slow
def test_simulate_and_validate_a_model_wind(mission_copy: Path, tmp_path: Path) -> None:
    mission = mission_with(mission_copy, "mean.yaml", wind=MEAN)
    result = run_cli_in_process("validate", str(mission))
    assert result.returncode == 0, result.stderr
    assert "January mean" in result.stdout and "RRA Table I T1cap19.txt" in result.stdout
    # The mission's own steering, tuned in its design wind, falls short in January's mean
    # (exit status 1: it flew, the file is written) and inserts in calm. (The core burns
    # out before the heating falls: the fairing rides into the core2 burn, which does not
    # climb back.)
    result = run_cli_in_process("simulate", str(mission), "--out", str(tmp_path / "m.h5"))
    assert result.returncode == 1, result.stderr
    assert "did not reach insertion: impact" in result.stderr
    calm = run_cli_in_process("simulate", str(mission_with(mission_copy, "calm.yaml", wind=None)),
                              "--out", str(tmp_path / "c.h5"))
    assert calm.returncode in (0, 1), calm.stderr
    with h5py.File(tmp_path / "m.h5") as windy, h5py.File(tmp_path / "c.h5") as still:
        assert (windy["trajectory"].attrs["max_q_alpha_Pa_rad"]
                != still["trajectory"].attrs["max_q_alpha_Pa_rad"])


def test_validate_names_a_synthetic_wind_as_such() -> None:
    result = run_cli_in_process("validate", str(MISSIONS / "heavy_185km.yaml"))
    assert result.returncode == 0, result.stderr
    assert "design_cape_winter_95.csv (Synthetic stressing design wind" in result.stdout
    assert f"sample winds from {CAPE_MODEL}, plan wind {CAPE_MODEL}, January mean" in result.stdout


# -- bad input ------------------------------------------------------------------------------
def _special_models(folder: Path) -> dict[str, str]:
    """Model files that are wrong: one month only, not HDF5, HDF5 but not a model, cut
    short."""
    january = folder / "january_only.h5"
    write_models(january, [load_model(CAPE_MODEL, 1)], "January only")
    other = folder / "other.h5"
    with h5py.File(other, "w") as h5:
        h5.attrs["format"] = "launchtool trajectories"
    cut = folder / "cut.h5"
    cut.write_bytes(CAPE_MODEL.read_bytes()[:5000])
    return {"january": str(january), "other": str(other), "cut": str(cut)}


BAD_MISSION_WINDS = [
    # (the value of wind, the field path, words of the message)
    ({**MEAN, "model": "no_such_model.h5"}, "wind.model", "wind model file"),
    ({**MEAN, "model": "../winds/calm.csv"}, "wind.model", "not an HDF5 file"),
    ({**MEAN, "model": "{other}"}, "wind.model", "format: not a wind model"),
    ({**MEAN, "model": "{cut}"}, "wind.model", "HDF5 file"),
    ({**MEAN, "model": "../winds/cape_canaveral"}, "wind.model", "is a directory"),
    ({**MEAN, "month": 13}, "wind.month", "must be a calendar month 1-12 or 'annual'"),
    ({**MEAN, "month": 0}, "wind.month", "got 0"),
    ({**MEAN, "month": "July"}, "wind.month", "got 'July'"),
    ({**MEAN, "month": True}, "wind.month", "got True"),
    ({**MEAN, "model": "{january}", "month": 7}, "wind.month",
     "holds no July model (its months: 01)"),
    ({**MEAN, "model": "{january}", "month": "annual"}, "wind.month", "holds no annual model"),
    ({**MEAN, "profile": "median"}, "wind.profile", "'mean' or 'percentile'"),
    ({**MEAN, "profile": "percentile"}, "wind.percentile", "needs the percentile"),
    ({**MEAN, "profile": "percentile", "percentile": 100}, "wind.percentile",
     "less than 100"),
    ({**MEAN, "profile": "percentile", "percentile": 0}, "wind.percentile", "greater than 0"),
    ({**MEAN, "profile": "percentile", "percentile": -5}, "wind.percentile", "greater than 0"),
    ({**MEAN, "percentile": 95}, "wind.percentile", "belongs to profile percentile"),
    ({**MEAN, "azimuth_deg": 270}, "wind.azimuth_deg", "belongs to profile percentile"),
    ({**MEAN, "profile": "percentile", "percentile": 95, "azimuth_deg": 360},
     "wind.azimuth_deg", "less than 360"),
    ({"model": MODEL, "profile": "mean"}, "wind.month", "required field is missing"),
    ({"model": MODEL, "month": 1}, "wind.profile", "required field is missing"),
    ({**MEAN, "gust": 9}, "wind.gust", "unknown key"),
    (12, "wind", "must be the path of a wind file, or a wind model's profile"),
]


def _filled(value: Any, models: dict[str, str]) -> Any:
    if isinstance(value, dict) and isinstance(value.get("model"), str):
        return {**value, "model": value["model"].format(**models)}
    return value


def _one_line_error(result, file: Path, field: str, words: str) -> None:
    assert result.returncode == 2, (result.stdout, result.stderr)
    line = result.stderr.strip()
    assert "\n" not in line and "Traceback" not in line, line
    assert line.startswith(f"error: {file}: {field}: "), line
    assert words in line, line
    assert result.stdout == ""


@pytest.mark.parametrize(("value", "field", "words"), BAD_MISSION_WINDS)
def test_a_bad_mission_wind_model_is_one_line(value: Any, field: str, words: str,
                                              mission_copy: Path, tmp_path: Path) -> None:
    mission = mission_with(mission_copy, "bad.yaml", wind=_filled(value, _special_models(tmp_path)))
    _one_line_error(run_cli_in_process("validate", str(mission)), mission, field, words)
    out = tmp_path / "out.h5"
    _one_line_error(run_cli_in_process("simulate", str(mission), "--out", str(out)), mission,
                    field, words)
    assert not out.exists()


BAD_SET_WINDS = [
    # (key of the set, its value, the field path inside the set, words)
    ("wind", {"model": "no_such_model.h5", "month": 1}, "wind.model", "not found"),
    ("wind", {"model": "{other}", "month": 1}, "wind.model", "not a wind model"),
    ("wind", {"model": "{cut}", "month": 1}, "wind.model", "HDF5 file"),
    ("wind", {"model": MODEL, "month": 14}, "wind.month", "calendar month 1-12"),
    ("wind", {"model": "{january}", "month": 2}, "wind.month", "holds no February model"),
    ("wind", {"model": MODEL}, "wind.month", "give month"),
    ("wind", {"model": MODEL, "month": 1, "choose_from": "../winds/cape_winter_set"},
     "wind", "exactly one of choose_from"),
    ("wind", {"model": MODEL, "month": 1, "weights": {"a": 1.0}}, "wind.weights",
     "belong to choose_from"),
    ("wind", {"choose_from": "../winds/cape_winter_set", "month": 1}, "wind.month",
     "belongs to model"),
    ("wind", {"month": 1}, "wind", "exactly one of choose_from"),
    ("plan_wind", {**MEAN, "month": 13}, "plan_wind.month", "calendar month"),
    ("plan_wind", {**MEAN, "model": "{january}", "month": 12}, "plan_wind.month",
     "holds no December model"),
    ("plan_wind", {**MEAN, "profile": "percentile", "percentile": 100.5},
     "plan_wind.percentile", "less than 100"),
    ("plan_wind", {**MEAN, "profile": "gust"}, "plan_wind.profile", "'mean' or 'percentile'"),
    ("plan_wind", {**MEAN, "model": "../winds/calm.csv"}, "plan_wind.model",
     "not an HDF5 file"),
    ("plan_wind", {**MEAN, "model": "missing.h5"}, "plan_wind.model", "not found"),
]


@pytest.mark.parametrize(("key", "value", "field", "words"), BAD_SET_WINDS)
def test_a_bad_set_wind_model_is_one_line(key: str, value: Any, field: str, words: str,
                                          mission_copy: Path, tmp_path: Path) -> None:
    """In the mission's block (validate and dispersions refuse it) and in a dispersion
    file of its own (dispersions --dispersions refuses it), nothing written."""
    value = _filled(value, _special_models(tmp_path))
    mission = mission_with(mission_copy, "bad.yaml", **{f"dispersions__{key}": value})
    _one_line_error(run_cli_in_process("validate", str(mission)), mission,
                    f"dispersions.{field}", words)
    out = tmp_path / "out"
    _one_line_error(run_cli_in_process("dispersions", str(mission), "--samples", "3",
                                       "--out", str(out)), mission, f"dispersions.{field}",
                    words)
    block = yaml.safe_load((mission_copy / "heavy_185km.yaml").read_text())["dispersions"]
    block[key] = value
    separate = mission_copy / "set.yaml"  # beside the mission: the same relative paths
    separate.write_text(yaml.safe_dump({"dispersions": block}))
    _one_line_error(run_cli_in_process("dispersions", str(mission_copy / "heavy_185km.yaml"),
                                       "--dispersions", str(separate), "--samples", "3",
                                       "--out", str(out)), separate, field, words)
    assert not out.exists()

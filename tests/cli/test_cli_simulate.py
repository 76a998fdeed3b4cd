"""End-to-end tests of `launchtool simulate`, `validate` and `schema` on the sample missions."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from launchtool.outputs.hdf5 import UNITS
from tests.conftest import MISSIONS, run_cli, run_cli_in_process
from tests.netcdf_support import assert_reads_as_netcdf

DESIGN_DATASETS = [
    "time", "position_eci", "velocity_eci", "mass", "altitude", "latitude", "longitude",
    "speed_relative", "mach", "dynamic_pressure", "alpha", "pitch_attitude",
    "pitch_attitude_command", "thrust", "phase", "events",
]
DESIGN_ATTRIBUTES = ["status", "propellant_margin_kg", "mission", "model", "tool_version"]


@pytest.fixture(scope="module")
def heavy_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[subprocess.CompletedProcess[str], Path]:
    """Fly heavy_185km once through the CLI for the tests of this module."""
    out = tmp_path_factory.mktemp("sim") / "heavy.h5"
    result = run_cli("simulate", str(MISSIONS / "heavy_185km.yaml"), "--out", str(out))
    return result, out


def test_heavy_mission_reaches_insertion(heavy_run) -> None:
    result, out = heavy_run
    assert result.returncode == 0, result.stderr
    assert "status inserted" in result.stdout
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        assert group.attrs["status"] == "inserted"
        # Insertion on target (185 km, gamma 0) within the mission's tolerances.
        assert abs(group.attrs["insertion_altitude_m"] - 185e3) < 1000.0
        assert abs(group.attrs["insertion_flight_path_angle_deg"]) < 0.05
        # Due-east launch from 28.56 deg N: inclination a little below the latitude
        # (Earth rotation and the slight yaw of the gravity turn), never above it.
        assert 28.0 < group.attrs["insertion_inclination_deg"] < 28.562
        # Cut off at local circular speed: the orbit is near circular.
        assert group.attrs["insertion_eccentricity"] < 2e-3
        margin = group.attrs["propellant_margin_kg"]
        assert 0.0 < margin < 35000.0
        final_propellant = group["propellant_remaining"][-1]
        names = list(group["propellant_remaining"].attrs["elements"])
        assert math.isclose(final_propellant[names.index("core2")], margin, rel_tol=1e-12)
        # The printed margin is the file's.
        assert f"propellant margin {margin:.1f} kg" in result.stdout


def test_heavy_hdf5_layout_and_units(heavy_run) -> None:
    _, out = heavy_run
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        for name in DESIGN_DATASETS:
            assert name in group, name
            assert "units" in group[name].attrs, name
        for name in group:
            assert group[name].attrs["units"] == UNITS.get(name, "s" if name == "events" else "1")
        for name in DESIGN_ATTRIBUTES:
            assert name in group.attrs
        n = group["time"].shape[0]
        assert group["position_eci"].shape == (n, 3)
        assert np.all(np.diff(group["time"][:]) >= 0)
        # Mass only decreases: burning and jettison.
        assert np.all(np.diff(group["mass"][:]) <= 1e-9)
        # Events: SRM jettison at its table end (140 s), fairing jettison after max-q.
        events = {row["name"].decode(): row["time"] for row in group["events"][:]}
        assert events["jettison srm"] == pytest.approx(140.0, abs=1e-9)
        assert events["jettison fairing"] > 140.0
        # Heating at fairing jettison equals the threshold (exact event location).
        t = group["time"][:]
        i = int(np.flatnonzero(np.isclose(t, events["jettison fairing"], atol=1e-9))[0])
        assert group["heating_rate"][i] == pytest.approx(1135.0, rel=1e-6)


def test_simulate_h5_reads_as_netcdf(heavy_run) -> None:
    """xarray (h5netcdf) opens the trajectory with named dimensions and units; the
    reports' altitudes name their reference."""
    result, out = heavy_run
    sizes = assert_reads_as_netcdf(out, {"trajectory": {"time", "axis", "element", "event"}})
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        assert sizes["trajectory"]["time"] == group["time"].shape[0]
        assert list(group["element"].asstr()[:]) == list(group["propellant_remaining"]
                                                          .attrs["elements"])
        assert "insertion_perigee_altitude_m: osculating perigee radius less the " \
               "equatorial radius (6378137.0 m)" in group.attrs["altitude_reference"]
    assert "altitude 185.127 km (geodetic)" in result.stdout
    assert "(above the equatorial radius, 6378.137 km)" in result.stdout


def test_heavy_max_q_in_expected_band(heavy_run) -> None:
    """Max q of a heavy launcher is typically 30-40 kPa around 50-80 s (DESIGN.md 5)."""
    _, out = heavy_run
    with h5py.File(out) as h5:
        group = h5["trajectory"]
        q = group["dynamic_pressure"][:]
        t = group["time"][:]
        assert 30e3 < q.max() < 40e3
        assert 45.0 < t[np.argmax(q)] < 80.0
        assert group.attrs["max_dynamic_pressure_Pa"] == pytest.approx(q.max(), rel=1e-3)


def test_default_output_location(mission_copy: Path) -> None:
    result = run_cli("simulate", str(mission_copy / "small_185km.yaml"), cwd=mission_copy.parent)
    assert result.returncode == 0, result.stderr
    out = mission_copy.parent / "out" / "small_185km" / "simulate.h5"
    assert out.is_file()
    with h5py.File(out) as h5:
        assert h5["trajectory"].attrs["status"] == "inserted"
    assert not list(out.parent.glob("*.tmp"))


def test_steering_file_overrides_mission(tmp_path: Path) -> None:
    """A steering file changes the flight: a weaker pitch-over lofts the small vehicle (it
    then misses the 185 km target, cut off climbing at 542 km into an orbit that comes back
    below the surface: exit 1, the file still written)."""
    steering = tmp_path / "steering.yaml"
    steering.write_text("mission: small_185km\nphases:\n  pitch_over: {rate_deg_s: 0.6}\n")
    out = tmp_path / "s.h5"
    result = run_cli_in_process("simulate", str(MISSIONS / "small_185km.yaml"), "--steering",
                                str(steering), "--out", str(out))
    assert result.returncode == 1, result.stderr
    assert "short of orbit (suborbital), the target missed: altitude_m" in result.stderr
    with h5py.File(out) as h5:
        assert h5["trajectory"].attrs["status"] == "suborbital"
        lofted = h5["trajectory"].attrs["insertion_altitude_m"]
    assert lofted > 300e3


def test_validate_and_schema(tmp_path: Path) -> None:
    result = run_cli_in_process("validate", str(MISSIONS / "heavy_185km.yaml"))
    assert result.returncode == 0
    assert "ok" in result.stdout
    result = run_cli_in_process("schema", "--out", str(tmp_path))
    assert result.returncode == 0
    mission_schema = json.loads((tmp_path / "mission.schema.json").read_text())
    assert "phases" in mission_schema["properties"]
    assert mission_schema["additionalProperties"] is False
    vehicle_schema = json.loads((tmp_path / "vehicle.schema.json").read_text())
    assert "elements" in vehicle_schema["properties"]


def test_missed_target_exits_1_and_names_the_conditions(mission_copy: Path,
                                                       tmp_path: Path) -> None:
    """The flight inserts (cut off at circular speed) but 115 km below a 300 km target:
    exit 1, and the error line names what missed; the file is still written."""
    import yaml

    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["target"]["altitude_m"] = 300000.0
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "missed.h5"
    result = run_cli_in_process("simulate", str(mission), "--out", str(out))
    assert result.returncode == 1, result.stderr
    assert "target was missed" in result.stderr and "altitude_m" in result.stderr
    assert "flight_path_angle_deg" not in result.stderr.split("missed:")[1]
    with h5py.File(out) as h5:
        assert h5["trajectory"].attrs["status"] == "inserted"


def test_simulate_imports_neither_scipy_special_nor_linalg(tmp_path: Path) -> None:
    """`simulate` of the sample mission imports neither scipy.special nor scipy.linalg (a
    sixth of its start-up): scipy.special only where a wind model's percentile needs it,
    numba's BLAS probe skipped (launchtool/numerics.py). Compiled code still finds BLAS
    afterwards. (Numba's import reads scipy's version: the package itself is loaded.) Nor,
    printing no progress line (--quiet), rich (outputs.terminal makes its console when
    first printed to)."""
    script = "\n".join([
        "import sys",
        "from launchtool.cli import main",
        f"sys.argv = ['launchtool', 'simulate', {str(MISSIONS / 'heavy_185km.yaml')!r},"
        f" '--out', {str(tmp_path / 'heavy.h5')!r}, '--quiet']",
        "try:",
        "    main()",
        "except SystemExit as done:",
        "    assert not done.code, done.code",
        "print(sorted(name for name in sys.modules if name.startswith(('scipy.special',"
        " 'scipy.linalg', 'rich'))))",
        "import numpy as np",
        "from numba import njit",
        "print(njit(lambda a, b: np.dot(a, b))(np.arange(3.0), np.ones(3)))",
    ])
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=1200)
    assert result.returncode == 0, result.stderr
    *_, scipy_modules, dot = result.stdout.splitlines()
    assert scipy_modules == "[]"
    assert dot == "3.0"

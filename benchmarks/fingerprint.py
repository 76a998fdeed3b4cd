"""Bit-for-bit fingerprint of launchtool's figures, taken through the command line only.

A restructuring must change no number. This flies every mission in every model it takes,
the sample missions' optimisations and comparisons and the 200-sample dispersion sets of
each mode, reads the files the commands wrote (HDF5 datasets and attributes, the JSON
reports) and prints one SHA-256 per figure. Timings, paths and versions are left out:
only numbers and statuses.

    python benchmarks/fingerprint.py --out before.json        # on the old code
    python benchmarks/fingerprint.py --against before.json    # on the new: lists differences

It goes through the CLI, not the library, so that it reads the same on both sides of an
API change. Fingerprints compare runs on one machine (the same numba, numpy, CPU): a
different machine may round differently, which is not a change of the code.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parents[1]
MISSIONS = REPO / "missions"
# Attributes and report keys that are not figures of the flight.
VOLATILE = {"tool_version", "input_hash", "wall_s", "samples_per_s", "trajectories_per_s",
            "plan", "steering_sha256", "steering_file", "created", "command", "elapsed_s"}
# Attributes that label, not figures: the netCDF dimension-scale bookkeeping HDF5 keeps on a
# dataset (references to its dimensions' datasets, whose values are fingerprinted as
# datasets of their own) and the texts naming each altitude's reference.
LABELS = {"DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME", "_Netcdf4Dimid",
          "_Netcdf4Coordinates", "altitude_reference"}
DISPERSION_SAMPLES = 200
MODES = ("open_loop", "retarget", "guided")


def _cli(*args: str, cwd: Path) -> int:
    result = subprocess.run([sys.executable, "-m", "launchtool.cli", *args, "--quiet"],
                            cwd=cwd, capture_output=True, text=True)
    if result.returncode not in (0, 1):
        raise SystemExit(f"launchtool {' '.join(args)} exited {result.returncode}:\n"
                         f"{result.stderr}")
    return result.returncode


def _digest_value(digest: hashlib._Hash, value: object) -> None:
    array = np.asarray(value)
    if array.dtype.kind in "OSUV":
        digest.update(repr(value.tolist() if isinstance(value, np.ndarray) else value)
                      .encode())
    else:
        digest.update(str(array.dtype).encode() + str(array.shape).encode())
        digest.update(np.ascontiguousarray(array).tobytes())


def h5_fingerprints(path: Path, prefix: str) -> dict[str, str]:
    """One digest per dataset (its values and attributes) and one for each group's
    attributes, volatile attributes and labels (:data:`LABELS`) left out."""
    out: dict[str, str] = {}
    with h5py.File(path, "r") as h5:
        def visit(name: str, item: h5py.HLObject) -> None:
            digest = hashlib.sha256()
            if isinstance(item, h5py.Dataset):
                _digest_value(digest, item[()])
            for key in sorted(item.attrs):
                if key not in VOLATILE and key not in LABELS:
                    digest.update(key.encode())
                    _digest_value(digest, item.attrs[key])
            out[f"{prefix}:{name}"] = digest.hexdigest()[:16]

        visit("/", h5)
        h5.visititems(visit)
    return out


def _strip(document: object, work: str) -> object:
    if isinstance(document, dict):
        return {k: _strip(v, work) for k, v in document.items() if k not in VOLATILE}
    if isinstance(document, list):
        return [_strip(v, work) for v in document]
    if isinstance(document, str):
        return document.replace(work, "<work>")  # this run's temporary folder
    return document


def json_fingerprint(path: Path, prefix: str) -> dict[str, str]:
    """One digest per top-level key of a report, volatile keys left out (the temporary
    folder's name in a path replaced by ``<work>``)."""
    work = str(path.parent.parent)
    document = _strip(json.loads(path.read_text(encoding="utf-8")), work)
    assert isinstance(document, dict)
    return {f"{prefix}:{key}": hashlib.sha256(json.dumps(value, sort_keys=True).encode())
            .hexdigest()[:16] for key, value in document.items()}


def _models(mission: Path) -> tuple[str, ...]:
    text = mission.read_text(encoding="utf-8")
    if mission.parent.name == "validation":
        return () if "tumbling" in mission.name else ("3dof",)
    return ("3dof", "enhanced", "6dof") if "closed_loop: true" in text else ("3dof",)


def rigid_body_fingerprints(mission: Path) -> dict[str, str]:
    """A free rigid body (the NESC tumbling bricks, no autopilot) flies the 6DOF without
    an enhanced command history, which only the library offers (the tests do the same)."""
    from launchtool.simulation.run import fly, prepare

    problem, info, _ = prepare(mission, model="6dof")
    trajectory = fly(problem, info, model="6dof")
    out = {}
    for name, values in [("status", str(trajectory.status)), ("time_s", trajectory.time_s),
                         ("state", trajectory.state), *trajectory.history.items()]:
        digest = hashlib.sha256()
        _digest_value(digest, values)
        out[f"6dof {mission.stem}:{name}"] = digest.hexdigest()[:16]
    return out


def fingerprint(work: Path, dispersions: bool) -> dict[str, str]:
    """Every figure's digest."""
    figures: dict[str, str] = {}
    missions = sorted(MISSIONS.glob("*.yaml")) + sorted((MISSIONS / "validation").glob("*.yaml"))
    for mission in missions:
        for model in _models(mission):
            path = work / f"{mission.stem}_{model}.h5"
            _cli("simulate", str(mission), "--model", model, "--out", str(path), cwd=REPO)
            if path.is_file():
                figures.update(h5_fingerprints(path, f"simulate {mission.stem} {model}"))
        if "tumbling" in mission.name:
            figures.update(rigid_body_fingerprints(mission))
    for mission in sorted(MISSIONS.glob("*.yaml")):
        if "optimization:" not in mission.read_text(encoding="utf-8"):
            continue
        folder = work / f"optimize_{mission.stem}"
        _cli("optimize", str(mission), "--out", str(folder), cwd=REPO)
        figures.update(json_fingerprint(folder / "report.json", f"optimize {mission.stem}"))
        figures.update(h5_fingerprints(folder / "trajectory.h5", f"optimize {mission.stem}"))
    for mission in (MISSIONS / "heavy_185km.yaml", MISSIONS / "heavy_185km_guided.yaml"):
        folder = work / f"compare_{mission.stem}"
        _cli("compare", str(mission), "--out", str(folder), cwd=REPO)
        figures.update(json_fingerprint(folder / "compare.json", f"compare {mission.stem}"))
        figures.update(h5_fingerprints(folder / "compare.h5", f"compare {mission.stem}"))
    if dispersions:
        heavy = MISSIONS / "heavy_185km.yaml"
        for mode in MODES:
            folder = work / f"dispersions_{mode}"
            _cli("dispersions", str(heavy), "--mode", mode, "--samples",
                 str(DISPERSION_SAMPLES), "--out", str(folder), cwd=REPO)
            figures.update(json_fingerprint(folder / "report.json", f"dispersions {mode}"))
            figures.update(h5_fingerprints(folder / "dispersions.h5", f"dispersions {mode}"))
    return figures


def main() -> None:
    """Take the fingerprint; write it, or compare it with an earlier one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the fingerprint (JSON) here")
    parser.add_argument("--against", type=Path, help="compare with this earlier fingerprint")
    parser.add_argument("--no-dispersions", action="store_true",
                        help="skip the dispersion sets (the slowest part)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        figures = fingerprint(Path(tmp), not args.no_dispersions)
    if args.out is not None:
        args.out.write_text(json.dumps(figures, indent=1, sort_keys=True) + "\n")
    print(f"{len(figures)} figures fingerprinted")
    if args.against is not None:
        before = json.loads(args.against.read_text(encoding="utf-8"))
        changed = sorted(k for k in before.keys() & figures.keys() if before[k] != figures[k])
        gone = sorted(before.keys() - figures.keys())
        new = sorted(figures.keys() - before.keys())
        for label, names in (("changed", changed), ("missing now", gone), ("new", new)):
            for name in names:
                print(f"{label}: {name}")
        if changed or gone:
            raise SystemExit(f"{len(changed)} figures changed, {len(gone)} missing")
        print("every figure is as before, bit for bit")


if __name__ == "__main__":
    main()

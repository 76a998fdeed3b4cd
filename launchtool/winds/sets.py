"""Writing a wind set: a folder of profile CSV files (``altitude_m,speed_mps,direction_deg``
under a provenance header, the format of winds/README.md) and its ``manifest.json``.

A set folder must hold nothing but its set (the loader reads every ``.csv``/``.yaml`` in
it), so a run writes into a new or empty folder, or over a set this tool wrote: the
previous set's profiles that this run does not rewrite are removed once the new ones are
written (a smaller set must not keep stale members). A profile file launchtool did not
write, or one edited since, is never replaced.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

import launchtool.interruption as interruption
from launchtool import __version__
from launchtool.config.wind import CSV_COLUMNS
from launchtool.errors import InputError
from launchtool.outputs.atomic import write_texts_together
from launchtool.outputs.manifest import FolderRun, sha256_file
from launchtool.outputs.safety import check_output_folder, read_manifest

SET_COMMANDS = ("winds import", "winds sample")
PROFILE_SUFFIXES = (".csv", ".yaml", ".yml")


def speed_direction(east: np.ndarray, north: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and the direction the wind blows FROM (deg, [0, 360); 0 when calm)."""
    speed = np.hypot(east, north)
    direction = np.degrees(np.arctan2(-east, -north)) % 360.0
    return speed, np.where(speed > 0, direction, 0.0)


def profile_csv(altitude_m: np.ndarray, east: np.ndarray, north: np.ndarray,
                comments: Iterable[str]) -> str:
    """A profile as the CSV the loader reads, ``comments`` as its header lines."""
    speed, direction = speed_direction(east, north)
    lines = [f"# {line}" if line else "#" for line in comments]
    lines.append(f"# written by launchtool {__version__}")
    lines.append(",".join(CSV_COLUMNS))
    previous = None
    for z, s, d in zip(altitude_m, speed, direction, strict=True):
        text_z, text_d = f"{z:.3f}", f"{d:.3f}"
        if text_d == "360.000":  # rounds up onto 360: the same direction is 0
            text_d = "0.000"
        if previous is not None and float(text_z) <= previous:
            raise ValueError(f"levels {previous} and {z} coincide at 1 mm")
        previous = float(text_z)
        lines.append(f"{text_z},{s:.4f},{text_d}")
    return "\n".join(lines) + "\n"


def _stray_profiles(folder: Path, ours: dict[str, str]) -> list[str]:
    return sorted(p.name for p in folder.iterdir()
                  if p.suffix.lower() in PROFILE_SUFFIXES and p.name not in ours)


def check_set_folder(folder: Path, names: Iterable[str], inputs: dict[Path, str]
                     ) -> dict[str, str]:
    """Refuse (InputError) a set folder that holds profiles this tool did not write, or
    edited since, and whatever :func:`check_output_folder` refuses. Returns the previous
    set's files (name -> sha256) when the folder holds one."""
    names = list(names)
    if folder.is_dir() and not folder.is_symlink():
        manifest = read_manifest(folder)
        previous: dict[str, str] = {}
        if manifest is not None and manifest.get("command") in SET_COMMANDS:
            previous = {name: digest for name, digest in manifest["files"].items()
                        if "/" not in name}
        stray = _stray_profiles(folder, previous)
        if stray:
            more = f" and {len(stray) - 1} more" if len(stray) > 1 else ""
            raise InputError(str(folder), "", f"holds wind profiles launchtool did not write "
                             f"({stray[0]}{more}); a wind set folder holds only its set: "
                             "name a new or empty folder")
        for name, digest in previous.items():
            path = folder / name
            if path.is_file() and not path.is_symlink() and sha256_file(path) != digest:
                raise InputError(str(path), "", "was edited since launchtool wrote it (its "
                                 "sha256 differs from the set's manifest.json): not replaced;"
                                 " name another folder")
        check_output_folder(folder, names, inputs, force=False)
        return previous
    check_output_folder(folder, names, inputs, force=False)
    return {}


def write_set(folder: Path, files: dict[str, str], command: str, inputs: dict[Path, str],
              settings: dict) -> list[Path]:
    """Write the set's profile files (name -> text), remove the previous set's others,
    then the manifest. Returns the paths written."""
    previous = check_set_folder(folder, files, inputs)
    written = [folder / name for name in files]
    # A signal while the set is written (a second or so) waits for the set and its
    # manifest to be complete, then stops the command (exit 130): never half a set under
    # the final names. A failure writes none of the profiles (write_texts_together).
    with interruption.graceful(), FolderRun(folder, command, inputs, settings):
        write_texts_together(dict(zip(written, files.values(), strict=True)))
        for name in sorted(set(previous) - set(files)):
            path = folder / name
            if path.suffix.lower() in PROFILE_SUFFIXES and path.is_file() and not (
                    path.is_symlink()):
                path.unlink()
    interruption.check()
    return written

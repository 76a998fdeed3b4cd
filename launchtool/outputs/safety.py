"""What ``--out`` may name, checked before a run starts.

An atomic rename replaces whatever the final name holds, so before any work: an output must
not be one of the run's input files, a symbolic link, a folder where a file goes, a device,
FIFO or socket, nor an existing regular file that is not this tool's output (unless
``--force``). Refusals are :class:`InputError` (one line, exit status 2). Then
:func:`probe_folder` proves the folder writable (OutputError, exit status 3) and
:func:`remove_stale_temporaries` clears what a killed run left.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from launchtool import __version__
from launchtool.errors import InputError
from launchtool.outputs.atomic import TEMPORARY, OutputError, reason, temporary_path

if TYPE_CHECKING:
    from launchtool.config.files import LoadedMission

MANIFEST = "manifest.json"
REPORTS = ("report.json", "compare.json")  # a folder holding one of ours is a run folder
YAML_MARKER = "# written by launchtool"  # first line of the YAML files the tool writes
SIMULATE_FILE = "simulate.h5"  # `simulate --out FOLDER` writes FOLDER/simulate.h5
# Sub-folders a run writes with its own optimisation (covered by the parent's manifest).
NESTED_RUN_FOLDERS = ("plan_3dof", "plain_3dof", "plan")
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"

# The files each folder command may write (relative to --out). Kept in step with the writers
# by tests/cli/test_output_safety.py; a name missed here is still never replaced when it is a
# link or special file (atomic.refuse_non_file), only later (exit status 3).
_OPTIMIZE_FILES = ("initial_steering.yaml", "optimized_steering.yaml", "report.json",
                   "report.md", "trajectory.h5")
_COMPARE_FILES = ("compare.h5", "compare.json", "compare.md", "pitch_attitude.png",
                  "alpha.png", "q_alpha.png", "gimbal.png", "attitude_difference.png",
                  "steering_3dof.yaml", "steering_enhanced.yaml", "steering_6dof.yaml")
_DISPERSIONS_FILES = ("dispersions.h5", "report.json", "report.md", "margin_distribution.png",
                      "q_alpha_envelope.png", "sensitivity.png", "insertion_scatter.png")
_AVAILABILITY_FILES = ("availability.h5", "report.json", "report.md", "availability.png")
_PERFORMANCE_FILES = ("report.json", "report.md", "performance.csv", "performance.h5",
                      "payload.png")
# Emptied by a fresh run.
SCRATCH_FOLDERS = {"dispersions": (".chunks",), "availability": (".chunks",),
                   "performance": (".chunks",)}


def run_files(command: str, *, model: str = "3dof", steering_given: bool = False,
              only: int | None = None) -> list[str]:
    """The files (relative paths) ``command`` writes into its output folder."""
    plan = [f"plan/{name}" for name in _OPTIMIZE_FILES]
    if command == "optimize":
        nested = [f"plain_3dof/{n}" for n in _OPTIMIZE_FILES] if model != "3dof" else []
        return [*_OPTIMIZE_FILES, *nested]
    if command == "compare":
        nested = [] if steering_given else [f"plan_3dof/{n}" for n in _OPTIMIZE_FILES]
        return [*_COMPARE_FILES, *nested]
    if command == "dispersions":
        own = [f"sample_{only}.h5"] if only is not None else list(_DISPERSIONS_FILES)
        return [*own, *([] if steering_given else plan)]
    if command == "availability":
        return [*_AVAILABILITY_FILES, *([] if steering_given else plan)]
    if command == "performance":
        return list(_PERFORMANCE_FILES)
    raise ValueError(f"no folder outputs for {command!r}")


def mission_inputs(loaded: LoadedMission, steering: Path | None = None) -> dict[Path, str]:
    """The files a mission run reads, by role."""
    inputs = {loaded.mission_path: "mission file", loaded.vehicle_path: "vehicle file"}
    if loaded.wind_path is not None:
        inputs[loaded.wind_path] = "wind file"
    if steering is not None:
        inputs[steering] = "steering file"
    return inputs


def marked_yaml(text: str, what: str) -> str:
    """A YAML document the tool writes, its first line marked as ours (is_tool_output)."""
    return f"{YAML_MARKER} {__version__}: {what}\n{text}"


def _mode(path: Path) -> int | None:
    try:
        return os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None


def _same(a: Path, b: Path) -> bool:
    """Whether two names reach the same file (links and hard links included)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def _input_role(path: Path, inputs: dict[Path, str]) -> str | None:
    return next((role for file, role in inputs.items() if _same(path, file)), None)


def _refuse(path: Path, problem: str) -> None:
    raise InputError(str(path), "", problem)


def tool_output_kind(path: Path) -> str | None:
    """Which of this tool's outputs a regular file recognisably is: ``hdf5`` (a root
    ``tool_version`` attribute), ``json`` (a ``tool_version`` key), ``yaml`` (the tool's
    first line); None when it is not recognisably ours."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(len(HDF5_SIGNATURE))
            if head == HDF5_SIGNATURE:
                import h5py

                with h5py.File(path, "r") as h5:
                    return "hdf5" if "tool_version" in h5.attrs else None
            handle.seek(0)
            if path.suffix.lower() == ".json":
                document = json.loads(handle.read().decode("utf-8"))
                return "json" if isinstance(document, dict) and "tool_version" in document else None
            if path.suffix.lower() in (".yaml", ".yml"):
                return "yaml" if handle.readline().decode("utf-8").startswith(YAML_MARKER) else None
    except Exception:  # unreadable or malformed (h5py raises several kinds): not ours
        return None
    return None


def is_tool_output(path: Path) -> bool:
    """Whether a regular file is recognisably one of this tool's outputs."""
    return tool_output_kind(path) is not None


def _kind_of_name(path: Path) -> str | None:
    return {".h5": "hdf5", ".json": "json", ".yaml": "yaml"}.get(path.suffix.lower())


def read_manifest(folder: Path) -> dict | None:
    """``folder``'s manifest when it is one of ours (a file of that name may be anything)."""
    path = folder / MANIFEST
    if _mode(path) is None or not path.is_file():
        return None
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if isinstance(document, dict) and "tool_version" in document and isinstance(
            document.get("files"), dict):
        return document
    return None


def has_tool_report(folder: Path) -> bool:
    """Whether ``folder`` holds one of the tool's JSON reports."""
    return any((folder / name).is_file() and is_tool_output(folder / name) for name in REPORTS)


def folder_is_ours(folder: Path) -> bool:
    """Whether ``folder`` is a run folder of this tool (its files are then ours)."""
    return read_manifest(folder) is not None or has_tool_report(folder)


def check_output_target(path: Path, inputs: dict[Path, str], force: bool,
                        ours: bool = False, kind: str | None = None) -> None:
    """Refuse (InputError) a file output that would destroy something. ``ours``: the file
    sits in one of the tool's run folders, so it is a previous run's; else it must be
    recognisably the tool's output of the ``kind`` about to be written (default: by its
    name's suffix), so `simulate --out` never turns an optimised steering into HDF5."""
    role = _input_role(path, inputs)
    if role is not None:
        _refuse(path, f"is this run's {role}: an output never replaces an input")
    mode = _mode(path)
    if mode is None:
        return
    if stat.S_ISLNK(mode):
        _refuse(path, "is a symbolic link: an output never replaces a link (name the real path)")
    if stat.S_ISDIR(mode):
        _refuse(path, "is a folder where an output file goes: not replaced")
    if not stat.S_ISREG(mode):
        _refuse(path, "is a special file (device, FIFO or socket), not an output: not replaced")
    if force or ours:
        return
    existing = tool_output_kind(path)
    if existing is None:
        _refuse(path, "exists and is not a launchtool output: give --force to replace it")
    wanted = kind or _kind_of_name(path)
    if wanted is not None and existing != wanted:
        _refuse(path, f"is a launchtool {existing} output; this writes {wanted}: give "
                "--force to replace it")


def output_file(out: Path, default_name: str) -> Path:
    """``--out`` of a one-file command: an existing folder (not a link to one) means
    ``FOLDER/default_name``."""
    mode = _mode(out)
    return out / default_name if mode is not None and stat.S_ISDIR(mode) else out


def check_output_folder(folder: Path, names: Iterable[str], inputs: dict[Path, str],
                        force: bool, scratch: Iterable[str] = ()) -> None:
    """Refuse (InputError) an output folder that would destroy something: the folder
    itself, the files ``names`` the run writes into it (and its manifest), the sub-folders
    they go to and the ``scratch`` folders the run empties."""
    role = _input_role(folder, inputs)
    if role is not None:
        _refuse(folder, f"is this run's {role}: an output never replaces an input")
    mode = _mode(folder)
    if mode is None:
        return
    if stat.S_ISLNK(mode):
        _refuse(folder, "is a symbolic link: an output folder is never a link (name the real "
                "path)")
    if stat.S_ISREG(mode):
        _refuse(folder, "is a file, not a folder: this command writes a folder of files "
                "(--force never turns a file into a folder)")
    if not stat.S_ISDIR(mode):
        _refuse(folder, "is a special file (device, FIFO or socket), not a folder")
    ours = folder_is_ours(folder)
    names = [*names, MANIFEST]
    subfolders = sorted({str(Path(n).parent) for n in names} - {"."} | set(scratch))
    for sub in subfolders:
        sub_mode = _mode(folder / sub)
        if sub_mode is not None and not stat.S_ISDIR(sub_mode):
            what = "a symbolic link" if stat.S_ISLNK(sub_mode) else "not a folder"
            _refuse(folder / sub, f"is {what}: the run writes a folder of files there")
    nested_ours = {sub: ours or folder_is_ours(folder / sub) for sub in subfolders}
    for name in names:
        sub = str(Path(name).parent)
        check_output_target(folder / name, inputs, force, nested_ours.get(sub, ours))


def probe_folder(folder: Path, output: Path | None = None) -> None:
    """Prove that files can be created in ``folder`` before the work starts: create it,
    write and remove a probe file (OutputError naming ``output`` when not). The folders the
    probe created are removed again, so a run refused later for bad input leaves nothing;
    the writes create them once more."""
    named = output or folder
    created: list[Path] = []
    existing = folder
    while _mode(existing) is None and existing.parent != existing:
        created.append(existing)
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(named, f"cannot be written: {existing} is not a folder")
    probe = temporary_path(folder / "launchtool-probe")  # a stale one matches TEMPORARY
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with open(probe, "xb") as handle:
            handle.write(b"probe\n")
        probe.unlink()
    except OSError as error:
        raise OutputError(named, f"cannot be written in {folder}: {reason(error)}") from None
    finally:
        with contextlib.suppress(OSError):
            probe.unlink(missing_ok=True)
        for path in created:  # deepest first
            with contextlib.suppress(OSError):
                path.rmdir()


def process_alive(pid: object) -> bool:
    """Whether process ``pid`` exists (another user's counts as alive)."""
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    except (OSError, OverflowError):
        return False
    return True


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (ours counts as dead: nothing of this process is
    being written when a run starts)."""
    return pid != os.getpid() and process_alive(pid)


def remove_stale_temporaries(folder: Path, name: str | None = None) -> list[Path]:
    """Remove the temporary files (``.NAME.PID.tmp``, atomic.TEMPORARY) that killed runs
    left in ``folder`` (only those of ``name`` when given); a live process's are kept, it
    may be writing them. Returns what was removed."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = TEMPORARY.match(entry.name)
        if match is None or (name is not None and match["name"] != name):
            continue
        if not entry.is_file(follow_symlinks=False) or _alive(int(match["pid"])):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed

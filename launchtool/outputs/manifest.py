"""A run's output folder stays consistent through a crash, and readers check it.

A folder command (optimize, compare, dispersions) runs inside :class:`FolderRun`. Before the
work it proves the folder writable and removes the temporary files of killed runs. Just
before the run's first file lands it removes the previous run's ``manifest.json`` (so a run
refused for bad input, or one that fails before writing anything, leaves the previous
folder as it was); at the end it writes ``manifest.json`` LAST, atomically: every file of
the run with its sha256, the tool version and the input hash. A folder with fresh files but
no manifest is therefore an unfinished run, whatever its stale files say.
:func:`check_steering_source` refuses a ``--steering`` file such a folder does not vouch for.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any

from launchtool import __version__
from launchtool.errors import InputError
from launchtool.outputs.atomic import OutputError, reason, watching, write_text_atomic
from launchtool.outputs.folder_lock import folder_lock
from launchtool.outputs.safety import (
    MANIFEST,
    NESTED_RUN_FOLDERS,
    folder_is_ours,
    has_tool_report,
    probe_folder,
    read_manifest,
    remove_stale_temporaries,
)


def sha256_file(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def input_digest(files: Iterable[Path], settings: dict[str, Any]) -> str:
    """SHA-256 over the bytes of every input file and the run's settings. Each file enters
    by its own hash, in sorted order: how a path is spelt does not change it."""
    digests = []
    for path in {Path(p) for p in files}:
        try:
            digests.append(sha256_file(path))
        except OSError as error:
            raise InputError(str(path), "", f"cannot be read: {reason(error)}") from None
    digest = hashlib.sha256()
    for item in sorted(digests):
        digest.update(bytes.fromhex(item))
    digest.update(json.dumps(settings, sort_keys=True, default=str).encode())
    return digest.hexdigest()


class FolderRun:
    """The output folder of one run: ``with FolderRun(...) as run:`` around the work and
    every write. On success the manifest is written; on a write failure (OutputError) the
    files already written are kept and listed in a manifest marked ``complete: false``;
    on any other failure or a signal no manifest is written (the folder reads as
    unfinished). ``manifest=False`` (``dispersions --only``) adds a file to a finished run's
    folder without touching its manifest. ``input_hash``: the run's own, over the inputs it
    read (dispersions), instead of one over the files read again here."""

    def __init__(self, folder: Path, command: str, inputs: Iterable[Path],
                 settings: dict[str, Any] | None = None, manifest: bool = True,
                 input_hash: str | None = None) -> None:
        self.folder = folder
        self.command = command
        self.inputs = sorted({Path(p) for p in inputs}, key=str)
        self.settings = {"command": command, **(settings or {})}
        self.manifest = manifest
        self.input_hash = input_hash or ""  # the given one, or set at the start
        self.files: dict[str, Path] = {}  # relative POSIX path -> path, as written
        self._cleared = False
        self._previous: str | None = None  # the removed manifest, while nothing is written
        self._stack = contextlib.ExitStack()

    @property
    def manifest_path(self) -> Path:
        """Where the manifest goes."""
        return self.folder / MANIFEST

    def _relative(self, path: Path) -> str | None:
        relative = Path(os.path.relpath(os.path.abspath(path), os.path.abspath(self.folder)))
        if relative.parts[:1] in ((), (os.curdir,), (os.pardir,)):
            return None
        return relative.as_posix()

    def __enter__(self) -> FolderRun:
        # One writer per folder: before anything of the folder is read or removed.
        self._stack.enter_context(folder_lock(self.folder, self.command))
        try:
            probe_folder(self.folder)
            for sub in (".", *NESTED_RUN_FOLDERS):
                remove_stale_temporaries(self.folder / sub)
            if not self.input_hash:
                self.input_hash = input_digest(self.inputs, self.settings)
            self._stack.enter_context(watching(self))
        except BaseException:
            self._stack.close()  # __exit__ is not called: release the lock here
            raise
        return self

    def before_write(self, final: Path) -> None:
        """The run's first write into the folder removes the previous run's manifest."""
        if not self.manifest or self._cleared or self._relative(final) is None:
            return
        self._cleared = True
        path = self.manifest_path
        try:
            if stat.S_ISREG(os.lstat(path).st_mode):
                self._previous = path.read_text(encoding="utf-8")
                path.unlink()
        except FileNotFoundError:
            pass
        except OSError as error:
            raise OutputError(path, "the previous run's manifest cannot be removed: "
                              f"{reason(error)}") from None

    def written(self, final: Path) -> None:
        """Record a file of the run (the manifest itself is not listed)."""
        relative = self._relative(final)
        if relative is not None and relative != MANIFEST:
            self.files[relative] = final

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self._stack.close()
        if not self.manifest:
            return
        if kind is None:
            self._write(complete=True)
        elif not self.files:
            self._restore()
        elif isinstance(error, OutputError):
            self._keep_what_was_written(error)

    def _restore(self) -> None:
        """Nothing of this run landed: put the previous run's manifest back."""
        if self._previous is not None:
            with contextlib.suppress(OutputError):
                write_text_atomic(self.manifest_path, self._previous)

    def _keep_what_was_written(self, error: OutputError) -> None:
        """A write failed mid-run: the files already written are results; list them. The
        previous run's version of the failed file would sit, stale, beside them: removed."""
        failed = self._relative(error.path)
        if failed is not None and failed not in self.files:
            with contextlib.suppress(OSError):
                if stat.S_ISREG(os.lstat(error.path).st_mode):
                    error.path.unlink()
        try:
            self._write(complete=False, failed=failed or str(error.path))
        except OutputError:
            return  # the folder reads as unfinished
        error.problem += f"; the files written before it are listed in {self.manifest_path}"

    def _write(self, complete: bool, failed: str | None = None) -> None:
        files = {}
        for relative, path in sorted(self.files.items()):
            try:
                files[relative] = sha256_file(path)
            except OSError as problem:
                raise OutputError(path, f"cannot be read back: {reason(problem)}") from None
        document: dict[str, Any] = {
            "tool_version": __version__, "command": self.command, "complete": complete,
            "input_hash": self.input_hash, "inputs": [str(p) for p in self.inputs],
            "files": files}
        if failed is not None:
            document["failed"] = failed
        write_text_atomic(self.manifest_path, json.dumps(document, indent=2) + "\n")


def check_steering_source(path: Path, data: bytes | None = None) -> None:
    """Refuse (InputError) a steering file from a run folder that does not vouch for it:
    its bytes (``data``, when the caller has read them) differ from the folder's manifest,
    or the folder has the tool's report but no manifest (the run that wrote it was
    interrupted). A file in a sub-folder of a run (``plan_3dof/``, ``plain_3dof/``,
    ``plan/``) is judged by its parent's manifest."""
    real = Path(os.path.realpath(path))  # a link to a run's file is that run's file
    folder = real.parent
    run_folder, relative = folder, real.name
    if folder.name in NESTED_RUN_FOLDERS and folder_is_ours(folder.parent):
        run_folder, relative = folder.parent, f"{folder.name}/{real.name}"
    manifest = read_manifest(run_folder)
    if manifest is not None:
        expected = manifest["files"].get(relative)
        if expected is not None and expected != (
                sha256_file(real) if data is None else hashlib.sha256(data).hexdigest()):
            raise InputError(str(path), "", f"differs from what the run wrote (sha256 in "
                             f"{run_folder / MANIFEST}): edited or stale; rerun "
                             f"{manifest.get('command', 'the run')}, or copy the file out "
                             "of its run folder to use it as it is")
        return
    if has_tool_report(run_folder) or has_tool_report(folder):
        raise InputError(str(path), "", f"{run_folder} has the tool's report but no {MANIFEST}"
                         ": the run that wrote it did not finish; rerun it")

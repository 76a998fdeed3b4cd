"""Write output files under a temporary name and rename them when complete.

Every output goes through :func:`atomic_path`: the data is written to ``.NAME.PID.tmp``
beside the final name (:func:`temporary_path`; :data:`TEMPORARY` matches it, so a later run
can remove what a killed one left) and renamed onto ``NAME`` only when complete. A write
that fails raises :class:`OutputError` (one line, exit status 3) after removing the
temporary file. Watchers (:func:`watching`) hear of every write: a run's output folder uses
them to drop the previous run's manifest before its first file lands and to list the files
of the run (``launchtool.outputs.manifest``).
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Protocol

# ``.NAME.PID.tmp``: the temporary beside an output while it is written.
TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<pid>[0-9]+)\.tmp$")


class OutputError(Exception):
    """An output could not be written: the path and what failed. The CLI prints
    ``error: PATH: PROBLEM`` and exits with status 3."""

    def __init__(self, path: Path, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message as shown to the user."""
        return f"{self.path}: {self.problem}"


class WriteWatcher(Protocol):
    """Told about each atomic write: before it starts and once it is under its final name."""

    def before_write(self, final: Path) -> None: ...

    def written(self, final: Path) -> None: ...


_watchers: list[WriteWatcher] = []


@contextlib.contextmanager
def watching(watcher: WriteWatcher) -> Iterator[None]:
    """Within this block ``watcher`` hears of every atomic write of this process."""
    _watchers.append(watcher)
    try:
        yield
    finally:
        _watchers.remove(watcher)


def temporary_path(final: Path, pid: int | None = None) -> Path:
    """The temporary name of ``final`` while this process (or ``pid``) writes it."""
    return final.with_name(f".{final.name}.{os.getpid() if pid is None else pid}.tmp")


def reason(error: BaseException) -> str:
    """What an I/O error says, briefly and on one line: the system's words for its errno
    when it has one, else its message."""
    number = getattr(error, "errno", None)
    text = os.strerror(number) if isinstance(number, int) and number > 0 else (
        str(error) or type(error).__name__)
    text = " ".join(text.split())
    return text if len(text) <= 200 else text[:197] + "..."


def refuse_non_file(final: Path) -> None:
    """Raise OutputError when ``final`` exists and is not a regular file: a rename would
    replace a symbolic link (not its target), a folder or a device node."""
    try:
        mode = os.lstat(final).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    if stat.S_ISLNK(mode):
        raise OutputError(final, "is a symbolic link: not replaced")
    if stat.S_ISDIR(mode):
        raise OutputError(final, "is a folder: not replaced")
    if not stat.S_ISREG(mode):
        raise OutputError(final, "is a special file (device, FIFO or socket): not replaced")


@contextlib.contextmanager
def atomic_path(final: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``final``; rename onto it only if the block succeeds.

    A failed or interrupted write never leaves a half-written file under the final name,
    nor the temporary file. An OSError of the block or the rename becomes
    :class:`OutputError`.
    """
    for watcher in list(_watchers):
        watcher.before_write(final)
    refuse_non_file(final)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(final, f"its folder cannot be created: {reason(error)}") from None
    temporary = temporary_path(final)
    try:
        yield temporary
        refuse_non_file(final)  # a link or device may have appeared while we wrote
        os.replace(temporary, final)
    except OSError as error:
        raise OutputError(final, f"could not be written: {reason(error)}") from None
    finally:
        with contextlib.suppress(OSError):
            temporary.unlink(missing_ok=True)
    for watcher in list(_watchers):
        watcher.written(final)


def write_texts_together(files: dict[Path, str]) -> None:
    """Write several text files as one: every file is written to its temporary name first,
    then all are renamed into place with Ctrl-C and SIGTERM held until the last rename (the
    caller checks ``interruption.check()`` once its run is complete). An interruption or a
    failure while they are written leaves none of them under its final name, and no
    temporary file."""
    import launchtool.interruption as interruption

    staged: list[tuple[Path, Path]] = []
    try:
        for final, text in files.items():
            refuse_non_file(final)
            try:
                final.parent.mkdir(parents=True, exist_ok=True)
                temporary = temporary_path(final)
                staged.append((temporary, final))
                temporary.write_text(text, encoding="utf-8")
            except OSError as error:
                raise OutputError(final, f"could not be written: {reason(error)}") from None
        with interruption.graceful():  # the renames are not interrupted half way
            for temporary, final in staged:
                for watcher in list(_watchers):
                    watcher.before_write(final)
                refuse_non_file(final)
                try:
                    os.replace(temporary, final)
                except OSError as error:
                    raise OutputError(final, f"could not be written: {reason(error)}") from None
                for watcher in list(_watchers):
                    watcher.written(final)
    finally:
        for temporary, _ in staged:
            with contextlib.suppress(OSError):
                temporary.unlink(missing_ok=True)


def write_text_atomic(final: Path, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(final) as tmp:
        tmp.write_text(text, encoding="utf-8")

"""Data files read line by line: plain text, or gzip- or xz-compressed (told apart by their
first bytes, not by the name).

A sounding archive is a data file, not a configuration file: it is streamed, so the 10 MB
limit of the YAML inputs does not apply (an IGRA-2 station's period of record is hundreds
of megabytes); what a reader keeps is bounded by what it selects. Two limits keep a
hostile file from exhausting the machine: a data file holds at most
``LAUNCHTOOL_MAX_DATA_BYTES`` (2 GB by default) of text once decompressed, which also
stops a decompression bomb, and no line is longer than :data:`MAX_LINE_BYTES` (the
longest line of an IGRA-2 or RRA file is under 200 characters).
"""

from __future__ import annotations

import gzip
import lzma
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from launchtool.config.loading import NOT_FOUND, byte_limit, file_problem
from launchtool.errors import InputError

XZ_MAGIC = b"\xfd7zXZ\x00"
GZIP_MAGIC = b"\x1f\x8b"


def compression(path: Path) -> str:
    """``xz``, ``gzip`` or ``none``: what the file's first bytes say it is (InputError
    when it is not a readable regular file)."""
    problem = file_problem(path)
    if problem is not None:
        raise InputError(str(path), "", "file not found" if problem == NOT_FOUND else problem)
    try:
        with open(path, "rb") as handle:
            head = handle.read(len(XZ_MAGIC))
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read file ({exc.strerror or exc})") from None
    if head.startswith(XZ_MAGIC):
        return "xz"
    if head.startswith(GZIP_MAGIC):
        return "gzip"
    return "none"


def _open(path: Path, kind: str) -> BinaryIO:
    if kind == "xz":
        return lzma.open(path, "rb")  # type: ignore[return-value]
    if kind == "gzip":
        return gzip.open(path, "rb")  # type: ignore[return-value]
    return open(path, "rb")


BLOCK_BYTES = 1 << 22  # decompressed bytes read at a time
MAX_LINE_BYTES = 1 << 16
NEWLINE = b"\n"
DEFAULT_MAX_DATA_BYTES = 2_000_000_000
MAX_DATA_BYTES_VARIABLE = "LAUNCHTOOL_MAX_DATA_BYTES"


def max_data_bytes() -> int:
    """The most text a data file may hold, decompressed: ``LAUNCHTOOL_MAX_DATA_BYTES`` or
    2 GB."""
    return byte_limit(MAX_DATA_BYTES_VARIABLE, DEFAULT_MAX_DATA_BYTES)


def _too_much(path: Path, limit: int, compressed: bool) -> InputError:
    what = "decompresses to" if compressed else "is"
    return InputError(str(path), "", f"{what} more than {limit} bytes of text, the limit of a "
                      f"data file (set {MAX_DATA_BYTES_VARIABLE} to change it)")


def line_blocks(path: Path) -> Iterator[tuple[int, list[str]]]:
    """The lines of a text data file (without their line ends) in blocks, each with the
    number of its first line, decompressing on the fly. Undecodable text and truncated or
    corrupt compressed data are InputErrors naming the line."""
    kind = compression(path)
    limit = max_data_bytes()
    if kind == "none" and path.stat().st_size > limit:
        raise _too_much(path, limit, False)  # told before a byte is read
    number = 1  # of the next line
    tail = b""
    read = 0
    try:
        with _open(path, kind) as stream:
            while True:
                chunk = stream.read(BLOCK_BYTES)
                read += len(chunk)
                if read > limit:
                    raise _too_much(path, limit, kind != "none")
                data = tail + chunk
                if not chunk:  # the end: the last line may lack its line end
                    if data:
                        yield number, [_decode(path, number, data)]
                    return
                cut = data.rfind(b"\n") + 1
                data, tail = data[:cut], data[cut:]
                if len(tail) > MAX_LINE_BYTES:
                    line = number + data.count(NEWLINE)
                    raise InputError(str(path), f"line {line}",
                                     f"longer than {MAX_LINE_BYTES} bytes: not a line of a "
                                     "text data file")
                if not data:
                    continue
                try:
                    decoded = data.decode("utf-8")
                except UnicodeDecodeError:
                    for offset, line in enumerate(data.split(b"\n")):
                        _decode(path, number + offset, line)
                    raise
                text = decoded.split("\n")[:-1]
                if "\r" in decoded:  # CRLF line ends
                    text = [line.rstrip("\r") for line in text]
                yield number, text
                number += len(text)
    except (lzma.LZMAError, EOFError, gzip.BadGzipFile, zlib.error) as exc:
        raise InputError(str(path), f"after line {number - 1}",
                         f"{kind} data is truncated or corrupt ({exc})") from None
    except OSError as exc:
        raise InputError(str(path), f"after line {number - 1}",
                         f"cannot read file ({exc.strerror or exc})") from None


def _decode(path: Path, number: int, line: bytes) -> str:
    try:
        return line.decode("utf-8").rstrip("\r")
    except UnicodeDecodeError:
        raise InputError(str(path), f"line {number}",
                         "not text (a byte that is not UTF-8)") from None


def numbered_lines(path: Path) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` for every line of a text data file (see
    :func:`line_blocks`)."""
    for first, lines in line_blocks(path):
        yield from enumerate(lines, first)

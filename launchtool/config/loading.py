"""Reading input files and translating their errors into one-line input errors.

Every YAML input goes through :func:`read_yaml_mapping` and its :class:`InputLoader`: a safe
loader that refuses duplicate keys, nesting deeper than :data:`MAX_DEPTH` and alias bombs,
and reads ``12e3`` as a number. Files are checked to be regular files within the size limit
before a byte of them is read.
"""

from __future__ import annotations

import os
import re
import stat
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar, get_args, get_origin

import yaml
from pydantic import BaseModel, ValidationError
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from launchtool.config.base import FieldValueError
from launchtool.errors import InputError

ModelT = TypeVar("ModelT", bound=BaseModel)

DEFAULT_MAX_FILE_BYTES = 10_000_000  # 10 MB: the largest sample input is 20 kB
MAX_FILE_BYTES_VARIABLE = "LAUNCHTOOL_MAX_FILE_BYTES"
MAX_DEPTH = 64  # nested mappings/sequences; the deepest real file has 6 levels
# Nodes after expanding aliases: a 10 MB file has fewer than 5e6 without aliases, so more
# than this can only come from aliases repeating aliases ("billion laughs").
MAX_EXPANDED_NODES = 10_000_000

NOT_FOUND = "not found"

# YAML 1.1 (PyYAML) reads a float only with a dot and a signed exponent, so 12e3 and 1.0e6
# would be strings. They are numbers in every other reader and in YAML 1.2: resolve them so.
EXPONENT_FLOAT = re.compile(
    r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"
)
MERGE_TAG = "tag:yaml.org,2002:merge"


class YamlInputError(yaml.YAMLError):
    """A structural problem the loader found: where (field path or line) and what."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(f"{where}: {problem}")
        self.where = where
        self.problem = problem


def _line(node_or_mark: Any) -> int:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return int(mark.line) + 1


class InputLoader(yaml.SafeLoader):
    """The safe loader of every input file, stricter than ``yaml.SafeLoader``.

    Before anything is constructed it refuses duplicate keys (a silent override of the first
    value), collections nested deeper than ``MAX_DEPTH`` (PyYAML composes recursively) and
    alias expansions beyond ``MAX_EXPANDED_NODES``; it reads unquoted exponent floats such
    as ``12e3`` as floats.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._walked: dict[int, tuple[int, int]] = {}  # node id -> (expanded size, height)

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        """Compose one node, refusing nesting deeper than ``MAX_DEPTH`` before recursing."""
        event = self.peek_event()
        opens = isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent)
        self._depth += opens
        try:
            if self._depth > MAX_DEPTH:
                raise YamlInputError(f"line {_line(event.start_mark)}",
                                     f"nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= opens

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        """Construct a node; a value Python cannot represent (the date ``2024-13-45``) is an
        error at its line, not a traceback."""
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, OverflowError) as exc:
            raise YamlInputError(f"line {_line(node)}",
                                 f"cannot read {_short(getattr(node, 'value', ''))} "
                                 f"({exc})") from None

    def get_single_data(self) -> Any:
        """The document, after the structural checks of the composed node tree."""
        node = self.get_single_node()
        if node is None:
            return None
        self._walk(node, (), 1, set())
        return self.construct_document(node)

    def _walk(self, node: Node, path: tuple[Any, ...], depth: int, active: set[int]
              ) -> tuple[int, int]:
        """Check ``node`` at nesting level ``depth``: returns its expanded node count and its
        height in collection levels. Shared (aliased) nodes are walked once."""
        if isinstance(node, ScalarNode):
            return 1, 0
        key = id(node)
        if key in active:
            raise YamlInputError(format_location(path) or f"line {_line(node)}",
                                 f"an alias refers to its own enclosing node (line {_line(node)})")
        if key in self._walked:
            size, height = self._walked[key]
            if depth + height - 1 > MAX_DEPTH:
                raise YamlInputError(format_location(path) or f"line {_line(node)}",
                                     f"nested deeper than {MAX_DEPTH} levels (through an alias)")
            return size, height
        if depth > MAX_DEPTH:  # reached only through aliases: composing checked the rest
            raise YamlInputError(format_location(path) or f"line {_line(node)}",
                                 f"nested deeper than {MAX_DEPTH} levels (through an alias)")
        active.add(key)
        size, height = 1, 0
        children: list[tuple[Any, Node]] = []
        if isinstance(node, SequenceNode):
            children = list(enumerate(node.value))
        elif isinstance(node, MappingNode):
            children = self._checked_pairs(node, path)
        for part, child in children:
            child_size, child_height = self._walk(child, (*path, part), depth + 1, active)
            size += child_size
            height = max(height, child_height)
            if size > MAX_EXPANDED_NODES:
                raise YamlInputError(format_location(path) or "aliases",
                                     f"expands to more than {MAX_EXPANDED_NODES} values "
                                     "(aliases repeating aliases)")
        active.discard(key)
        self._walked[key] = (size, height + 1)
        return size, height + 1

    def _checked_pairs(self, node: MappingNode, path: tuple[Any, ...]
                       ) -> list[tuple[Any, Node]]:
        """The (key, value node) pairs of a mapping, refusing a key given twice."""
        first_line: dict[Any, yaml.Mark] = {}
        pairs: list[tuple[Any, Node]] = []
        for key_node, value_node in node.value:
            if key_node.tag == MERGE_TAG:  # "<<: *base": later keys override on purpose
                pairs.append(("<<", value_node))
                continue
            if not isinstance(key_node, ScalarNode):
                pairs.append((f"line {_line(key_node)}", value_node))
                continue
            key = self.construct_object(key_node)
            if key in first_line:
                first, again = first_line[key], key_node.start_mark
                where = f"line {again.line + 1}"
                if first.line == again.line:  # {a: 1, a: 2}: tell them apart by column
                    where += f", column {again.column + 1} (first at column {first.column + 1})"
                else:
                    where += f" (first given at line {first.line + 1})"
                raise YamlInputError(format_location((*path, str(key))),
                                     f"duplicate key {key_node.value!r} at {where}")
            first_line[key] = key_node.start_mark
            pairs.append((str(key), value_node))
        return pairs


InputLoader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT,
                                  list("-+0123456789."))


# --- files ------------------------------------------------------------------------------


def byte_limit(variable: str, default: int) -> int:
    """A size limit an environment variable may set (a positive whole number of bytes,
    ``_`` allowed between digits), else ``default``; a bad value is an InputError naming
    the variable."""
    raw = os.environ.get(variable)
    if raw is None or not raw.strip():
        return default
    try:
        limit = int(raw.strip().replace("_", ""))
    except ValueError:
        limit = 0
    if limit <= 0:
        raise InputError(None, variable,
                         f"must be a positive whole number of bytes, got {raw!r}")
    return limit


def max_file_bytes() -> int:
    """The size limit of an input file: ``LAUNCHTOOL_MAX_FILE_BYTES`` or 10 MB."""
    return byte_limit(MAX_FILE_BYTES_VARIABLE, DEFAULT_MAX_FILE_BYTES)


def file_problem(path: Path) -> str | None:
    """Why ``path`` cannot be an input file (``not found``, ``is a directory``...), or None.

    Only ``stat``: a directory, a device such as /dev/zero or a pipe is refused without
    being opened (reading /dev/zero never ends; opening a pipe blocks).
    """
    return _kind_problem(path, folder=False)


def folder_problem(path: Path) -> str | None:
    """Why ``path`` cannot be an input folder (``not found``, ``is a file``...), or None."""
    return _kind_problem(path, folder=True)


def _kind_problem(path: Path, folder: bool) -> str | None:
    try:
        mode = path.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        return NOT_FOUND
    except PermissionError:
        return "cannot be accessed (permission denied)"
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        return f"cannot be accessed ({getattr(exc, 'strerror', None) or exc})"
    if stat.S_ISDIR(mode):
        return None if folder else "is a directory, not a file"
    if stat.S_ISREG(mode):
        return "is a file, not a folder" if folder else None
    return f"is not a {'folder' if folder else 'regular file'} (a device, pipe or socket)"


def check_named_path(source: Path, field: str, kind: str, path: Path,
                     folder: bool = False) -> None:
    """Refuse a path that ``field`` of the file ``source`` names when it is not what it
    must be (a file, or with ``folder`` a folder), saying what it is instead:
    ``mission.yaml: wind: wind file ../winds is a directory, not a file``."""
    problem = folder_problem(path) if folder else file_problem(path)
    if problem is not None:
        raise InputError(str(source), field, f"{kind} {path} {problem}")


def _too_big(size: str, limit: int) -> str:
    return (f"file is {size}, more than the limit of {limit} bytes (set "
            f"{MAX_FILE_BYTES_VARIABLE} to change it)")


def read_input_bytes(path: Path) -> bytes:
    """The bytes of an input file, after checking that it is a regular file within the size
    limit; every failure is an InputError naming the file."""
    problem = file_problem(path)
    if problem is not None:
        raise InputError(str(path), "", "file not found" if problem == NOT_FOUND else problem)
    limit = max_file_bytes()
    size = path.stat().st_size
    if size > limit:
        raise InputError(str(path), "", _too_big(f"{size} bytes", limit))
    try:
        with path.open("rb") as stream:
            data = stream.read(limit + 1)  # a file that grew since stat() stops here
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read file ({exc})") from None
    if len(data) > limit:
        raise InputError(str(path), "", _too_big(f"over {limit} bytes", limit))
    return data


def _decoded(path: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(str(path), "", f"cannot read file ({exc})") from None


class InputFiles:
    """The input files of one run, each read once.

    A loader given this object reads through it: the first read of a file keeps its bytes,
    a later one (the same file named twice, such as a plan wind that is also the mission's
    wind) gets them from here, and the bytes a run hashes for its input hash are the bytes
    it parsed. Files are known by the path they were named by."""

    def __init__(self) -> None:
        self._data: dict[Path, bytes] = {}

    def data(self, path: Path) -> bytes:
        """The file's bytes, read on the first call only."""
        path = Path(path)
        if path not in self._data:
            self._data[path] = read_input_bytes(path)
        return self._data[path]

    def text(self, path: Path) -> str:
        """The file's text (UTF-8)."""
        return _decoded(path, self.data(path))

    @property
    def paths(self) -> list[Path]:
        """Every file read so far, in the order of the first reads."""
        return list(self._data)


def read_input_text(path: Path, files: InputFiles | None = None) -> str:
    """The text of an input file (through ``files`` when given: read once per run), after
    checking that it is a regular file within the size limit; every failure is an InputError
    naming the file."""
    if files is not None:
        return files.text(path)
    return _decoded(path, read_input_bytes(path))


def read_yaml_mapping(path: Path, files: InputFiles | None = None) -> dict[str, Any]:
    """Read a YAML file that must hold a mapping (through ``files`` when given); every
    failure is an InputError."""
    text = read_input_text(path, files)
    if not text.strip():
        raise InputError(str(path), "", "file is empty")
    try:
        data = yaml.load(text, Loader=InputLoader)  # a SafeLoader: no arbitrary objects
    except YamlInputError as exc:
        raise InputError(str(path), exc.where, exc.problem) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "syntax"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(str(path), where, f"YAML syntax error: {problem}") from None
    except RecursionError:  # not expected past compose_node's limit; never a traceback
        raise InputError(str(path), "", f"nested deeper than {MAX_DEPTH} levels") from None
    if data is None:
        raise InputError(str(path), "", "file holds no data")
    if not isinstance(data, dict):
        raise InputError(str(path), "", f"expected a mapping at the top, got {type(data).__name__}")
    return data


# --- pydantic errors --------------------------------------------------------------------


def _unwrap(annotation: Any) -> tuple[Any, str | None]:
    """Strip ``Annotated`` and ``None`` from an annotation; the discriminator it names."""
    discriminator = None
    while True:
        if get_origin(annotation) is Annotated:
            args = get_args(annotation)
            for meta in args[1:]:
                discriminator = getattr(meta, "discriminator", None) or discriminator
            annotation = args[0]
            continue
        members = _union_members(annotation)
        if members is not None and len(members) == 1:  # X | None: no tag in the location
            annotation = members[0]
            continue
        return annotation, discriminator


def _union_members(annotation: Any) -> list[Any] | None:
    if get_origin(annotation) in (typing.Union, types.UnionType):
        return [a for a in get_args(annotation) if a is not type(None)]
    return None


def _member_for_tag(members: list[Any], discriminator: str | None, tag: str) -> Any:
    """The union member that ``tag`` selects (discriminated unions), else None."""
    for member in members:
        member, _ = _unwrap(member)
        fields = getattr(member, "model_fields", None)
        if discriminator and fields and discriminator in fields:
            choice = fields[discriminator].annotation
            if get_origin(choice) is Literal and tag in get_args(choice):
                return member
    return None


def _child(annotation: Any, part: Any) -> tuple[Any, str | None] | None:
    """The annotation (and its discriminator) at ``part`` below ``annotation``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        field = annotation.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        inner, discriminator = _unwrap(field.annotation)
        if isinstance(field.discriminator, str):  # Annotated[..., Field(discriminator=...)]
            discriminator = field.discriminator
        return inner, discriminator
    origin, args = get_origin(annotation), get_args(annotation)
    if origin in (list, set, frozenset) and args:
        return _unwrap(args[0])
    if origin is tuple and args:
        index = 0 if len(args) == 2 and args[1] is Ellipsis else part
        return _unwrap(args[index]) if isinstance(index, int) and index < len(args) else None
    if origin is dict and len(args) == 2:
        return _unwrap(args[1])
    return None


def drop_union_tags(location: tuple[Any, ...], model: type[BaseModel] | None
                    ) -> tuple[Any, ...]:
    """The location without pydantic's union tags (``phases[2].steering.pitch_over.x`` is
    ``phases[2].steering.x``): walked against ``model`` so a file key that happens to equal
    a tag (a phase named ``pitch_over``) is kept."""
    if model is None:
        return tuple(location)
    kept: list[Any] = []
    current: tuple[Any, str | None] | None = (model, None)
    for part in location:
        if current is not None:
            annotation, discriminator = current
            members = _union_members(annotation)
            if members is not None and isinstance(part, str):
                current = (_member_for_tag(members, discriminator, part), None)
                continue
            current = _child(annotation, part)
        kept.append(part)
    return tuple(kept)


def format_location(location: tuple[Any, ...], model: type[BaseModel] | None = None) -> str:
    """Turn a pydantic error location into ``phases[3].end.time_s``, without union tags
    when the model is given."""
    text = ""
    for part in drop_union_tags(location, model):
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def describe_error(error: Any, model: type[BaseModel] | None) -> tuple[tuple[Any, ...], str]:
    """The location (tags dropped) and the message of one pydantic error."""
    location = drop_union_tags(tuple(error["loc"]), model)
    kind, message, value = error["type"], error["msg"], error.get("input")
    cause = (error.get("ctx") or {}).get("error")
    if kind == "extra_forbidden":
        message = "unknown key (check the spelling)"
    elif kind == "missing":
        message = "required field is missing"
    elif kind in ("float_type", "int_type") and isinstance(value, bool | str):
        wanted = "a number" if kind == "float_type" else "a whole number"
        if isinstance(value, bool):
            message = (f"Input should be {wanted}, not the boolean {str(value).lower()} "
                       "(YAML reads yes/no/on/off as booleans)")
        else:
            message = (f"Input should be {wanted}, not the string {_short(value)} "
                       "(write numbers without quotes)")
    elif kind == "int_type" and isinstance(value, float):
        message = f"Input should be a whole number, not {value:g}"
    elif kind == "value_error" and isinstance(cause, ValueError):
        message = str(cause)  # without pydantic's "Value error, " prefix
        if isinstance(cause, FieldValueError):
            location = (*location, *cause.location)
    return location, message


def validate_mapping(model: type[ModelT], data: dict[str, Any], path: Path) -> ModelT:
    """Validate ``data`` against ``model``; the first error becomes an InputError."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        location, message = describe_error(exc.errors()[0], model)
        raise InputError(str(path), format_location(location), message) from None


def load_model(model: type[ModelT], path: Path, files: InputFiles | None = None) -> ModelT:
    """Read (through ``files`` when given) and validate one YAML file."""
    return validate_mapping(model, read_yaml_mapping(path, files), path)

"""Reading configuration documents: bounded safe YAML, and validation into a model with
one line per problem (the file, the key path, a "did you mean")."""

from __future__ import annotations

import difflib
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from sins.config.limits import MAX_YAML_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES
from sins.errors import InputError
from sins.fileio import read_regular_file

M = TypeVar("M", bound=BaseModel)


class _BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses nesting deeper than :data:`MAX_YAML_DEPTH`
    (Python's recursion limit would end it with a ``RecursionError`` first) and documents
    that, with aliases (``*name``) expanded, hold more than :data:`MAX_YAML_NODES` values
    (a few lines of nested aliases expand to billions)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}
        """Expanded size of each composed node, by ``id``."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        mark: Any = self.peek_event().start_mark
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_YAML_DEPTH} levels", mark
                )
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if id(node) not in self._sizes:
            self._sizes[id(node)] = 1 + sum(self._sizes.get(id(c), 1) for c in _children(node))
        if self._sizes[id(node)] > MAX_YAML_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"expands to more than {MAX_YAML_NODES:,} values (aliases)", mark
            )
        return node


def _children(node: Any) -> list[Any]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text safely (bounded depth and size); every failure is a one-line
    ``InputError`` naming ``source``."""
    try:
        loader = _BoundedLoader(text)  # a SafeLoader: plain data only, never objects
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise InputError(f"{source}: malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise InputError(f"{source}: malformed YAML: nested too deeply") from None


def read_yaml(path: Path) -> Any:
    """Read a YAML file safely; every failure becomes a one-line ``InputError``.

    Only a regular file of at most :data:`MAX_YAML_BYTES` is read (see :func:`parse_yaml`
    for what the parser refuses)."""
    data = read_regular_file(path, "a YAML file", MAX_YAML_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: cannot read ({err})") from None
    return parse_yaml(text, str(path))


def _model_at(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that owns the last key of ``loc`` (for suggestions)."""
    current: type[BaseModel] = model
    for key in loc[:-1]:
        if isinstance(key, int):  # an index into a list: the list's model is already found
            continue
        field = current.model_fields.get(str(key))
        found = find_model(getattr(field, "annotation", None) if field else None)
        if found is None:
            return None
        current = found
    return current


def find_model(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation such as ``Model``, ``list[Model]`` or
    ``Model | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = find_model(arg)
        if found is not None:
            return found
    return None


def format_validation_error(
    err: ValidationError, source: str, model: type[BaseModel], prefix: tuple[Any, ...] = ()
) -> str:
    """One line for the first problem in ``err``, with a 'did you mean' for unknown keys."""
    errors = err.errors()
    # An unknown key is the likeliest cause of everything else (a misspelt required key
    # also reports "Field required"), so name it first.
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(first["loc"])
    path = ".".join(str(p) for p in (*prefix, *loc)) or "(top level)"
    if first["type"] == "extra_forbidden":
        from sins.config.versions import removed_hint

        removed = removed_hint(".".join(str(p) for p in loc))
        if removed is not None:
            return f"{source}: unknown key '{path}': {removed}"
        owner = _model_at(model, loc)
        hint = ""
        if owner is not None:
            close = difflib.get_close_matches(str(loc[-1]), list(owner.model_fields), n=1)
            if close:
                hint = f" (did you mean '{close[0]}'?)"
            else:
                hint = f" (allowed: {', '.join(owner.model_fields)})"
        return f"{source}: unknown key '{path}'{hint}"
    missing = [e for e in errors if e["type"] == "missing"]
    if first["type"] == "missing" and len(missing) > 1:
        # An empty or half-written file: name every key it lacks, not the first of them.
        names = ", ".join(
            "'" + ".".join(str(p) for p in (*prefix, *e["loc"])) + "'" for e in missing
        )
        more = len(errors) - len(missing)
        tail = f" (and {more} more problem{'s' if more > 1 else ''})" if more else ""
        return f"{source}: missing required keys {names}{tail}"
    msg = first["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    more = len(errors) - 1
    tail = f" (and {more} more problem{'s' if more > 1 else ''})" if more else ""
    if not loc and not prefix:  # a check of the whole model names its own fields
        return f"{source}: {msg}{tail}"
    return f"{source}: {located(msg, (*prefix, *loc))}{tail}"


def located(msg: str, loc: tuple[Any, ...]) -> str:
    """``msg`` about the value at ``loc``, prefixed by its path — unless a section's own
    check already names the key (``learner.max_cases: …``, ``unknown key
    'learner.max_case' …``), whose path is then completed instead."""
    head = ".".join(str(p) for p in loc[:-1])
    section = str(loc[-1]) if loc else ""
    if section and msg.startswith(f"{section}."):
        return f"{head + '.' if head else ''}{msg}"
    unknown = "unknown key '"
    if section and msg.startswith(f"{unknown}{section}."):
        return f"{unknown}{head + '.' if head else ''}{msg.removeprefix(unknown)}"
    return f"{'.'.join(str(p) for p in loc)}: {msg}" if loc else msg


def parse_model(model: type[M], data: Any, source: str, prefix: tuple[Any, ...] = ()) -> M:
    """Validate ``data`` into ``model``; problems become a one-line ``InputError``."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of keys, got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation_error(err, source, model, prefix)) from None

"""One-line config errors: pydantic's errors and YAML's, as ``file[:line]: dotted.field: ...``.

Every problem a config can have is reported in the same shape, so a user (or a
script) finds the field whatever went wrong: the dotted path of the key, the line
of the deepest key of that path the file has, and what was wrong and expected.
pydantic puts the chosen member of a union into an error's location, and YAML
reports a position rather than a key; both are mapped back to the keys the user
wrote here.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Iterator, Mapping
from typing import Annotated, Any, Union

import yaml
from pydantic import BaseModel, ValidationError

from tauframe.extend.registry import suggest

#: dotted path (tuple of keys, list indices as strings) -> line in the YAML file, or
#: None where a --set replaced the file's value (its line would point at the wrong value)
Lines = Mapping[tuple[str, ...], int | None]

#: at most this many problems are listed; a document of a million bad list items
#: must not print a million lines
MAX_PROBLEMS = 20
TOP = "(top level)"


def dotted(parts: typing.Sequence[str]) -> str:
    """The dotted path as printed; absurdly long keys are cut, so a line stays a line."""
    shown = [p if p.isprintable() and p.strip() == p and p else repr(p) for p in parts]
    cut = [p if len(p) <= 40 else p[:37] + "..." for p in shown]
    if len(cut) > 8:
        cut = [*cut[:4], f"({len(cut) - 7} more)", *cut[-3:]]
    return ".".join(cut) or TOP


def capped(problems: list[str]) -> list[str]:
    """At most MAX_PROBLEMS lines, each one line whatever text a plugin's message has."""
    problems = [p.replace("\r", "\\r").replace("\n", "\\n") for p in problems]
    if len(problems) <= MAX_PROBLEMS:
        return problems
    rest = len(problems) - MAX_PROBLEMS
    first = problems[0].split(": ", 1)[0]
    return [*problems[:MAX_PROBLEMS], f"{first}: ... and {rest} more problems"]


# --- YAML: the key a syntax error is in ------------------------------------------


def path_at_error(text: str) -> tuple[str, ...]:
    """The key path the YAML parser had reached when it failed.

    The parser is run again on its own (events only, no composition), keeping a
    stack of open mappings and sequences; where it stops, the stack is the path.
    """
    stack: list[list[Any]] = []  # [is_mapping, key or index, expecting_key]

    def value_done() -> None:
        if stack:
            top = stack[-1]
            if top[0]:
                top[2] = True
            else:
                top[1] += 1

    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.ScalarEvent | yaml.AliasEvent):
                if stack and stack[-1][0] and stack[-1][2]:
                    value = event.value if isinstance(event, yaml.ScalarEvent) else "*"
                    stack[-1][1], stack[-1][2] = str(value), False
                else:
                    value_done()
            elif isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
                if stack and stack[-1][0] and stack[-1][2]:
                    stack[-1][1], stack[-1][2] = "?", False  # a complex key
                stack.append([isinstance(event, yaml.MappingStartEvent), None, True])
                if not stack[-1][0]:
                    stack[-1][1] = 0
            elif isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
                stack.pop()
                value_done()
    except yaml.YAMLError:
        pass
    return tuple(str(f[1]) for f in stack if f[1] is not None)


def yaml_problem(source: str, text: str, exc: yaml.YAMLError) -> str:
    """One line for a YAML error: the line, the key it is under and the parser's words."""
    mark = getattr(exc, "problem_mark", None)
    line = f":{mark.line + 1}" if mark is not None else ""
    col = f" at column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    what = " ".join(str(problem).split())
    if "\\t" in what or "\t" in what:
        what += " (indent with spaces: YAML does not allow tabs there)"
    return f"{source}{line}: {dotted(path_at_error(text))}: YAML syntax error{col}: {what}"


# --- pydantic ----------------------------------------------------------------------


def _unwrap(ann: Any) -> Any:
    """Strip ``Annotated`` and ``X | None`` down to what a value is validated as."""
    while True:
        if typing.get_origin(ann) is Annotated:
            ann = typing.get_args(ann)[0]
            continue
        args = typing.get_args(ann) if _is_union(ann) else ()
        rest = [a for a in args if a is not type(None)]
        if len(args) > len(rest) == 1:
            ann = rest[0]
            continue
        return ann


def _is_union(ann: Any) -> bool:
    return typing.get_origin(ann) in (Union, types.UnionType)


def _is_model(ann: Any) -> bool:
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def _tag(member: Any) -> Any:
    field = member.model_fields.get("type") if _is_model(member) else None
    args = typing.get_args(field.annotation) if field is not None else ()
    return args[0] if len(args) == 1 else None


def _walk(model: type[BaseModel], loc: tuple[int | str, ...]) -> tuple[list[str], Any]:
    """The dotted path of a pydantic error location and the annotation it ends at.

    pydantic puts the chosen member of a union into the location (the ``type:``
    value of a discriminated union, the member's name of a plain one); those are
    not keys of the YAML and are dropped here, using the model to recognise them.
    """
    parts: list[str] = []
    ann: Any = model
    for item in loc:
        ann = _unwrap(ann)
        if _is_union(ann):
            members = typing.get_args(ann)
            chosen = [m for m in members if item in (_tag(m), getattr(m, "__name__", None))]
            ann = chosen[0] if chosen else None
            continue
        if isinstance(item, str) and item.startswith(("function-", "tagged-union[")):
            continue
        parts.append(str(item))
        if _is_model(ann):
            field = ann.model_fields.get(str(item))
            ann = field.annotation if field is not None else None
        elif typing.get_origin(ann) in (dict, Mapping):
            ann = typing.get_args(ann)[1]
        elif typing.get_origin(ann) in (list, tuple, set, frozenset):
            ann = typing.get_args(ann)[0]
        else:
            ann = None
    return parts, _unwrap(ann)


def line_of(lines: Lines | None, parts: typing.Sequence[str]) -> str:
    """':LINE' of the deepest key of ``parts`` the YAML file has, or ''."""
    if not lines:
        return ""
    for n in range(len(parts), 0, -1):
        key = tuple(parts[:n])
        if key in lines:
            line = lines[key]
            return "" if line is None else f":{line}"
    return ""


def _names(text: str) -> list[str]:
    """The names in pydantic's "'a', 'b' or 'c'" lists."""
    return [t.strip().strip("'") for t in text.replace(" or ", ",").split(",") if t.strip()]


def format_errors(
    source: str, data: Any, exc: ValidationError, model: type[BaseModel], lines: Lines | None
) -> list[str]:
    """One line per problem; a plain union's alternatives on one path become one line."""
    out: dict[str, list[str]] = {}
    for err in exc.errors():
        parts, _ = _walk(model, tuple(err["loc"]))
        if err["type"] in ("union_tag_invalid", "union_tag_not_found"):
            parts.append("type")  # pydantic reports the section; the problem is its type
        where = f"{source}{line_of(lines, parts)}: {dotted(parts)}"
        out.setdefault(where, []).append(format_error(err, model))
    return capped([f"{where}: {' or '.join(dict.fromkeys(msgs))}" for where, msgs in out.items()])


def format_error(err: Any, model: type[BaseModel]) -> str:
    """The message of one pydantic error: what was wrong and what was expected."""
    loc = tuple(err["loc"])
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    if kind == "union_tag_invalid":
        tag, tags = str(ctx.get("tag")), _names(str(ctx.get("expected_tags", "")))
        return f"unknown type {_short(tag)!r}{suggest(tag, tags)} (registered: {', '.join(tags)})"
    last = loc[-1] if loc else None
    _, parent = _walk(model, loc[:-1])
    if kind == "literal_error" and last == "type" and _tag(parent) is not None:
        names = _names(str(ctx.get("expected", "")))
        shown = _short(str(got)) if isinstance(got, str) else got
        return f"unknown type {shown!r}{suggest(str(got), names)} (registered: {', '.join(names)})"
    if kind == "union_tag_not_found" or (kind == "missing" and last == "type"):
        _, here = _walk(model, loc if kind == "union_tag_not_found" else loc[:-1])
        members = typing.get_args(here) if _is_union(here) else (here,)
        tags = [str(t) for t in map(_tag, members) if t is not None]
        return f"missing 'type:' naming the stage (registered: {', '.join(tags)})"
    if kind == "extra_forbidden":
        key = _short(str(last))
        if not _is_model(parent):
            return f"unknown key {key!r}"
        allowed = sorted(parent.model_fields)
        return f"unknown key {key!r}{suggest(key, allowed)} (allowed: {', '.join(allowed)})"
    if kind == "missing":
        return "required field is missing"
    if _non_finite_input(got):  # NaN fails every bound check: "must be <= 1000" misleads
        return f"must be a finite number (got {got})"
    msg = str(err["msg"])
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    msg = msg.replace("Input should be", "must be").replace("Input should", "must")
    msg = " ".join(msg.split())
    msg = msg[:1].lower() + msg[1:]
    if not (kind == "value_error" and isinstance(got, dict | list)):  # a model's own check
        kinds: dict[type, str] = {dict: "a mapping", list: "a list"}
        shown = kinds.get(type(got), repr(got))
        msg += f" (got {_short(shown, 60)})"
    if kind == "literal_error":
        msg += suggest(str(got)[:100], _names(str(ctx.get("expected", ""))))
    return msg


def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def non_finite(source: str, dumped: Any, lines: Lines | None) -> list[str]:
    """A line for every NaN or infinite number in a dumped config: pydantic takes
    ``.inf`` and ``"nan"`` for a float, and no bound check catches an infinite rate
    or an infinite time limit."""
    return capped(
        [
            f"{source}{line_of(lines, path)}: {dotted(path)}: must be a finite number (got {value})"
            for path, value in _non_finite(dumped, ())
        ]
    )


def _non_finite_input(got: Any) -> bool:
    """Whether a raw input is a NaN or an infinity (a YAML ``.nan`` or a ``"nan"``)."""
    if isinstance(got, str) and got.strip().lower().lstrip("+-") in ("nan", "inf", "infinity"):
        return True
    return isinstance(got, float) and not math.isfinite(got)


#: the largest integer a config may hold: OpenCV, pybullet and numpy's C code take a
#: C int, and Python's unbounded ints would pass validation and overflow in a run
MAX_INT = 2**31 - 1


def too_large(source: str, dumped: Any, lines: Lines | None) -> list[str]:
    """A line for every integer in a dumped config beyond a C int (either sign); each
    field's own bound is tighter where it has one, this is the floor under them all
    (a third-party stage's fields included)."""
    return capped(
        [
            f"{source}{line_of(lines, path)}: {dotted(path)}: must be at most {MAX_INT}"
            f" in magnitude (got {_short(str(value), 30)})"
            for path, value in _ints(dumped, ())
            if abs(value) > MAX_INT
        ]
    )


def _ints(value: Any, path: tuple[str, ...]) -> Iterator[tuple[tuple[str, ...], int]]:
    if isinstance(value, int) and not isinstance(value, bool):
        yield path, value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from _ints(item, (*path, str(key)))
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            yield from _ints(item, (*path, str(i)))


def _non_finite(value: Any, path: tuple[str, ...]) -> Iterator[tuple[tuple[str, ...], float]]:
    if isinstance(value, float) and not math.isfinite(value):
        yield path, value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from _non_finite(item, (*path, str(key)))
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            yield from _non_finite(item, (*path, str(i)))

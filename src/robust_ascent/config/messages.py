"""One-line messages that name the offending field: a validation error described, non-finite
numbers refused, text made printable. Shared by the TOML reader (config.io) and the models'
own editing (``Config.replace``)."""

from __future__ import annotations

import difflib
import math
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from robust_ascent.errors import ConfigError

MAX_MESSAGE = 800
"""Longest description of a validation error; a longer one (huge inputs, names of hundreds
of characters) is cut, so the error stays one readable line."""
MAX_INPUT = 60
"""Longest echo of an offending input value in an error message."""


def printable(text: str) -> str:
    """``text`` with line breaks and other control characters escaped (``\\n``), so that a
    file name or key holding one cannot split a one-line error message."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def short_error(exc: BaseException) -> str:
    return _cut(printable(str(exc) or type(exc).__name__), 120)


def _cut(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[:limit - 3] + "..."


def reject_non_finite(data: Any, source: str) -> None:
    """TOML allows nan and inf; no field of ours does, so say which one holds it.

    Walks the tree with a stack, not recursion: a table nested thousands deep (a dotted
    header ``[a.a.a...]``) is valid TOML."""
    stack: list[tuple[tuple[int | str, ...], Any]] = [((), data)]
    while stack:
        loc, value = stack.pop()
        if isinstance(value, dict):
            stack.extend(((*loc, k), v) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend(((*loc, i), v) for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, float) and not math.isfinite(value):
            where = _cut(_path(loc), 200)
            raise ConfigError(f"{source}: {where}: {value} is not allowed; give a finite number")


def describe_validation_error(exc: ValidationError,
                              template: str = "ascent config show",
                              model: type[BaseModel] | None = None) -> str:
    """One line naming each failing field (dotted path) and what it allows; an unknown key
    gets the closest known one and the keys its table takes (when ``model``, the validated
    class, is given)."""
    parts = []
    for error in exc.errors(include_url=False):
        where = _dotted(error["loc"])
        kind = error["type"]
        if kind == "extra_forbidden":
            message = _unknown_key(error["loc"], model, template)
        elif kind == "missing":
            message = "required but missing"
        else:
            message = error["msg"].removeprefix("Value error, ")
            if "input" in error and not isinstance(error["input"], dict | list):
                message += f", got {_input(error['input'])}"
        parts.append(f"{where}: {message}" if where else message)
    return _cut(printable("; ".join(parts)), MAX_MESSAGE)


def _unknown_key(loc: tuple[int | str, ...], model: type[BaseModel] | None,
                 template: str) -> str:
    """"unknown key" with the nearest spelling and the keys its table takes, where the
    model can say; otherwise a pointer to the template."""
    known = _keys_at(model, loc[:-1]) if model is not None else None
    if not known:
        return f"unknown key (check its spelling against `{template}`)"
    key = str(loc[-1])
    near = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    hint = f"did you mean '{near[0]}'? " if near else ""
    return _cut(f"unknown key; {hint}this table takes {', '.join(known)} (see `{template}`)",
                400)


def _keys_at(model: type[BaseModel], loc: tuple[int | str, ...]) -> list[str] | None:
    """The keys of the table at ``loc`` of ``model`` (its TOML names), or None where the
    location leaves the models (a union pydantic names, a free-form table)."""
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue  # an array of tables: its element's model is already current
        fields = getattr(current, "model_fields", None)
        if fields is None or part not in fields:
            return None
        current = _model_in(fields[part].annotation)
        if current is None:
            return None
    fields = getattr(current, "model_fields", None)
    return None if fields is None else [name for name in fields if not name.startswith("_")]


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The one pydantic model inside ``annotation`` (``X | None``, ``list[X]``, ``tuple[X,
    ...]``), or None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    found = [m for m in map(_model_in, typing.get_args(annotation)) if m is not None]
    return found[0] if len(found) == 1 else None


def _input(value: Any) -> str:
    """The repr of an offending value, cut to MAX_INPUT characters (a 400-digit integer, a
    string of hundreds of characters)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**MAX_INPUT:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return _cut(repr(value), MAX_INPUT)


def _dotted(loc: tuple[int | str, ...]) -> str:
    # pydantic names the union member it tried ('float', 'str', 'tuple[...]'): the field
    # path is enough
    return _path(tuple(p for p in loc if isinstance(p, int)
                       or not (p in ("float", "str", "int") or "[" in p)))


def _path(loc: tuple[int | str, ...]) -> str:
    """``("vehicle", "elements", 0, "name")`` -> ``vehicle.elements[0].name``, each key
    escaped and cut (a key may hold a line break, or be hundreds of characters)."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            name = _cut(printable(part), 60)
            text += f".{name}" if text else name
    return text

"""Typed records to and from JSON: the generic encoder and decoder of runtime/contract.py.

`decode(Record, data, where, key)` checks every field against its type hint (numbers, strings,
booleans, tuples of fixed or any length, dicts, nested records, `X | None`) and raises
BakedSetError(where, "<key path>: <problem>"); `encode(record)` gives plain JSON back.
Hand-written: the records must stay plain frozen dataclasses (the bake builds them directly),
and the error must name the key path the way the runtime's one-line errors do.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import field
from pathlib import Path
from typing import Any, TypeVar, Union

FIX = "run `make bake`"


class BakedSetError(Exception):
    """A baked set the runtime cannot use: `.path` (the file) and `.problem`; one line."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        self.problem = " ".join(str(problem).split())
        super().__init__(f"{self.path}: {self.problem}; {FIX}")


def optional() -> Any:
    """A field that may be absent from the JSON (then None); None is not written."""
    return field(default=None, metadata={"optional": True})


R = TypeVar("R")


def encode(record: Any) -> Any:
    """A record as JSON-ready data (tuples as lists; optional fields left out when None)."""
    if dataclasses.is_dataclass(record) and not isinstance(record, type):
        out = {}
        for f in dataclasses.fields(record):
            value = getattr(record, f.name)
            if value is None and f.metadata.get("optional"):
                continue
            out[f.name] = encode(value)
        return out
    if isinstance(record, (list, tuple)):
        return [encode(v) for v in record]
    if isinstance(record, dict):
        return {str(k): encode(v) for k, v in record.items()}
    return record


def decode(cls: type[R], data: Any, where: Path | str, key: str) -> R:
    """`data` (parsed JSON) as a `cls` record; BakedSetError(where, "<key path>: <problem>")."""
    return _decode(cls, data, Path(where), key)


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _fail(where: Path, key: str, problem: str) -> BakedSetError:
    return BakedSetError(where, f"{key}: {problem}")


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _decode(tp: Any, value: Any, where: Path, key: str) -> Any:
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if tp is type(None):
        if value is not None:
            raise _fail(where, key, f"expected null, got {_describe(value)}")
        return None
    if origin in (Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _decode(inner, value, where, key)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise _fail(where, key, f"expected an object, got {_describe(value)}")
        hints = _hints(tp)
        kwargs = {}
        for f in dataclasses.fields(tp):
            if f.name not in value:
                if f.metadata.get("optional"):
                    continue
                raise _fail(where, f"{key}.{f.name}", "missing")
            kwargs[f.name] = _decode(hints[f.name], value[f.name], where, f"{key}.{f.name}")
        return tp(**kwargs)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            raise _fail(where, key, f"expected a list, got {_describe(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            args = (args[0],) * len(value)
        elif len(value) != len(args):
            raise _fail(where, key, f"expected {len(args)} values, got {len(value)}")
        items = enumerate(zip(args, value, strict=True))
        return tuple(_decode(a, v, where, f"{key}[{i}]") for i, (a, v) in items)
    if origin is dict:
        _, value_type = typing.get_args(tp)
        if not isinstance(value, dict):
            raise _fail(where, key, f"expected an object, got {_describe(value)}")
        return {k: _decode(value_type, v, where, f"{key}.{k}") for k, v in value.items()}
    if tp is bool:
        if not isinstance(value, bool):
            raise _fail(where, key, f"expected true or false, got {_describe(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(where, key, f"expected an integer, got {_describe(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(where, key, f"expected a number, got {_describe(value)}")
        if not math.isfinite(value):
            raise _fail(where, key, f"expected a finite number, got {_describe(value)}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise _fail(where, key, f"expected a string, got {_describe(value)}")
        return value
    raise TypeError(f"runtime/contract.py: no decoder for {tp!r} ({key})")

"""Fuzzing the step data records (runtime/contract.py through runtime/record_codec.py):

- every record, generated from its own type hints (any finite numbers, any strings, any
  lengths where a tuple is open, optional fields present or not), survives encode -> JSON ->
  decode unchanged;
- the same records' JSON, damaged at one place (a key removed, a value replaced by any JSON
  value, a list cut short or grown), decodes to a record that encodes back to itself, or
  raises BakedSetError naming the file and a key path under the record's own key; never
  another exception;
- through BakedSet.read, a manifest whose step data is damaged so: the same, one line.

The strategies walk the type hints the way the decoder does, so a field added to a record is
fuzzed without a change here.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from typing import Any, Union

import pytest
from hypothesis import given
from hypothesis import strategies as st

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.contract import EMPTY_RECORD_OF_STEP, FIX, RECORDS, SCHEMA_VERSION
from seacabin.runtime.record_codec import BakedSetError, decode, encode

from .budget import FUZZ

ALL_RECORDS = (*RECORDS, *EMPTY_RECORD_OF_STEP.values())
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


def values_for(tp: Any) -> st.SearchStrategy:
    """Valid values of the type hint `tp`, as the decoder accepts them."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return json_values
    if tp is type(None):
        return st.none()
    if origin in (Union, types.UnionType):
        return st.one_of(*(values_for(a) for a in typing.get_args(tp)))
    if dataclasses.is_dataclass(tp):
        hints = typing.get_type_hints(tp)
        fields = {f.name: values_for(hints[f.name]) for f in dataclasses.fields(tp)}
        return st.builds(tp, **fields)
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(values_for(args[0]), max_size=3).map(tuple)
        return st.tuples(*(values_for(a) for a in args))
    if origin is dict:
        return st.dictionaries(st.text(max_size=6), values_for(typing.get_args(tp)[1]), max_size=2)
    if tp is bool:
        return st.booleans()
    if tp is int:
        return st.integers(-(2**40), 2**40)
    if tp is float:
        return st.floats(allow_nan=False, allow_infinity=False, width=64)
    if tp is str:
        return st.text(max_size=12)
    raise TypeError(f"no strategy for {tp!r}")


records = st.sampled_from(ALL_RECORDS).flatmap(values_for)


def _paths(data: Any, path: tuple = ()) -> list[tuple]:
    """Every place in a JSON value: a dict key or a list index path."""
    out = [path]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, (*path, i))
    return out


@st.composite
def damaged(draw, data: Any) -> Any:
    data = json.loads(json.dumps(data))
    places = [p for p in _paths(data) if p]
    if not places:
        return draw(json_values)
    how = draw(st.sampled_from(["remove", "replace", "grow"]))

    def at(path):
        node = data
        for part in path:
            node = node[part]
        return node

    if how == "grow":  # a list longer (or shorter) than its tuple: lists are the places
        places = [p for p in places if isinstance(at(p), list)] or places
    path = draw(st.sampled_from(places))
    parent, last = at(path[:-1]), path[-1]
    if how == "remove":
        del parent[last]
    elif how == "replace":
        parent[last] = draw(json_values)
    elif isinstance(parent[last], list):
        parent[last].append(draw(json_values))
    else:
        parent[last] = [parent[last]]
    return data


def _one_line(exc: BakedSetError, file, key: str) -> None:
    message = str(exc)
    assert "\n" not in message and message.endswith(FIX), message
    assert exc.path == file, message
    assert exc.problem.startswith(key), message


@FUZZ
@given(record=records)
def test_every_record_round_trips(record):
    text = json.dumps(encode(record), allow_nan=False)
    assert decode(type(record), json.loads(text), "manifest.json", "steps.x.data") == record


@FUZZ
@given(data=st.data())
def test_damaged_record_json_decodes_or_names_the_key(data):
    record = data.draw(records)
    broken = data.draw(damaged(encode(record)))
    key = f"steps.{record.STEP}.data"
    try:
        decoded = decode(type(record), broken, "manifest.json", key)
    except BakedSetError as exc:
        _one_line(exc, type(exc.path)("manifest.json"), key)
        return
    assert decode(type(record), encode(decoded), "manifest.json", key) == decoded


@pytest.fixture(scope="module")
def set_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("records")


@FUZZ
@given(data=st.data())
def test_damaged_step_data_in_a_manifest_is_one_line(set_folder, data):
    record = data.draw(records)
    broken = data.draw(damaged(encode(record)))
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "scene": "records",
        "files": {},
        "steps": {record.STEP: {"key": "k", "options": {}, "files": [], "data": broken}},
    }
    (set_folder / "manifest.json").write_text(json.dumps(manifest))
    try:
        baked = BakedSet(set_folder)
        baked.read(type(record))
    except BakedSetError as exc:
        message = str(exc)
        assert "\n" not in message and message.endswith(FIX), message
        assert exc.path.name == "manifest.json" or exc.path.parent == set_folder, message

"""Probe file names: unique for any set of distinct probe names, stable, and plain ASCII."""

from __future__ import annotations

import re

from hypothesis import given
from hypothesis import strategies as st

from seacabin.bake.steps.probes import probe_file

SAFE = re.compile(r"env/probe_[A-Za-z0-9_.-]+\.exr")


def test_names_that_differ_only_in_non_ascii_get_different_files():
    files = {probe_file("探针"), probe_file("画廊")}
    assert len(files) == 2, files
    assert all(SAFE.fullmatch(f) for f in files), files
    assert probe_file("探针") == probe_file("探针")  # stable across calls and bakes
    assert probe_file("Probe_Room").startswith("env/probe_Probe_Room_")


@given(st.sets(st.text(min_size=1, max_size=12), min_size=2, max_size=20))
def test_distinct_names_give_distinct_safe_files(names):
    files = [probe_file(n) for n in names]
    # Case-insensitive file systems must keep them apart too.
    assert len({f.lower() for f in files}) == len(files)
    assert all(SAFE.fullmatch(f) for f in files)

"""The integrity checks the bake and the runtime rely on, with files built in the test:

- the runtime refuses a baked file whose bytes changed anywhere, also past its first MiB (the
  sha256 must cover the whole file, checked against hashlib over the whole bytes);
- a step's cached output whose bytes changed on disk is never reused nor published: the next
  bake reruns the step and publishes what the step writes.

The bake here runs one step defined in this test (no Blender), through the real pipeline.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import types

import pytest

from seacabin.bake import pipeline
from seacabin.runtime.bakeset import BakedSet, BakedSetError, sha256_file

MIB = 1 << 20


def test_sha256_covers_the_whole_file(tmp_path):
    path = tmp_path / "big.bin"
    data = bytearray(range(256)) * (3 * MIB // 256)  # 3 MiB
    path.write_bytes(data)
    assert sha256_file(path) == hashlib.sha256(data).hexdigest()
    data[2 * MIB + 12345] ^= 0xFF
    path.write_bytes(data)
    assert sha256_file(path) == hashlib.sha256(data).hexdigest()


def test_baked_file_changed_past_first_mib_is_refused(tmp_path):
    root = tmp_path / "scene"
    root.mkdir()
    data = bytearray(b"\x5a" * (2 * MIB + 100))
    (root / "big.bin").write_bytes(data)
    manifest = {
        "schema_version": 1,
        "files": {"big.bin": hashlib.sha256(data).hexdigest()},
        "steps": {},
    }
    (root / "manifest.json").write_text(json.dumps(manifest))
    BakedSet(root)  # intact: accepted
    data[MIB + 7] ^= 0x01  # one bit, past the first MiB
    (root / "big.bin").write_bytes(data)
    with pytest.raises(BakedSetError, match="big.bin: file does not match its sha256"):
        BakedSet(root)


STEP_SOURCE = """
from dataclasses import dataclass


@dataclass(frozen=True)
class PayloadData:
    STEP = "payload"
    file: str


NAME = "payload"
DEPENDS = ()
READS_BLEND = False
PROFILES = {"preview": None}
RUNS = []


def run(ctx, options):
    RUNS.append(ctx.out_dir)
    (ctx.out_dir / "payload.bin").write_bytes(b"step output " * 100000)
    return PayloadData("payload.bin")
"""


@pytest.fixture
def one_step_bake(tmp_path, monkeypatch):
    """pipeline.bake with a single step, defined in a file here, in place of the real ones."""
    source = tmp_path / "payload_step.py"
    source.write_text(STEP_SOURCE)
    step = types.ModuleType("payload_step")
    step.__file__ = str(source)
    monkeypatch.setitem(sys.modules, "payload_step", step)  # dataclasses look the module up
    exec(compile(STEP_SOURCE, str(source), "exec"), step.__dict__)  # noqa: S102 - test's own code
    monkeypatch.setattr(pipeline, "step_names", lambda: ("payload",))
    monkeypatch.setattr(pipeline, "load_step", lambda name: step)
    monkeypatch.setattr(pipeline, "step_options", lambda module, profile: _Options())
    blend = tmp_path / "scene.blend"
    blend.write_bytes(b"not read by the payload step")
    return step, blend, tmp_path / "baked"


@dataclasses.dataclass(frozen=True)
class _Options:
    """The payload step has no options; the step key needs a dataclass all the same."""


def test_changed_cached_output_is_rerun_not_published(one_step_bake):
    step, blend, baked = one_step_bake
    first = pipeline.bake(blend, baked)
    published = baked / "scene" / "payload.bin"
    good = published.read_bytes()
    assert len(step.RUNS) == 1 and first.changed
    again = pipeline.bake(blend, baked)
    assert len(step.RUNS) == 1 and not again.changed  # unchanged cache: reused
    cached = next((baked / ".cache" / "scene" / "payload").glob("*/payload.bin"))
    tampered = bytearray(good)
    tampered[-3] ^= 0x20  # past the first MiB of the 1.2 MB file
    cached.write_bytes(tampered)
    pipeline.bake(blend, baked)
    assert len(step.RUNS) == 2, "a cached output whose bytes changed was reused"
    assert published.read_bytes() == good, "changed cached bytes were published"
    assert cached.read_bytes() == good  # the rerun replaced the damaged cache entry
    BakedSet(baked / "scene")  # and the published set verifies

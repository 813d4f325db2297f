"""runtime/contract.py is the whole bake contract: every step's manifest data decodes into its
record and encodes back to the same JSON, and a manifest that lacks any key stops the runtime
with one line naming the manifest and the key path, and `make bake`.

The key list is read from a real baked manifest (the test scene, and the cabin in the slow
run), not from the records, so a key the bake writes but the contract forgets also fails."""

from __future__ import annotations

import copy
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.contract import RECORD_OF_STEP, RECORDS, decode, encode

# Keys that a record declares optional: absent means "the scene has none" (the ocean step's
# Options fill sea fields; a sky baked without the disc panorama has no display cube, one
# without its panorama no horizon colour; the probes step names the sky type only when it
# rendered something).
OPTIONAL = {
    "steps.markers.data.sea.extent",
    "steps.markers.data.sea.wind_speed",
    "steps.markers.data.sea.amplitude",
    "steps.markers.data.sea.choppiness",
    "steps.markers.data.sea.patch_size",
    "steps.probes.data.sky_type",
    "steps.scene.data.lightmap_atlas",
    "steps.ibl.data.sky.display",
    "steps.ibl.data.sky.horizon_radiance",
}


@pytest.fixture(params=["test", pytest.param("cabin", marks=pytest.mark.slow)])
def baked(request) -> Path:
    return request.getfixturevalue("baked_test_scene" if request.param == "test" else "baked_cabin")


def _manifest(root: Path) -> dict:
    return json.loads((root / "manifest.json").read_text())


def _key_paths(value, prefix: str):
    """Every object key under `value` (list items: the first one stands for all)."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield f"{prefix}.{key}", (key,)
            for path, keys in _key_paths(item, f"{prefix}.{key}"):
                yield path, (key, *keys)
    elif isinstance(value, list) and value:
        for path, keys in _key_paths(value[0], f"{prefix}[0]"):
            yield path, (0, *keys)


def _data_keys(manifest: dict) -> list[tuple[str, tuple]]:
    out = []
    for step, entry in sorted(manifest["steps"].items()):
        if step == "scene":  # scene.meshes is a free-form report; its own key is still checked
            keys = [(f"steps.scene.data.{k}", (k,)) for k in entry["data"]]
        else:
            keys = list(_key_paths(entry["data"], f"steps.{step}.data"))
        out += [(path, ("steps", step, "data", *k)) for path, k in keys]
    return out


def _without(manifest: dict, keys: tuple) -> dict:
    damaged = copy.deepcopy(manifest)
    node = damaged
    for k in keys[:-1]:
        node = node[k]
    del node[keys[-1]]
    return damaged


def test_every_step_of_a_real_manifest_has_a_record(baked):
    assert set(_manifest(baked)["steps"]) <= set(RECORD_OF_STEP)


def test_every_record_round_trips(baked):
    """decode then encode gives back the bake's JSON byte for byte; decode(encode(r)) == r."""
    manifest = _manifest(baked)
    for step, entry in manifest["steps"].items():
        record = decode(RECORD_OF_STEP[step], entry["data"], "m.json", f"steps.{step}.data")
        assert json.dumps(encode(record), sort_keys=True) == json.dumps(
            entry["data"], sort_keys=True
        ), step
        again = decode(type(record), json.loads(json.dumps(encode(record))), "m.json", step)
        assert again == record


def test_records_cover_every_step():
    assert len({r.STEP for r in RECORDS}) == len(RECORDS)
    for record in RECORDS:
        assert RECORD_OF_STEP[record.STEP] is record


def test_each_missing_key_is_named(baked, tmp_path):
    manifest = _manifest(baked)
    root = tmp_path / "set"
    root.mkdir()
    path = root / "manifest.json"
    checked = 0
    for key_path, keys in _data_keys(manifest):
        path.write_text(json.dumps(_without(manifest, keys)))
        if key_path in OPTIONAL:
            BakedSet(root, verify=False)
            continue
        with pytest.raises(BakedSetError) as info:
            BakedSet(root, verify=False)
        assert str(info.value) == f"{path}: {key_path}: missing; run `make bake`"
        checked += 1
    assert checked > 100  # every field of every step, not a few


def test_wrong_types_are_named(baked, tmp_path):
    manifest = _manifest(baked)
    manifest["steps"]["markers"]["data"]["sun"]["strength"] = "bright"
    manifest["steps"]["shadow"]["data"]["size"] = [1024]
    root = tmp_path / "set"
    root.mkdir()
    (root / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BakedSetError, match=r"steps\.markers\.data\.sun\.strength: expected a"):
        BakedSet(root, verify=False)
    manifest = _manifest(baked)
    manifest["steps"]["shadow"]["data"]["size"] = [1024]
    (root / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BakedSetError, match=r"steps\.shadow\.data\.size: expected 2 values, got 1"):
        BakedSet(root, verify=False)


@pytest.mark.parametrize(
    "keys",
    [
        ("shadow", "bias"),
        ("markers", "sun", "direction"),
        ("ocean", "cascades", 0, "patch_size"),
        ("ibl", "sky", "sh9_irradiance"),
    ],
)
def test_viewer_names_the_missing_key_and_exits_2(baked_test_scene, tmp_path, keys):
    root = tmp_path / "set"
    shutil.copytree(baked_test_scene, root)
    manifest = _manifest(root)
    (root / "manifest.json").write_text(
        json.dumps(_without(manifest, ("steps", keys[0], "data", *keys[1:])))
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "seacabin.runtime.cli",
            "--baked",
            str(root),
            "--render",
            str(tmp_path / "x"),
        ],
        capture_output=True,
        text=True,
    )
    key = f"steps.{keys[0]}.data" + "".join(
        f"[{k}]" if isinstance(k, int) else f".{k}" for k in keys[1:]
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"seacabin-view: error: {root / 'manifest.json'}: {key}: missing; run `make bake`"
    ]

"""The .blend contract (assets_src/README.md) is checked before any Cycles work: every broken
rule is one line naming the object, the bake exits 2 and the last good set stays as it was.

The fixture (tests/fixtures/build_contract_scene.py) is a valid tiny room; each flag breaks
one rule. The valid variants check what the contract promises instead: no sea marker gives no
sea, a probe's capture point is its own, modifiers are baked at render level.
"""

from __future__ import annotations

import json

import pygltflib
import pytest

from seacabin.bake import cli, pipeline
from seacabin.bake.errors import BakeError
from tests.bake.scenes import bake, build_blend, snapshot

pytestmark = pytest.mark.slow
MARKERS = ("markers",)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    d = tmp_path_factory.mktemp("contract")
    blend = build_blend("build_contract_scene", d / "src" / "room.blend")
    report = bake(blend, d / "baked", steps=MARKERS)
    return d, report.scene_dir, snapshot(report.scene_dir)


VIOLATIONS = {
    "--no-uv-image": "mesh 'Painted_Box' has no UV map but its material 'Painting' reads image",
    "--camera-outside": "camera 'overview' at (0.00, -6.00, 1.40) is outside camera_box",
    "--no-camera": "the scene has no camera",
    "--two-suns": "2 SUN lamps ('Sun', 'Sun_Second')",
    "--sun-disc": "turn the sky's sun_disc off",
}


@pytest.mark.parametrize("flag", sorted(VIOLATIONS))
def test_violation_is_one_line_exit_2_and_keeps_the_last_good_set(good, flag, capsys):
    d, scene_dir, before = good
    bad = build_blend("build_contract_scene", d / flag.strip("-") / "room.blend", flag)
    with pytest.raises(BakeError) as info:
        bake(bad, d / "baked", steps=MARKERS)
    assert str(info.value).count("\n") == 0
    assert VIOLATIONS[flag] in str(info.value)
    assert info.value.path == bad
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "step_names", lambda: tuple(MARKERS))
        code = cli.main([str(bad), "--out", str(d / "baked"), "--profile", "preview"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and VIOLATIONS[flag] in err[0] and str(bad) in err[0], err
    assert snapshot(scene_dir) == before


def test_every_violation_is_listed_at_once(good):
    d = good[0]
    flags = ("--no-uv-image", "--camera-outside", "--two-suns", "--sun-disc")
    bad = build_blend("build_contract_scene", d / "all" / "room.blend", *flags)
    with pytest.raises(BakeError) as info:
        bake(bad, d / "baked", steps=MARKERS)
    lines = str(info.value).splitlines()
    assert len(lines) == len(flags), lines
    for flag in flags:
        assert sum(VIOLATIONS[flag] in line for line in lines) == 1, (flag, lines)


def _markers(d, *flags) -> dict:
    name = "_".join(f.strip("-") for f in flags) or "plain"
    blend = build_blend("build_contract_scene", d / name / "room.blend", *flags)
    report = bake(blend, d / f"baked_{name}", steps=MARKERS)
    return json.loads((report.scene_dir / "manifest.json").read_text())["steps"]["markers"]


def test_no_sea_marker_gives_no_sea(good):
    assert _markers(good[0], "--no-sea")["data"]["sea"] is None
    assert _markers(good[0])["data"]["sea"]["level"] == pytest.approx(-2.0)


def test_probe_capture_point_is_its_own(good):
    (probe,) = _markers(good[0], "--capture-point")["data"]["probes"]
    # Blender (0.5, -0.5, 1.2) in glTF axes (x, z, -y); the box stays centred on the empty.
    assert probe["position"] == pytest.approx([0.5, 1.2, 0.5], abs=1e-6)
    assert probe["box"]["min"] == pytest.approx([-2.0, 0.0, -2.0], abs=1e-6)
    assert probe["box"]["max"] == pytest.approx([2.0, 3.0, 2.0], abs=1e-6)


def test_modifiers_are_baked_at_render_level(tmp_path):
    blend = build_blend("build_contract_scene", tmp_path / "subdiv" / "room.blend", "--subdivision")
    report = bake(blend, tmp_path / "baked", steps=("markers", "scene"))
    gltf = pygltflib.GLTF2().load(str(report.scene_dir / "scene.gltf"))
    (node,) = [n for n in gltf.nodes if n.name == "Block"]
    mesh = gltf.meshes[node.mesh]
    triangles = sum(gltf.accessors[p.indices].count // 3 for p in mesh.primitives)
    # A cube at render level 3: 6 faces x 4^3 quads x 2 triangles (viewport level 1 gives 48).
    assert triangles == 6 * 4**3 * 2

"""`seacabin-bake inspect` and `seacabin-bake validate` on the baked cabin.

inspect --json is held to the baked files themselves: the steps and files of manifest.json, the
file sizes from the file system, the camera presets of the markers step, each light's candela
or lux as the glTF's KHR_lights_punctual holds it and its watts from KHR_lights_punctual's
683 lm/W. validate passes the cabin (exit 0) and fails a copy with one thing broken (exit 2),
each naming the check and the file: a texture byte changed, a step record missing a field, a
USD texture that is not there, a glTF accessor past its buffer (the last two with their hashes
updated in the manifest, so only the validator in question can catch them); a USD warning (a
normal map without its scale and bias) is listed and does not fail the set.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from seacabin.bake.cli import main
from seacabin.runtime.bakeset import sha256_file
from tests.gltf_validator import require_validator

pytestmark = pytest.mark.slow


def _run(capsys, *argv: str) -> tuple[int, str]:
    status = main(list(argv))
    return status, capsys.readouterr().out


def _copy(baked_cabin: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "cabin"
    shutil.copytree(Path(baked_cabin).resolve(), copy)
    return copy


def _rehash(copy: Path, rel: str) -> None:
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["files"][rel] = sha256_file(copy / rel)
    (copy / "manifest.json").write_text(json.dumps(manifest))


def _checks(out: str) -> dict[str, str]:
    doc = json.loads(out)
    return {c["name"]: c["status"] for c in doc["checks"]}


def _check(out: str, name: str) -> dict:
    return next(c for c in json.loads(out)["checks"] if c["name"] == name)


def test_inspect_reports_what_the_files_hold(baked_cabin, capsys):
    status, out = _run(capsys, "inspect", str(baked_cabin), "--json")
    assert status == 0
    info = json.loads(out)
    root = Path(baked_cabin).resolve()
    manifest = json.loads((root / "manifest.json").read_text())
    assert info["profile"] == manifest["profile"] == "preview"
    assert set(info["steps"]) == set(manifest["steps"])
    assert info["files"]["count"] == len(manifest["files"])
    assert info["files"]["bytes"] == sum((root / f).stat().st_size for f in manifest["files"])
    for name, step in info["steps"].items():
        files = manifest["steps"][name]["files"]
        assert step["bytes"] == sum((root / f).stat().st_size for f in files), name
    cameras = manifest["steps"]["markers"]["data"]["cameras"]
    assert [p["name"] for p in info["presets"]] == [c["name"] for c in cameras]
    assert [p["name"] for p in info["probes"]] == [
        p["name"] for p in manifest["steps"]["markers"]["data"]["probes"]
    ]
    assert info["sizes"]["lightmap"] == manifest["steps"]["lightmap"]["data"]["size"]
    gltf = json.loads((root / "scene.gltf").read_text())
    lights = gltf["extensions"]["KHR_lights_punctual"]["lights"]
    assert len(info["lights"]) == len(lights) == 3
    by_intensity = sorted(light["intensity"] for light in lights)
    reported = sorted(light.get("candela", light.get("lux")) for light in info["lights"])
    assert reported == pytest.approx(by_intensity, rel=1e-6)
    for light in info["lights"]:
        if "candela" in light:
            assert light["watts"] == pytest.approx(light["candela"] * 4 * math.pi / 683, rel=1e-6)
        else:
            assert light["watts_per_m2"] == pytest.approx(light["lux"] / 683, rel=1e-6)
    status, text = _run(capsys, "inspect", str(baked_cabin))
    assert status == 0
    for word in ("profile preview", "steps:", "sizes:", "presets:", "lights:", "probes:", "cd ="):
        assert word in text, word


def test_validate_passes_the_cabin(baked_cabin, capsys):
    require_validator()
    status, out = _run(capsys, "validate", str(baked_cabin), "--json")
    assert status == 0, out
    assert _checks(out) == {
        "manifest": "ok",
        "hashes": "ok",
        "images": "ok",
        "gltf": "ok",
        "usd": "ok",
    }


def test_validate_fails_a_changed_texture(baked_cabin, tmp_path, capsys):
    copy = _copy(baked_cabin, tmp_path)
    texture = sorted((copy / "textures").iterdir())[0]
    data = bytearray(texture.read_bytes())
    data[-1] ^= 0xFF
    texture.write_bytes(bytes(data))
    status, out = _run(capsys, "validate", str(copy))
    assert status == 2
    line = next(li for li in out.splitlines() if "hashes" in li)
    assert line.strip().startswith("FAIL") and texture.name in line


def test_validate_fails_a_record_missing_a_field(baked_cabin, tmp_path, capsys):
    copy = _copy(baked_cabin, tmp_path)
    manifest = json.loads((copy / "manifest.json").read_text())
    del manifest["steps"]["markers"]["data"]["sun"]
    (copy / "manifest.json").write_text(json.dumps(manifest))
    status, out = _run(capsys, "validate", str(copy), "--json")
    assert status == 2
    doc = json.loads(out)
    assert (
        doc["checks"][0]["status"] == "FAIL" and "steps.markers.data" in doc["checks"][0]["detail"]
    )


def _edit_usd(copy: Path, edit) -> None:
    from pxr import Usd, UsdShade

    stage = Usd.Stage.Open(str(copy / "scene.usda"))
    edit([UsdShade.Shader(p) for p in stage.Traverse() if p.IsA(UsdShade.Shader)])
    stage.Save()
    _rehash(copy, "scene.usda")


def test_validate_fails_a_usd_texture_that_is_not_there(baked_cabin, tmp_path, capsys):
    from pxr import Sdf

    copy = _copy(baked_cabin, tmp_path)

    def point_at_nothing(shaders):
        texture = next(s for s in shaders if s.GetIdAttr().Get() == "UsdUVTexture")
        texture.GetInput("file").Set(Sdf.AssetPath("./textures/not_there.png"))

    _edit_usd(copy, point_at_nothing)
    status, out = _run(capsys, "validate", str(copy), "--json")
    checks = _checks(out)
    assert status == 2 and checks["hashes"] == "ok" and checks["usd"] == "FAIL", out
    assert "not_there.png" in _check(out, "usd")["detail"]


def test_validate_lists_a_usd_warning_and_still_passes(baked_cabin, tmp_path, capsys):
    from pxr import Gf

    copy = _copy(baked_cabin, tmp_path)

    def unscaled_normal_map(shaders):
        normal = next(s for s in shaders if s.GetPrim().GetName() == "Normal")
        normal.GetInput("scale").Set(Gf.Vec4f(1, 1, 1, 1))
        normal.GetInput("bias").Set(Gf.Vec4f(0, 0, 0, 0))

    _edit_usd(copy, unscaled_normal_map)
    status, out = _run(capsys, "validate", str(copy), "--json")
    usd = _check(out, "usd")
    assert usd["status"] == "ok"
    assert any("NormalMap" in w for w in usd["warnings"]), usd
    assert status == (2 if _checks(out)["gltf"] == "FAIL" else 0)


def test_validate_fails_a_gltf_accessor_past_its_buffer(baked_cabin, tmp_path, capsys):
    require_validator()
    copy = _copy(baked_cabin, tmp_path)
    gltf = json.loads((copy / "scene.gltf").read_text())
    gltf["accessors"][0]["count"] *= 1000
    (copy / "scene.gltf").write_text(json.dumps(gltf))
    _rehash(copy, "scene.gltf")
    status, out = _run(capsys, "validate", str(copy), "--json")
    checks = _checks(out)
    assert status == 2 and checks["hashes"] == "ok" and checks["gltf"] == "FAIL", out

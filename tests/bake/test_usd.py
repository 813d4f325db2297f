"""Step `usd`: scene.usda beside scene.gltf, sharing its textures.

Independent checks: the geometry against the fixture's construction (a 6 m ground plane at
height 0 and a sphere of radius 0.5 resting on it, Blender +Z up -> USD +Y up), the texture
coordinates against the glTF accessor bytes (st = (u, 1 - v)), the texture files against the
glTF's image URIs. Tolerance 1e-5 m / 1e-6. USD's validators (usd-core 26's successor of
UsdUtils.ComplianceChecker, the same rules) must pass the stage with no error or warning and
must flag a stage whose normal map lacks its [0, 1] -> [-1, 1] scale and bias (a warning), or
whose texture is missing (an error), so the check is live.

Lights and cameras: the cabin's scene.usda imported into an empty scene by Blender's own USD
importer gives back the source .blend's lamps (type, watts and W/m² within 1%, colour, spot
size and blend, sun angle, position and aim) and camera presets (position, vertical field of
view from Blender's own projection, calc_matrix_camera): an independent reader and the source
itself as the reference.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdLux, UsdShade

from seacabin.bake.steps.usd import validate_usd
from tests.bake.scenes import FIXTURES, ROOT, bake, build_blend

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    d = tmp_path_factory.mktemp("usd")
    blend = build_blend("build_test_scene", d / "src" / "scene.blend")
    return bake(blend, d / "baked")


def _stage(baked):
    return Usd.Stage.Open(str(baked.scene_dir / "scene.usda"))


def _mesh(stage, name: str) -> UsdGeom.Mesh:
    return UsdGeom.Mesh(stage.GetPrimAtPath(f"/Scene/Geometry/{name}"))


def test_stage_metadata(baked):
    stage = _stage(baked)
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetDefaultPrim().GetPath() == "/Scene"


def test_geometry_matches_the_fixture(baked):
    stage = _stage(baked)
    sphere = np.array(_mesh(stage, "Sphere").GetPointsAttr().Get())
    np.testing.assert_allclose(np.linalg.norm(sphere - [0, 0.5, 0], axis=1), 0.5, atol=1e-5)
    ground = np.array(_mesh(stage, "Ground").GetPointsAttr().Get())
    np.testing.assert_allclose(ground[:, 1], 0.0, atol=1e-6)
    np.testing.assert_allclose(np.abs(ground[:, [0, 2]]).max(), 3.0, atol=1e-5)
    for name in ("Sphere", "Ground"):
        mesh = _mesh(stage, name)
        counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
        assert (counts == 3).all()
        assert mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none


def test_st_is_gltf_uv_flipped(baked):
    doc = json.loads((baked.scene_dir / "scene.gltf").read_text())
    blob = (baked.scene_dir / doc["buffers"][0]["uri"]).read_bytes()
    node = next(n for n in doc["nodes"] if n.get("name") == "Ground")
    mesh = doc["meshes"][node["mesh"]]
    acc = doc["accessors"][mesh["primitives"][0]["attributes"]["TEXCOORD_0"]]
    view = doc["bufferViews"][acc["bufferView"]]
    offset = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    uv = np.frombuffer(blob, np.float32, acc["count"] * 2, offset).reshape(-1, 2)
    stage = _stage(baked)
    st = np.array(UsdGeom.PrimvarsAPI(_mesh(stage, "Ground")).GetPrimvar("st").Get())
    np.testing.assert_allclose(st, np.column_stack([uv[:, 0], 1 - uv[:, 1]]), atol=1e-6)


def test_materials_read_the_gltf_textures(baked):
    stage = _stage(baked)
    doc = json.loads((baked.scene_dir / "scene.gltf").read_text())
    gltf_images = {img["uri"] for img in doc["images"]}
    for name in ("Ground", "Sphere"):
        material = UsdShade.Material(stage.GetPrimAtPath(f"/Scene/Materials/{name}"))
        surface = material.ComputeSurfaceSource()[0]
        assert surface.GetIdAttr().Get() == "UsdPreviewSurface"
        wiring = {}
        for inp in surface.GetInputs():
            source = inp.GetConnectedSource()
            if source:
                tex = UsdShade.Shader(source[0].GetPrim())
                path = tex.GetInput("file").Get().path
                assert path.startswith("./textures/") and path[2:] in gltf_images
                wiring[inp.GetBaseName()] = (
                    path[2:],
                    source[1],
                    tex.GetInput("sourceColorSpace").Get(),
                )
        assert wiring["diffuseColor"] == (f"textures/{name}_base.png", "rgb", "sRGB")
        arm = f"textures/{name}_arm.png"
        assert wiring["occlusion"] == (arm, "r", "raw")
        assert wiring["roughness"] == (arm, "g", "raw")
        assert wiring["metallic"] == (arm, "b", "raw")
        assert wiring["normal"] == (f"textures/{name}_normal.png", "rgb", "raw")
        binding = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath(f"/Scene/Geometry/{name}"))
        assert binding.ComputeBoundMaterial()[0].GetPath() == material.GetPath()


def test_validation_passes_and_can_fail(baked, tmp_path):
    # The stage checked holds the scene's sun (UsdLux) and camera, so their validators run too.
    stage = _stage(baked)
    assert [p.GetTypeName() for p in stage.Traverse() if p.HasAPI(UsdLux.LightAPI)] == [
        "DistantLight"
    ]
    assert any(p.IsA(UsdGeom.Camera) for p in stage.Traverse())
    assert validate_usd(baked.scene_dir / "scene.usda", warnings=True) == []
    shutil.copytree(baked.scene_dir / "textures", tmp_path / "textures")
    broken = tmp_path / "scene.usda"
    shutil.copyfile(baked.scene_dir / "scene.usda", broken)
    stage = Usd.Stage.Open(str(broken))
    normal = UsdShade.Shader(stage.GetPrimAtPath("/Scene/Materials/Ground/Normal"))
    normal.GetInput("scale").Set(Gf.Vec4f(1, 1, 1, 1))
    normal.GetInput("bias").Set(Gf.Vec4f(0, 0, 0, 0))
    stage.Save()
    assert any("NormalMap" in p for p in validate_usd(broken, warnings=True))
    (tmp_path / "textures" / "Sphere_base.png").unlink()
    assert any("Sphere_base.png" in p for p in validate_usd(broken))


def test_blender_reads_back_the_cabins_lights_and_cameras(baked_cabin):
    cmd = [
        sys.executable,
        str(FIXTURES / "reimport_roundtrip.py"),
        str(ROOT / "assets_src" / "cabin.blend"),
    ]
    proc = subprocess.run(
        [*cmd, str(baked_cabin / "scene.usda")], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    both = json.loads(proc.stdout.strip().splitlines()[-1])
    source, usd = both["source"], both["imported"]
    assert source["lights"].keys() == usd["lights"].keys() and len(source["lights"]) == 3
    for name, want in source["lights"].items():
        got = usd["lights"][name]
        assert got["type"] == want["type"], name
        assert got["energy"] == pytest.approx(want["energy"], rel=0.01), name
        np.testing.assert_allclose(got["color"], want["color"], atol=1e-3, err_msg=name)
        np.testing.assert_allclose(got["location"], want["location"], atol=1e-4, err_msg=name)
        np.testing.assert_allclose(got["forward"], want["forward"], atol=1e-4, err_msg=name)
        if want["type"] == "SPOT":
            assert got["spot_size"] == pytest.approx(want["spot_size"], rel=1e-4), name
            assert got["spot_blend"] == pytest.approx(want["spot_blend"], abs=1e-4), name
        if want["type"] == "SUN":
            assert got["angle"] == pytest.approx(want["angle"], rel=0.01), name
    assert source["cameras"].keys() == usd["cameras"].keys() and len(source["cameras"]) >= 4
    for name, want in source["cameras"].items():
        got = usd["cameras"][name]
        np.testing.assert_allclose(got["location"], want["location"], atol=1e-4, err_msg=name)
        assert got["yfov"] == pytest.approx(want["yfov"], rel=1e-3), name

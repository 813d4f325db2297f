"""The material bake end to end on a scene with known answers (tests/fixtures/build_material_scene).

Physics checked (preview profile, 256² maps, 16 AO samples):
- constant roughness / metallic come back in ARM G / B within 1/255 on every texel;
- ambient occlusion (rays of length ao_distance) on a floor next to one wall: half the
  hemisphere is blocked -> 0.5; in the corner of two walls a quarter is open -> 0.25; farther
  than ao_distance from any wall -> 1. Tolerances: ±0.07 (edge, mean of ~100 texels), ±0.1
  (corner, ~9 texels), >= 0.98 (open): 16-sample noise is ~0.12 per texel;
- a Bump node with height h = 0.5 x, distance 1, tilts the normal to normalize((-0.5, 0, 1))
  in tangent space (N' = N - d ∇h for a planar height field): within 0.02 per component;
- the base colour is the sRGB encoding of its linear value (±1 code value);
- the glTF passes the Khronos glTF-Validator with 0 errors and 0 warnings, and the USD copy
  passes USD's validators.
"""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest
from PIL import Image

from seacabin.bake.steps import scene as scene_step
from seacabin.bake.steps.usd import validate_usd
from tests.bake.scenes import FIXTURES, bake, build_blend
from tests.gltf_validator import problems, require_validator, validate

pytestmark = pytest.mark.slow
PREVIEW = scene_step.PROFILES["preview"]
_spec = importlib.util.spec_from_file_location(
    "material_scene", FIXTURES / "build_material_scene.py"
)
_module = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_module)
SPEC = vars(_module)


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    d = tmp_path_factory.mktemp("material")
    blend = build_blend("build_material_scene", d / "corner.blend")
    return bake(blend, d / "baked")


def _png(report, name: str) -> np.ndarray:
    return np.asarray(Image.open(report.scene_dir / "textures" / name)).astype(np.float64) / 255


def _floor_texels(res: int, x_range, y_range) -> tuple[np.ndarray, np.ndarray]:
    """PNG (row, col) of texels whose centres lie on the floor chart in the given box (m)."""
    lo, hi, size = 0.02, 0.48, SPEC["FLOOR"]
    centres = (np.arange(res) + 0.5) / res
    x = (centres - lo) / (hi - lo) * size  # column -> x (u = x)
    y = ((1.0 - centres) - lo) / (hi - lo) * size  # PNG row runs top-down; v = y
    cols = np.flatnonzero((x >= x_range[0]) & (x <= x_range[1]))
    rows = np.flatnonzero((y >= y_range[0]) & (y <= y_range[1]))
    return tuple(np.meshgrid(rows, cols, indexing="ij"))


def test_arm_holds_the_constants(baked):
    for mat, rough, metal in (
        ("Corner", SPEC["ROUGHNESS"], SPEC["METALLIC"]),
        ("Bumped", SPEC["RAMP_ROUGHNESS"], SPEC["RAMP_METALLIC"]),
    ):
        arm = _png(baked, f"{mat}_arm.png")
        assert arm.shape == (PREVIEW.resolution, PREVIEW.resolution, 3)
        assert np.abs(arm[..., 1] - rough).max() <= 1 / 255 + 1e-9, mat
        assert np.abs(arm[..., 2] - metal).max() <= 1 / 255 + 1e-9, mat


def test_ambient_occlusion_matches_geometry(baked):
    ao = _png(baked, "Corner_arm.png")[..., 0]
    res, reach = PREVIEW.resolution, PREVIEW.ao_distance
    size = SPEC["FLOOR"]
    open_ = ao[_floor_texels(res, (reach + 0.1, size - 0.05), (reach + 0.1, size - 0.05))]
    edge = ao[_floor_texels(res, (reach + 0.05, size - 0.3), (0.0, 0.03))]
    corner = ao[_floor_texels(res, (0.0, 0.03), (0.0, 0.03))]
    assert open_.size > 100 and edge.size > 20 and corner.size >= 4
    assert open_.min() >= 0.98
    assert edge.mean() == pytest.approx(0.5, abs=0.07)
    assert corner.mean() == pytest.approx(0.25, abs=0.1)
    assert corner.mean() < edge.mean() - 0.1 < open_.mean() - 0.2


def test_bump_is_in_the_normal_map(baked):
    n = _png(baked, "Bumped_normal.png") * 2.0 - 1.0
    expected = np.array([-SPEC["SLOPE"], 0.0, 1.0]) / np.hypot(SPEC["SLOPE"], 1.0)
    np.testing.assert_allclose(n.reshape(-1, 3).mean(axis=0), expected, atol=0.02)
    np.testing.assert_allclose(np.linalg.norm(n, axis=2), 1.0, atol=0.02)
    # Flat faces without bump: (0, 0, 1) on every texel, whatever the layout (kept, fresh from
    # xatlas, packed). A tangent frame from another UV map than the exported one breaks this.
    for mat in ("Corner", "Plain", "Twin"):
        flat = _png(baked, f"{mat}_normal.png") * 2.0 - 1.0
        np.testing.assert_allclose(
            flat.reshape(-1, 3), np.tile([0, 0, 1], (flat[..., 0].size, 1)), atol=0.02
        )


def test_base_color_is_srgb(baked):
    base = _png(baked, "Corner_base.png")
    lin = np.array([0.5, 0.4, 0.3])
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    assert np.abs(base - srgb).max() <= 1.5 / 255


def test_gltf_is_valid_and_points_at_the_maps(baked):
    require_validator()
    gltf_path = baked.scene_dir / "scene.gltf"
    report = validate(gltf_path)
    assert report["issues"]["numErrors"] == 0, problems(report)
    assert report["issues"]["numWarnings"] == 0, problems(report)
    doc = json.loads(gltf_path.read_text())
    uri = [img["uri"] for img in doc["images"]]
    for mat in doc["materials"]:
        pbr = mat["pbrMetallicRoughness"]
        arm = uri[doc["textures"][pbr["metallicRoughnessTexture"]["index"]]["source"]]
        occ = uri[doc["textures"][mat["occlusionTexture"]["index"]]["source"]]
        assert arm == occ == f"textures/{mat['name']}_arm.png"
        base = uri[doc["textures"][pbr["baseColorTexture"]["index"]]["source"]]
        assert base == f"textures/{mat['name']}_base.png"
        normal = uri[doc["textures"][mat["normalTexture"]["index"]]["source"]]
        assert normal == f"textures/{mat['name']}_normal.png"
        for factor in ("baseColorFactor", "metallicFactor", "roughnessFactor"):
            assert factor not in pbr  # the glTF default, 1
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            assert {"TANGENT", "TEXCOORD_0", "NORMAL"} <= set(prim["attributes"])
    markers = baked.results[[r.name for r in baked.results].index("markers")].data
    assert doc["asset"]["extras"]["markers"] == json.loads(json.dumps(markers))


def test_tangent_frame_matches_the_normal_map(baked):
    """The normal map's +X is the glTF tangent and its +Y (image up, Blender +v) is
    cross(N, T) * w: on the ramp, T = +x and the bitangent is Blender +y = glTF -z."""
    from seacabin.runtime.gltf_model import load_model

    model = load_model(baked.scene_dir / "scene.gltf")
    ramp = next(p for p in model.primitives if p.node_name == "Ramp")
    t = ramp.tangents[:, :3]
    b = np.cross(ramp.normals, t) * ramp.tangents[:, 3:4]
    np.testing.assert_allclose(t, np.tile([1, 0, 0], (len(t), 1)), atol=1e-4)
    np.testing.assert_allclose(b, np.tile([0, 0, -1], (len(b), 1)), atol=1e-4)


def test_usd_passes_validation(baked):
    assert validate_usd(baked.scene_dir / "scene.usda", warnings=True) == []


def test_report_lists_mesh_work(baked):
    scene = baked.results[[r.name for r in baked.results].index("scene")]
    meshes = scene.data["meshes"]
    assert set(meshes) == {"Corner", "Ramp", "NoUV", "Twin_A", "Twin_B"}
    assert meshes["Corner"]["uv"]["Corner"] == {"uv": "kept"}  # hand-made UVs are fine
    assert meshes["NoUV"]["uv"]["Plain"] == {"uv": "new layout", "reason": "no UV map"}
    for twin in ("Twin_A", "Twin_B"):
        assert meshes[twin]["uv"]["Twin"]["uv"] == "kept"
        assert meshes[twin]["uv"]["Twin"]["packed"] == "with 1 other meshes"
    assert meshes["Corner"]["cleanup"]["area_after"] == pytest.approx(3 * SPEC["FLOOR"] ** 2)


def test_padding_copies_the_nearest_covered_texel():
    """Independent: brute-force nearest covered texel by Euclidean distance."""
    rng = np.random.default_rng(3)
    plane = rng.random((16, 16, 3)).astype(np.float32)
    coverage = np.zeros((16, 16), bool)
    coverage[2:5, 3:9] = True
    coverage[11:14, 10:12] = True
    padded = scene_step.pad(plane, coverage)
    covered = np.argwhere(coverage)
    for r, c in np.ndindex(16, 16):
        d = ((covered - (r, c)) ** 2).sum(axis=1)
        nearest = covered[d == d.min()]
        assert any(np.array_equal(padded[r, c], plane[tuple(n)]) for n in nearest), (r, c)

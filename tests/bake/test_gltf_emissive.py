"""Emission in the glTF: the baked radiance becomes emissiveTexture x emissiveFactor x
KHR_materials_emissive_strength, and the runtime's reader multiplies them back.

Independent check: glTF 2.0 + KHR_materials_emissive_strength define emitted radiance as
strength * emissiveFactor * sRGB-decoded(texel); the bake stores radiance / max with the max as
strength, so a texel of radiance (2.4, 1.2, 0.6) with a maximum of 2.4 must read back as
(2.4, 1.2, 0.6) within one 8-bit sRGB code value.
"""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from seacabin.bake.arm import write_srgb_png
from seacabin.bake.gltf_materials import EMISSIVE_STRENGTH, MaterialTextures, apply_baked_materials
from seacabin.runtime.gltf_model import load_model


def _minimal_gltf(folder) -> None:
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    (folder / "scene.bin").write_bytes(tri.tobytes())
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "Panel"}],
        "meshes": [
            {"name": "Panel", "primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}
        ],
        "materials": [{"name": "Glow"}, {"name": "Wood"}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 3,
                "type": "VEC3",
                "min": [0, 0, 0],
                "max": [1, 1, 0],
            }
        ],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"uri": "scene.bin", "byteLength": 36}],
    }
    (folder / "scene.gltf").write_text(json.dumps(doc))


def test_emissive_strength_round_trip(tmp_path):
    _minimal_gltf(tmp_path)
    (tmp_path / "textures").mkdir()
    radiance = np.array([2.4, 1.2, 0.6], np.float32)
    strength = float(radiance.max())
    for name in ("base", "normal", "arm"):
        Image.new("RGB", (2, 2)).save(tmp_path / "textures" / f"{name}.png")
    write_srgb_png(tmp_path / "textures" / "glow.png", np.tile(radiance / strength, (2, 2, 1)))
    textures = {
        "Glow": MaterialTextures(
            "textures/base.png",
            "textures/normal.png",
            "textures/arm.png",
            "textures/glow.png",
            strength,
        ),
        "Wood": MaterialTextures("textures/base.png", "textures/normal.png", "textures/arm.png"),
    }
    apply_baked_materials(tmp_path / "scene.gltf", textures, None)
    doc = json.loads((tmp_path / "scene.gltf").read_text())
    glow, wood = doc["materials"]
    assert doc["extensionsUsed"] == [EMISSIVE_STRENGTH]
    assert glow["extensions"][EMISSIVE_STRENGTH]["emissiveStrength"] == strength
    assert "emissiveTexture" not in wood and "emissiveFactor" not in wood

    model = load_model(tmp_path / "scene.gltf")
    mat = model.materials[0]
    texel = np.asarray(Image.open(mat.emissive_texture.image).convert("RGB"), np.float64)[0, 0]
    srgb = texel / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    assert mat.emissive_texture.srgb
    np.testing.assert_allclose(np.asarray(mat.emissive) * linear, radiance, rtol=0.01)
    assert model.materials[1].emissive == (0.0, 0.0, 0.0)

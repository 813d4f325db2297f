"""glTF texture factors read as written, 0 included: normalTexture.scale 0 flattens the normal
map and occlusionTexture.strength 0 turns occlusion off (glTF 2.0, material.normalTextureInfo
and material.occlusionTextureInfo); absent, both are 1."""

from __future__ import annotations

import json

import pytest

from seacabin.runtime.gltf_model import load_model

from . import shading_scene


@pytest.mark.parametrize("scale, strength", [(0.0, 0.0), (0.25, 0.6), (None, None)])
def test_normal_scale_and_occlusion_strength(tmp_path, scale, strength):
    shading_scene.write_textures(tmp_path)
    shading_scene.write_gltf(tmp_path)
    path = tmp_path / "scene.gltf"
    gltf = json.loads(path.read_text())
    ground = gltf["materials"][0]
    ground["normalTexture"].pop("scale", None)
    if scale is not None:
        ground["normalTexture"]["scale"] = scale
    if strength is not None:
        ground["occlusionTexture"]["strength"] = strength
    path.write_text(json.dumps(gltf))
    material = load_model(path).materials[0]
    assert material.normal_texture.scale == (1.0 if scale is None else scale)
    assert material.occlusion_texture.scale == (1.0 if strength is None else strength)

"""Boxes that share a whole face inside one object (walls modelled as touching boxes) bake
with right normals: every texel of their material's baked tangent-space normal map is within
5° of the flat faces' geometric normal (+Z in tangent space). Before the shared face was
removed, 47 % of the texels were off by up to 90°.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tests.bake.scenes import bake, build_blend

pytestmark = pytest.mark.slow


def test_touching_boxes_bake_geometric_normals(tmp_path):
    blend = build_blend("build_contract_scene", tmp_path / "src" / "room.blend", "--touching-boxes")
    report = bake(blend, tmp_path / "baked", steps=("markers", "scene"))
    png = np.asarray(Image.open(report.scene_dir / "textures" / "Concrete_normal.png"))
    n = png[..., :3].astype(np.float64) / 255.0 * 2.0 - 1.0
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    tilt = np.degrees(np.arccos(np.clip(n[..., 2], -1.0, 1.0)))
    assert tilt.max() < 5.0, f"{(tilt > 5).mean():.1%} of texels tilted, up to {tilt.max():.0f}°"

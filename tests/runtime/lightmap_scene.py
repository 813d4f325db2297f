"""The shading reference's scene (shading_scene.py) with a lightmap on its plane.

The plane gets TEXCOORD_1 = its TEXCOORD_0 (u = (x + 2) / 4, v = (z + 2) / 4) and a lightmap
step with a float EXR varying linearly in u and v (lightmap_radiance); the sphere has none.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from seacabin.bake.formats.exr import write_exr

from . import shading_scene

LIGHTMAP_SIZE = 32
MAP = "lightmap/lightmap.exr"


def lightmap_radiance(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """E / pi of the fixture lightmap at (u, v): linear in both, different per channel."""
    return np.stack([0.4 + 1.6 * u, 0.3 + 1.2 * v, 1.0 + 0.0 * u], -1)


def rehash(root: Path, rel: str) -> None:
    manifest = json.loads((root / "manifest.json").read_text())
    manifest["files"][rel] = hashlib.sha256((root / rel).read_bytes()).hexdigest()
    (root / "manifest.json").write_text(json.dumps(manifest))


def build(root: Path) -> Path:
    shading_scene.build(root)
    gltf = json.loads((root / "scene.gltf").read_text())
    plane = next(
        p for m in gltf["meshes"] for p in m["primitives"] if "TEXCOORD_0" in p["attributes"]
    )
    plane["attributes"]["TEXCOORD_1"] = plane["attributes"]["TEXCOORD_0"]
    (root / "scene.gltf").write_text(json.dumps(gltf))
    n = LIGHTMAP_SIZE
    centres = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(centres, centres)  # row r holds v = (r + 0.5) / n: top row is v = 0
    write_exr(root / MAP, lightmap_radiance(u, v).astype(np.float32))
    manifest = json.loads((root / "manifest.json").read_text())
    manifest["steps"]["lightmap"] = {
        "key": "fixture",
        "options": {},
        "files": [MAP],
        "data": {
            "file": MAP,
            "size": [n, n],
            "texcoord": 1,
            "texels_per_metre": n / (2 * shading_scene.PLANE_HALF),
            "samples": 1,
            "denoised": False,
            "covered": 1.0,
            "encoding": "float32 RGB E/pi per unit albedo; top image row at TEXCOORD_1 v = 0",
            "holds": "a linear test pattern",
            "meshes": [],
        },
    }
    (root / "manifest.json").write_text(json.dumps(manifest))
    rehash(root, "scene.gltf")
    rehash(root, MAP)
    return root

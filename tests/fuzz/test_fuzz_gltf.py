"""Fuzzing runtime.gltf_model.load_model: a small valid glTF (two nodes, a triangle with
normals, UVs and 16-bit indices, a material with a texture, a punctual light) with its JSON
fields overwritten by hostile values, its text cut or flipped, or its .bin truncated, either
loads into consistent arrays or raises GltfError naming the file; never another exception
(the viewer would show a traceback or upload garbage to the GPU), never a hang."""

from __future__ import annotations

import copy
import json
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from seacabin.runtime.gltf_model import GltfError, load_model

from .budget import FUZZ

POSITIONS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
NORMALS = np.array([[0, 0, 1]] * 3, np.float32)
UVS = np.array([[0, 0], [1, 0], [0, 1]], np.float32)
INDICES = np.array([0, 1, 2, 0], np.uint16)  # 3 indices + 2 bytes of padding to 4-byte align
BIN = POSITIONS.tobytes() + NORMALS.tobytes() + UVS.tobytes() + INDICES.tobytes()

BASE = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [
        {"name": "root", "children": [1], "translation": [0, 1, 0]},
        {
            "name": "tri",
            "mesh": 0,
            "rotation": [0, 0, 0, 1],
            "scale": [1, 1, 1],
            "extensions": {"KHR_lights_punctual": {"light": 0}},
        },
    ],
    "meshes": [
        {
            "name": "tri",
            "primitives": [
                {
                    "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                    "indices": 3,
                    "material": 0,
                }
            ],
        }
    ],
    "materials": [
        {
            "name": "m",
            "pbrMetallicRoughness": {
                "baseColorFactor": [1, 0.5, 0.5, 1],
                "baseColorTexture": {"index": 0},
                "metallicFactor": 0.0,
            },
        }
    ],
    "textures": [{"source": 0}],
    "images": [{"uri": "textures/base.png"}],
    "accessors": [
        {
            "bufferView": 0,
            "componentType": 5126,
            "count": 3,
            "type": "VEC3",
            "min": [0, 0, 0],
            "max": [1, 1, 0],
        },
        {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
        {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
    ],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": 36},
        {"buffer": 0, "byteOffset": 36, "byteLength": 36},
        {"buffer": 0, "byteOffset": 72, "byteLength": 24},
        {"buffer": 0, "byteOffset": 96, "byteLength": 6},
    ],
    "buffers": [{"uri": "scene.bin", "byteLength": len(BIN)}],
    "extensionsUsed": ["KHR_lights_punctual"],
    "extensions": {
        "KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 1, 1], "intensity": 5}]}
    },
}

# Every field the loader reads, as a path into BASE.
SLOTS = [
    ("scene",),
    ("scenes", 0, "nodes"),
    ("nodes", 0, "children"),
    ("nodes", 0, "translation"),
    ("nodes", 1, "mesh"),
    ("nodes", 1, "rotation"),
    ("nodes", 1, "scale"),
    ("nodes", 1, "matrix"),
    ("nodes", 1, "extras"),
    ("nodes", 1, "extensions", "KHR_lights_punctual", "light"),
    ("meshes", 0, "primitives", 0, "attributes", "POSITION"),
    ("meshes", 0, "primitives", 0, "attributes", "NORMAL"),
    ("meshes", 0, "primitives", 0, "attributes", "TANGENT"),
    ("meshes", 0, "primitives", 0, "attributes", "TEXCOORD_0"),
    ("meshes", 0, "primitives", 0, "indices"),
    ("meshes", 0, "primitives", 0, "material"),
    ("meshes", 0, "primitives", 0, "mode"),
    ("materials", 0, "pbrMetallicRoughness", "baseColorFactor"),
    ("materials", 0, "pbrMetallicRoughness", "baseColorTexture", "index"),
    ("materials", 0, "pbrMetallicRoughness", "metallicFactor"),
    ("materials", 0, "emissiveFactor"),
    ("materials", 0, "normalTexture"),
    ("textures", 0, "source"),
    ("images", 0, "uri"),
    *(
        (("accessors", i, key))
        for i in range(4)
        for key in ("bufferView", "componentType", "count", "type", "byteOffset", "normalized")
    ),
    *(
        (("bufferViews", i, key))
        for i in range(4)
        for key in ("buffer", "byteOffset", "byteLength", "byteStride")
    ),
    ("buffers", 0, "uri"),
    ("buffers", 0, "byteLength"),
    ("extensions", "KHR_lights_punctual", "lights", 0, "type"),
    ("extensions", "KHR_lights_punctual", "lights", 0, "color"),
    ("extensions", "KHR_lights_punctual", "lights"),
]

numbers = (
    st.integers(-3, 8)
    | st.sampled_from([5120, 5121, 5122, 5123, 5125, 5126, 2**31, 2**63, -(2**31)])
    | st.floats(allow_nan=True, allow_infinity=True)
)
words = st.sampled_from(
    [
        "SCALAR",
        "VEC2",
        "VEC3",
        "VEC4",
        "MAT4",
        "point",
        "spot",
        "sun",
        "scene.bin",
        "../scene.bin",
        "/etc/hostname",
        "data:,",
        "data:application/octet-stream;base64,@@",
        "",
        "textures/%2e%2e/x",
    ]
) | st.text(max_size=8)
values = st.recursive(
    st.none() | st.booleans() | numbers | words,
    lambda inner: (
        st.lists(inner, max_size=17) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=20,
)


def _set(doc, path, value) -> None:
    node = doc
    for key in path[:-1]:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return  # an earlier edit changed the shape: this slot is gone
    if isinstance(node, dict) or (
        isinstance(node, list) and isinstance(path[-1], int) and path[-1] < len(node)
    ):
        node[path[-1]] = value


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "textures").mkdir()
    return tmp_path


def _load(folder, text: bytes, binary: bytes = BIN) -> None:
    path = folder / "scene.gltf"
    path.write_bytes(text)
    (folder / "scene.bin").write_bytes(binary)
    try:
        model = load_model(path)
    except GltfError as exc:
        message = str(exc)
        assert message.startswith(f"{path}: ") and "\n" not in message, message
        return
    # What the Scene uploads must be consistent: equal counts, indices in range, finite positions.
    for prim in model.primitives:
        n = len(prim.positions)
        assert prim.positions.shape == (n, 3) and prim.normals.shape == (n, 3)
        assert prim.tangents.shape == (n, 4) and prim.uvs.shape == (n, 2)
        assert prim.indices.dtype == np.uint32 and prim.indices.size % 3 == 0
        assert prim.indices.size == 0 or int(prim.indices.max()) < n
        assert np.all(np.isfinite(prim.positions))
        assert 0 <= prim.material < len(model.materials)
        assert isinstance(prim.extras, dict)


def test_base_document_loads(folder):
    """The fuzz seed itself is valid, so every failure below comes from the edit."""
    path = folder / "scene.gltf"
    path.write_text(json.dumps(BASE))
    (folder / "scene.bin").write_bytes(BIN)
    model = load_model(path)
    np.testing.assert_allclose(model.primitives[0].positions, POSITIONS + [0, 1, 0])
    assert model.lights[0].type == "point"


@FUZZ
@given(edits=st.lists(st.tuples(st.sampled_from(SLOTS), values), min_size=1, max_size=4))
def test_gltf_fields(folder, edits):
    doc = copy.deepcopy(BASE)
    for path, value in edits:
        _set(doc, path, value)
    _load(folder, json.dumps(doc, allow_nan=True).encode())


@FUZZ
@given(data=st.data())
def test_gltf_text_and_bin(folder, data):
    """Byte-level damage: truncated or flipped JSON text, a truncated or grown .bin."""
    text = bytearray(json.dumps(BASE).encode())
    binary = bytearray(BIN)
    for _ in range(data.draw(st.integers(1, 3))):
        target = data.draw(st.sampled_from(["text", "bin"]))
        buf = text if target == "text" else binary
        at = data.draw(st.integers(0, len(buf)))
        edit = data.draw(st.sampled_from(["truncate", "flip", "insert"]))
        if edit == "truncate":
            del buf[at:]
        elif edit == "flip" and at < len(buf):
            buf[at] ^= data.draw(st.integers(1, 255))
        else:
            buf[at:at] = data.draw(st.binary(min_size=1, max_size=8))
    _load(folder, bytes(text), bytes(binary))


@FUZZ
@given(doc=values)
def test_gltf_any_json(folder, doc):
    _load(folder, json.dumps(doc, allow_nan=True).encode())


def test_index_buffer_layout_is_what_the_seed_says():
    """Guard for the seed: the .bin layout matches its bufferViews byte for byte."""
    assert struct.unpack_from("<3H", BIN, 96) == (0, 1, 2)

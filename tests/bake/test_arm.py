"""ARM packing and the other baked-map PNGs, checked byte for byte on tiny synthetic images.

Independent reader: Pillow decodes the PNGs (not OpenImageIO, which wrote them). Expected bytes
are computed here from the definitions: value v in [0, 1] -> round(v * 255) (or 65535); sRGB
from the IEC 61966-2-1 transfer function. Tolerance: exact, except sRGB (±1 code value: OCIO's
transfer is a fit within 2e-5 of the formula).
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from seacabin.bake.arm import pack_arm, read_png, write_arm_png, write_normal_png, write_srgb_png


def _marked(corner: tuple[int, int], value: float) -> np.ndarray:
    plane = np.zeros((4, 4), np.float32)
    plane[corner] = value
    return plane


# A different corner marked in each channel, so a channel swap or a flip cannot pass.
AO = _marked((0, 0), 1.0)  # top-left
ROUGH = _marked((0, 3), 128 / 255)  # top-right
METAL = _marked((3, 3), 64 / 255)  # bottom-right


def test_arm_channels_bytes(tmp_path):
    path = tmp_path / "m_arm.png"
    write_arm_png(path, AO, ROUGH, METAL)
    img = Image.open(path)
    assert img.mode == "RGB" and img.size == (4, 4)
    got = np.asarray(img)
    expected = np.zeros((4, 4, 3), np.uint8)
    expected[0, 0, 0] = 255  # R = ambient occlusion
    expected[0, 3, 1] = 128  # G = roughness
    expected[3, 3, 2] = 64  # B = metallic
    np.testing.assert_array_equal(got, expected)


def test_arm_16_bit(tmp_path):
    path = tmp_path / "m_arm16.png"
    write_arm_png(path, AO, ROUGH, METAL, bits=16)
    with open(path, "rb") as fh:
        header = fh.read(33)
    assert header[24] == 16 and header[25] == 2  # IHDR: bit depth 16, colour type RGB
    got = read_png(path)
    assert got.shape == (4, 4, 3)
    assert round(got[0, 0, 0] * 65535) == 65535
    assert round(got[0, 3, 1] * 65535) == round(128 / 255 * 65535)
    assert round(got[3, 3, 2] * 65535) == round(64 / 255 * 65535)
    assert np.count_nonzero(got) == 3


def test_arm_clamps_and_rounds():
    buf = pack_arm(np.full((2, 2), 1.5), np.full((2, 2), -0.2), np.full((2, 2), 0.5))
    px = buf.get_pixels()
    np.testing.assert_allclose(px[0, 0], [1.0, 0.0, 0.5])


def test_arm_size_mismatch():
    with pytest.raises(ValueError):
        pack_arm(np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((2, 2)))


def test_base_color_is_srgb_encoded(tmp_path):
    lin = np.array([0.0, 0.0031308, 0.05, 0.18, 0.5, 1.0], np.float32)
    rgb = np.zeros((1, 6, 3), np.float32)
    rgb[0, :, 0] = lin
    rgb[0, :, 2] = lin[::-1]  # B mirrored: a channel swap shows
    path = tmp_path / "m_base.png"
    write_srgb_png(path, rgb)
    got = np.asarray(Image.open(path)).astype(int)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    expected = np.rint(srgb * 255).astype(int)
    assert np.abs(got[0, :, 0] - expected).max() <= 1
    assert np.abs(got[0, :, 2] - expected[::-1]).max() <= 1
    assert np.all(got[0, :, 1] == 0)


def test_normal_png_linear(tmp_path):
    enc = np.zeros((4, 4, 3), np.float32) + np.array([0.5, 0.5, 1.0], np.float32)
    enc[1, 2] = [0.25, 0.75, 0.5]
    path = tmp_path / "m_normal.png"
    write_normal_png(path, enc)
    got = np.asarray(Image.open(path))
    assert tuple(got[0, 0]) == (128, 128, 255)
    assert tuple(got[1, 2]) == (64, 191, 128)  # round(63.75), round(191.25), round(127.5)

"""GGX-prefiltered specular cube (bake/ibl/prefilter.py) against a brute-force numpy integral
of the same definition over every texel of the source,

    P_r(n) = sum_texels L D(h) (n.l)+ dw / sum_texels D(h) (n.l)+ dw,  h = (n + l)/|n + l|,

D = GGX with alpha = r^2 (glTF), written here independently of the shaders. Also the white
furnace, mip 0, seams, and the `env` command end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seacabin.bake.cli import env_main
from seacabin.bake.errors import BakeError
from seacabin.bake.formats.ktx2 import read_ktx2
from seacabin.bake.ibl import cubemap
from seacabin.bake.ibl.prefilter import (
    PrefilterOptions,
    SpecularPrefilter,
    plan_level,
    prefilter_specular,
)
from seacabin.runtime.gl import create_headless_context
from tests.bake.test_cubemap import _edge_pairs

N = 32  # source face size
LEVELS = 5  # mips hold roughness 0, 0.25, 0.5, 0.75, 1


@pytest.fixture(scope="module")
def ctx():
    context = create_headless_context()
    yield context
    context.release()


def _solid_angle(n: int) -> np.ndarray:
    """Texel solid angles by a 4x4 midpoint sub-grid of dA / (1 + a^2 + b^2)^(3/2)."""
    sub = (np.arange(4 * n) + 0.5) / (4 * n) * 2 - 1
    a, b = np.meshgrid(sub, sub)
    w = (1 + a * a + b * b) ** -1.5 * (2 / (4 * n)) ** 2
    return w.reshape(n, 4, n, 4).sum(axis=(1, 3))


def ggx_brute_force(faces: np.ndarray, normals: np.ndarray, roughness: float) -> np.ndarray:
    n = faces.shape[1]
    l_dirs = cubemap.face_directions(n).reshape(-1, 3)
    omega = np.tile(_solid_angle(n).reshape(-1), 6)
    radiance = faces.reshape(-1, 3).astype(np.float64)
    a2 = roughness**4
    out = []
    for chunk in np.array_split(normals.reshape(-1, 3), max(1, normals.size // 192)):
        h = chunk[:, None, :] + l_dirs[None]
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        nh = np.einsum("ij,ikj->ik", chunk, h)
        nl = chunk @ l_dirs.T
        w = np.where(nl > 0, a2 / (np.pi * (nh * nh * (a2 - 1) + 1) ** 2) * nl, 0.0) * omega
        out.append((w @ radiance) / w.sum(axis=1, keepdims=True))
    return np.concatenate(out)


def environment(n: int) -> np.ndarray:
    """Smooth sky gradient + a sharp-edged bright band + a small disc 80x brighter (0.12 rad)."""
    d = cubemap.face_directions(n)
    sun = np.array([0.5, 0.6, -0.62]) / np.linalg.norm([0.5, 0.6, -0.62])
    disc = np.arccos(np.clip(d @ sun, -1, 1)) < 0.12
    lum = 0.5 + 0.5 * np.maximum(d[..., 1], 0) + 2.0 * ((d[..., 0] > 0.3) & (d[..., 1] < 0))
    lum = lum + 40.0 * disc
    return np.stack([lum, 0.8 * lum, 0.6 * lum], -1).astype(np.float32)


@pytest.mark.parametrize("method", ["exact", "fis"])
def test_white_furnace_every_mip(ctx, method):
    """Constant L = 1 in, every texel of every mip within 1% of 1 (measured < 1e-5)."""
    faces = np.ones((6, N, N, 3), np.float32)
    with SpecularPrefilter(ctx, faces, PrefilterOptions(samples=256)) as pre:
        for m in range(LEVELS):
            out = pre.level(m, LEVELS, method)
            np.testing.assert_allclose(out[..., :3], 1.0, rtol=0.01)


@pytest.fixture(scope="module")
def env_levels(ctx):
    faces = environment(N)
    levels = {}
    with SpecularPrefilter(ctx, faces, PrefilterOptions(samples=4096)) as pre:
        for method in ("exact", "fis"):
            levels[method] = [pre.level(m, LEVELS, method) for m in range(LEVELS)]
    refs = {
        m: ggx_brute_force(faces, cubemap.face_directions(N >> m), m / (LEVELS - 1))
        for m in range(1, LEVELS)
    }
    return faces, levels, refs


@pytest.mark.parametrize("method", ["exact", "fis"])
@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_matches_brute_force_ggx_integral(env_levels, method, m):
    """Every texel of mip m (roughness 0.25, 0.5, 0.75, 1) within 3% of the numpy integral.
    The exact path sums the same texels (measured < 1e-4); filtered importance sampling with
    4096 samples measured 2.1% at worst (next to the disc), 0.2% on average."""
    _, levels, refs = env_levels
    got = levels[method][m][..., :3].reshape(-1, 3)
    assert np.abs(got / refs[m] - 1).max() < 0.03


def test_filtered_sampling_lod_is_what_makes_few_samples_work(ctx, env_levels):
    """Krivanek & Colbert's point: with only 64 samples, reading the mip chain at the sample's
    solid angle keeps the mean error under 6% at every roughness (measured 1.2-5.5%) and at
    most half of what point samples (lod forced to 0) give; a wrong lod (+2) fails both."""
    faces, _, refs = env_levels
    errors = {}
    for name, bias in (("fis", PrefilterOptions().lod_bias), ("point", -20.0)):
        with SpecularPrefilter(ctx, faces, PrefilterOptions(samples=64, lod_bias=bias)) as pre:
            errors[name] = [
                np.abs(pre.level(m, LEVELS, "fis")[..., :3].reshape(-1, 3) / refs[m] - 1).mean()
                for m in range(1, LEVELS)
            ]
    assert max(errors["fis"]) < 0.06
    assert all(f <= 0.5 * p for f, p in zip(errors["fis"], errors["point"], strict=True))


def test_mip_zero_is_the_source(env_levels):
    faces, levels, _ = env_levels
    np.testing.assert_allclose(levels["exact"][0][..., :3], faces, rtol=1e-6)


@pytest.mark.parametrize("method", ["exact", "fis"])
def test_no_seams_across_face_edges(env_levels, method):
    """Prefiltered texels across a face edge differ no more than 1.5x the largest neighbour
    difference inside a face: the shader's texel directions join up across edges."""
    _, levels, _ = env_levels
    for m in (1, 2, 3):
        lum = levels[method][m][..., 1]
        inside = max(np.abs(np.diff(lum, axis=1)).max(), np.abs(np.diff(lum, axis=2)).max())
        across = max(abs(lum[a] - lum[b]) for a, b in _edge_pairs(lum.shape[1]))
        assert across <= 1.5 * inside, (m, across, inside)


def test_plan_uses_sampling_only_for_sharp_large_mips():
    """At 256^2 x 9 mips: mips 1-2 are sampled (too many texel pairs), the rest exact."""
    plan = [plan_level(m, 9, 256, PrefilterOptions())[0] for m in range(1, 9)]
    assert plan == ["fis", "fis"] + ["exact"] * 6


def test_full_chain(ctx):
    out = prefilter_specular(ctx, np.ones((6, 8, 8, 3), np.float32))
    assert [lv.shape for lv in out] == [(6, 8 >> m, 8 >> m, 4) for m in range(4)]


def test_env_command_writes_the_set(tmp_path):
    """`seacabin-bake env`: a uniform 2:1 EXR of radiance c in, four files out: every specular
    mip and the irradiance (E/pi) are c (float16, 1e-3), and SH L00 = sqrt(4 pi) c."""
    import OpenImageIO as oiio

    c = 0.75
    pano = np.full((32, 64, 3), c, np.float32)
    path = tmp_path / "flat.exr"
    assert oiio.ImageBuf(pano).write(str(path))
    assert (
        env_main([str(path), "--out", str(tmp_path / "env"), "--size", "16", "--samples", "64"])
        == 0
    )
    out = tmp_path / "env"
    spec = read_ktx2(out / "specular.ktx2")
    assert spec.vk_format == 97 and spec.is_cubemap and len(spec.levels) == 5
    for lv in spec.levels:
        np.testing.assert_allclose(lv[..., :3].astype(np.float32), c, rtol=1e-3)
    irr = read_ktx2(out / "irradiance.ktx2")
    assert irr.width == 32
    np.testing.assert_allclose(irr.levels[0][..., :3].astype(np.float32), c, rtol=1e-3)
    assert len(read_ktx2(out / "cubemap.ktx2").levels) == 5
    sh = json.loads((out / "sh9.json").read_text())
    assert sh["radiance"][0] == pytest.approx([c * np.sqrt(4 * np.pi)] * 3, rel=1e-6)
    assert sh["irradiance"][0] == pytest.approx([c * np.sqrt(4 * np.pi)] * 3, rel=1e-6)


@pytest.mark.parametrize("size", ["65536", "4096", "3", "0"])
def test_env_refuses_a_cube_size_out_of_bounds_before_reading_anything(tmp_path, size):
    # The panorama does not exist: the size must be refused first, without allocating it.
    with pytest.raises(BakeError, match=rf"--size {size} is not a power of two in 1..2048"):
        env_main([str(tmp_path / "none.exr"), "--out", str(tmp_path / "env"), "--size", size])

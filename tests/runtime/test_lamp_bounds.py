"""runtime/lamp_shadows.py cube_bounds: each cell's least distance must hold every texel a
search tap of lamp_shadow.glsl can read, and its greatest at each umbra angle every texel a
filter tap at that angle can read, or the shader's early-outs would change shadows.

Independent computation: the taps themselves, in numpy. For 20,000 seeded receiver directions
(uniform, and close to face edges and corners), a random kernel rotation and the shader's tap
offsets at an angle (LAMP_MAX_ANGLE, or an umbra angle, times a unit-disk point, on the
tangent plane of the direction), the texel each tap reads is found by OpenGL's cube rule
(major axis, then s and t; written here from the GL 4.5 table, not from the module) and must
lie within the bounds of the cell the direction falls in. The cube is random noise, so any
texel left out of a cell shows. Bounds without the angles (the cell alone) miss, which the
test checks too.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from seacabin.runtime import lamp_shadows
from seacabin.runtime.glsl import SHADER_DIR
from seacabin.runtime.lamp_shadows import MAX_ANGLE, UMBRA_ANGLES, cube_bounds
from seacabin.runtime.shadow_map import poisson_disk

N, CELLS = 64, 16


def _face_coords(r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """OpenGL 4.5 table 8.19: (face, s, t) of directions r (..., 3)."""
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    use_x = (ax >= ay) & (ax >= az)
    use_y = ~use_x & (ay >= az)
    face = np.where(
        use_x,
        np.where(x >= 0, 0, 1),
        np.where(use_y, np.where(y >= 0, 2, 3), np.where(z >= 0, 4, 5)),
    )
    m = np.where(use_x, ax, np.where(use_y, ay, az))
    sc = np.select([face == 0, face == 1, face == 2, face == 3, face == 4], [-z, z, x, x, x], -x)
    tc = np.select([face == 2, face == 3], [z, -z], -y)
    return face, 0.5 * (sc / m + 1.0), 0.5 * (tc / m + 1.0)


def _directions(rng: np.random.Generator) -> np.ndarray:
    uniform = rng.normal(size=(14000, 3))
    near = rng.choice([-1.0, 1.0], size=(6000, 3)) * (1.0 + rng.uniform(-0.05, 0.05, (6000, 3)))
    near[:3000, 0] *= rng.uniform(0, 1, 3000)  # edges, not only corners
    d = np.concatenate([uniform, near])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _misses(cube: np.ndarray, bounds: np.ndarray) -> int:
    """Taps reading below a cell's least distance (search taps) or above its greatest at an
    umbra angle (filter taps at that angle)."""
    rng = np.random.default_rng(3)
    dirs = _directions(rng)
    helper = np.where(np.abs(dirs[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t = np.cross(helper, dirs)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(dirs, t)
    face, s, tt = _face_coords(dirs)
    cell = (
        face,
        np.minimum((tt * CELLS).astype(int), CELLS - 1),
        np.minimum((s * CELLS).astype(int), CELLS - 1),
    )
    angle = rng.uniform(0, 2 * np.pi, len(dirs))
    c, sn = np.cos(angle), np.sin(angle)
    misses = 0
    # (channel, tap angle, sign): below the least at the search angle, above the greatest at
    # each umbra angle.
    checks = [(0, MAX_ANGLE, -1.0)]
    checks += [(1 + k, a, 1.0) for k, a in enumerate(UMBRA_ANGLES)]
    for channel, reach, sign in checks:
        bound = bounds[cell][:, channel]
        for p in poisson_disk()[:16]:
            o = np.stack([c * p[0] - sn * p[1], sn * p[0] + c * p[1]], axis=1) * reach
            tap = dirs + t * o[:, :1] + b * o[:, 1:]
            f, ts, tt_ = _face_coords(tap)
            i = np.clip((ts * N).astype(int), 0, N - 1)
            j = np.clip((tt_ * N).astype(int), 0, N - 1)
            misses += int(np.sum(sign * (cube[f, j, i] - bound) > 0.0))
    return misses


@pytest.fixture(scope="module")
def cube() -> np.ndarray:
    return np.random.default_rng(1).uniform(0.1, 5.0, (6, N, N)).astype(np.float32)


@pytest.mark.parametrize("tile", [8, 16])
def test_cube_bounds_hold_every_texel_a_tap_reads(cube, tile):
    bounds = cube_bounds(cube, CELLS, tile)
    assert bounds.shape == (6, CELLS, CELLS, 1 + len(UMBRA_ANGLES))
    assert _misses(cube, bounds) == 0
    # Not trivially wide: a cell's bounds are not the whole cube's range, and the greatest
    # within a smaller angle is less.
    assert np.mean(bounds[..., 0] > cube.min()) > 0.5
    assert np.mean(bounds[..., 1] < cube.max()) > 0.5
    assert np.all(bounds[..., 1] <= bounds[..., 2]) and np.all(bounds[..., 2] <= bounds[..., 3])


@pytest.mark.parametrize("name", ["MAX_ANGLE", "UMBRA_ANGLES"])
def test_bounds_without_the_tap_angles_miss(cube, monkeypatch, name):
    value = 0.0 if name == "MAX_ANGLE" else (0.0,) * len(UMBRA_ANGLES)
    monkeypatch.setattr(lamp_shadows, name, value)
    assert _misses(cube, cube_bounds(cube, CELLS)) > 100


def test_angles_are_the_shaders():
    text = (SHADER_DIR / "lamp_shadow.glsl").read_text()
    assert float(re.search(r"LAMP_MAX_ANGLE = ([\d.]+);", text).group(1)) == MAX_ANGLE
    umbra = re.search(r"LAMP_UMBRA_ANGLES = vec3\(([\d.]+), ([\d.]+), LAMP_MAX_ANGLE\);", text)
    assert (float(umbra.group(1)), float(umbra.group(2)), MAX_ANGLE) == UMBRA_ANGLES

"""Lamp distance cubes (bake/lamp_cubes.py) against ray casting and the OpenGL cube-map rule.

Independent computation: a lamp inside an axis-aligned box whose six walls stand at different
distances; for 400 seeded random directions the analytic distance to the first wall along the
ray is compared with the texel that OpenGL's cube lookup (GL 4.5 spec, table 8.19: major axis,
then s_c, t_c and s = (s_c / |m| + 1) / 2) selects in the baked array. Wrong face order or a
flipped face would pick a texel of another wall (the walls differ by 20% and more). Tolerance:
6% (across one texel of a 64² face the distance to an oblique wall changes by up to about 4%).
A tiny shell around the lamp, smaller than its radius, must not cast.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from seacabin.bake.lamp_cubes import render_cubes

LAMP = np.array([0.1, 0.2, -0.3])
LOW = LAMP - (1.5, 0.5, 0.8)  # walls: -X 1.5 m, -Y 0.5 m, -Z 0.8 m away
HIGH = LAMP + (1.0, 2.0, 1.2)  # +X 1.0 m, +Y 2.0 m, +Z 1.2 m
SIZE = 64


def _box(lo, hi) -> SimpleNamespace:
    corners = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)], "f4")
    quads = [(0, 2, 6, 4), (1, 5, 7, 3), (0, 4, 5, 1), (2, 3, 7, 6), (0, 1, 3, 2), (4, 6, 7, 5)]
    tris = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    return SimpleNamespace(positions=corners, indices=np.array(tris, "u4").ravel(), material=0)


def _gl_texel(cube: np.ndarray, r: np.ndarray) -> float:
    """The texel OpenGL's cube lookup reads for direction r (nearest filtering)."""
    ax = int(np.argmax(np.abs(r)))
    m = r[ax]
    sc, tc = {
        (0, True): (-r[2], -r[1]),
        (0, False): (r[2], -r[1]),
        (1, True): (r[0], r[2]),
        (1, False): (r[0], -r[2]),
        (2, True): (r[0], -r[1]),
        (2, False): (-r[0], -r[1]),
    }[(ax, m > 0)]
    face = 2 * ax + (0 if m > 0 else 1)
    s, t = (sc / abs(m) + 1) / 2, (tc / abs(m) + 1) / 2
    col, row = min(int(s * SIZE), SIZE - 1), min(int(t * SIZE), SIZE - 1)
    return float(cube[face * SIZE + row, col])


def test_cube_matches_ray_cast_distances():
    shell = _box(LAMP - 0.01, LAMP + 0.01)  # inside the lamp's 0.03 m radius: ignored
    model = SimpleNamespace(
        primitives=[_box(LOW, HIGH), shell], materials=[SimpleNamespace(alpha_mode="OPAQUE")]
    )
    (cube,) = render_cubes(model, [LAMP], SIZE, radius=0.03)
    assert cube.shape == (6 * SIZE, SIZE)
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(400, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    checked = 0
    for d in dirs:
        t = np.where(d > 0, (HIGH - LAMP) / d, (LOW - LAMP) / np.minimum(d, -1e-12))
        expected = float(t.min())
        hit = LAMP + expected * d
        near_edge = np.sum(np.minimum(np.abs(hit - LOW), np.abs(hit - HIGH)) < 0.06) > 1
        if near_edge:  # a texel there may see either wall
            continue
        assert abs(_gl_texel(cube, d) - expected) <= 0.06 * expected, (d, expected)
        checked += 1
    assert checked > 300

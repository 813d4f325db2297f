"""Light classes of the deferred shading (runtime/passes/pbr.py, pbr_deferred.glsl): on the real
cabin, each pixel's class and lamp bits (written by the G-buffer pass) against numpy's
evaluation of the same tests from the G-buffer's own values, and every preset's frame drawn
by class against the same frame lit by the one program that evaluates every term (with and
without the lightmap, so that the SH9 classes are drawn too). The classes must leave the
picture exactly as it is, and the stencil buffer as the mirror pass leaves it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.gbuffer import decode
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.passes.pbr import LIGHT_LAMPS, LIGHT_SH9, LIGHT_SUN
from seacabin.runtime.renderer import camera_from_preset

SIZE = (320, 180)
EPS = 1e-3  # where a test's quantity is this near its threshold, float rounding may decide


@pytest.fixture(scope="module")
def view(baked_cabin, module_ctx):
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    if not view.renderer.pbr.light_classes:
        pytest.skip("the driver has no ARB_shader_stencil_export: no light classes")
    return view


def _cameras(view):
    return {n: camera_from_preset(p, SIZE[0] / SIZE[1]) for n, p in view.scene.cameras.items()}


def _clear_gbuffer(view) -> None:
    """NaN positions and zeros elsewhere in the G-buffer, which a frame writes only where a
    surface is."""
    first, *rest = view.renderer.target.gbuffer.textures
    first.write(np.full((SIZE[1], SIZE[0], 4), np.nan, np.float32).tobytes())
    for texture in rest:
        texture.write(np.zeros((SIZE[1], SIZE[0], 4), np.uint32).tobytes())


def _gbuffer(view) -> dict[str, np.ndarray]:
    """The G-buffer's surfaces (runtime/gbuffer.py decode), top row last."""
    return decode(view.renderer.target.gbuffer)


def _stencil(view) -> np.ndarray:
    renderer = view.renderer
    return np.frombuffer(renderer.raw.read_stencil(renderer.target.fbo, SIZE), np.uint8)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("lightmap", "shadows"), [(True, "pcf"), (False, "pcf"), (True, "off"), (True, "pcss")]
)
def test_frames_by_class_equal_the_one_program_frames(view, lightmap, shadows):
    """With the sun's shadows off too: sun_shadow then lights a pixel whose geometric normal
    faces away from the sun, and a normal map can turn its shading normal toward it."""
    pbr = view.renderer.pbr
    settings = replace(Settings(), lightmap=lightmap, shadows=shadows)
    classes_seen = set()
    for name, camera in _cameras(view).items():
        pbr.light_classes = False
        whole = render_image(view.renderer, view.output, camera, settings).astype(int)
        whole_stencil = _stencil(view)
        pbr.light_classes = True
        by_class = render_image(view.renderer, view.output, camera, settings).astype(int)
        assert np.array_equal(by_class, whole), f"{name}: the classes changed the picture"
        assert np.array_equal(_stencil(view), whole_stencil), f"{name}: stencil left behind"
        classes_seen |= set(np.unique(_gbuffer(view)["light_class"]).tolist())
        _clear_gbuffer(view)
    # Every term is in and out of some class, so each class program was drawn and compared.
    for term in (LIGHT_SUN, LIGHT_LAMPS) + ((LIGHT_SH9,) if not lightmap else ()):
        assert any(c & term for c in classes_seen) and any(not c & term for c in classes_seen)
    if lightmap:
        assert not any(c & LIGHT_SH9 for c in classes_seen)  # the cabin is lightmapped


@pytest.mark.slow
def test_classes_and_lamp_bits_match_numpy(view):
    """light_class and lamps_lighting (pbr_lighting.glsl) against the same tests in numpy, at
    every covered pixel of every preset, from the G-buffer's world position and normals."""
    pbr = view.renderer.pbr
    sun = np.asarray(view.scene.sun.direction, np.float64)
    sun /= np.linalg.norm(sun)
    reach = view.scene.lamp_shadows.reach
    lamp_pixels = 0
    for name, camera in _cameras(view).items():
        _clear_gbuffer(view)
        render_image(view.renderer, view.output, camera, Settings())
        surfaces = _gbuffer(view)
        covered = np.isfinite(surfaces["world"]).all(-1)  # written there
        world, N, Ng = (surfaces[key][covered] for key in ("world", "N", "Ng"))
        bits = surfaces["lamp_mask"][covered]
        light_class = surfaces["light_class"][covered]
        # The sun: facing it with both normals, where the G-buffer's values are clear of 0.
        n_sun, ng_sun = N @ sun, Ng @ sun
        clear = (np.abs(n_sun) > EPS) & (np.abs(ng_sun) > EPS)
        want_sun = (n_sun > 0) & (ng_sun > 0)
        got_sun = (light_class & LIGHT_SUN) > 0
        assert np.array_equal(got_sun[clear], want_sun[clear]), name
        assert np.array_equal((light_class & LIGHT_LAMPS) > 0, bits != 0), name
        assert not np.any(light_class & LIGHT_SH9), name  # lightmapped everywhere
        # Each lamp: a bit only where the lamp faces the point and the point is in its cone;
        # and a bit wherever that holds within the lamp's reach (the draw's box mask keeps
        # every lamp whose reach and cone hold some point of the box).
        for i, lamp in enumerate(pbr.lamps):
            d = np.asarray(lamp.position) - world
            dist = np.linalg.norm(d, axis=-1)
            L = d / dist[:, None]
            facing = np.einsum("ij,ij->i", N, L)
            lit, near_edge = facing > 0, np.abs(facing) <= EPS
            if lamp.type == "spot":
                cd = -(L @ np.asarray(lamp.direction))
                cone = cd - np.cos(lamp.outer_cone)
                lit &= cone > 0
                near_edge |= np.abs(cone) <= EPS
            got = (bits >> i) & 1 > 0
            sure = ~near_edge
            assert not np.any(got[sure] & ~lit[sure]), f"{name}: lamp {i} bit, no light"
            within = sure & (dist < reach[i] * 0.99)
            assert np.array_equal(got[within], lit[within]), f"{name}: lamp {i} bit missing"
            lamp_pixels += int(got.sum())
    assert lamp_pixels > 1000

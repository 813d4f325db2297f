"""runtime/shaders/shadow.glsl through the real viewer (Scene, Renderer, PBR pass), headless.

The ground is seen from straight above by an orthographic camera, so every pixel is a known
world point. Sun visibility per pixel is the ratio of the HDR radiance with shadows on to the
radiance with shadows off (no ambient, no lamps: only the sun term differs). It is compared to
independent geometry: the analytic shadow of a box (its top face projected along -sun onto the
ground), measured in the light's image plane where one shadow-map texel is texel_size metres.

Tolerances: shadow edge within 2 texels; acne under 0.1% of lit pixels; contact gap under
2 texels; PCSS penumbra width within 30% of the circular-light prediction.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.mathutil import look_at, orthographic
from seacabin.runtime.renderer import Renderer
from seacabin.runtime.scene import Scene
from tests.fixtures.shadow_scene import bake_set, box, markers, plane, sun_toward

MAP = 512
PIXELS = 320
BOX = dict(size=(1.0, 1.0, 1.0), base=(0.15, 0.0, -0.1), yaw=np.radians(25.0))


@pytest.fixture(scope="module")
def ctx(module_ctx):
    """The module's own headless context (tests/conftest.py); renders check GL errors."""
    module_ctx.__enter__()  # current again after any in-process bake (tests/conftest.py)
    module_ctx.sentinel_fbo.use()
    return module_ctx


class TopDown:
    """Orthographic view of the square [cx +- half] x [cz +- half] of the ground, from above."""

    def __init__(self, ctx, root, center=(0.0, 0.0), half=1.6, pixels=PIXELS):
        ctx.__enter__()  # the fixture's bake made and released a context of its own
        self.scene = Scene(ctx, BakedSet(root))
        self.renderer = Renderer(ctx, self.scene, (pixels, pixels))
        self.data = (
            self.scene.bakeset.step("shadow") if self.scene.bakeset.has_step("shadow") else {}
        )
        cx, cz = center
        eye = np.array([cx, 20.0, cz])
        view = look_at(eye, (cx, 0.0, cz), up=(0.0, 0.0, -1.0))  # screen right +x, up -z
        proj = orthographic(-half, half, -half, half, 1.0, 40.0)
        self.camera = Camera(eye, view, proj, 1.0, 40.0)
        centers = -half + (np.arange(pixels) + 0.5) * (2 * half / pixels)
        x, view_y = np.meshgrid(cx + centers, centers)  # row 0 = bottom of the image
        self.ground = np.stack([x, np.zeros_like(x), cz - view_y], -1)  # world point per pixel
        self.pixel = 2 * half / pixels

    def radiance(self, **settings) -> np.ndarray:
        self.renderer.ctx.__enter__()
        frame = self.renderer.frame(self.camera, 0.0, Settings(ambient=0.0, **settings))
        self.renderer.target.fbo.use()
        self.renderer.render(frame, self.renderer.target.fbo)  # post writes nothing we read
        check_gl_error(self.renderer.ctx, "shadow test render")
        w, h = self.renderer.target.size
        frame_bytes = self.renderer.target.color.read()
        return np.frombuffer(frame_bytes, np.float16).reshape(h, w, 4)[..., :3].astype(np.float64)

    def visibility(self, mode: str, taps: int = 16) -> np.ndarray:
        off = self.radiance(shadows="off").sum(-1)
        on = self.radiance(shadows=mode, shadow_kernel=taps).sum(-1)
        return on / np.maximum(off, 1e-6)


def light_plane(sun: np.ndarray, points: np.ndarray) -> np.ndarray:
    """2-D coordinates in the plane perpendicular to the sun (metres)."""
    e1 = np.cross([0.0, 1.0, 0.0], sun)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(sun, e1)
    return np.stack([points @ e1, points @ e2], -1)


def polygon_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from each 2-D point to the boundary of polygon `poly` (vertices in order)."""
    best = np.full(points.shape[:-1], np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        t = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[..., None] * ab), axis=-1))
    return best


def inside_convex(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """poly counter-clockwise."""
    inside = np.ones(points.shape[:-1], bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab, ap = b - a, points - a
        inside &= ab[0] * ap[..., 1] - ab[1] * ap[..., 0] >= 0
    return inside


def hull(points2d: np.ndarray) -> np.ndarray:
    return points2d[ConvexHull(points2d).vertices]  # counter-clockwise


def box_geometry(sun: np.ndarray, params: dict = BOX):
    """The box's base corners (ground) and the analytic shadow: the convex hull of the base and
    the top face moved along -sun to the ground (t = height / sun_y)."""
    mesh = box("Box", **params)
    height = params["size"][1]
    low = mesh.positions[:, 1] < 0.5 * height
    base = np.unique(mesh.positions[low].round(9), axis=0)  # 4 corners
    shifted = base + np.array([0.0, height, 0.0]) - sun * (height / sun[1])
    return mesh, base, np.vstack([base, shifted])  # shifted[i] is the top above base[i]


@pytest.fixture(scope="module")
def box_scene(ctx, tmp_path_factory):
    sun = sun_toward(40.0, 200.0)
    cam_box = ((-2.0, -0.1, -2.0), (2.0, 1.6, 2.0))
    mesh, base, shadow_pts = box_geometry(sun)
    root = bake_set(
        tmp_path_factory.mktemp("box"),
        [plane("Ground", 8.0), mesh],
        markers(sun, cam_box, angle=0.02),
        MAP,
    )
    center = shadow_pts[:, [0, 2]].mean(axis=0)
    return TopDown(ctx, root, center=tuple(center), half=1.5), sun, base, shadow_pts


def _ground_mask(view: TopDown, base: np.ndarray) -> np.ndarray:
    """Pixels that see the ground: outside the box footprint grown by one pixel."""
    foot = hull(base[:, [0, 2]])
    xz = view.ground[..., [0, 2]]
    return ~inside_convex(xz, foot) & (polygon_distance(xz, foot) > view.pixel)


@pytest.mark.parametrize("mode", ["pcf", "pcss"])
def test_shadow_edge_matches_analytic_projection(box_scene, mode):
    """Pixels classified shadowed (visibility < 0.5) differ from the analytic shadow polygon
    only within 2 texels of its boundary, distances taken in the light's image plane."""
    view, sun, base, shadow_pts = box_scene
    vis = view.visibility(mode)
    texel = view.data["texel_size"]
    poly = hull(light_plane(sun, shadow_pts))
    pts = light_plane(sun, view.ground)
    analytic = inside_convex(pts, poly)
    ground = _ground_mask(view, base)
    assert (analytic & ground).sum() > 5000, "the shadow should fill much of the view"
    wrong = ground & (analytic != (vis < 0.5))
    dist = polygon_distance(pts[wrong], poly) / texel
    worst = dist.max() if dist.size else 0.0
    print(f"{mode}: {wrong.sum()} pixels off, worst {worst:.2f} texels")
    assert worst < 2.0


SLAB = dict(size=(0.8, 0.03, 0.5), base=(0.0, 0.0, 0.0), yaw=np.radians(25.0))


@pytest.fixture(scope="module")
def slab_scene(ctx, tmp_path_factory):
    """A 3 cm slab lying on the ground: the light sees its top face only 3 cm / sin(elevation)
    above the ground just past its shadow-side edge, so biases that large would detach its
    whole shadow (peter-panning)."""
    return _lying_on_the_ground(ctx, tmp_path_factory, "slab", sun_toward(40.0, 200.0), SLAB, 0.8)


def _lying_on_the_ground(ctx, tmp_path_factory, name, sun, params, half):
    """A flat box on the ground under `sun`, seen from above over `half` metres."""
    mesh, base, shadow_pts = box_geometry(sun, params)
    root = bake_set(
        tmp_path_factory.mktemp(name),
        [plane("Ground", 8.0), mesh],
        markers(sun, ((-1.5, -0.1, -1.5), (1.5, 0.5, 1.5)), angle=0.02),
        MAP,
    )
    return TopDown(ctx, root, half=half), sun, base, shadow_pts


def contact_gaps(view: TopDown, vis: np.ndarray, sun: np.ndarray, base, height: float) -> list:
    """From points along each base edge on the shadow side, walk outward over the ground until
    visibility drops below 0.5; the distance walked, in texels of the light image plane. The
    walk ends where the analytic shadow ends (height / tan(elevation) along the sun's azimuth);
    a walk that finds no shadow gives inf."""
    texel = view.data["texel_size"]
    foot = hull(base[:, [0, 2]])
    s_xz = sun[[0, 2]] / np.linalg.norm(sun[[0, 2]])
    gaps = []
    for a, b in zip(foot, np.roll(foot, -1, axis=0), strict=True):
        edge = b - a
        out = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward (ccw polygon)
        if out @ s_xz > -0.5:
            continue  # this side faces the sun, or runs nearly along its azimuth
        # Ground distance along `out` inside the analytic shadow, and its light-plane length.
        reach = height * np.hypot(sun[0], sun[2]) / sun[1] / -(out @ s_xz)
        lateral = np.sqrt(1.0 - (np.array([out[0], 0.0, out[1]]) @ sun) ** 2)
        for f in np.linspace(0.15, 0.85, 9):
            gap = np.inf
            for t in np.arange(1.0, 200.0) * 0.25 * view.pixel:
                if t > min(reach, 0.5):
                    break
                x, z = a + f * edge + t * out
                col = int((x - view.ground[0, 0, 0]) / view.pixel + 0.5)
                row = int((view.ground[0, 0, 2] - z) / view.pixel + 0.5)
                if vis[row, col] < 0.5:
                    gap = t * lateral / texel
                    break
            gaps.append(gap)
    return gaps


@pytest.mark.parametrize("mode", ["pcf", "pcss"])
@pytest.mark.parametrize("caster", ["box", "slab"])
def test_contact_has_no_gap(box_scene, slab_scene, caster, mode):
    """Walking from an object's foot outward on its shadow side, the ground is shadowed within
    2 texels (light image plane) of the foot: the biases do not detach contact shadows."""
    view, sun, base, _ = box_scene if caster == "box" else slab_scene
    height = (BOX if caster == "box" else SLAB)["size"][1]
    gaps = contact_gaps(view, view.visibility(mode), sun, base, height)
    assert len(gaps) >= 9
    print(f"{caster} {mode}: contact gap max {max(gaps):.2f} texels")
    assert max(gaps) < 2.0


@pytest.fixture(scope="module")
def wide_sun_scene(ctx, tmp_path_factory):
    """The box under a sun 0.15 rad wide, so penumbrae span many texels. The sun's azimuth is
    45 degrees off the box's faces: a face within the sun's angular radius of edge-on would
    put a second, farther edge into the sun disk and break the single-edge model below."""
    sun = sun_toward(40.0, 250.0)
    mesh, base, shadow_pts = box_geometry(sun)
    root = bake_set(
        tmp_path_factory.mktemp("wide"),
        [plane("Ground", 8.0), mesh],
        markers(sun, ((-2.0, -0.1, -2.0), (2.0, 1.6, 2.0)), angle=0.15),
        MAP,
    )
    center = shadow_pts[:, [0, 2]].mean(axis=0)
    return TopDown(ctx, root, center=tuple(center), half=1.5), sun, base, shadow_pts


def test_pcss_penumbra_grows_with_blocker_distance(wide_sun_scene):
    """Contact hardening. Beside the shadow of a vertical box edge standing at C, a ground point
    g = C - t s_xz sees that edge at height h = t s_y, at distance z = h / s_y along the ray.
    A disk light of angular radius theta/2 past a straight edge gives the circular-segment
    profile, whose 25-75% visibility width is 0.808 R with R = z tan(theta/2) (light image
    plane). PCSS estimates z from a mean blocker depth: widths within 30%, growing with h."""
    view, sun, base, shadow_pts = wide_sun_scene
    vis = view.visibility("pcss", taps=32)
    tan_half = np.tan(0.5 * view.scene.sun.angle)
    pts = light_plane(sun, view.ground)
    poly = hull(light_plane(sun, shadow_pts))
    signed = polygon_distance(pts, poly) * np.where(inside_convex(pts, poly), -1.0, 1.0)
    ground = _ground_mask(view, base)
    s_xz = sun[[0, 2]]
    xz = view.ground[..., [0, 2]]
    hull_idx = set(ConvexHull(light_plane(sun, shadow_pts)).vertices.tolist())
    # Vertical edges on the outline: their base corner and its moved top are both hull vertices.
    silhouette = [i for i in range(len(base)) if {i, i + len(base)} <= hull_idx]
    assert len(silhouette) == 2
    bands = ((0.1, 0.2), (0.25, 0.4), (0.5, 0.6), (0.8, 0.95))
    for i in silhouette:
        corner = base[i, [0, 2]]
        rel = corner - xz
        t = rel @ s_xz / (s_xz @ s_xz)
        height = t * sun[1]
        off_line = np.linalg.norm(rel - t[..., None] * s_xz, axis=-1)
        measured, expected = [], []
        for lo, hi in bands:
            band = ground & (off_line < 0.25) & (height >= lo) & (height <= hi)
            measured.append(_width_25_75(signed[band], vis[band]))
            expected.append(0.808 * (0.5 * (lo + hi) / sun[1]) * tan_half)
        print("25-75% widths (m):", np.round(measured, 4), "expected:", np.round(expected, 4))
        assert np.all(np.diff(measured) > 0), "the penumbra must widen away from the contact"
        assert measured == pytest.approx(expected, rel=0.3)


def _width_25_75(x: np.ndarray, v: np.ndarray) -> float:
    """25-75% width of visibility v(x) across an edge (x signed, + outside): binned means."""
    order = np.argsort(x)
    x, v = x[order], v[order]
    bins = np.linspace(x.min(), x.max(), 60)
    idx = np.digitize(x, bins)
    centers, means = [], []
    for i in range(1, len(bins)):
        sel = idx == i
        if sel.sum() >= 5:
            centers.append(x[sel].mean())
            means.append(v[sel].mean())
    centers, means = np.array(centers), np.maximum.accumulate(np.array(means))
    return float(np.interp(0.75, means, centers) - np.interp(0.25, means, centers))


@pytest.mark.parametrize("mode", ["pcf", "pcss"])
@pytest.mark.parametrize("incidence", [30.0, 55.0, 80.0])
def test_no_acne_on_a_lit_plane(ctx, tmp_path_factory, incidence, mode):
    """A flat plane alone under the sun at 30-80 degrees from its normal is fully lit: fewer
    than 0.1% of its pixels have visibility below 0.98."""
    sun = sun_toward(90.0 - incidence, 17.0)
    root = bake_set(
        tmp_path_factory.mktemp(f"acne{int(incidence)}{mode}"),
        [plane("Ground", 8.0)],
        markers(sun, ((-2.0, -0.1, -2.0), (2.0, 0.1, 2.0)), angle=0.02),
        MAP,
    )
    view = TopDown(ctx, root, half=1.8, pixels=256)
    vis = view.visibility(mode)
    shadowed = (vis < 0.98).mean()
    print(f"incidence {incidence}, {mode}: {100 * shadowed:.3f}% shadowed")
    assert shadowed < 0.001


def test_no_shadow_step_means_unshadowed(ctx, tmp_path):
    """A baked set without the shadow step renders as with shadows off (sun_shadow = 1)."""
    sun = sun_toward(40.0, 200.0)
    mesh, _, _ = box_geometry(sun)
    root = bake_set(
        tmp_path / "noshadow",
        [plane("Ground", 8.0), mesh],
        markers(sun, ((-2.0, -0.1, -2.0), (2.0, 1.6, 2.0))),
        MAP,
        with_shadow=False,
    )
    view = TopDown(ctx, root, pixels=64)
    assert np.array_equal(view.radiance(shadows="pcf"), view.radiance(shadows="off"))


@pytest.fixture(scope="module")
def sheet_scene(ctx, tmp_path_factory):
    """A 1.5 cm sheet on the ground, the sun low and at an angle to the map's axes: a step of a
    few texels' depth, which the depth planes' bounds must tell from the ground's own slope."""
    sheet = dict(SLAB, size=(0.8, 0.015, 0.5))
    return _lying_on_the_ground(ctx, tmp_path_factory, "sheet", sun_toward(20.0, 215.0), sheet, 0.6)


@pytest.mark.parametrize("mode", ["pcf", "pcss"])
@pytest.mark.parametrize("scene", ["box", "wide", "slab", "sheet"])
def test_early_outs_give_the_taps_answer(
    box_scene, wide_sun_scene, slab_scene, sheet_scene, scene, mode
):
    """The shadow's exact early-outs (depth bounds, depth planes: Settings.fast_paths) against
    the taps alone, on a ground slanted to the sun with a box's, a slab's or a thin sheet's
    shadow on it: the same light (up to the deferred and forward paths' rounding), lit,
    penumbra and umbra alike."""
    scenes = {"box": box_scene, "wide": wide_sun_scene, "slab": slab_scene, "sheet": sheet_scene}
    view = scenes[scene][0]
    fast = view.radiance(shadows=mode).sum(-1)
    taps = view.radiance(shadows=mode, fast_paths=False).sum(-1)
    lit = taps.max()
    partial = (taps > 0.05 * lit) & (taps < 0.95 * lit)
    assert partial.mean() > 0.002  # edges seen; and umbra, but under the sheet's thin shadow
    assert (taps < 1e-3 * lit).mean() > 0.001 or scene == "sheet"
    assert np.abs(fast - taps).max() <= 2e-3 * lit

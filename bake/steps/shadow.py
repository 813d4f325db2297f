"""Step `shadow`: the sun's static depth map and its light matrix.

An orthographic light looks along -sun at the box of what can receive shadows in view: the
model's bounds clipped to the camera box (markers "camera_box"), grown by a margin. The light's
rotation about its axis is chosen to make the map's larger side as short as possible (smallest
texels). The near plane is then pulled toward the sun until every triangle whose light-space
footprint overlaps the map lies behind it, so casters outside the camera box still cast.

Depth is rendered headless with moderngl from the baked glTF through runtime.gltf_model (the
viewer's own loader, so both see the same triangles) into an R32F target holding
gl_FragCoord.z = NDC depth * 0.5 + 0.5 (linear in distance for an orthographic light; 1.0 where
no surface is). It is written as shadow/sun_depth.exr (one float32 channel "Z", top image row
at v = 1, as image files are stored). The manifest data holds the matrices (row-major, applied
as M @ v to column vectors, glTF world metres, +Y up), the depth range, the texel size and the
recommended biases that runtime/shadow_map.py hands to runtime/shaders/shadow.glsl.

The scene's lamps (KHR_lights_punctual point and spot lights) are static too: each gets a
distance cube (bake/lamp_cubes.py) in shadow/lamp_<i>.exr, listed under "lamps" with the lamp's
name and position and the radius its soft shadows assume (runtime/lamp_shadows.py).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from seacabin.runtime.contract import (
    Box,
    LampShadow,
    MarkersData,
    SceneData,
    ShadowBias,
    ShadowData,
)
from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.gltf_model import GltfError, Model, load_model
from seacabin.runtime.mathutil import gl_bytes, orthographic

from ..errors import BakeError
from ..formats.exr import write_exr
from ..lamp_cubes import EMPTY, render_cubes
from ..pipeline import StepContext

log = logging.getLogger(__name__)

NAME = "shadow"
DEPENDS: tuple[str, ...] = ("markers", "scene")
READS_BLEND = False
MAP = ShadowData.MAP
_ROTATION_STEPS = 180  # light roll angles tried over [0, 90) degrees (0.5 degree apart)


@dataclass(frozen=True)
class Options:
    size: int = 4096  # texels per side of the square map
    margin: float = 0.25  # metres the receiver box grows on every side
    # Recommended biases, in texels (texel_size metres), read by runtime/shaders/shadow.glsl.
    constant_bias: float = 0.25  # along the light ray
    slope_bias: float = 0.5  # along the light ray, times tan(incidence)
    normal_offset: float = 1.0  # along the surface normal, times sin(incidence)
    pcf_radius: float = 1.5  # PCF filter radius
    lamp_cube_size: int = 512  # texels per side of each lamp's distance cube face
    # Radius (m) of the lamps' light-emitting sphere, which sets their penumbrae. glTF has no
    # field for it; the cabin's lamps have a Blender radius (shadow_soft_size) of 0.03 m.
    lamp_radius: float = 0.03


# The preview bakes the final's maps (2.5 s): with 1024² and 256² faces the cabin's table view
# measured 0.003 further from Cycles (mean FLIP), for a frame about 5% cheaper on llvmpipe.
PROFILES = {"preview": Options(), "final": Options()}
MAX_LAMPS = 8  # runtime/scene.py MAX_LAMPS: the lamps the runtime lights with


@dataclass(frozen=True)
class LightFrustum:
    view: np.ndarray  # 4x4 world -> light view (right-handed, looking along -sun)
    proj: np.ndarray  # 4x4 orthographic light view -> clip
    eye: np.ndarray  # a point on the near plane
    extent: tuple[float, float]  # width, height of the map in metres
    near: float
    far: float
    receiver_box: tuple[np.ndarray, np.ndarray]

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view


def receiver_box(
    model_bounds: tuple[np.ndarray, np.ndarray], camera_box: Box | None, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Model bounds clipped to the camera box, grown by `margin` metres."""
    lo, hi = (np.asarray(b, np.float64) for b in model_bounds)
    if camera_box is not None:
        lo = np.maximum(lo, np.asarray(camera_box.min, np.float64))
        hi = np.minimum(hi, np.asarray(camera_box.max, np.float64))
    if np.any(lo > hi):
        raise ValueError("the camera box does not overlap the model")
    return lo - margin, hi + margin


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])


def _light_basis(sun: np.ndarray, corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right/up axes perpendicular to the sun, rolled so the corners' bounding square is
    smallest."""
    helper = np.array([0.0, 1.0, 0.0]) if abs(sun[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(helper, sun)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(sun, e1)
    flat = np.stack([corners @ e1, corners @ e2], axis=1)
    # Over a quarter turn every rectangle orientation occurs once; minimise the larger side,
    # then the area (the texel size follows the larger side of a square map).
    best = None
    for phi in np.arange(_ROTATION_STEPS) * (0.5 * np.pi / _ROTATION_STEPS):
        c, s = np.cos(phi), np.sin(phi)
        x = flat @ np.array([c, s])
        y = flat @ np.array([-s, c])
        w, h = np.ptp(x), np.ptp(y)
        score = (round(max(w, h), 9), w * h)
        if best is None or score < best[0]:
            best = (score, phi)
    c, s = np.cos(best[1]), np.sin(best[1])
    return c * e1 + s * e2, -s * e1 + c * e2


def fit_light_frustum(
    model: Model, sun: np.ndarray, camera_box: Box | None, margin: float
) -> LightFrustum:
    """Orthographic light frustum along -sun around the receivers, near plane behind all casters."""
    sun = np.asarray(sun, np.float64)
    sun = sun / np.linalg.norm(sun)
    lo, hi = receiver_box(model.bounds(), camera_box, margin)
    corners = _box_corners(lo, hi)
    right, up = _light_basis(sun, corners)
    basis = np.stack([right, up, sun])  # light view axes: x right, y up, z toward the sun
    c = corners @ basis.T
    x0, y0 = c[:, 0].min(), c[:, 1].min()
    x1, y1 = c[:, 0].max(), c[:, 1].max()
    far_h = c[:, 2].min()  # receivers' lowest height along the sun
    near_h = c[:, 2].max()
    for prim in model.primitives:
        tri = (prim.positions.astype(np.float64) @ basis.T)[prim.indices.reshape(-1, 3)]
        tmin, tmax = tri.min(axis=1), tri.max(axis=1)
        over = (tmax[:, 0] >= x0) & (tmin[:, 0] <= x1) & (tmax[:, 1] >= y0) & (tmin[:, 1] <= y1)
        over &= tmax[:, 2] >= far_h
        if np.any(over):
            near_h = max(near_h, float(tmax[over, 2].max()))
    pad = 0.01 + 0.005 * (near_h - far_h)  # keeps surfaces on the bounds inside the clip volume
    near_h += pad
    far_h -= pad
    eye = basis.T @ np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), near_h])
    view = np.eye(4)
    view[:3, :3] = basis
    view[:3, 3] = -basis @ eye
    w, h = x1 - x0, y1 - y0
    depth = near_h - far_h
    proj = orthographic(-w / 2, w / 2, -h / 2, h / 2, 0.0, depth)
    return LightFrustum(view, proj, eye, (float(w), float(h)), 0.0, float(depth), (lo, hi))


def render_depth(model: Model, view_proj: np.ndarray, size: int) -> np.ndarray:
    """(size, size) float32 window depth, row 0 at v = 0 (OpenGL order); 1.0 where empty."""
    casters = [p for p in model.primitives if model.materials[p.material].alpha_mode != "BLEND"]
    # BLEND materials (glass) let the sun through; MASK and OPAQUE cast as solid.
    if not casters:
        return np.ones((size, size), np.float32)
    positions = np.concatenate([p.positions for p in casters]).astype("f4")
    offsets = np.cumsum([0] + [len(p.positions) for p in casters[:-1]])
    shifted = [p.indices + o for p, o in zip(casters, offsets, strict=True)]
    indices = np.concatenate(shifted).astype("u4")
    ctx = create_headless_context()
    try:
        program = ProgramCache(ctx).program("shadow_depth.glsl", "shadow_depth.glsl")
        program["u_light_view_proj"].write(gl_bytes(view_proj))
        color = ctx.texture((size, size), 1, dtype="f4")
        depth = ctx.depth_renderbuffer((size, size))
        fbo = ctx.framebuffer([color], depth)
        fbo.use()
        ctx.viewport = (0, 0, size, size)
        fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)  # both faces cast: walls may be single planes
        vbo = ctx.buffer(positions.tobytes())
        ibo = ctx.buffer(indices.tobytes())
        vao = ctx.vertex_array(program, [(vbo, "3f", "in_position")], ibo)
        vao.render(moderngl.TRIANGLES)
        check_gl_error(ctx, "shadow depth render")
        data = np.frombuffer(color.read(), np.float32).reshape(size, size).copy()
    finally:
        ctx.release()
    return data


def write_depth_exr(path: Path, depth: np.ndarray) -> None:
    """One float32 channel "Z", top row first (row 0 of `depth` is the bottom, v = 0)."""
    write_exr(path, depth[::-1, :, None], channel_names=("Z",))


def _matrix(m: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in m)


def _vector(v) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def run(ctx: StepContext, options: Options) -> ShadowData:
    markers = ctx.deps["markers"].read(MarkersData)
    scene = ctx.deps["scene"]
    gltf = scene.path(scene.read(SceneData).gltf)
    try:
        model = load_model(gltf)
    except GltfError as exc:
        raise BakeError(gltf, exc.problem) from None
    direction = markers.sun.direction
    if not np.any(direction):
        raise BakeError(ctx.blend, "markers have no sun direction")
    try:
        frustum = fit_light_frustum(model, direction, markers.camera_box, options.margin)
    except ValueError as exc:
        raise BakeError(ctx.blend, str(exc)) from None
    ctx.progress(0.1)
    depth = render_depth(model, frustum.view_proj, options.size)
    ctx.progress(0.6)
    write_depth_exr(ctx.out_dir / MAP, depth)
    lamps = _lamp_cubes(model, options, ctx.out_dir)
    ctx.progress(1.0)
    texel_xy = [frustum.extent[0] / options.size, frustum.extent[1] / options.size]
    log.info(
        "shadow: %d² map over %.2f x %.2f m (%.1f mm texels), depth range %.2f m",
        options.size,
        *frustum.extent,
        1000 * max(texel_xy),
        frustum.far - frustum.near,
    )
    return ShadowData(
        map=MAP,
        size=(options.size, options.size),
        encoding="float32 NDC depth*0.5+0.5 (linear), 1.0 where empty; top image row is v=1",
        matrix_layout="row-major, applied as M @ v (column vectors)",
        view=_matrix(frustum.view),
        proj=_matrix(frustum.proj),
        view_proj=_matrix(frustum.view_proj),
        eye=_vector(frustum.eye),
        sun_direction=_vector(frustum.view[2, :3]),
        sun_angle=float(markers.sun.angle),
        near=frustum.near,
        far=frustum.far,
        depth_range=frustum.far - frustum.near,
        extent=frustum.extent,
        texel_size=max(texel_xy),
        texel_size_xy=tuple(texel_xy),
        receiver_box=Box(_vector(frustum.receiver_box[0]), _vector(frustum.receiver_box[1])),
        bias=ShadowBias(
            unit="texels of texel_size metres",
            constant=options.constant_bias,
            slope=options.slope_bias,
            normal_offset=options.normal_offset,
        ),
        pcf_radius=options.pcf_radius,
        lamps=tuple(lamps),
    )


def _lamp_cubes(model: Model, options: Options, out_dir: Path) -> list[LampShadow]:
    """Write shadow/lamp_<i>.exr for each runtime lamp; the manifest entries."""
    lamps = [light for light in model.lights if light.type != "directional"][:MAX_LAMPS]
    n = options.lamp_cube_size
    cubes = render_cubes(model, [lamp.position for lamp in lamps], n, options.lamp_radius)
    entries = []
    for i, (lamp, cube) in enumerate(zip(lamps, cubes, strict=True)):
        rel = f"shadow/lamp_{i}.exr"
        write_exr(out_dir / rel, cube[:, :, None], channel_names=("Z",))
        entries.append(
            LampShadow(
                name=lamp.name,
                type=lamp.type,
                map=rel,
                size=n,
                position=tuple(float(v) for v in lamp.position),
                radius=options.lamp_radius,
                faces="+X -X +Y -Y +Z -Z stacked top to bottom, rows in framebuffer order",
                encoding=f"float32 radial distance from the lamp (m), {EMPTY:g} where empty",
            )
        )
    log.info("shadow: %d lamp distance cubes of %d² per face", len(entries), n)
    return entries

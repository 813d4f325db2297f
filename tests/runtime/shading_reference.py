"""A numpy reference renderer for the scene of shading_scene.py, sharing no code with the
shaders: analytic ray casts (plane, sphere), the textures' known values, the glTF 2.0 BRDF
(Appendix B) for the two lamps with the inverse-square law and the KHR_lights_punctual spot
cone falloff, and the split-sum IBL evaluated from first principles:

    L_o = (1 - S) c_diff E(n)/pi ao  +  L_pre(r', roughness) S so,   S = F0 A + B,

with E/pi and the GGX-prefiltered radiance L_pre in closed form for the analytic environment
(at the exact roughness, not interpolated between mips), (A, B) integrated per pixel's N.V
(analytic_environment.split_sum_terms), r' the dominant specular direction of Lagarde & de Rousiers
2014 (listing 22) and so their specular occlusion (listing 26).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import analytic_environment as env
from . import shading_scene as sc

PLANE, SPHERE = 1, 2


@dataclass
class Surfaces:
    """Per pixel: what the camera ray hits (0 nothing, PLANE, SPHERE) and its shading inputs."""

    hit: np.ndarray  # (h, w) int
    position: np.ndarray  # (h, w, 3)
    normal: np.ndarray  # (h, w, 3) shading normal (normal map applied)
    view: np.ndarray  # (h, w, 3) unit, toward the camera
    base: np.ndarray  # (h, w, 3) linear base colour
    metallic: np.ndarray  # (h, w)
    roughness: np.ndarray  # (h, w)
    ao: np.ndarray  # (h, w)
    stripe: np.ndarray  # (h, w) normal-map stripe on the plane, -1 elsewhere
    stripe_u: np.ndarray  # (h, w) position across the stripe, 0..1


def srgb_to_linear(byte: np.ndarray) -> np.ndarray:
    c = np.asarray(byte, float) / 255
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def camera_rays(view_proj: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    w, h = size
    inv = np.linalg.inv(view_proj)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = 1 - (np.arange(h) + 0.5) / h * 2
    px, py = np.meshgrid(xs, ys)
    one = np.ones_like(px)
    near = np.stack([px, py, -one, one], -1) @ inv.T
    far = np.stack([px, py, one, one], -1) @ inv.T
    o = near[..., :3] / near[..., 3:]
    d = far[..., :3] / far[..., 3:] - o
    return o, d / np.linalg.norm(d, axis=-1, keepdims=True)


def surfaces(view_proj: np.ndarray, size: tuple[int, int]) -> Surfaces:
    o, d = camera_rays(view_proj, size)
    c, r = np.asarray(sc.SPHERE["center"]), sc.SPHERE["radius"]
    oc = o - c
    b = (oc * d).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - r * r)
    t_sphere = np.where(disc > 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t_sphere = np.where(t_sphere > 0, t_sphere, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_plane = np.where(np.abs(d[..., 1]) > 1e-9, -o[..., 1] / d[..., 1], np.inf)
    p = o + np.where(np.isfinite(t_plane), t_plane, 0)[..., None] * d
    inside = (np.abs(p[..., 0]) <= sc.PLANE_HALF) & (np.abs(p[..., 2]) <= sc.PLANE_HALF)
    t_plane = np.where((t_plane > 0) & inside, t_plane, np.inf)
    hit = np.where(t_sphere < t_plane, SPHERE, np.where(np.isfinite(t_plane), PLANE, 0)).astype(int)
    t = np.where(hit == SPHERE, t_sphere, np.where(hit == PLANE, t_plane, 0.0))
    pos = o + t[..., None] * d

    # The plane: u = (x + 2) / 4 across four stripes, v = (z + 2) / 4. T = +x (increasing u),
    # B = -z (decreasing v: the image's up, the normal map's +green), N = +y.
    u = (pos[..., 0] + sc.PLANE_HALF) / (2 * sc.PLANE_HALF)
    k = np.clip(np.floor(u * len(sc.STRIPES)).astype(int), 0, len(sc.STRIPES) - 1)
    tn = sc.stripe_normals()[k] * [sc.NORMAL_SCALE, sc.NORMAL_SCALE, 1.0]
    plane_n = np.stack([tn[..., 0], tn[..., 2], -tn[..., 1]], -1)
    plane_n /= np.linalg.norm(plane_n, axis=-1, keepdims=True)
    sphere_n = (pos - c) / r
    normal = np.where((hit == SPHERE)[..., None], sphere_n, plane_n)

    base = np.where(
        (hit == SPHERE)[..., None],
        np.asarray(sc.SPHERE["color"]),
        srgb_to_linear(np.asarray(sc.BASE_SRGB)),
    )
    occ, rough, metal = (np.asarray(sc.ARM_BYTES) / 255).tolist()
    sphere = hit == SPHERE
    return Surfaces(
        hit=hit,
        position=pos,
        normal=normal,
        view=-d,
        base=base,
        metallic=np.where(sphere, sc.SPHERE_METALLIC, metal),
        roughness=np.where(sphere, sc.SPHERE_ROUGHNESS, rough),
        ao=np.where(sphere, 1.0, occ),
        stripe=np.where(hit == PLANE, k, -1),
        stripe_u=u * len(sc.STRIPES) - k,
    )


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1)


def gltf_brdf_direct(s: Surfaces, l: np.ndarray, radiance: np.ndarray) -> np.ndarray:
    """glTF 2.0 Appendix B: GGX D, height-correlated Smith V, Schlick F on V.H; alpha = r^2."""
    n, v = s.normal, s.view
    h = v + l
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    ndl = np.clip(_dot(n, l), 0, 1)[..., None]
    ndv = np.clip(np.abs(_dot(n, v)), 1e-4, 1)[..., None]
    ndh = np.clip(_dot(n, h), 0, 1)[..., None]
    vdh = np.clip(_dot(v, h), 0, 1)[..., None]
    a = np.maximum(s.roughness**2, 1e-3)[..., None]
    a2 = a * a
    d = a2 / (np.pi * (ndh**2 * (a2 - 1) + 1) ** 2)
    den = ndl * np.sqrt(ndv**2 * (1 - a2) + a2) + ndv * np.sqrt(ndl**2 * (1 - a2) + a2)
    vis = np.where(den > 0, 0.5 / np.maximum(den, 1e-30), 0.0)
    metal = s.metallic[..., None]
    f0 = 0.04 * (1 - metal) + s.base * metal
    f = f0 + (1 - f0) * (1 - vdh) ** 5
    c_diff = s.base * (1 - metal)
    return ((1 - f) * c_diff / np.pi + f * d * vis) * radiance * ndl


def spot_attenuation(cos_angle: np.ndarray, inner: float, outer: float) -> np.ndarray:
    """KHR_lights_punctual's reference cone falloff: a squared linear ramp in cos angle."""
    scale = 1.0 / max(0.001, np.cos(inner) - np.cos(outer))
    offset = -np.cos(outer) * scale
    return np.clip(cos_angle * scale + offset, 0, 1) ** 2


def lamp_light(s: Surfaces, lamp: dict, spot: bool) -> np.ndarray:
    """One punctual lamp: intensity (W/sr) x colour / distance^2 x cone falloff."""
    d = np.asarray(lamp["position"]) - s.position
    dist2 = _dot(d, d)
    l = d / np.sqrt(dist2)[..., None]
    falloff = np.ones_like(dist2)
    if spot:
        axis = np.subtract(lamp["target"], lamp["position"])
        axis /= np.linalg.norm(axis)
        falloff = spot_attenuation(_dot(-l, axis), lamp["inner"], lamp["outer"])
    radiance = np.asarray(lamp["color"]) * lamp["intensity"] * (falloff / dist2)[..., None]
    return gltf_brdf_direct(s, l, radiance)


def split_sum_ab(ndv: np.ndarray, roughness: np.ndarray) -> np.ndarray:
    """(A, B) per pixel, integrated on a fine N.V grid per distinct roughness (1024 x 2048)."""
    out = np.zeros(ndv.shape + (2,))
    grid = np.linspace(0.0, 1.0, 1025)
    for rough in np.unique(roughness):
        sel = roughness == rough
        table = env.split_sum_terms(np.maximum(grid, 1e-4), np.full_like(grid, rough), 2048)
        out[sel] = np.stack([np.interp(ndv[sel], grid, table[:, i]) for i in range(2)], -1)
    return out


def image_based_light(s: Surfaces) -> np.ndarray:
    n, v = s.normal, s.view
    ndv = np.clip(_dot(n, v), 1e-4, 1)
    metal = s.metallic[..., None]
    f0 = 0.04 * (1 - metal) + s.base * metal
    ab = split_sum_ab(ndv, s.roughness)
    spec_albedo = f0 * ab[..., :1] + ab[..., 1:]
    diffuse = (1 - spec_albedo) * s.base * (1 - metal) * env.irradiance_over_pi(n)[..., None]
    diffuse = diffuse * s.ao[..., None]
    r = 2 * _dot(n, v)[..., None] * n - v  # reflect(-v, n)
    a = s.roughness**2
    lerp = ((1 - a) * (np.sqrt(1 - a) + a))[..., None]
    dominant = n + (r - n) * lerp
    dominant /= np.linalg.norm(dominant, axis=-1, keepdims=True)
    prefiltered = np.zeros(ndv.shape)
    for rough in np.unique(s.roughness):
        sel = s.roughness == rough
        prefiltered[sel] = env.prefiltered_radiance(dominant[sel], float(rough))
    so = np.clip((ndv + s.ao) ** np.exp2(-16 * a - 1) - 1 + s.ao, 0, 1)
    return diffuse + (prefiltered * so)[..., None] * spec_albedo


def render(view_proj: np.ndarray, size: tuple[int, int]) -> tuple[dict[str, np.ndarray], Surfaces]:
    """Linear scene-referred radiance (h, w, 3) of each light ("point", "spot", "ibl") and
    their sum ("total"), black where nothing is hit."""
    s = surfaces(view_proj, size)
    parts = {
        "point": lamp_light(s, sc.POINT, spot=False),
        "spot": lamp_light(s, sc.SPOT, spot=True),
        "ibl": image_based_light(s),
    }
    parts["total"] = parts["point"] + parts["spot"] + parts["ibl"]
    hit = (s.hit > 0)[..., None]
    return {k: np.where(hit, v, 0.0) for k, v in parts.items()}, s

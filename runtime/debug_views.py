"""Debug views: one material channel, the lightmap, or one light alone, instead of the frame.

Material views show what the PBR shader reads before any lighting (runtime/shaders/
debug_channels.glsl): base colour (sRGB-encoded, so a texel shows with its own bytes), the
world-space shading normal as n * 0.5 + 0.5, roughness, metallic and the ambient occlusion
factor as grey values (raw, no sRGB curve), and the lightmap's radiance (tone-mapped like the
frame). Light views draw the full shading with every light but one switched off by its
uniforms: the sun, the lamps, one lamp, the indirect light (IBL and lightmap; the constant
ambient when IBL is off) or the emission. Sun + lamps + indirect + emissive is the full frame
in linear radiance, since the shader sums them.

Every debug view draws the glTF geometry only: no sky, no ocean (neither is a glTF material
or one of these lights). Light views keep the mirror (its glass multiplies the reflected
radiance, so the sum still holds); material views draw the mirror's own material instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .frame import Settings

# u_debug_channel in debug_channels.glsl
LIT, BASE_COLOR, NORMAL, ROUGHNESS, METALLIC, AO, LIGHTMAP = range(7)
# u_output in post.glsl: how the HDR value becomes a display value
TONE_MAPPED, SRGB, RAW = range(3)
ALL_LAMPS = -1


@dataclass(frozen=True)
class DebugView:
    name: str
    label: str
    channel: int = LIT
    output: int = TONE_MAPPED
    sun: bool = True
    lamp: int | None = ALL_LAMPS  # ALL_LAMPS, one lamp's index, or None: no lamp
    indirect: bool = True
    emissive: bool = True

    @property
    def is_material(self) -> bool:
        return self.channel != LIT

    @property
    def is_debug(self) -> bool:
        return self.name != FULL.name


FULL = DebugView("full", "full frame")
_ONLY = dict(sun=False, lamp=None, indirect=False, emissive=False)
MATERIAL_VIEWS = (
    DebugView("base_color", "base colour", BASE_COLOR, SRGB),
    DebugView("normal", "normals (world)", NORMAL, RAW),
    DebugView("roughness", "roughness", ROUGHNESS, RAW),
    DebugView("metallic", "metallic", METALLIC, RAW),
    DebugView("ao", "ambient occlusion", AO, RAW),
    DebugView("lightmap", "lightmap", LIGHTMAP, TONE_MAPPED),
)


def lamp_view(index: int, lamp_name: str = "") -> DebugView:
    label = f"lamp {index + 1} only" + (f" ({lamp_name})" if lamp_name else "")
    return DebugView(f"lamp{index + 1}", label, **{**_ONLY, "lamp": index})


def views(lamp_names: list[str] | tuple[str, ...] = ()) -> tuple[DebugView, ...]:
    """Every view a scene with these lamps offers, in the order the key cycles them."""
    lights = [
        DebugView("sun", "sun only", **{**_ONLY, "sun": True}),
        DebugView("lamps", "lamps only", **{**_ONLY, "lamp": ALL_LAMPS}),
        *(lamp_view(i, name) for i, name in enumerate(lamp_names)),
        DebugView("indirect", "indirect only (IBL, lightmap)", **{**_ONLY, "indirect": True}),
        DebugView("emissive", "emission only", **{**_ONLY, "emissive": True}),
    ]
    return (FULL, *MATERIAL_VIEWS, *lights)


class UnknownDebugViewError(ValueError):
    """A debug view name the scene does not offer (the message lists those it does)."""


def find(name: str, lamp_names: list[str] | tuple[str, ...] = ()) -> DebugView:
    offered = views(lamp_names)
    for view in offered:
        if view.name == name:
            return view
    names = ", ".join(v.name for v in offered)
    raise UnknownDebugViewError(f"no debug view '{name}' (views: {names})")


def output_mode(name: str) -> int:
    """post.glsl's u_output for the view called `name` (light views are tone-mapped)."""
    return next((v.output for v in MATERIAL_VIEWS if v.name == name), TONE_MAPPED)


def frame_settings(settings: Settings, view: DebugView) -> Settings:
    """The settings a debug view draws with: geometry only (see the module docstring)."""
    if not view.is_debug:
        return settings
    mirror = settings.mirror and not view.is_material
    return replace(settings, sky=False, ocean=False, mirror=mirror)

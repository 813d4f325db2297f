"""What every render pass receives each frame.

A pass is a class in runtime/passes/<pass>.py constructed once as `Pass(ctx, programs, ...)`
(`programs` is a runtime.glsl.ProgramCache; the rest are the GPU resources and records that
runtime/scene.py loaded for it) and called as `pass.draw(frame)` with the target framebuffer bound.
The mirror pass draws the other passes again with a reflected camera, so passes must read the
camera, clip plane and winding from `frame`, never from globals.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .culling import view_planes


@dataclass(frozen=True)
class Camera:
    position: np.ndarray  # world position, metres, +Y up
    view: np.ndarray  # 4x4 world -> view
    proj: np.ndarray  # 4x4 view -> clip (OpenGL)
    near: float
    far: float

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view


# Sun shadow filters; the index is u_shadow_mode in runtime/shaders/shadow.glsl.
SHADOW_MODES = ("off", "pcf", "pcss")


@dataclass
class Settings:
    """Viewer toggles; the panel, keys and CLI flags all edit this one object."""

    ibl: bool = True
    shadows: str = "pcf"  # one of SHADOW_MODES
    shadow_kernel: int = 16  # Poisson taps
    lamp_shadows: bool = True  # the lamps' baked distance cubes (runtime/lamp_shadows.py)
    lightmap: bool = True  # baked diffuse indirect light (runtime/lightmap.py); off: probe SH9
    mirror: bool = True
    ocean: bool = True
    ocean_wireframe: bool = False
    ocean_amplitude: float = 1.0  # multiplies the baked h0, so every ocean field scales by it
    ocean_choppiness: float | None = None  # Tessendorf's lambda; None: the baked value
    fog: bool = True
    sky: bool = True
    exposure: float = 0.0  # EV; scene-referred radiance is scaled by 2**exposure
    ambient: float = 0.03  # the small constant ambient used when IBL is off
    debug_view: str = "full"  # a runtime.debug_views name: a material channel or one light
    # Culling, cheap early-outs and deferred shading, which leave the picture as it is
    # (runtime/culling.py, runtime/passes/pbr.py); off draws and shades everything forward,
    # the reference the tests and the bench compare against.
    fast_paths: bool = True


@dataclass(frozen=True)
class Frame:
    camera: Camera
    time: float
    settings: Settings
    width: int
    height: int
    # World-space plane (a, b, c, d): geometry with a*x+b*y+c*z+d < 0 is clipped (mirror pass).
    clip_plane: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    mirrored: bool = False  # winding is flipped: cull front faces instead of back faces
    # Pixel rectangle (x, y, w, h) the draws are scissored to (the mirror's on screen), None
    # for the whole frame: culling keeps only what can reach it (runtime/culling.py).
    scissor: tuple[int, int, int, int] | None = None

    def with_camera(
        self,
        camera: Camera,
        clip_plane,
        mirrored: bool,
        scissor: tuple[int, int, int, int] | None = None,
    ) -> Frame:
        return replace(
            self,
            camera=camera,
            clip_plane=np.asarray(clip_plane),
            mirrored=mirrored,
            scissor=scissor,
        )

    def cull_planes(self) -> np.ndarray:
        """The planes geometry must be inside of to reach this frame's pixels."""
        size = (self.width, self.height)
        return view_planes(self.camera.view_proj, self.scissor, size, self.clip_plane)

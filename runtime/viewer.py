"""The interactive viewer window (moderngl-window, glfw): a free or orbit camera inside the
camera box, the ImGui panel (runtime/panel.py, closed at start: Tab) and per-pass timings
(runtime/gpu_timers.py).

Keys (runtime/key_bindings.py, also shown by H): WASD move, Q/E down/up, Shift faster, mouse
drag (or M to toggle mouse look) looks around, V free/orbit camera, 1-9 the scene's camera
presets, one key per on/off setting (I IBL, K sky, L lamp shadows, N lightmap, R mirror,
C ocean, X ocean wireframe, F fog), O shadows off/PCF/PCSS, B debug view, +/- exposure, F12 or
P screenshot into screenshots/ (Shift: with the panel), Tab panel, H help, Esc quit.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from datetime import datetime
from pathlib import Path

import glfw
import moderngl_window as mglw
import numpy as np
from PIL import Image

from .bakeset import BakedSet
from .camera_path import FlyCamera
from .contract import MarkersData, OceanData
from .debug_views import views
from .frame import SHADOW_MODES, Settings
from .gpu_timers import PassTimers
from .key_bindings import MAX_PRESET_KEYS, TOGGLES
from .motion_scale import MotionScale, scaled_size
from .orbit_camera import OrbitCamera
from .panel import OceanControls, Panel, PanelActions, Stats
from .renderer import Renderer
from .scene import Scene, unknown_preset

log = logging.getLogger(__name__)

SPEED = 1.5  # m/s; Shift multiplies by 4
MOUSE = 0.003  # radians per pixel
EXPOSURE_STEP = 0.5  # EV per key press
SCREENSHOT_DIR = Path("screenshots")


def screenshot_path(folder: Path = SCREENSHOT_DIR, now: datetime | None = None) -> Path:
    """screenshots/seacabin_YYYYmmdd-HHMMSS-mmm.png; never overwrites an earlier one."""
    now = now or datetime.now()
    stem = f"seacabin_{now:%Y%m%d-%H%M%S}-{now.microsecond // 1000:03d}"
    path, n = folder / f"{stem}.png", 1
    while path.exists():
        n += 1
        path = folder / f"{stem}_{n}.png"
    return path


class Viewer(mglw.WindowConfig):
    gl_version = (4, 5)
    title = "seacabin"
    resizable = True
    vsync = True
    aspect_ratio = None
    log_level = logging.WARNING  # moderngl-window's own INFO lines (GL version...) only with -v
    # Filled by run_viewer before the window opens.
    bakeset: BakedSet
    settings: Settings
    start_camera: str | None = None
    moving_fps: float = 1.0 / MotionScale.target_s

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.scene = Scene(self.ctx, self.bakeset)
        self.timers = PassTimers(self.ctx)
        self.renderer = Renderer(self.ctx, self.scene, self.wnd.buffer_size)
        self.timers.instrument(self.renderer.passes)
        self.preset_names = list(self.scene.cameras)
        has_ocean = self.bakeset.has_data(OceanData)
        ocean_data = self.bakeset.read(OceanData) if has_ocean else None
        baked_ocean = OceanControls.from_bake(ocean_data)  # shown; sliders edit self.settings
        lamps = self.renderer.pbr.lamp_names
        self.debug_views = [v.name for v in views(lamps)]
        self.panel = Panel.for_window(
            self.wnd, self.settings, baked_ocean, self.preset_names, lamps
        )
        start = self.preset_names.index(self.start_camera) if self.start_camera else 0
        self.fly = self._preset_camera(start) if self.preset_names else self._default_camera()
        self.orbit: OrbitCamera | None = None  # the orbit camera while in orbit mode
        self.looking = False
        self.frame_times: deque[float] = deque(maxlen=30)
        # Requested shots: (with the panel?, first frame it may be taken). A shot with the
        # panel waits one frame: ImGui hides a window in its first frame while it fits it.
        self.pending_shots: list[tuple[bool, int]] = []
        self.frame_index = 0
        self.motion = MotionScale(target_s=1.0 / max(self.moving_fps, 1e-3))
        self.last_view: np.ndarray | None = None  # None: the next frame is not "moving"
        self.drawn_scale = 1.0
        ocean = self.renderer.ocean
        self.ocean_backend = ocean.backend_choice.describe() if ocean is not None else ""

    def _default_camera(self) -> FlyCamera:
        lo, hi = self.scene.bounds
        centre = (np.asarray(lo) + np.asarray(hi)) / 2
        eye = centre + np.array([0.0, 0.0, float(np.max(hi - lo))])
        return FlyCamera.looking(eye, centre - eye, 0.8, self.scene.camera_box)

    def _preset_camera(self, index: int) -> FlyCamera:
        self.panel.current_preset = index
        self.last_view = None  # a jump to a preset is not motion: draw it at full size
        preset = self.scene.cameras[self.preset_names[index]]
        return FlyCamera.from_preset(preset, self.scene.camera_box)

    @property
    def rig(self) -> FlyCamera | OrbitCamera:
        """The camera the keys and the mouse drive now."""
        return self.orbit or self.fly

    def set_orbit(self, on: bool) -> None:
        if on and self.orbit is None:
            lo, hi = self.scene.bounds
            self.orbit = OrbitCamera.around(self.fly, (np.asarray(lo) + np.asarray(hi)) / 2)
        elif not on and self.orbit is not None:
            self.fly, self.orbit = self.orbit.free(), None
        self.panel.orbit = self.orbit is not None
        log.info("camera: %s", "orbit" if self.orbit else "free")

    def _jump_to_preset(self, index: int) -> None:
        orbiting = self.orbit is not None
        self.fly, self.orbit = self._preset_camera(index), None
        if orbiting:
            self.set_orbit(True)

    def on_render(self, time_s: float, frame_time: float) -> None:
        self._move(frame_time)
        w, h = self.wnd.buffer_size
        camera = self.rig.camera(w / max(h, 1))
        moving = self.last_view is not None and not np.array_equal(camera.view, self.last_view)
        self.last_view = camera.view
        scale = self.motion.update(moving, time.perf_counter(), frame_time)
        if self.pending_shots:
            scale = 1.0  # a screenshot is always of the full-size frame
        # The HDR frame at the scaled size; the post pass fills the whole window from it.
        self.renderer.resize(scaled_size((w, h), scale))
        frame = self.renderer.frame(camera, time_s, self.settings)
        self.renderer.render(frame, self.wnd.fbo)
        if scale != self.drawn_scale:
            self.drawn_scale = scale
            self.ctx.finish()  # logged once drawn: the tests time the refinement by it
            log.info("render scale %.2f: %dx%d drawn", scale, *self.renderer.target.size)
        self._take_shots(with_panel=False)
        stats = Stats(
            frame_ms=1000.0 * sum(self.frame_times) / max(len(self.frame_times), 1),
            gpu_ms=self.timers.results(),
            clock=self.timers.clock,
            size=(w, h),
            camera=self.preset_names[self.panel.current_preset] if self.preset_names else "",
            render_scale=scale,
            ocean_backend=self.ocean_backend,
        )
        self.wnd.fbo.use()
        with self.timers.scope("panel"):
            actions = self.panel.draw(stats, frame_time)
        self._take_shots(with_panel=True)
        self.timers.end_frame()
        self._apply(actions)
        if frame_time > 0:
            self.frame_times.append(frame_time)
        if self.frame_index == 0:
            log.info("viewer ready: first frame drawn at %dx%d", w, h)
        # One line a frame with -v: bench/bench_moving.py reads the frame rate while moving.
        log.debug(
            "frame %d: %.1f ms since the last, scale %.3f, %s",
            self.frame_index,
            1000.0 * frame_time,
            scale,
            "moving" if moving else "still",
        )
        self.frame_index += 1

    def _move(self, frame_time: float) -> None:
        if self.panel.wants_keyboard:
            return
        keys = self.wnd.keys
        speed = SPEED * (4.0 if self.wnd.modifiers.shift else 1.0) * frame_time
        fwd = self.wnd.is_key_pressed(keys.W) - self.wnd.is_key_pressed(keys.S)
        right = self.wnd.is_key_pressed(keys.D) - self.wnd.is_key_pressed(keys.A)
        up = self.wnd.is_key_pressed(keys.E) - self.wnd.is_key_pressed(keys.Q)
        if fwd or right or up:
            self.rig.move(fwd * speed, right * speed, up * speed)

    def _apply(self, actions: PanelActions) -> None:
        if actions.preset is not None:
            self._jump_to_preset(actions.preset)
        if actions.orbit is not None:
            self.set_orbit(actions.orbit)
        if actions.screenshot:
            self.request_shot(with_panel=False)

    def request_shot(self, with_panel: bool) -> None:
        self.pending_shots.append((with_panel, self.frame_index + (1 if with_panel else 0)))

    def _take_shots(self, with_panel: bool) -> None:
        """Save the requested screenshots of this phase: before (clean) or after the panel."""
        due = [s for s in self.pending_shots if s[0] == with_panel and s[1] <= self.frame_index]
        if not due:
            return
        self.pending_shots = [s for s in self.pending_shots if s not in due]
        w, h = self.wnd.buffer_size
        data = np.frombuffer(self.wnd.fbo.read(components=3, alignment=1), np.uint8)
        image = Image.fromarray(data.reshape(h, w, 3)[::-1])
        SCREENSHOT_DIR.mkdir(parents=True, exist_ok=True)
        for _ in due:
            path = screenshot_path()
            partial = path.with_name(f".{path.name}.partial")
            image.save(partial, format="PNG")
            partial.replace(path)  # the file appears whole: a watcher never reads half of it
            log.info("screenshot saved: %s", path)

    def on_resize(self, width: int, height: int) -> None:
        self.panel.resize(width, height)

    def on_mouse_position_event(self, x: int, y: int, dx: int, dy: int) -> None:
        self.panel.mouse_position_event(x, y, dx, dy)
        if self.looking:
            self.rig.look(dx * MOUSE, -dy * MOUSE)

    def on_mouse_drag_event(self, x: int, y: int, dx: int, dy: int) -> None:
        self.panel.mouse_drag_event(x, y, dx, dy)
        if not self.panel.wants_mouse:
            self.rig.look(dx * MOUSE, -dy * MOUSE)

    def on_mouse_press_event(self, x: int, y: int, button: int) -> None:
        self.panel.mouse_press_event(x, y, button)

    def on_mouse_release_event(self, x: int, y: int, button: int) -> None:
        self.panel.mouse_release_event(x, y, button)

    def on_mouse_scroll_event(self, x_offset: float, y_offset: float) -> None:
        self.panel.mouse_scroll_event(x_offset, y_offset)

    def on_unicode_char_entered(self, char: str) -> None:
        self.panel.unicode_char_entered(char)

    def on_key_event(self, key, action, modifiers) -> None:
        self.panel.key_event(key, action, modifiers)
        keys = self.wnd.keys
        if action != keys.ACTION_PRESS or self.panel.wants_keyboard:
            return
        s = self.settings
        toggles = {getattr(keys, key): setting for key, setting, _ in TOGGLES}
        digits = [getattr(keys, f"NUMBER_{i}") for i in range(1, MAX_PRESET_KEYS + 1)]
        if key == keys.ESCAPE:
            self.wnd.close()
        elif key in toggles:
            setattr(s, toggles[key], not getattr(s, toggles[key]))
            log.info("%s: %s", toggles[key], getattr(s, toggles[key]))
        elif key == keys.O:
            s.shadows = SHADOW_MODES[(SHADOW_MODES.index(s.shadows) + 1) % len(SHADOW_MODES)]
            log.info("shadows: %s", s.shadows)
        elif key in (keys.EQUAL, glfw.KEY_KP_ADD):
            s.exposure += EXPOSURE_STEP
            log.info("exposure: %+.1f EV", s.exposure)
        elif key in (keys.MINUS, glfw.KEY_KP_SUBTRACT):
            s.exposure -= EXPOSURE_STEP
            log.info("exposure: %+.1f EV", s.exposure)
        elif key in (keys.F12, keys.P):
            self.request_shot(with_panel=bool(modifiers.shift))
        elif key == keys.TAB:
            self.panel.visible = not self.panel.visible
        elif key == keys.H:
            self.panel.show_help = not self.panel.show_help
        elif key == keys.V:
            self.set_orbit(self.orbit is None)
        elif key == keys.B:
            step = -1 if modifiers.shift else 1
            index = self.debug_views.index(s.debug_view) if s.debug_view in self.debug_views else 0
            s.debug_view = self.debug_views[(index + step) % len(self.debug_views)]
            log.info("debug_view: %s", s.debug_view)
        elif key == keys.M:
            self.looking = not self.looking
            self.wnd.mouse_exclusivity = self.looking
        elif key in digits and digits.index(key) < len(self.preset_names):
            self._jump_to_preset(digits.index(key))
            log.info("camera: %s", self.preset_names[digits.index(key)])


def window_problem() -> str | None:
    """Why no glfw window can open here (no X server, ...), or None when one can."""
    reporting, glfw.ERROR_REPORTING = glfw.ERROR_REPORTING, "ignore"
    try:
        if glfw.init():
            return None
        _, description = glfw.get_error()
        return (description or b"glfw cannot start").decode(errors="replace")
    finally:
        glfw.ERROR_REPORTING = reporting


def run_viewer(
    bakeset: BakedSet,
    size: tuple[int, int],
    settings: Settings,
    camera: str | None,
    moving_fps: float = 1.0 / MotionScale.target_s,
) -> int:
    problem = window_problem()
    if problem:
        log.error(
            "seacabin-view: error: cannot open a window (%s); render headless with --render, "
            "--record or --flythrough",
            problem,
        )
        return 2
    names = [c.name for c in bakeset.read(MarkersData).cameras]
    if camera is not None and camera not in names:
        raise unknown_preset(camera, names)
    Viewer.bakeset, Viewer.settings, Viewer.start_camera = bakeset, settings, camera
    Viewer.window_size = size
    Viewer.moving_fps = moving_fps
    Viewer.log_level = logging.INFO if log.isEnabledFor(logging.DEBUG) else logging.WARNING
    t0 = time.perf_counter()
    mglw.run_window_config(Viewer, args=["--window", "glfw"])
    log.debug("viewer closed after %.1f s", time.perf_counter() - t0)
    return 0

"""The viewer's on-screen panel: Dear ImGui (imgui-bundle) drawn through moderngl-window.

The panel edits the same runtime.frame.Settings object that the keys and CLI flags edit; its
ocean sliders write Settings.ocean_amplitude / ocean_choppiness, which the ocean pass applies
each frame. OceanControls holds the baked ocean values it shows: the wind is read-only (a new
wind needs a new h0, and the runtime never bakes). It never draws the scene; the viewer calls
`draw()` after the frame, into the same framebuffer.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import moderngl
from imgui_bundle import imgui

from . import debug_views
from .contract import DEFAULT_WIND_SPEED, OceanData
from .frame import SHADOW_MODES, Settings
from .key_bindings import key_help

log = logging.getLogger(__name__)

# PassTimers.clock -> (what the timings are, the total's label). On a software rasterizer the
# "GPU" is this machine's CPU and the times are wall-clock between glFinish calls.
TIMING_LABELS = {
    "query": ("per pass, GPU timer queries", "GPU total"),
    "finish": ("per pass, CPU wall-clock (software rasterizer)", "CPU total"),
}


@dataclass(frozen=True)
class OceanControls:
    """The baked ocean values the panel shows (manifest steps.ocean.data).

    wind_speed (m/s) is display only; amplitude is the bake's spectrum multiplier (the runtime
    Settings.ocean_amplitude multiplies on top of it); choppiness is the baked lambda, which
    the choppiness slider starts from while Settings.ocean_choppiness is None.
    """

    wind_speed: float = DEFAULT_WIND_SPEED
    amplitude: float = 1.0
    choppiness: float = 1.0

    @property
    def baked_wind_speed(self) -> float:
        return self.wind_speed  # the only wind there is: the runtime cannot change it

    @classmethod
    def from_bake(cls, ocean: OceanData | None) -> OceanControls:
        """The baked values, or the class defaults for a set baked without the ocean."""
        if ocean is None:
            return cls()
        return cls(ocean.wind_speed, ocean.amplitude, ocean.choppiness)


@dataclass
class Stats:
    """What the stats block shows; the viewer fills it each frame."""

    frame_ms: float = 0.0  # CPU time between frames, averaged
    gpu_ms: dict[str, float] = field(default_factory=dict)  # PassTimers.results()
    # What gpu_ms measures: PassTimers.clock, "query" (GPU timer queries) or "finish" (the
    # wall clock between glFinish calls, on a software rasterizer, where the CPU draws).
    clock: str = "query"
    size: tuple[int, int] = (0, 0)
    camera: str = ""
    render_scale: float = 1.0  # runtime/motion_scale.py: below 1 while the camera moves
    ocean_backend: str = ""  # runtime/ocean/backend_choice.py BackendChoice.describe()


@dataclass
class PanelActions:
    """Requests from this frame's widgets that the viewer carries out."""

    preset: int | None = None
    screenshot: bool = False
    orbit: bool | None = None  # switch to the orbit (True) or the free (False) camera


def summary_lines(stats: Stats) -> list[str]:
    """The stats block's first lines: size, frame time, render scale, ocean backend."""
    fps = 1000.0 / stats.frame_ms if stats.frame_ms > 0 else 0.0
    w, h = stats.size
    lines = [f"{w}x{h}  frame {stats.frame_ms:6.1f} ms  ({fps:5.1f} fps)"]
    sw, sh = round(w * stats.render_scale), round(h * stats.render_scale)
    moving = "  (moving)" if stats.render_scale < 1.0 else ""
    lines.append(f"render scale {stats.render_scale:.2f}: {sw}x{sh}{moving}")
    if stats.ocean_backend:  # two short lines: the panel is as wide as its widest line
        path, _, why = stats.ocean_backend.partition(" (")
        lines += [path, "  " + why.rstrip(")").replace("measured: ", "")]
    return lines


class Panel:
    """One ImGui context and renderer. Build it with `for_window` or `offscreen`."""

    def __init__(
        self,
        renderer,
        settings: Settings,
        ocean: OceanControls,
        presets: list[str],
        lamps: tuple[str, ...] = (),
    ):
        self.renderer = renderer
        self.io = imgui.get_io()
        self.io.set_ini_filename("")  # no imgui.ini next to the user's files
        self.settings = settings
        self.ocean = ocean
        self.presets = presets
        self.current_preset = 0
        self.visible = False  # Tab opens it: the frame first
        self.show_help = False
        self.orbit = False  # the viewer's camera mode, shown and switched here
        self.debug_views = debug_views.views(lamps)
        self.help = key_help(presets)

    @classmethod
    def for_window(
        cls,
        wnd,
        settings: Settings,
        ocean: OceanControls,
        presets: list[str],
        lamps: tuple[str, ...] = (),
    ):
        from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer

        imgui.create_context()
        return cls(ModernglWindowRenderer(wnd), settings, ocean, presets, lamps)

    @classmethod
    def offscreen(
        cls,
        ctx: moderngl.Context,
        size: tuple[int, int],
        settings: Settings,
        ocean: OceanControls,
        presets: list[str],
        lamps: tuple[str, ...] = (),
    ) -> Panel:
        """A panel without a window (tests, recordings): draws into whatever fbo is bound."""
        from moderngl_window.integrations.imgui_bundle import ModernGLRenderer

        imgui.create_context()
        renderer = ModernGLRenderer(ctx=ctx, display_size=size)
        return cls(renderer, settings, ocean, presets, lamps)

    def release(self) -> None:
        self.renderer.shutdown()
        imgui.destroy_context()

    @property
    def wants_keyboard(self) -> bool:
        return self.visible and self.io.want_capture_keyboard

    @property
    def wants_mouse(self) -> bool:
        return self.visible and self.io.want_capture_mouse

    def draw(self, stats: Stats, frame_time: float) -> PanelActions:
        """Build and draw this frame's panel into the bound framebuffer."""
        actions = PanelActions()
        self.io.delta_time = max(frame_time, 1e-4)
        imgui.new_frame()
        if self.visible:
            self._main_window(stats, actions)
        if self.show_help:
            self._help_window()
        imgui.render()
        self.renderer.render(imgui.get_draw_data())
        return actions

    def _main_window(self, stats: Stats, actions: PanelActions) -> None:
        s = self.settings
        imgui.set_next_window_pos(imgui.ImVec2(8, 8), imgui.Cond_.first_use_ever)
        imgui.set_next_window_bg_alpha(0.8)
        flags = imgui.WindowFlags_.always_auto_resize
        imgui.begin("seacabin", None, flags)
        imgui.push_item_width(150)
        if self.presets:
            changed, index = imgui.combo("camera", self.current_preset, self.presets)
            if changed:
                self.current_preset = index
                actions.preset = index
        changed, orbit = imgui.checkbox("orbit (V)", self.orbit)
        if changed:
            actions.orbit = orbit
        self._debug_view_combo(s)
        imgui.separator_text("lighting")
        _, s.ibl = imgui.checkbox("IBL", s.ibl)
        imgui.same_line()
        _, s.fog = imgui.checkbox("fog", s.fog)
        imgui.same_line()
        _, s.sky = imgui.checkbox("sky", s.sky)
        _, s.lamp_shadows = imgui.checkbox("lamp shadows", s.lamp_shadows)
        imgui.same_line()
        _, s.lightmap = imgui.checkbox("lightmap", s.lightmap)
        mode = SHADOW_MODES.index(s.shadows) if s.shadows in SHADOW_MODES else 0
        changed, mode = imgui.combo("shadows", mode, list(SHADOW_MODES))
        if changed:
            s.shadows = SHADOW_MODES[mode]
        _, s.exposure = imgui.slider_float("exposure (EV)", s.exposure, -6.0, 6.0, "%.1f")
        imgui.separator_text("mirror and sea")
        _, s.mirror = imgui.checkbox("mirror", s.mirror)
        imgui.same_line()
        _, s.ocean = imgui.checkbox("ocean", s.ocean)
        imgui.same_line()
        _, s.ocean_wireframe = imgui.checkbox("wireframe", s.ocean_wireframe)
        self._ocean_controls(s)
        imgui.separator_text("stats")
        self._stats(stats)
        if imgui.button("screenshot"):
            actions.screenshot = True
        imgui.same_line()
        if imgui.button("help (H)"):
            self.show_help = not self.show_help
        imgui.pop_item_width()
        imgui.end()

    def _debug_view_combo(self, s: Settings) -> None:
        names = [v.name for v in self.debug_views]
        current = names.index(s.debug_view) if s.debug_view in names else 0
        labels = [v.label for v in self.debug_views]
        changed, index = imgui.combo("view (B)", current, labels)
        if changed:
            s.debug_view = names[index]

    def _ocean_controls(self, s: Settings) -> None:
        baked = self.ocean
        imgui.begin_disabled(not s.ocean)
        imgui.text(f"wind {baked.wind_speed:.1f} m/s (baked)")
        imgui.same_line()
        imgui.text_disabled("re-bake to change")
        _, amplitude = imgui.slider_float("amplitude (x)", s.ocean_amplitude, 0.0, 4.0, "%.2f")
        s.ocean_amplitude = float(amplitude)
        lam = baked.choppiness if s.ocean_choppiness is None else s.ocean_choppiness
        changed, lam = imgui.slider_float("choppiness", lam, 0.0, 3.0, "%.2f")
        if changed:  # until moved, None keeps following the baked lambda
            s.ocean_choppiness = float(lam)
        imgui.end_disabled()

    def _stats(self, stats: Stats) -> None:
        for line in summary_lines(stats):
            imgui.text(line)
        title, total_label = TIMING_LABELS[stats.clock]
        if not stats.gpu_ms:
            imgui.text_disabled(f"{title}: waiting for results")
            return
        imgui.text_disabled(title)
        total = 0.0
        for name, ms in stats.gpu_ms.items():
            total += ms
            indent = "  " * name.count("/")
            imgui.text(f"{indent}{name.rsplit('/', 1)[-1]:<12s}{ms:7.2f} ms")
        imgui.text(f"{total_label:<12s}{total:7.2f} ms")

    def _help_window(self) -> None:
        w, _ = self.io.display_size
        imgui.set_next_window_pos(imgui.ImVec2(w - 8, 8), imgui.Cond_.always, imgui.ImVec2(1, 0))
        imgui.set_next_window_bg_alpha(0.85)
        _, open_ = imgui.begin("keys", True, imgui.WindowFlags_.always_auto_resize)
        for keys, what in self.help:
            imgui.text(f"{keys:<10s}{what}")
        imgui.end()
        self.show_help = bool(open_)

    # Events from the window, forwarded so that ImGui sees the mouse and keyboard.
    def resize(self, width: int, height: int) -> None:
        self.renderer.resize(width, height)

    def key_event(self, key, action, modifiers) -> None:
        self.renderer.key_event(key, action, modifiers)

    def mouse_position_event(self, x, y, dx, dy) -> None:
        self.renderer.mouse_position_event(x, y, dx, dy)

    def mouse_drag_event(self, x, y, dx, dy) -> None:
        self.renderer.mouse_drag_event(x, y, dx, dy)

    def mouse_scroll_event(self, x_offset, y_offset) -> None:
        self.renderer.mouse_scroll_event(x_offset, y_offset)

    def mouse_press_event(self, x, y, button) -> None:
        self.renderer.mouse_press_event(x, y, button)

    def mouse_release_event(self, x, y, button) -> None:
        self.renderer.mouse_release_event(x, y, button)

    def unicode_char_entered(self, char: str) -> None:
        self.renderer.unicode_char_entered(char)

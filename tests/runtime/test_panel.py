"""The ImGui panel draws through moderngl into whatever framebuffer is bound: the settings
window at the top left, the key help at the top right, nothing when hidden; and the ocean
sliders start from the baked ocean parameters. Pixel regions are checked exactly (the panel
is the only thing drawn into a cleared target)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from seacabin.runtime.contract import OceanCascade, OceanData
from seacabin.runtime.frame import Settings
from seacabin.runtime.panel import OceanControls, Panel, Stats

SIZE = (640, 360)
OCEAN = OceanData(
    file=OceanData.H0,
    layout="rgba32f",
    n=16,
    cascades=(OceanCascade(64.0, 0.0, None, 0.3),),
    spectrum="phillips",
    seed=1,
    gravity=9.81,
    level=0.0,
    extent=2000.0,
    wind_speed=8.0,
    wind_direction=(1.0, 0.0),
    amplitude=1.0,
    choppiness=1.0,
    patch_size=64.0,
    suppression_length=0.05,
    upwind=0.25,
    significant_wave_height=1.2,
    unresolved_slope_variance=0.0,
)


@pytest.fixture
def panel(gl_ctx):
    fbo = gl_ctx.simple_framebuffer(SIZE)
    p = Panel.offscreen(gl_ctx, SIZE, Settings(), OceanControls(), ["front", "side"])

    def draw(frames: int = 2) -> np.ndarray:
        stats = Stats(frame_ms=16.0, gpu_ms={"pbr": 2.0, "mirror": 1.0, "mirror/pbr": 1.5})
        for _ in range(frames):  # a new ImGui window is hidden for its first frame (auto-fit)
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 1.0)
            p.draw(stats, 1 / 60)
        data = np.frombuffer(fbo.read(components=3), np.uint8).reshape(SIZE[1], SIZE[0], 3)
        return data[::-1]  # top row first

    yield p, draw
    p.release()


def test_panel_is_closed_at_start(panel):
    p, draw = panel
    assert not p.visible
    assert draw().max() == 0, "the panel covers the frame before Tab opens it"


def test_panel_draws_top_left_only(panel):
    p, draw = panel
    p.visible = True
    image = draw()
    lit = image.max(axis=2) > 0
    assert lit[:40, :40].mean() > 0.5  # the window's title bar and frame
    assert not lit[:, SIZE[0] // 2 + 80 :].any()  # the right part stays scene-only


def test_hidden_panel_draws_nothing(panel):
    p, draw = panel
    p.visible = False
    assert draw().max() == 0


def test_help_window_is_on_the_right(panel):
    p, draw = panel
    p.visible = False
    p.show_help = True
    lit = draw().max(axis=2) > 0
    assert lit[:, -40:].any() and not lit[:, :20].any()


def test_ocean_controls_from_bake():
    baked = replace(OCEAN, wind_speed=12.5, amplitude=0.5, choppiness=1.3)
    controls = OceanControls.from_bake(baked)
    assert (controls.wind_speed, controls.amplitude, controls.choppiness) == (12.5, 0.5, 1.3)
    assert controls.baked_wind_speed == 12.5
    assert OceanControls.from_bake(None) == OceanControls()


def test_help_lists_the_scenes_presets_and_a_key_for_every_toggle():
    from dataclasses import fields

    from seacabin.runtime.key_bindings import TOGGLES, key_help

    help_ = dict(key_help(["interior", "window", "mirror", "table"]))
    presets = [(k, v) for k, v in help_.items() if v.startswith("camera: ")]
    assert presets == [("1", "camera: interior"), ("2", "camera: window")] + [
        ("3", "camera: mirror"),
        ("4", "camera: table"),
    ]
    assert not any("1-9" in k for k in help_), "the help must not promise nine presets"
    switches = {f.name for f in fields(Settings) if f.type == "bool"}
    keyed = {setting for _, setting, _ in TOGGLES}
    assert switches == keyed, f"settings without a key: {sorted(switches - keyed)}"
    keys = [key for key, _, _ in TOGGLES]
    assert len(set(keys)) == len(keys), "two toggles share a key"
    used = {"W", "A", "S", "D", "Q", "E", "M", "V", "O", "B", "P", "H"}
    assert not used & set(keys), f"a toggle takes a key already bound: {used & set(keys)}"


@pytest.mark.parametrize("clock, label", [("query", "GPU total"), ("finish", "CPU total")])
def test_timings_say_what_clock_measured_them(gl_ctx, clock, label, monkeypatch):
    """The panel's timing lines, captured as ImGui is asked to draw them."""
    from imgui_bundle import imgui

    lines: list[str] = []
    real_text, real_disabled = imgui.text, imgui.text_disabled
    monkeypatch.setattr(imgui, "text", lambda t: (lines.append(t), real_text(t))[1])
    monkeypatch.setattr(imgui, "text_disabled", lambda t: (lines.append(t), real_disabled(t))[1])
    fbo = gl_ctx.simple_framebuffer(SIZE)
    p = Panel.offscreen(gl_ctx, SIZE, Settings(), OceanControls(), ["front"])
    p.visible = True
    try:
        fbo.use()
        p.draw(Stats(frame_ms=16.0, gpu_ms={"pbr": 2.0}, clock=clock), 1 / 60)
    finally:
        p.release()
    text = "\n".join(lines)
    assert label in text
    assert ("CPU wall-clock" in text) == (clock == "finish")
    assert ("GPU" in text) == (clock == "query"), text

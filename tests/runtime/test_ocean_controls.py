"""Runtime ocean controls: Settings.ocean_amplitude / ocean_choppiness through OceanPass.apply,
the panel's sliders and the CLI flags (N = 32, one synthetic bake).

Independent references and tolerances:
- Linearity: every field is a linear function of h0 (Tessendorf 2001: h, i k h, i lambda k/|k| h
  and their inverse FFTs), so amplitude a multiplies the height, the horizontal displacement and
  the slopes/derivatives by a: max |F(a) - a F(1)| < 1e-5 max |a F(1)| per channel.
- lambda = 0 removes the horizontal displacement and its derivatives (Dx = Dz = Dxx = Dzz = 0,
  so J = 1) and leaves h, dh/dx, dh/dz as they were: within 1e-5 of the field's max (the
  height's float32 FFT shares its transform with Dx, so rounding from one shows in the other).
- GPU and CPU paths with the same controls applied agree as in test_ocean_fft.py:
  max |GPU - numpy| < 1e-4 x max |numpy| per channel (J compared as J - 1).
- The foam threshold's Gaussian has sigma^2 = lambda^2 a^2 sum k^2 |h0|^2 + width^2, so it
  depends on lambda a only: (a = 2, lambda = 0.5) gives the baked (1, 1) threshold.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.runtime.cli import parser, settings_from
from seacabin.runtime.frame import Settings
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.panel import OceanControls, Panel, Stats
from seacabin.runtime.passes.ocean import OceanPass
from tests.runtime.test_ocean_pass import ocean_pass, synthetic_scene

T = 3.0  # s


@pytest.fixture(scope="module")
def passes(module_ctx, tmp_path_factory):
    ctx = module_ctx
    ctx.__enter__()
    scene = synthetic_scene(ctx, tmp_path_factory.mktemp("controls"), n=32)
    programs = ProgramCache(ctx)
    out = {b: ocean_pass(ctx, scene, programs, backend=b) for b in ("gpu", "cpu")}
    assert out["gpu"].sim.backend == "gpu" and out["cpu"].sim.backend == "cpu"
    yield out
    for p in out.values():
        p.release()
    scene.sky_cubemap.release()


def fields(ocean: OceanPass, settings: Settings, t: float = T) -> tuple[np.ndarray, np.ndarray]:
    ocean.apply(settings)
    ocean.update(t)
    return tuple(f.astype(np.float64) for f in ocean.sim.read_fields())


def close(got: np.ndarray, want: np.ndarray, rel: float) -> bool:
    return bool(np.abs(got - want).max() <= rel * np.abs(want).max())


@pytest.mark.parametrize("amplitude", [2.0, 0.37])
def test_amplitude_scales_every_field(passes, amplitude):
    ocean = passes["gpu"]
    disp1, slope1 = fields(ocean, Settings())
    disp, slope = fields(ocean, Settings(ocean_amplitude=amplitude))
    assert np.abs(disp1[..., 1]).max() > 0.01  # a real sea, not zeros
    for ch in (0, 1, 2):  # lambda Dx, h, lambda Dz
        assert close(disp[..., ch], amplitude * disp1[..., ch], 1e-5), ch
    for ch in range(4):  # dh/dx, dh/dz, Dxx, Dzz
        assert close(slope[..., ch], amplitude * slope1[..., ch], 1e-5), ch
    # Back to the baked sea: the same fields again.
    disp_again, _ = fields(ocean, Settings())
    assert close(disp_again[..., :3], disp1[..., :3], 1e-6)


def test_zero_choppiness_removes_horizontal_displacement(passes):
    ocean = passes["gpu"]
    assert ocean.baked.choppiness > 0
    disp1, slope1 = fields(ocean, Settings())
    disp0, slope0 = fields(ocean, Settings(ocean_choppiness=0.0))
    h_max = np.abs(disp1[..., 1]).max()
    assert np.abs(disp1[..., 0]).max() > 0.1 * h_max  # there was choppy motion to remove
    assert np.abs(disp0[..., [0, 2]]).max() < 1e-5 * h_max
    assert close(disp0[..., 1], disp1[..., 1], 1e-5)
    assert close(slope0[..., :2], slope1[..., :2], 1e-5)
    slope_max = np.abs(slope1[..., :2]).max()
    assert np.abs(slope0[..., 2:]).max() < 1e-5 * slope_max
    assert np.abs(disp0[..., 3] - 1.0).max() < 1e-5


def test_cpu_path_matches_gpu_with_controls(passes):
    settings = Settings(ocean_amplitude=1.7, ocean_choppiness=0.6)
    gpu = fields(passes["gpu"], settings)
    ref = fields(passes["cpu"], settings)
    for f in (gpu[0], ref[0]):
        f[..., 3] -= 1.0  # J - 1 carries the waves, not J ~ 1
    for g, r in zip(gpu, ref, strict=True):
        scale = np.abs(r).max(axis=(1, 2))
        err = np.abs(g - r).max(axis=(1, 2))
        assert np.all(err < 1e-4 * scale), err / scale


def test_surface_uniforms_follow_the_controls(passes):
    ocean = passes["gpu"]
    p = ocean.program

    def value(name: str) -> float:
        return float(p[name].value)

    ocean.apply(Settings())
    foam, rms = value("u_foam_jacobian"), value("u_height_rms")
    lam = ocean.baked.choppiness
    ocean.apply(Settings(ocean_amplitude=2.0, ocean_choppiness=0.5 * lam))
    assert value("u_lambda2") == pytest.approx(0.25 * lam * lam, rel=1e-6)
    assert float(ocean.sim.spectrum_program["u_lambda"].value) == pytest.approx(0.5 * lam)
    assert value("u_height_rms") == pytest.approx(2.0 * rms, rel=1e-6)
    assert value("u_foam_jacobian") == pytest.approx(foam, rel=1e-6)
    ocean.apply(Settings())


def test_panel_writes_the_sliders_into_settings(gl_ctx, monkeypatch):
    import seacabin.runtime.panel as panel_module

    size = (640, 360)
    fbo = gl_ctx.simple_framebuffer(size)
    settings = Settings()
    panel = Panel.offscreen(gl_ctx, size, settings, OceanControls(12.0, 1.0, 0.8), [])
    panel.visible = True  # closed at start; Tab opens it
    real = panel_module.imgui.slider_float
    moves: dict[str, float] = {}
    labels: list[str] = []

    def slider(label, value, *args):  # stands in for the user's drag on the named slider
        labels.append(label)
        changed, value = real(label, value, *args)
        for prefix, new in moves.items():
            if label.startswith(prefix):
                return True, new
        return changed, value

    monkeypatch.setattr(panel_module.imgui, "slider_float", slider)
    stats = Stats(frame_ms=16.0)
    try:
        for _ in range(2):  # untouched sliders leave the baked lambda in charge
            fbo.use()
            panel.draw(stats, 1 / 60)
        assert (settings.ocean_amplitude, settings.ocean_choppiness) == (1.0, None)
        assert not any("wind" in label for label in labels)  # the wind is read-only
        moves.update({"amplitude": 2.5, "choppiness": 0.4})
        fbo.use()
        panel.draw(stats, 1 / 60)
        assert (settings.ocean_amplitude, settings.ocean_choppiness) == (2.5, 0.4)
    finally:
        panel.release()  # the framebuffer stays: releasing a bound one breaks the next GL call


def test_cli_flags():
    args = parser().parse_args(["--ocean-amplitude", "2", "--ocean-choppiness", "0.5"])
    s = settings_from(args)
    assert (s.ocean_amplitude, s.ocean_choppiness) == (2.0, 0.5)
    d = settings_from(parser().parse_args([]))
    assert (d.ocean_amplitude, d.ocean_choppiness) == (Settings().ocean_amplitude, None)
    with pytest.raises(SystemExit):
        parser().parse_args(["--ocean-amplitude", "-1"])

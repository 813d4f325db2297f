"""Each toggle key of the viewer window (I IBL, K sky, L lamp shadows, N lightmap, R mirror,
C ocean, X ocean wireframe, F fog; runtime/key_bindings.py),
pressed in the real window under Xvfb (xdotool), flips its setting and changes the next frame:

- the setting: the viewer logs "<setting>: <value>" when a key changes it; the value must be
  the opposite of the one before, and a second press must bring the first back;
- the frame: the panel (closed at start, opened with Tab; in the Shift+F12 shot) draws each
  setting's checkbox, so the frame after the key differs there; I, K and C also change the
  scene itself (constant ambient instead of IBL;
  the sea appears), and a second press gives the first picture back (the scene is static
  without its sea; tolerance 1/255).
"""

from __future__ import annotations

import re
import time

import numpy as np

from .test_viewer_window import Viewer, _differs, display, two_preset_scene  # noqa: F401

# key, setting, initial value (the viewer starts with --no-ocean), changes the scene itself
TOGGLES = [
    ("i", "ibl", True, True),
    ("k", "sky", True, True),
    ("l", "lamp_shadows", True, False),
    ("n", "lightmap", True, False),
    ("r", "mirror", True, False),
    ("f", "fog", True, False),
    ("x", "ocean_wireframe", False, False),
    ("c", "ocean", False, True),  # last: the sea moves, later pictures would not be static
]
PANEL = (slice(0, 400), slice(0, 260))  # rows, columns the panel's window covers at 480x270


def _logged(viewer: Viewer, setting: str, start: int) -> list[str]:
    text = viewer.log.read_text()[start:]
    return re.findall(rf"\b{setting}: (True|False)", text)


def _press(viewer: Viewer, key: str, setting: str, want: bool) -> None:
    start = len(viewer.log.read_text())
    viewer.keys(key)
    viewer._wait(lambda: _logged(viewer, setting, start), f"the {setting} log line", 30.0)
    (value,) = _logged(viewer, setting, start)
    assert value == str(want), f"key {key!r}: {setting} is {value} after the press, want {want}"


def test_toggle_keys_flip_their_setting_and_the_frame(display, two_preset_scene, tmp_path):  # noqa: F811
    viewer = Viewer(display, two_preset_scene, tmp_path)
    try:
        base = viewer.shot("F12")
        assert np.abs(viewer.shot("shift+F12") - base).max() <= 1, "the panel is open at start"
        viewer.keys("Tab")
        base_panel = viewer.shot("shift+F12")
        for key, setting, initial, changes_scene in TOGGLES:
            _press(viewer, key, setting, not initial)
            panel = viewer.shot("shift+F12")
            assert _differs(panel[PANEL], base_panel[PANEL], 0.0005), (
                f"{key!r}: the panel did not change with {setting}"
            )
            if changes_scene:
                shot = viewer.shot("F12")
                assert _differs(shot, base, 0.01), f"{key!r}: the frame did not change"
            _press(viewer, key, setting, initial)
            if setting != "ocean":
                time.sleep(0.1)
                assert np.abs(viewer.shot("F12") - base).max() <= 1, f"{key!r} twice"
        viewer.keys("Escape")
        assert viewer.proc.wait(timeout=30) == 0
    finally:
        if viewer.proc.poll() is None:
            viewer.proc.kill()

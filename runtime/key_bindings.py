"""The viewer's keys, in one table that the window's key handler and the help both read.

Each on/off setting of runtime.frame.Settings has its key in TOGGLES; the help's preset lines
come from the loaded scene's presets (keys 1-9, as many as it has).
"""

from __future__ import annotations

# (key, Settings field, what it switches). Keys are moderngl-window key names.
TOGGLES: tuple[tuple[str, str, str], ...] = (
    ("I", "ibl", "image-based lighting"),
    ("K", "sky", "sky"),
    ("L", "lamp_shadows", "lamp shadows"),
    ("N", "lightmap", "lightmap"),
    ("R", "mirror", "mirror"),
    ("C", "ocean", "ocean"),
    ("X", "ocean_wireframe", "ocean wireframe"),
    ("F", "fog", "fog"),
    ("G", "fast_paths", "culling and fast paths"),
)
MAX_PRESET_KEYS = 9  # keys 1-9


def preset_help(presets: list[str]) -> tuple[tuple[str, str], ...]:
    """One line per preset key the scene has: ("1", "camera: interior"), ..."""
    keyed = presets[:MAX_PRESET_KEYS]
    return tuple((str(i + 1), f"camera: {name}") for i, name in enumerate(keyed))


def key_help(presets: list[str]) -> tuple[tuple[str, str], ...]:
    """(keys, what they do) for the help window."""
    return (
        ("W A S D", "move (orbit: closer/farther, around)"),
        ("Q / E", "down / up (orbit: over / under)"),
        ("Shift", "move 4x faster"),
        ("drag / M", "look (M: mouse look on/off)"),
        ("V", "free / orbit camera"),
        *preset_help(presets),
        *((key, what) for key, _, what in TOGGLES),
        ("O", "shadows off/PCF/PCSS"),
        ("B", "debug view (Shift: back)"),
        ("+ / -", "exposure +-0.5 EV"),
        ("F12 / P", "screenshot (Shift: +panel)"),
        ("Tab", "panel on/off"),
        ("H", "this help"),
        ("Esc", "quit"),
    )

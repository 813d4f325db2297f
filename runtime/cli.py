"""seacabin-view: look at a baked scene.

    seacabin-view [--baked baked/cabin]                 a window (free camera), needs a display
    seacabin-view --render out.png --camera NAME --size WxH     one frame, headless (EGL)
    seacabin-view --flythrough DIR [--frames N] [--size WxH]   PNG frames along the presets
    seacabin-view --record OUT.mp4|DIR [--path presets|NAME] [--seconds S] [--fps F]  a video
Without a display, the window mode says so and writes the flythrough instead.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from . import debug_views
from .bakeset import BakedSet, BakedSetError
from .frame import SHADOW_MODES, Settings
from .motion_scale import MotionScale
from .scene import UnknownPresetError

log = logging.getLogger("seacabin-view")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, not {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {text} is out of range (16..8192)")
    return w, h


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
    if not value >= 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number >= 0")
    return value


class _HelpFormat(argparse.ArgumentDefaultsHelpFormatter):
    """Every default in --help, except "None" (an option that is off unless given)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None:
            return action.help
        return super()._get_help_string(action)


def version() -> str:
    from importlib import metadata

    try:
        return metadata.version("seacabin")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seacabin-view", description=__doc__.split("\n")[0], formatter_class=_HelpFormat
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    p.add_argument("--baked", type=Path, default=Path("baked/cabin"), help="baked scene folder")
    p.add_argument("--render", type=Path, metavar="OUT.png", help="render one frame headless")
    p.add_argument("--camera", help="camera preset name (default: the first preset)")
    p.add_argument(
        "--size", type=_size, default="1280x720", metavar="WxH", help="frame or window size"
    )
    p.add_argument("--time", type=float, default=0.0, help="scene time in seconds (ocean)")
    p.add_argument("--flythrough", type=Path, metavar="DIR", help="write flythrough frames")
    p.add_argument("--frames", type=int, default=48, help="flythrough frame count")
    p.add_argument(
        "--record", type=Path, metavar="OUT", help="record a video (or PNGs to a folder)"
    )
    p.add_argument("--path", default="presets", help="recording path: presets, or a preset name")
    p.add_argument("--seconds", type=float, default=10.0, help="recording length")
    p.add_argument("--fps", type=float, default=30.0, help="recording frame rate")
    p.add_argument("--exposure", type=float, default=Settings.exposure, help="exposure in EV")
    p.add_argument("--no-ibl", action="store_true", help="constant ambient instead of IBL")
    p.add_argument(
        "--shadows", choices=SHADOW_MODES, default=Settings.shadows, help="sun shadow filter"
    )
    p.add_argument(
        "--shadow-kernel",
        type=int,
        default=Settings.shadow_kernel,
        metavar="TAPS",
        help="shadow filter taps",
    )
    p.add_argument("--no-mirror", action="store_true", help="no planar mirror")
    p.add_argument("--no-ocean", action="store_true", help="no FFT ocean")
    p.add_argument("--no-fog", action="store_true", help="no fog")
    p.add_argument(
        "--ocean-amplitude",
        type=_non_negative,
        default=Settings.ocean_amplitude,
        metavar="X",
        help="multiplier on the baked wave heights",
    )
    p.add_argument(
        "--ocean-choppiness",
        type=_non_negative,
        default=Settings.ocean_choppiness,
        metavar="LAMBDA",
        help="horizontal displacement lambda (default: the baked value)",
    )
    p.add_argument(
        "--debug-view",
        default=Settings.debug_view,
        metavar="NAME",
        help="a material channel or one light instead of the frame: "
        + ", ".join(v.name for v in debug_views.views())
        + ", lampN (lamp N alone, 1-based)",
    )
    p.add_argument(
        "--moving-fps",
        type=float,
        default=1.0 / MotionScale.target_s,
        metavar="FPS",
        help="window: frame rate aimed at while the camera moves (the render scale follows)",
    )
    p.add_argument("-v", "--verbose", action="store_true", help="debug lines too")
    return p


def settings_from(args: argparse.Namespace) -> Settings:
    return Settings(
        ibl=not args.no_ibl,
        shadows=args.shadows,
        shadow_kernel=args.shadow_kernel,
        mirror=not args.no_mirror,
        ocean=not args.no_ocean,
        fog=not args.no_fog,
        exposure=args.exposure,
        ocean_amplitude=args.ocean_amplitude,
        ocean_choppiness=args.ocean_choppiness,
        debug_view=args.debug_view,
    )


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    settings = settings_from(args)
    try:
        bakeset = BakedSet(args.baked)  # validates every file before any GL work
        if args.render:
            from .offline import render_still

            render_still(bakeset, args.render, args.camera, args.size, settings, args.time)
            log.info("wrote %s", args.render)
            return 0
        if args.record:
            from .recording import RecordingError, record

            try:
                record(bakeset, args.record, args.path, args.seconds, args.fps, args.size, settings)
            except RecordingError as exc:
                print(f"seacabin-view: error: {exc}", file=sys.stderr)  # noqa: T201
                return 2
            return 0
        if args.flythrough or not has_display():
            from .offline import render_flythrough

            out = args.flythrough or Path("out/flythrough")
            if not args.flythrough:
                log.info("no display (DISPLAY is not set): rendering a flythrough instead")
            paths = render_flythrough(bakeset, out, args.frames, args.size, settings)
            log.info("wrote %d frames to %s/", len(paths), out)
            return 0
        from .viewer import run_viewer

        return run_viewer(bakeset, args.size, settings, args.camera, moving_fps=args.moving_fps)
    except BakedSetError as exc:
        print(f"seacabin-view: error: {exc}", file=sys.stderr)  # noqa: T201
        return 2
    except (UnknownPresetError, debug_views.UnknownDebugViewError) as exc:
        print(f"seacabin-view: error: {exc}", file=sys.stderr)  # noqa: T201
        return 2


if __name__ == "__main__":
    sys.exit(main())

"""seacabin-bake: bake a .blend into baked/<scene>/, or run a standalone tool.

seacabin-bake SCENE.blend [--out baked] [--profile preview|final] [--only STEP] [--force]
seacabin-bake env PANORAMA.(hdr|exr) --out DIR [--size N] [--samples N]
seacabin-bake brdf-lut --size N --out FILE.ktx2
seacabin-bake fidelity BAKED_SCENE [--blend SCENE.blend] [--out out/fidelity] [--size WxH]
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.logging import RichHandler
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from . import pipeline
from .errors import BakeError
from .pipeline import DEFAULT_PROFILE, PROFILE_NAMES, bake

log = logging.getLogger("seacabin-bake")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seacabin-bake",
        description="Bake a Blender scene into baked/<scene>/ (glTF, textures, lighting data). "
        "Standalone tools: 'seacabin-bake env --help', 'seacabin-bake brdf-lut --help'.",
    )
    p.add_argument("blend", type=Path, help="source scene, e.g. assets_src/cabin.blend")
    p.add_argument("--out", type=Path, default=Path("baked"), help="baked root (default: baked)")
    p.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default=DEFAULT_PROFILE,
        help="quality of every step (default: %(default)s)",
    )
    p.add_argument(
        "--only", choices=pipeline.step_names(), help="run only this step (and missing inputs)"
    )
    p.add_argument("--force", action="store_true", help="rerun steps even when cached")
    p.add_argument("-v", "--verbose", action="store_true")
    return p


def _progress_bar(label: str):
    from rich.progress import Progress

    bar = Progress(transient=True)
    task = bar.add_task(label, total=1.0)
    return bar, lambda fraction: bar.update(task, completed=fraction)


# float32 RGBA faces of 2048 px are 400 MB while prefiltering; larger would not fit the memory a
# bake may use, and the viewer reads faces up to 8192 px only.
MAX_ENV_SIZE = 2048


def _setup_logging() -> None:
    if not logging.getLogger().handlers:  # the standalone tools print their one summary line
        logging.basicConfig(level=logging.INFO, format="%(message)s")


def env_main(argv: list[str]) -> int:
    """seacabin-bake env: bake one panorama into an IBL set. Bad input raises BakeError."""
    from .ibl import cubemap
    from .ibl.ibl_set import EnvOptions, write_ibl_set
    from .ibl.prefilter import MAX_SAMPLES

    defaults = EnvOptions()
    parser = argparse.ArgumentParser(
        prog="seacabin-bake env",
        description="Bake a panorama into an IBL set (bake/ibl/ibl_set.py).",
    )
    parser.add_argument("panorama", type=Path, help="equirectangular .hdr or .exr (2:1)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--size", type=int, default=defaults.size, help="cube face size")
    parser.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")
    args = parser.parse_args(argv)
    _setup_logging()
    from runtime.gl import create_headless_context

    if args.size < 1 or args.size & (args.size - 1) or args.size > MAX_ENV_SIZE:
        raise BakeError(
            args.panorama, f"--size {args.size} is not a power of two in 1..{MAX_ENV_SIZE}"
        )
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise BakeError(args.panorama, f"--samples {args.samples} is not in 1..{MAX_SAMPLES}")
    t0 = time.perf_counter()
    faces = cubemap.equirect_to_cube(cubemap.read_panorama(args.panorama), args.size)
    ctx = create_headless_context()
    bar, progress = _progress_bar("prefiltering")
    try:
        with bar:
            info = write_ibl_set(
                ctx, faces, args.out, EnvOptions(args.size, args.samples), progress
            )
    finally:
        ctx.release()
    seconds = time.perf_counter() - t0
    log.info("wrote %s to %s in %.1f s", ", ".join(info["files"]), args.out, seconds)
    return 0


def brdf_lut_main(argv: list[str]) -> int:
    """seacabin-bake brdf-lut: write the split-sum LUT as a KTX2 file."""
    from runtime.gl import create_headless_context

    from .ibl.brdf_lut import MAX_SAMPLES as LUT_MAX_SAMPLES
    from .ibl.brdf_lut import compute_brdf_lut, write_brdf_lut
    from .steps.brdf_lut import Options

    defaults = Options()
    parser = argparse.ArgumentParser(prog="seacabin-bake brdf-lut")
    parser.add_argument("--size", type=int, default=defaults.size, help="LUT width and height")
    parser.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")
    parser.add_argument("--out", type=Path, required=True, help="output .ktx2 file")
    args = parser.parse_args(argv)
    _setup_logging()
    if args.size < 1 or not 1 <= args.samples <= LUT_MAX_SAMPLES:
        raise BakeError(args.out, f"--size must be >= 1 and --samples in 1..{LUT_MAX_SAMPLES}")
    ctx = create_headless_context()
    try:
        write_brdf_lut(args.out, compute_brdf_lut(ctx, args.size, args.samples))
    finally:
        ctx.release()
    log.info("wrote %s (%dx%d)", args.out, args.size, args.size)
    return 0


def fidelity_main(argv: list[str]) -> int:
    """seacabin-bake fidelity: the runtime against Cycles (bake/fidelity.py)."""
    from . import fidelity

    return fidelity.main(argv)


def export_main(argv: list[str]) -> int:
    """seacabin-bake export: the baked set as one .glb and an .hdr (bake/export_glb.py)."""
    from . import export_glb

    return export_glb.main(argv)


# subcommands: seacabin-bake env ...
TOOLS = {"env": env_main, "brdf-lut": brdf_lut_main, "fidelity": fidelity_main}
TOOLS["export"] = export_main


def _log_handler(console: Console) -> logging.Handler:
    """Rich on a terminal; elsewhere (a pipe, a log file, CI) plain lines that are never
    wrapped, so a path or an error stays on one line."""
    if console.is_terminal:
        return RichHandler(console=console, show_time=False, show_path=False)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s %(message)s"))
    return handler


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in TOOLS:
        try:
            return TOOLS[argv[0]](argv[1:])
        except BakeError as exc:
            print(f"seacabin-bake: error: {exc}", file=sys.stderr)  # noqa: T201
            return 2
    args = _parser().parse_args(argv)
    console = Console(stderr=True)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(message)s",
        handlers=[_log_handler(console)],
    )
    columns = (
        TextColumn("{task.description:>10}"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console, transient=True) as progress:
        tasks: dict[str, int] = {}

        def progress_factory(step: str):
            tasks[step] = progress.add_task(step, total=1.0)
            return lambda fraction: progress.update(tasks[step], completed=fraction)

        def on_step(step: str, state: str) -> None:
            if state == "done" and step in tasks:
                progress.update(tasks[step], completed=1.0)

        try:
            report = bake(
                args.blend,
                args.out,
                profile=args.profile,
                only=args.only,
                force=args.force,
                on_step=on_step,
                progress_factory=progress_factory,
            )
        except BakeError as exc:
            progress.stop()
            for line in str(exc).splitlines():  # one line per problem, unwrapped
                print(f"seacabin-bake: error: {line}", file=sys.stderr)  # noqa: T201
            return 2
        except OSError as exc:  # a full disk, a folder that vanished: the file and the reason
            progress.stop()
            where = exc.filename or args.out
            print(f"seacabin-bake: error: {where}: {exc.strerror or exc}", file=sys.stderr)  # noqa: T201
            return 2
        except KeyboardInterrupt:  # the step's and the publish's partial work is already gone
            progress.stop()
            print("seacabin-bake: interrupted; the last published set is intact", file=sys.stderr)  # noqa: T201
            return 130
    table = Table(title=f"bake {args.blend.name} ({args.profile})")
    for column in ("step", "status", "seconds", "files"):
        table.add_column(column)
    for r in report.results:
        status = "cached" if r.cached else "ran"
        table.add_row(r.name, status, "-" if r.cached else f"{r.seconds:.1f}", str(len(r.files)))
    console.print(table)
    ran = [r.name for r in report.results if not r.cached]
    console.print(
        f"{report.scene_dir}: {'updated' if report.changed else 'unchanged'}; "
        f"ran {', '.join(ran) if ran else 'no step'}",
        markup=False,
        highlight=False,
        soft_wrap=True,  # one line, however long the path: logs and scripts read it
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

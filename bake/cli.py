"""seacabin-bake: bake a .blend into baked/<scene>/, or run a standalone tool.

seacabin-bake SCENE.blend [--out baked] [--profile preview|final] [--only STEP] [--force]
seacabin-bake env PANORAMA.(hdr|exr) --out DIR [--size N] [--samples N]
seacabin-bake brdf-lut --size N --out FILE.ktx2
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from rich.console import Console
from rich.logging import RichHandler
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from .errors import BakeError
from .pipeline import DEFAULT_PROFILE, PROFILE_NAMES, bake, step_names

TOOLS = {"env": "env_main", "brdf-lut": "brdf_lut_main"}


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
    p.add_argument("--only", choices=step_names(), help="run only this step (and missing inputs)")
    p.add_argument("--force", action="store_true", help="rerun steps even when cached")
    p.add_argument("-v", "--verbose", action="store_true")
    return p


def _tool(name: str, argv: list[str]) -> int:
    from .ibl import commands

    return getattr(commands, TOOLS[name])(argv)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in TOOLS:
        try:
            return _tool(argv[0], argv[1:])
        except BakeError as exc:
            print(f"seacabin-bake: error: {exc}", file=sys.stderr)  # noqa: T201
            return 2
    args = _parser().parse_args(argv)
    console = Console(stderr=True)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(message)s",
        handlers=[RichHandler(console=console, show_time=False, show_path=False)],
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
            print(f"seacabin-bake: error: {exc}", file=sys.stderr)  # noqa: T201 - one line, unwrapped
            return 2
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
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

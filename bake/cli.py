"""seacabin-bake: bake a .blend into baked/<scene>/, or run one of its other commands.

    seacabin-bake SCENE.blend [options]      short for `seacabin-bake bake SCENE.blend [options]`
    seacabin-bake COMMAND --help             a command's options, with their defaults

A command is one entry of COMMANDS: its help line, the function that adds its arguments and the
function that runs it. A command's arguments are added only when that command runs, so the
imports its defaults need (and --help) stay cheap for the others.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from .errors import BakeError

log = logging.getLogger("seacabin-bake")

PROG = "seacabin-bake"


class HELP_FORMAT(argparse.ArgumentDefaultsHelpFormatter):
    """Every default in --help, except "None" (an option that is off unless given)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None:
            return action.help
        return super()._get_help_string(action)


@dataclass(frozen=True)
class Command:
    help: str
    arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]  # exit status; BakeError becomes one line, exit 2


def version() -> str:
    from importlib import metadata  # here, not at the top: reading it costs every command

    try:
        return metadata.version("seacabin")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


class _VersionAction(argparse.Action):
    """--version, looked up only when asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        sys.stdout.write(f"{parser.prog} {version()}\n")  # stdout, as argparse's own action
        parser.exit()


# --- bake -----------------------------------------------------------------------------------


def _bake_arguments(p: argparse.ArgumentParser) -> None:
    from . import pipeline
    from .pipeline import DEFAULT_PROFILE, PROFILE_NAMES

    # Optional here so that an unknown flag is reported as such, not as a missing .blend.
    p.add_argument(
        "blend",
        type=Path,
        nargs="?",
        metavar="SCENE.blend",
        help="source scene, e.g. assets_src/cabin.blend",
    )
    p.add_argument("--out", type=Path, default=Path("baked"), help="baked root")
    p.add_argument(
        "--profile", choices=PROFILE_NAMES, default=DEFAULT_PROFILE, help="quality of every step"
    )
    p.add_argument(
        "--only", choices=pipeline.step_names(), help="run only this step (and missing inputs)"
    )
    p.add_argument("--force", action="store_true", help="rerun steps even when cached")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the steps on a Dask cluster: tcp://HOST:8786 (a running `dask scheduler`) "
        "or local:N (N worker processes here); default: this process",
    )
    _verbosity_arguments(p)


def _verbosity_arguments(p: argparse.ArgumentParser) -> None:
    loud = p.add_mutually_exclusive_group()
    loud.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only")
    loud.add_argument("-v", "--verbose", action="count", default=0, help="debug lines too")


def bake_main(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from .console import StepProgress, log_level, setup_logging
    from .pipeline import bake

    if getattr(args, "blend", None) is None:
        raise UsageError("bake", "the following arguments are required: SCENE.blend")
    console = Console(stderr=True)
    setup_logging(console, log_level(args.quiet, args.verbose))
    with StepProgress(console, args.quiet) as progress:
        try:
            report = bake(
                args.blend,
                args.out,
                profile=args.profile,
                only=args.only,
                force=args.force,
                on_step=progress.on_step,
                progress_factory=progress.factory,
                scheduler=args.scheduler,
            )
        except BakeError as exc:
            progress.stop()
            for line in str(exc).splitlines():  # one line per problem, unwrapped
                print(f"{PROG}: error: {line}", file=sys.stderr)  # noqa: T201
            return 2
        except OSError as exc:  # a full disk, a folder that vanished: the file and the reason
            progress.stop()
            where = exc.filename or args.out
            print(f"{PROG}: error: {where}: {exc.strerror or exc}", file=sys.stderr)  # noqa: T201
            return 2
        except KeyboardInterrupt:  # the step's and the publish's partial work is already gone
            # A second Ctrl-C while this unwinds would kill the process by SIGINT instead of
            # letting it exit 130 with its one line: the interrupt is taken once.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            progress.stop()
            print(f"{PROG}: interrupted; the last published set is intact", file=sys.stderr)  # noqa: T201
            return 130
    if args.quiet:
        return 0
    if console.is_terminal:  # a log already has each step's summary line
        table = Table(title=f"bake {args.blend.name} ({args.profile})")
        for column in ("step", "status", "seconds", "files"):
            table.add_column(column)
        for r in report.results:
            seconds = "-" if r.cached else f"{r.seconds:.1f}"
            table.add_row(r.name, "cached" if r.cached else "ran", seconds, str(len(r.files)))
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


# --- env, brdf-lut, fidelity ----------------------------------------------------------------


# float32 RGBA faces of 2048 px are 400 MB while prefiltering; larger would not fit the memory a
# bake may use, and the viewer reads faces up to 8192 px only.
MAX_ENV_SIZE = 2048


def _tool_logging() -> None:
    if not logging.getLogger().handlers:  # the standalone tools print their one summary line
        logging.basicConfig(level=logging.INFO, format="%(message)s")


def _env_arguments(p: argparse.ArgumentParser) -> None:
    from .ibl.ibl_set import EnvOptions

    defaults = EnvOptions()
    p.add_argument("panorama", type=Path, help="equirectangular .hdr or .exr (2:1)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--size", type=int, default=defaults.size, help="cube face size")
    p.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")


def _env(args: argparse.Namespace) -> int:
    """Bake one panorama into an IBL set. Bad input raises BakeError."""
    from seacabin.runtime.gl import create_headless_context

    from .ibl import cubemap
    from .ibl.ibl_set import EnvOptions, write_ibl_set
    from .ibl.prefilter import MAX_SAMPLES

    _tool_logging()
    if args.size < 1 or args.size & (args.size - 1) or args.size > MAX_ENV_SIZE:
        raise BakeError(
            args.panorama, f"--size {args.size} is not a power of two in 1..{MAX_ENV_SIZE}"
        )
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise BakeError(args.panorama, f"--samples {args.samples} is not in 1..{MAX_SAMPLES}")
    t0 = time.perf_counter()
    faces = cubemap.equirect_to_cube(cubemap.read_panorama(args.panorama), args.size)
    ctx = create_headless_context()
    try:
        with _env_progress() as progress:
            options = EnvOptions(args.size, args.samples)
            info = write_ibl_set(ctx, faces, args.out, options, progress)
    finally:
        ctx.release()
    seconds = time.perf_counter() - t0
    log.info("wrote %s to %s in %.1f s", ", ".join(info["files"]), args.out, seconds)
    return 0


@contextlib.contextmanager
def _env_progress() -> Iterator[Callable[[float], None]]:
    """A prefiltering bar on a terminal; elsewhere (a script, a log) none, and rich.progress
    (30 ms of the command's start-up) is not imported."""
    if not sys.stderr.isatty():
        yield lambda fraction: None
        return
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task("prefiltering", total=1.0)
        yield lambda fraction: bar.update(task, completed=fraction)


def env_main(argv: list[str]) -> int:
    """`seacabin-bake env ARGS`, raising BakeError on bad input (for callers and tests)."""
    return _env(command_parser("env").parse_args(argv))


def _brdf_lut_arguments(p: argparse.ArgumentParser) -> None:
    from .steps.brdf_lut import Options

    defaults = Options()
    p.add_argument("--size", type=int, default=defaults.size, help="LUT width and height")
    p.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")
    p.add_argument("--out", type=Path, required=True, help="output .ktx2 file")


def _brdf_lut(args: argparse.Namespace) -> int:
    from seacabin.runtime.gl import create_headless_context

    from .ibl.brdf_lut import MAX_SAMPLES as LUT_MAX_SAMPLES
    from .ibl.brdf_lut import compute_brdf_lut, write_brdf_lut

    _tool_logging()
    if args.size < 1 or not 1 <= args.samples <= LUT_MAX_SAMPLES:
        raise BakeError(args.out, f"--size must be >= 1 and --samples in 1..{LUT_MAX_SAMPLES}")
    ctx = create_headless_context()
    try:
        write_brdf_lut(args.out, compute_brdf_lut(ctx, args.size, args.samples))
    finally:
        ctx.release()
    log.info("wrote %s (%dx%d)", args.out, args.size, args.size)
    return 0


def _fidelity_arguments(p: argparse.ArgumentParser) -> None:
    from .fidelity import add_arguments

    add_arguments(p)


def _fidelity(args: argparse.Namespace) -> int:
    from .fidelity import run_command

    return run_command(args)


# --- inspect, validate ----------------------------------------------------------------------


def _inspect_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("baked", type=Path, metavar="BAKED_SCENE", help="e.g. baked/cabin")
    p.add_argument("--json", action="store_true", help="one JSON object instead of text")


def _inspect(args: argparse.Namespace) -> int:
    from .inspect_set import inspect_command

    return inspect_command(args.baked, args.json)


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("baked", type=Path, metavar="BAKED_SCENE", help="e.g. baked/cabin")
    p.add_argument("--json", action="store_true", help="one JSON object instead of text")


def _validate(args: argparse.Namespace) -> int:
    from .validate_set import validate_command

    return validate_command(args.baked, args.json)


def _export_arguments(p: argparse.ArgumentParser) -> None:
    from .export_glb import add_arguments

    add_arguments(p)


def _export(args: argparse.Namespace) -> int:
    from .export_glb import run_command

    return run_command(args)


# --- the command table ------------------------------------------------------------------------

COMMANDS: dict[str, Command] = {
    "bake": Command("bake a .blend into OUT/<scene>/ (the default)", _bake_arguments, bake_main),
    "env": Command("bake an equirect panorama into an IBL set", _env_arguments, _env),
    "brdf-lut": Command("write the split-sum BRDF LUT (KTX2)", _brdf_lut_arguments, _brdf_lut),
    "fidelity": Command(
        "a baked scene's presets: viewer vs Cycles", _fidelity_arguments, _fidelity
    ),
    "inspect": Command("summarise a baked scene", _inspect_arguments, _inspect),
    "validate": Command("check a baked scene's files, exit 0 or 2", _validate_arguments, _validate),
    "export": Command("a baked scene as one .glb and an .hdr", _export_arguments, _export),
}


class UsageError(Exception):
    def __init__(self, command: str | None, message: str) -> None:
        super().__init__(message)
        self.command = command


def _command_description(name: str) -> str:
    if name == "bake":
        return f"Bake a Blender scene into OUT/<scene>/. `{PROG} SCENE.blend` is short for this."
    return COMMANDS[name].help[0].upper() + COMMANDS[name].help[1:] + "."


def parser(command: str | None = None) -> tuple[argparse.ArgumentParser, dict]:
    """The top-level parser and its subparsers; only `command`'s arguments are added."""
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Bake a Blender scene into baked/<scene>/ (glTF, textures, lighting data), "
        "or inspect and validate a baked one.",
        epilog=f"`{PROG} SCENE.blend ...` is short for `{PROG} bake SCENE.blend ...`; "
        f"`{PROG} COMMAND --help` lists a command's options.",
        formatter_class=HELP_FORMAT,
    )
    p.add_argument("--version", action=_VersionAction, help="show the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    subparsers = {}
    for name, cmd in COMMANDS.items():
        sp = sub.add_parser(
            name, help=cmd.help, description=_command_description(name), formatter_class=HELP_FORMAT
        )
        if name == command:
            cmd.arguments(sp)
        subparsers[name] = sp
    return p, subparsers


def command_parser(name: str) -> argparse.ArgumentParser:
    return parser(name)[1][name]


TOP_LEVEL_FLAGS = ("-h", "--help", "--version")


def parse_args(argv: list[str]) -> argparse.Namespace:
    """argv with `bake` put in front when it starts with neither a command nor a top-level flag."""
    if argv and argv[0] not in COMMANDS and argv[0] not in TOP_LEVEL_FLAGS:
        first = argv[0]
        if not first.startswith("-") and not first.endswith(".blend") and not Path(first).exists():
            top, _ = parser()
            top.error(f"'{first}' is neither a command ({', '.join(COMMANDS)}) nor a .blend file")
        argv = ["bake", *argv]
    top, subparsers = parser(argv[0] if argv else None)
    if not argv:
        top.error(f"give a SCENE.blend or a command ({', '.join(COMMANDS)}); see {PROG} --help")
    args = top.parse_args(argv)
    args.usage_error = lambda message: subparsers[args.command].error(message)
    return args


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parse_args(argv)
    try:
        return COMMANDS[args.command].run(args)
    except UsageError as exc:
        args.usage_error(str(exc))  # exits 2 with the command's usage line
    except BakeError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)  # noqa: T201
        return 2
    return 2


if __name__ == "__main__":
    sys.exit(main())

"""seacabin-bake's command line.

Its defaults are the pipeline's: the profile the Makefile gets when PROFILE is unset (preview),
shown in --help; the steps it offers are every module in bake/steps/, in an order that puts
each step after everything in its DEPENDS. It behaves like the tools people know: --version
(the installed distribution's version, checked against pyproject.toml), every command listed in
--help with every option's default, `seacabin-bake SCENE.blend` short for `bake SCENE.blend`,
one clear line for an unknown flag, an unknown command and a folder given as the .blend.
"""

from __future__ import annotations

import argparse
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from seacabin.bake import cli, pipeline
from seacabin.bake.cli import COMMANDS, Command, command_parser, main, parse_args

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def run(capsys):
    """seacabin-bake in this process: (exit status, stdout, stderr)."""

    def run(*argv: str) -> tuple[int, str, str]:
        try:
            status = main(list(argv))
        except SystemExit as exc:  # argparse's --version, --help and usage errors
            status = exc.code
        out, err = capsys.readouterr()
        return status, out, err

    return run


def _help(parser: argparse.ArgumentParser) -> str:
    return " ".join(parser.format_help().split())


def test_default_profile_is_preview_and_shown_in_help():
    assert parse_args(["scene.blend"]).profile == pipeline.DEFAULT_PROFILE == "preview"
    assert "(default: preview)" in _help(command_parser("bake"))


def test_a_blend_alone_is_the_bake_command():
    short = vars(parse_args(["scene.blend", "--force", "--out", "x"]))
    full = vars(parse_args(["bake", "scene.blend", "--force", "--out", "x"]))
    short.pop("usage_error"), full.pop("usage_error")
    assert short == full and short["command"] == "bake" and short["blend"] == Path("scene.blend")


def test_version_is_the_distributions(run):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    status, out, _ = run("--version")
    assert status == 0 and out.strip() == f"seacabin-bake {project['version']}"


def test_help_lists_every_command_and_every_default():
    text = _help(cli.parser()[0])
    for name in ("bake", "env", "brdf-lut", "fidelity", "inspect", "validate", *COMMANDS):
        assert f" {name} " in text, name
    for name in COMMANDS:
        parser = command_parser(name)
        for action in parser._actions:  # every option with a default shows it
            if action.option_strings and action.default not in (None, argparse.SUPPRESS):
                if action.help != argparse.SUPPRESS and "-h" not in action.option_strings:
                    assert f"(default: {action.default})" in _help(parser), (name, action.dest)


def test_a_command_is_one_registration(monkeypatch):
    ran = []

    def arguments(p):
        p.add_argument("--level", type=int, default=3, help="how much")

    def run(args):
        ran.append(args.level)
        return 0

    monkeypatch.setitem(COMMANDS, "hello", Command("say hello", arguments, run))
    assert main(["hello", "--level", "5"]) == 0 and ran == [5]
    assert "say hello" in _help(cli.parser()[0])
    assert "(default: 3)" in _help(command_parser("hello"))


def test_an_unknown_flag_is_named_not_a_missing_blend(run):
    for argv in (["--bogus"], ["scene.blend", "--bogus"], ["bake", "--bogus"]):
        status, _, err = run(*argv)
        last = err.strip().splitlines()[-1]
        assert status == 2, argv
        assert last == "seacabin-bake: error: unrecognized arguments: --bogus", (argv, last)


def test_a_missing_blend_and_an_unknown_command_are_one_line_each(run):
    status, _, err = run("bake")
    assert status == 2 and err.strip().splitlines()[-1].endswith("required: SCENE.blend")
    status, _, err = run("inspec", "baked/cabin")
    last = err.strip().splitlines()[-1]
    assert status == 2 and "'inspec' is neither a command" in last and "inspect" in last


def test_a_folder_given_as_the_blend_is_named(tmp_path):
    folder = tmp_path / "cabin"
    folder.mkdir()
    (folder / "manifest.json").write_text("{}")
    cmd = [sys.executable, "-m", "seacabin.bake.cli", str(folder), "--out", str(tmp_path / "baked")]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"seacabin-bake: error: {folder}: is a folder, not a .blend file")
    assert "inspect" in lines[0]  # a baked set: the command that reads one
    assert not (tmp_path / "baked").exists()


def test_step_order_follows_depends():
    names = pipeline.step_names()
    modules = {m.name for m in pkgutil.iter_modules([str(pipeline.STEPS_DIR)])}
    assert set(names) == modules and len(names) == len(modules)
    for i, name in enumerate(names):
        assert set(pipeline.load_step(name).DEPENDS) <= set(names[:i]), name
    assert pipeline.STEP_NAMES == names


def test_every_step_has_every_profile():
    for name in pipeline.step_names():
        module = pipeline.load_step(name)
        assert set(module.PROFILES) == set(pipeline.PROFILE_NAMES), name
        for profile in pipeline.PROFILE_NAMES:
            assert pipeline.step_options(module, profile) is module.PROFILES[profile]


@pytest.mark.parametrize("flag", ["-q", "-v"])
def test_quiet_and_verbose_are_bake_options(flag):
    args = parse_args(["scene.blend", flag])
    assert (args.quiet, args.verbose) == ((True, 0) if flag == "-q" else (False, 1))

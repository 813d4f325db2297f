"""seacabin-view's command line: --version (the distribution's, checked against
pyproject.toml) and every option's default shown in --help."""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

import pytest

from seacabin.runtime.cli import parser

ROOT = Path(__file__).resolve().parents[2]


def test_version_is_the_distributions(capsys):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    with pytest.raises(SystemExit) as exit_:
        parser().parse_args(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"seacabin-view {project['version']}"


def test_every_default_is_in_the_help():
    p = parser()
    text = " ".join(p.format_help().split())
    for action in p._actions:
        if action.option_strings and action.default not in (None, argparse.SUPPRESS):
            shown = action.default
            assert f"(default: {shown})" in text, action.dest

"""seacabin-bake's defaults are the pipeline's: the profile the Makefile gets when PROFILE is
unset (preview), shown in --help; the steps it offers are every module in bake/steps/, in an
order that puts each step after everything in its DEPENDS."""

from __future__ import annotations

import pkgutil

from bake import pipeline
from bake.cli import _parser


def test_default_profile_is_preview_and_shown_in_help():
    parser = _parser()
    assert parser.parse_args(["scene.blend"]).profile == pipeline.DEFAULT_PROFILE == "preview"
    assert "(default: preview)" in " ".join(parser.format_help().split())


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

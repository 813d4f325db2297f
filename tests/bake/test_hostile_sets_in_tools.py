"""`seacabin-bake inspect`, `validate` and `export` on the hostile sets the viewer refuses.

Each attack ends in exit 2 and the one line of the viewer's own reader (runtime/bakeset.py,
runtime/gltf_model.py, runtime/image_files.py) naming the file and the problem: on stderr for
inspect and export, as the failed check's line for validate's report. Export writes nothing
(no partial or temporary .glb or .hdr) and never into the set. The image bombs run as a child
whose peak RSS is measured (tests/peak_rss.py): refused from the header, under 1 GiB.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from seacabin.bake.cli import main
from seacabin.bake.errors import BakeError
from seacabin.bake.export_glb import write_atomically
from seacabin.bake.formats.exr import write_exr
from seacabin.runtime.image_files import read_exr
from tests.peak_rss import run_measured
from tests.runtime.test_containment import (
    _a_png,
    _add_base_color_image,
    _list,
    _manifest,
    _write_manifest,
)
from tests.runtime.test_hostile_images import exr_claiming, png_claiming

COMMANDS = ("inspect", "validate", "export")


@pytest.fixture
def baked_copy(baked_test_scene, tmp_path) -> Path:
    dst = tmp_path / "test"
    shutil.copytree(baked_test_scene, dst)
    return dst


def _argv(command: str, root: Path) -> list[str]:
    argv = [command, str(root)]
    if command == "export":
        argv += ["--glb", str(root.parent / "out" / "test.glb")]
    return argv


def _assert_refused(command: str, root: Path, status: int, out: str, err: str, line: str):
    """Exit 2 with `line` ("<file>: <problem>") as the one line; export wrote nothing."""
    assert status == 2, (out, err)
    if command == "validate":
        failed = [x for x in out.splitlines() if x.strip().startswith("FAIL")]
        assert len(failed) == 1, out
        assert failed[0].split(": ", 1)[1].startswith(line), failed[0]
        assert err == ""
    else:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"seacabin-bake: error: {line}"), lines
        assert out == ""
    out_dir = root.parent / "out"
    assert not out_dir.exists() or list(out_dir.iterdir()) == []


def _run(capsys, command: str, root: Path) -> tuple[int, str, str]:
    status = main(_argv(command, root))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# --- the set's shape and containment (in-process: fast) ------------------------------------


def _sibling_prefix(root: Path) -> str:
    # <tmp>/test-sibling starts with the string <tmp>/test but is not inside it.
    sibling = root.parent / f"{root.name}-sibling"
    sibling.mkdir()
    (sibling / "x.bin").write_bytes(b"outside the set")
    manifest = _manifest(root)
    rel = f"../{sibling.name}/x.bin"
    manifest["files"][rel] = "0" * 64
    _write_manifest(root, manifest)
    return f"{root / 'manifest.json'}: file path {rel!r} leaves the set"


def _linked_manifest(root: Path) -> str:
    real = root / "manifest.json"
    moved = root.parent / "manifest-elsewhere.json"
    real.rename(moved)
    real.symlink_to(moved)
    return f"{real}: manifest is a link (a baked set holds only plain files)"


def _unlisted_image(root: Path) -> str:
    unlisted = Path(_a_png(root)).with_name("unlisted.png").as_posix()
    shutil.copyfile(root / _a_png(root), root / unlisted)
    _add_base_color_image(root, unlisted)
    return f"{(root / unlisted).resolve()}: file is not in the manifest"


def _step_of_wrong_shape(root: Path) -> str:
    manifest = _manifest(root)
    manifest["steps"]["sky"] = ["not", "an", "object"]
    _write_manifest(root, manifest)
    return f"{root / 'manifest.json'}: steps.sky: not an object whose 'files' are files"


def _step_files_outside_the_manifest(root: Path) -> str:
    manifest = _manifest(root)
    manifest["steps"]["sky"]["files"].append("../../elsewhere.exr")
    _write_manifest(root, manifest)
    return f"{root / 'manifest.json'}: steps.sky: not an object whose 'files' are files"


def _manifest_a_list(root: Path) -> str:
    (root / "manifest.json").write_text("[1, 2]")
    return f"{root / 'manifest.json'}: manifest is not a JSON object"


def _truncated_manifest(root: Path) -> str:
    text = (root / "manifest.json").read_bytes()
    (root / "manifest.json").write_bytes(text[: len(text) // 2])
    return f"{root / 'manifest.json'}: manifest is not valid JSON"


def _truncated_gltf(root: Path) -> str:
    text = (root / "scene.gltf").read_bytes()
    (root / "scene.gltf").write_bytes(text[: len(text) // 2])
    _list(root, "scene.gltf")  # its hash updated: only the glTF reader can tell
    return f"{(root / 'scene.gltf').resolve()}: not a readable glTF"


ATTACKS = {
    "sibling-prefix": _sibling_prefix,
    "linked-manifest": _linked_manifest,
    "unlisted-image": _unlisted_image,
    "step-of-wrong-shape": _step_of_wrong_shape,
    "step-files-outside": _step_files_outside_the_manifest,
    "manifest-a-list": _manifest_a_list,
    "truncated-manifest": _truncated_manifest,
    "truncated-gltf": _truncated_gltf,
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("attack", ATTACKS)
def test_a_hostile_set_is_one_line_and_exit_2(baked_copy, capsys, command, attack):
    line = ATTACKS[attack](baked_copy)
    status, out, err = _run(capsys, command, baked_copy)
    _assert_refused(command, baked_copy, status, out, err, line)


@pytest.mark.parametrize("command", ("validate", "export"))
def test_a_truncated_file_fails_its_hash(baked_copy, capsys, command):
    path = baked_copy / "scene.bin"
    path.write_bytes(path.read_bytes()[:100])
    status, out, err = _run(capsys, command, baked_copy)
    line = f"{path.resolve()}: file does not match its sha256 in the manifest"
    _assert_refused(command, baked_copy, status, out, err, line)


# --- image bombs and non-finite maps (a child process: its peak RSS measured) --------------


def _sky_rel(root: Path) -> str:
    return _manifest(root)["steps"]["sky"]["data"]["file"]


def _huge_png(root: Path) -> dict[str, str]:
    rel = json.loads((root / "scene.gltf").read_text())["images"][0]["uri"]
    path = png_claiming(root / rel, 12000, 12000)  # a few hundred bytes
    _list(root, rel)
    line = f"{path.resolve()}: texture is 12000x12000, more than 128 MiB decoded"
    return {"validate": line, "export": line}


def _huge_sky_exr(root: Path) -> dict[str, str]:
    rel = _sky_rel(root)
    path = exr_claiming(root / rel, 12000, 6000, channels=4)
    _list(root, rel)
    sky = _manifest(root)["steps"]["sky"]["data"]
    return {
        "validate": f"{path.resolve()}: float map is 12000x6000, more than 128 MiB decoded",
        "export": f"{path.resolve()}: sky panorama is 12000x6000, the manifest says "
        f"{sky['width']}x{sky['height']}",
    }


def _nan_sky(root: Path) -> dict[str, str]:
    rel = _sky_rel(root)
    pixels = read_exr(root / rel, "sky")
    pixels[pixels.shape[0] // 3, pixels.shape[1] // 2, 1] = np.nan
    write_exr(root / rel, pixels)
    _list(root, rel)
    path = (root / rel).resolve()
    return {
        "validate": f"{path}: float map holds NaN or infinite values",
        "export": f"{path}: sky panorama holds NaN or infinite values",
    }


BOMBS = {"huge-png": _huge_png, "huge-sky-exr": _huge_sky_exr, "nan-sky": _nan_sky}


@pytest.mark.parametrize("command", ("validate", "export"))
@pytest.mark.parametrize("bomb", BOMBS)
def test_an_image_bomb_is_refused_with_bounded_memory(baked_copy, bomb, command):
    line = BOMBS[bomb](baked_copy)[command]
    cmd = [sys.executable, "-m", "seacabin.bake.cli", *_argv(command, baked_copy)]
    status, output, peak_mib = run_measured(cmd, baked_copy.parent / f"{command}.log")
    if command == "validate":
        _assert_refused(command, baked_copy, status, output, "", line)
    else:
        _assert_refused(command, baked_copy, status, "", output, line)
    assert peak_mib < 1024, f"{command}: peak RSS {peak_mib:.0f} MiB"


# --- export's outputs ------------------------------------------------------------------------


def test_export_never_writes_into_the_set(baked_copy, capsys):
    glb = baked_copy / "copy.glb"
    status = main(["export", str(baked_copy), "--glb", str(glb)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert err == [
        f"seacabin-bake: error: {glb}: output lies inside the baked set {baked_copy.resolve()}"
    ]
    assert not glb.exists() and not glb.with_suffix(".hdr").exists()


@pytest.mark.parametrize("failure", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_failed_write_leaves_the_previous_file_and_no_partial_one(tmp_path, failure):
    target = tmp_path / "scene.glb"
    target.write_bytes(b"the previous export")

    def half_then_fail(tmp: Path) -> None:
        tmp.write_bytes(b"half of the new")
        raise failure

    with pytest.raises(BakeError if isinstance(failure, OSError) else KeyboardInterrupt) as info:
        write_atomically(target, half_then_fail)
    if isinstance(failure, OSError):
        assert str(info.value) == f"{target}: cannot write (No space left on device)"
    assert target.read_bytes() == b"the previous export"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.glb"]


def test_a_write_replaces_the_file_whole(tmp_path):
    target = tmp_path / "scene.glb"
    target.write_bytes(b"the previous export")
    write_atomically(target, lambda tmp: tmp.write_bytes(b"the new export"))
    assert target.read_bytes() == b"the new export"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.glb"]

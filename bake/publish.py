"""Publishing a baked set into the baked root, and the lock that serialises bakes of one scene.

Layout of a baked root:
    <scene>                 symlink to .builds/<scene>-<16 hex>, switched by one rename
    .builds/<scene>-<hex>/  complete builds, manifest.json written last
    .builds/.tmp-<scene>-<32 hex>/  a build being assembled
    .cache/<scene>/         step results (bake/step_cache.py)
    .locks/<scene>.lock     held (flock, exclusive) by the one bake of <scene> running

A publish touches only its own scene's builds and staging folders, matched by their exact
pattern (a prefix match would let `cabin` delete `cabin-night`). The build the link pointed to
before the switch is kept, and so is any build a reader still holds (a shared flock on its
manifest.json, see runtime/bakeset.py), so a viewer that opened a set keeps reading that set.
Files, manifest and folders are fsynced before the switch, so the switch is atomic on a power
loss as well as on a crash.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import logging
import os
import re
import shutil
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from seacabin.runtime.bakeset import sha256_file

from .errors import BakeError

log = logging.getLogger(__name__)

# A scene name becomes a file name in the baked root: it may not start with a dot (which would
# let it name .builds, .cache or .locks) nor hold a path separator.
SCENE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
BUILDS = ".builds"


def check_scene_name(scene: str, blend: Path) -> None:
    if not SCENE_NAME.fullmatch(scene):
        raise BakeError(
            blend,
            f"scene name {scene!r} (the file name) must start with a letter or digit and hold "
            "only letters, digits, '.', '_' and '-'",
        )


def _build_pattern(scene: str) -> re.Pattern[str]:
    return re.compile(re.escape(scene) + r"-[0-9a-f]{16}")


def _staging_pattern(scene: str) -> re.Pattern[str]:
    return re.compile(r"\.tmp-" + re.escape(scene) + r"-[0-9a-f]{32}")


@contextmanager
def scene_lock(baked_root: Path, scene: str) -> Iterator[None]:
    """Hold the scene's bake lock; a second bake of the same scene waits for the first."""
    locks = baked_root / ".locks"
    try:
        locks.mkdir(parents=True, exist_ok=True)
        fd = os.open(locks / f"{scene}.lock", os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise BakeError(baked_root, f"cannot use as the baked root ({exc.strerror})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            log.info("%s: another bake of %s is running; waiting for it", baked_root, scene)
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock, also when the process is killed


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _files_match(root: Path, files: dict[str, str]) -> bool:
    return all((root / rel).is_file() and sha256_file(root / rel) == d for rel, d in files.items())


def _remove_unless_read(build: Path) -> None:
    """Remove an old build unless a reader holds a shared lock on its manifest.

    The exclusive lock is held while removing, and the manifest goes first: a reader that
    opened it meanwhile then sees it unlinked once it gets its lock, and opens the new build.
    """
    try:
        fd = os.open(build / "manifest.json", os.O_RDONLY)
    except OSError:
        shutil.rmtree(build, ignore_errors=True)  # no manifest: no reader can have opened it
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                return  # held by a reader; a later publish removes it
            raise
        (build / "manifest.json").unlink()
        shutil.rmtree(build, ignore_errors=True)
    finally:
        os.close(fd)


def _assemble(staging: Path, sources: Iterable[tuple[Path, str]], text: str) -> None:
    staging.mkdir(parents=True)
    dirs = {staging}
    for src, rel in sources:
        dst = staging / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        # A copy, not a hard link: editing a published file must never reach the cache.
        shutil.copyfile(src, dst)
        _fsync(dst)
        dirs.update(p for p in dst.parents if p.is_relative_to(staging))
    manifest = staging / "manifest.json"
    manifest.write_text(text)  # written last
    _fsync(manifest)
    for d in sorted(dirs, key=lambda p: len(p.parts), reverse=True):
        _fsync(d, directory=True)


def publish(
    baked_root: Path, scene: str, manifest: dict, sources: Iterable[tuple[Path, str]]
) -> bool:
    """Assemble the set in a new folder and switch baked/<scene> to it atomically.

    `sources` gives (file to copy, path in the set) for every file the manifest names. The
    caller holds scene_lock(baked_root, scene). Returns False when the set was already published.
    """
    text = json.dumps(manifest, indent=1, sort_keys=True) + "\n"
    build_id = f"{scene}-{hashlib.sha256(text.encode()).hexdigest()[:16]}"
    builds = baked_root / BUILDS
    final = builds / build_id
    link = baked_root / scene
    target = f"{BUILDS}/{build_id}"
    intact = final.is_dir() and _files_match(final, manifest["files"])
    if intact and (final / "manifest.json").read_text() != text:
        intact = False
    previous = os.readlink(link) if link.is_symlink() else None
    if previous == target and intact:
        return False  # identical to what is published
    staging_re = _staging_pattern(scene)
    if builds.is_dir():
        for stale in builds.iterdir():  # left by a bake of this scene that was killed
            if staging_re.fullmatch(stale.name):
                shutil.rmtree(stale, ignore_errors=True)
    if final.is_dir() and not intact:
        shutil.rmtree(final)
    if not final.is_dir():
        staging = builds / f".tmp-{scene}-{uuid.uuid4().hex}"
        try:
            _assemble(staging, sources, text)
            os.replace(staging, final)
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)  # a full disk leaves nothing behind
        _fsync(builds, directory=True)
    if link.exists() and not link.is_symlink():
        shutil.rmtree(link)  # a plain folder from elsewhere is replaced by the managed link
    tmp_link = baked_root / f".{scene}.link-{uuid.uuid4().hex}"
    os.symlink(target, tmp_link)
    os.replace(tmp_link, link)
    _fsync(baked_root, directory=True)
    keep = {build_id, Path(previous).name if previous else None}
    build_re = _build_pattern(scene)
    for old in builds.iterdir():
        if build_re.fullmatch(old.name) and old.name not in keep:
            _remove_unless_read(old)
    return True

"""The .blend a bake reads: one copy taken at the start, so saving the source mid-bake cannot
mix two versions in one set or store one version's results under the other's key.

The copy lies beside the source (a hidden file), so Blender resolves the file's relative paths
(`//textures/...`, linked libraries) exactly as for the source; where the source folder is not
writable it goes to a temporary folder, where relative paths no longer resolve. Errors that
name the copy are reported against the source.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import BakeError, BakeErrors

log = logging.getLogger(__name__)


def _as_source(exc: BakeError, copy: Path, source: Path) -> BakeError:
    if isinstance(exc, BakeErrors):  # several problems: each one's file mapped back
        return BakeErrors([_as_source(e, copy, source) for e in exc.errors])
    path = source if exc.path == copy else exc.path
    problem = exc.problem.replace(str(copy), str(source)).replace(copy.name, source.name)
    return BakeError(path, problem)


@contextmanager
def blend_snapshot(source: Path) -> Iterator[Path]:
    """Yield a private copy of `source`, removed afterwards; BakeErrors name the source."""
    copy = source.with_name(f".{source.stem}.snapshot-{uuid.uuid4().hex[:12]}.blend")
    folder = None
    try:
        shutil.copyfile(source, copy)
    except PermissionError:
        folder = Path(tempfile.mkdtemp(prefix="seacabin-blend-"))
        copy = folder / source.name
        log.warning("%s: folder not writable; relative paths in the file will not resolve", source)
        shutil.copyfile(source, copy)
    except OSError as exc:
        raise BakeError(source, f"cannot be copied for the bake ({exc.strerror})") from None
    try:
        yield copy
    except BakeError as exc:
        raise _as_source(exc, copy, source) from None
    finally:
        copy.unlink(missing_ok=True)
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)

"""Render passes: one file per pass, each a RenderPass the renderer keeps in its ordered list."""

from __future__ import annotations

from typing import Protocol

from ..frame import Frame


class RenderPass(Protocol):
    """What runtime/renderer.py calls: once per frame `prepare`, then `draw` (the scene passes
    again for each mirror reflection), and `release` when the renderer goes. `name` labels the
    pass in GPU timings and in the panel."""

    name: str

    def prepare(self, frame: Frame) -> None: ...

    def draw(self, frame: Frame) -> None: ...

    def release(self) -> None: ...

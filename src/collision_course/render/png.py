"""A PNG per drawn frame (frame_00000.png, ...), for slides or for an encoder of your own.

Frames left by an earlier, longer run in the same folder are removed first (only files named
like ours), so the folder never mixes two runs.
"""
from __future__ import annotations

from pathlib import Path

from .pygame_canvas import pygame


class PngWriter:
    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        for old in self.folder.glob("frame_[0-9][0-9][0-9][0-9][0-9].png"):
            old.unlink()
        self.frames = 0

    def add(self, surface) -> None:
        pygame.image.save(surface, str(self.folder / f"frame_{self.frames:05d}.png"))
        self.frames += 1

    def close(self) -> None:
        pass

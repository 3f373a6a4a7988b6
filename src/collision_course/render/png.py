"""A PNG per drawn frame (frame_00000.png, ...), for slides or for an encoder of your own.

Frames left by an earlier, longer run in the same folder are removed first (only files named
like ours), so the folder never mixes two runs.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import UserError
from .pygame_canvas import pygame

PATTERN = "frame_[0-9][0-9][0-9][0-9][0-9].png"


def check_frames_folder(folder: str | Path, force: bool = False) -> Path:
    """Refuse, before the run starts, a folder that holds anything but frames of ours."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"--frames {folder}: exists and is not a directory")
    if folder.is_dir() and not force:
        ours = set(folder.glob(PATTERN))
        foreign = sorted(p.name for p in folder.iterdir() if p not in ours)
        if foreign:
            raise UserError(f"--frames {folder}: directory holds files that are not our frames "
                            f"(e.g. {foreign[0]}); use --force to write into it anyway")
    return folder


class PngWriter:
    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        for old in self.folder.glob(PATTERN):
            old.unlink()
        self.frames = 0

    def add(self, surface) -> None:
        pygame.image.save(surface, str(self.folder / f"frame_{self.frames:05d}.png"))
        self.frames += 1

    def close(self) -> None:
        pass

"""`run --gif/--mp4/--frames`: a simulation listener that draws frames and feeds the writers.

The listener takes every control step (trails and contact counts need them all) but draws
only every K-th (`--every K`), plus the final state, so a GIF of N steps has
ceil(N / K) + 1 frames. One off-screen surface is drawn once per frame and handed to each
writer, so GIF, MP4 and PNG frames are the same picture.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Protocol

from ..errors import UserError
from .camera import View
from .draw import STYLE, Layers, draw_frame, fitted_view
from .scene import Facts, History

MIN_SIDE, MAX_SIDE = 64, 8192


class FrameWriter(Protocol):
    """What the listener needs of a GIF, MP4 or PNG writer: a frame at a time, then close."""

    def add(self, surface: Any) -> None: ...

    def close(self) -> None: ...


def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", str(text))
    if not m:
        raise UserError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x640")
    w, h = int(m[1]), int(m[2])
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise UserError(f"--size {text!r}: each side must be {MIN_SIDE} to {MAX_SIDE} pixels")
    return w, h


def real_time_fps(dt: float, every: int) -> float:
    """One drawn step per dt*every seconds of simulated time plays back in real time."""
    return 1.0 / (dt * every)


def _writable(path: str, flag: str) -> Path:
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{flag} {path}: is a directory, expected a file name")
    p.parent.mkdir(parents=True, exist_ok=True)
    return p


class FrameListener:
    """Draws every K-th step (and the end) once, and hands the picture to every writer."""

    def __init__(self, make_writers, size: tuple[int, int], every: int, fps: float | None,
                 layers: Layers | None = None):
        self.make_writers, self.size, self.every, self.fps = make_writers, size, every, fps
        self.layers = layers or Layers()
        self.writers: list = []
        self.history: History | None = None

    def _start(self, sim) -> History:
        from .pygame_canvas import PygameCanvas, new_surface

        fps = self.fps or real_time_fps(sim.dt, self.every)
        self.writers = self.make_writers(self.size, fps)
        self.history = History(Facts.from_sim(sim), STYLE)
        self.canvas = PygameCanvas(new_surface(self.size))
        self.view: View | None = None
        return self.history

    def on_step(self, sim, record) -> None:
        history = self.history or self._start(sim)
        history.observe(record)
        if record.step % self.every == 0:
            self._emit(history.frame(sim, record, self.layers.scan))

    def _emit(self, frame) -> None:
        if self.view is None:
            self.view = fitted_view(self.canvas, frame, self.layers)
        draw_frame(self.canvas, frame, self.view, self.layers)
        for writer in self.writers:
            writer.add(self.canvas.surface)

    def on_finish(self, sim, complete: bool) -> None:
        """Draw where the run ended and close every file (valid even after an interrupt)."""
        if self.history is None:
            return
        try:
            self._emit(self.history.state_frame(sim))
        finally:
            for writer in self.writers:
                writer.close()


def writers_factory(args):
    """The writers `args` asks for, made once the frame rate is known (it needs the scenario's dt)."""
    gif = _writable(args.gif, "--gif") if args.gif else None
    mp4 = _writable(args.mp4, "--mp4") if args.mp4 else None
    frames = args.frames
    if frames:
        from .png import check_frames_folder
        check_frames_folder(frames, getattr(args, "force", False))

    def make(size, fps):
        from .gif import GifWriter
        from .mp4 import Mp4Writer
        from .png import PngWriter

        out: list[FrameWriter] = []
        if gif:
            out.append(GifWriter(gif, size, fps, STYLE.palette()))
        if mp4:
            out.append(Mp4Writer(mp4, size, fps))
        if frames:
            out.append(PngWriter(frames))
        return out
    return make


def frame_listeners(args) -> list[FrameListener]:
    """The listeners for `run`'s rendering options (empty when no picture was asked for)."""
    if not (args.gif or args.mp4 or args.frames):
        return []
    if args.every < 1:
        raise UserError(f"--every {args.every}: must be at least 1")
    if args.fps is not None and not (0 < args.fps <= 1000):
        raise UserError(f"--fps {args.fps:g}: must be above 0 and at most 1000")
    size = parse_size(args.size)
    if args.mp4 and (size[0] % 2 or size[1] % 2):
        raise UserError(f"--mp4 needs an even width and height, got --size {args.size}")
    if args.mp4:
        from .mp4 import require_video
        require_video()
    return [FrameListener(writers_factory(args), size, args.every, args.fps,
                          Layers(scan=getattr(args, "show_scan", None)))]


def check_show_scan(scenario, robot_id: str | None) -> None:
    """`--show-scan ID` names a robot of a scenario that senses with a lidar."""
    if robot_id is None:
        return
    ids = [r.id for r in scenario.robots]
    if robot_id not in ids:
        from ..registry import did_you_mean
        raise UserError(f"--show-scan {robot_id}: no robot of that id{did_you_mean(robot_id, ids)}")
    if scenario.sensing.model != "lidar":
        raise UserError(f"--show-scan {robot_id}: the scenario senses ideally; a scan needs "
                        f"sensing: {{model: lidar}}")

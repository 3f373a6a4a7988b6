"""The viewer window: a pygame window around a live Simulation or a recorded run.

This is the window itself; `cli/view.py` is only the `view` subcommand that parses arguments
and opens it, and `camera.py` is the world-to-pixel transform it zooms and pans.

Live (`view SCENARIO.yaml`), simulation time advances by real time x speed, in whole control
steps, and the predictor or avoidance can be switched on the fly. Replay (`view OUTDIR`) walks
the recorded times of a `Recording` the same way, and can also step back, scrub along a
timeline that marks every contact and warning, and jump to the next or previous one. Both
draw with `draw_frame`, so a replay looks like the live run.

`Viewer.frame()` is one turn of the loop (events, time, drawing), so tests can post pygame
events under SDL_VIDEODRIVER=dummy, call `frame(real_dt=...)` and check the effect. With
`headless=True` the viewer draws on an off-screen surface and never opens a window
(`view ... --frames N --screenshot F.png`).
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import UserError
from ..registry import POLICIES, PREDICTORS
from ..scenario.schema import PluginSpec, Scenario
from ..sim.simulation import Simulation, StepRecord
from .camera import View, pick
from .draw import AUTO_LABELS_UP_TO, STYLE, Layers, draw_frame, draw_key_table, fitted_view, world_rect
from .pygame_canvas import PygameCanvas, new_surface, pygame
from .replay import Recording
from .scene import Facts, History

if TYPE_CHECKING:             # the GIF writer is imported when recording starts
    from .gif import GifWriter

LIVE_HELP = [("space", "pause / resume"), ("right", "one step"), ("+  -", "faster / slower"),
             ("r", "restart"), ("p", "next predictor"), ("a", "next avoidance")]
REPLAY_HELP = [("space", "pause / resume"), ("right  left", "one step forward / back"),
               ("+  -", "faster / slower"), ("c  shift+c", "next / previous contact"),
               ("w  shift+w", "next / previous warning"), ("home  end", "first / last step"),
               ("click timeline", "jump there (drag to scrub)")]
COMMON_HELP = [("wheel", "zoom"), ("drag", "pan"), ("f", "fit the world again"),
               ("click", "select a robot (hover shows its id)"), ("l", "LOS lines on / off"),
               ("t", "trails on / off"), ("n", "labels on / off"), ("v", "velocity arrows on / off"),
               ("o", "lidar scan and tracks of the selected robot"),
               ("g", "start / stop GIF"), ("s", "screenshot"), ("h", "this help"), ("q  esc", "quit")]
SPEEDS = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
MAX_STEPS_PER_FRAME = 64
DRAG_PX = 4
MESSAGE_SECONDS = 2.5
NO_DISPLAY = ("cannot open a window: no display (DISPLAY, WAYLAND_DISPLAY and SDL_VIDEODRIVER are "
              "all unset); use run --gif or view --screenshot")


def next_name(names: list[str], current: str) -> str:
    return names[(names.index(current) + 1) % len(names)] if current in names else names[0]


def switched(spec: PluginSpec, kind: str, registry) -> PluginSpec:
    """The next plug-in, keeping options it understands (a predictor's horizon), else defaults."""
    try:
        registry.get(kind).Options.model_validate(spec.options)
        return PluginSpec(kind=kind, **spec.options)
    except Exception:
        return PluginSpec(kind=kind)


def has_display(env=os.environ, platform: str = sys.platform) -> bool:
    """Whether a window can be opened: X11 or Wayland, or an SDL driver chosen on purpose.

    Only X11/Wayland systems need the variables; macOS and Windows always have a display.
    Without this check SDL falls back to an invisible off-screen window and runs until killed.
    """
    if not (platform.startswith("linux") or "bsd" in platform):
        return True
    return any(env.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"))


class Viewer:
    def __init__(self, scenario: Scenario | None = None, size=(900, 900), fps: int = 60,
                 out_dir: str | Path = ".", paused: bool = False, recording: Recording | None = None,
                 headless: bool = False, show_scan: str | None = None):
        self.recording = recording
        if recording is not None:
            self.scenario: Scenario = recording.scenario
        elif scenario is not None:
            self.scenario = scenario
        else:
            raise ValueError("give a scenario (live) or a recording (replay)")
        self.fps, self.out_dir, self.headless = fps, Path(out_dir), headless
        title = f"collision-course: {self.scenario.name}" + (" (replay)" if recording else "")
        self.screen = new_surface(size) if headless else open_window(size, title)
        self.canvas = PygameCanvas(self.screen)
        self.clock = pygame.time.Clock()
        self.layers = Layers(scan=show_scan)
        self.paused, self.speed, self.show_help = paused, 1.0, False
        self.predictor, self.avoidance = self.scenario.predictor, self.scenario.avoidance
        self.recorder: tuple[GifWriter, Any, float] | None = None    # writer, surface, last frame time
        self.message, self._message_until = "", 0.0
        self._press: tuple[int, int] | None = None
        self.view: View | None = None
        self.last: StepRecord | None = None
        self.index = 0
        self._dragged = self._scrubbing = False
        self._shots = 0
        self.restart()

    @property
    def replay(self) -> bool:
        return self.recording is not None

    @property
    def rec(self) -> Recording:
        """The recording being replayed (only called in replay mode)."""
        if self.recording is None:
            raise RuntimeError("not a replay")
        return self.recording

    @property
    def dt(self) -> float:
        return self.rec.dt if self.replay else self.sim.dt

    # --- time -----------------------------------------------------------------------------
    def restart(self) -> None:
        """Live: a fresh Simulation with the plug-ins chosen so far. Replay: back to the start."""
        self._acc = 0.0
        self.view = None
        self.layers.selected = self.layers.hovered = None
        if self.replay:
            self.index = 0
            return
        self.sim = Simulation(self.scenario, predictor=self.predictor, avoidance=self.avoidance,
                              keep_events=False)
        self.history = History(Facts.from_sim(self.sim), STYLE)
        self.last = None

    @property
    def finished(self) -> bool:
        return self.index >= len(self.rec) - 1 if self.replay else self.sim.finished

    @property
    def step_index(self) -> int:
        """The step of the frame on screen (live: the one just taken, drawn as it began)."""
        return self.current_frame().step

    def step_once(self, direction: int = 1) -> None:
        if self.replay:
            self.index = max(0, min(len(self.rec) - 1, self.index + direction))
            return
        if direction < 0:
            self.say("live run: no step back (replay a recorded run to step back)")
            return
        if self.sim.finished:
            return
        self.last = self.sim.step()
        self.history.observe(self.last)

    def advance(self, real_dt: float) -> int:
        """Whole steps for real_dt seconds at the current speed; returns how many."""
        if self.paused or self.finished:
            self._acc = 0.0
            return 0
        self._acc += real_dt * self.speed
        if self.replay:
            times, start = self.rec.times, self.index
            target = times[self.index] + self._acc + 1e-9
            while self.index < len(times) - 1 and times[self.index + 1] <= target:
                self.index += 1
            self._acc = target - 1e-9 - times[self.index]
            return self.index - start
        n = int(self._acc / self.sim.dt + 1e-9)
        if n > MAX_STEPS_PER_FRAME:             # too slow to keep up: drop time, not frames
            n, self._acc = MAX_STEPS_PER_FRAME, 0.0
        else:
            self._acc -= n * self.sim.dt
        for _ in range(n):
            self.step_once()
        return n

    def seek(self, index: int) -> None:
        self.index = max(0, min(len(self.rec) - 1, int(index)))
        self._acc = 0.0

    def jump(self, kind: str, direction: int) -> None:
        if not self.replay:
            self.say("jumping to events needs a recorded run: view OUTDIR")
            return
        target = self.rec.next_index(self.index, kind, direction)
        if target is None:
            self.say(f"no {'next' if direction > 0 else 'previous'} {kind}")
            return
        self.paused = True
        self.seek(target)
        self.say(f"{kind} at t {self.rec.times[target]:.2f} s")

    def cycle_predictor(self) -> None:
        if self.replay:
            self.say("replay: the recording fixes the predictor")
            return
        self.predictor = switched(self.sim.predictor_spec, next_name(PREDICTORS.names(), self.sim.predictor_spec.kind), PREDICTORS)
        self.sim.replace_plugins(predictor=self.predictor)
        self.say(f"predictor: {self.predictor.kind}")

    def cycle_avoidance(self) -> None:
        if self.replay:
            self.say("replay: the recording fixes the avoidance")
            return
        self.avoidance = switched(self.sim.avoidance_spec, next_name(POLICIES.names(), self.sim.avoidance_spec.kind), POLICIES)
        self.sim.replace_plugins(avoidance=self.avoidance)
        self.say(f"avoidance: {self.avoidance.kind}")

    # --- input ----------------------------------------------------------------------------
    def handle(self, ev) -> bool:
        """Apply one pygame event; False means quit."""
        if ev.type == pygame.QUIT:
            return False
        if ev.type == pygame.KEYDOWN:
            return self.key(ev)
        if ev.type == pygame.VIDEORESIZE:
            surface = pygame.display.get_surface()
            if surface is not None:
                self.screen = surface
                self.canvas = PygameCanvas(surface)
            self.view = None
        elif ev.type == pygame.MOUSEWHEEL:
            self.zoom(1.2 ** ev.y, pygame.mouse.get_pos())
        elif ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1:
            if self.replay and self.on_timeline(ev.pos):
                self._scrubbing = True
                self.scrub_to(ev.pos)
            else:
                self._press, self._dragged = ev.pos, False
        elif ev.type == pygame.MOUSEMOTION:
            if self._scrubbing:
                self.scrub_to(ev.pos)
            elif self._press is not None:
                self.drag(ev)
            else:
                self.hover_at(ev.pos)
        elif ev.type == pygame.MOUSEBUTTONUP and ev.button == 1:
            if self._scrubbing:
                self._scrubbing = False
            elif self._press is not None:
                if not self._dragged:
                    self.select_at(ev.pos)
                self._press = None
        return True

    def key(self, ev) -> bool:
        k, ch = ev.key, getattr(ev, "unicode", "")
        shift = bool(getattr(ev, "mod", 0) & pygame.KMOD_SHIFT) or ch in ("C", "W")
        if k in (pygame.K_ESCAPE, pygame.K_q):
            return False
        if k == pygame.K_SPACE:
            self.paused = not self.paused
        elif k in (pygame.K_RIGHT, pygame.K_LEFT):
            self.paused = True
            self.step_once(1 if k == pygame.K_RIGHT else -1)
        elif k in (pygame.K_PLUS, pygame.K_EQUALS, pygame.K_KP_PLUS) or ch == "+":
            self.set_speed(+1)
        elif k in (pygame.K_MINUS, pygame.K_KP_MINUS) or ch == "-":
            self.set_speed(-1)
        elif k == pygame.K_r:
            self.restart()
        elif k in (pygame.K_c, pygame.K_w):
            self.jump("contact" if k == pygame.K_c else "warning", -1 if shift else 1)
        elif k in (pygame.K_HOME, pygame.K_END) and self.replay:
            self.seek(0 if k == pygame.K_HOME else len(self.rec) - 1)
        else:
            self.toggle(k)
        return True

    def toggle(self, k: int) -> None:
        actions: dict[int, Callable[[], object]] = {pygame.K_l: lambda: setattr(self.layers, "los", not self.layers.los),
                   pygame.K_t: lambda: setattr(self.layers, "trails", not self.layers.trails),
                   pygame.K_v: lambda: setattr(self.layers, "velocity", not self.layers.velocity),
                   pygame.K_o: self.toggle_scan,
                   pygame.K_n: self.toggle_labels, pygame.K_p: self.cycle_predictor,
                   pygame.K_a: self.cycle_avoidance, pygame.K_g: self.toggle_recording,
                   pygame.K_s: self.screenshot, pygame.K_f: self.fit,
                   pygame.K_h: lambda: setattr(self, "show_help", not self.show_help)}
        if k in actions:
            actions[k]()

    def toggle_scan(self) -> None:
        """o: the selected robot's lidar scan and tracks (robot 0 if none is selected), or off."""
        if self.layers.scan is not None:
            self.layers.scan = None
            return
        if self.replay or getattr(self.sim, "perception", None) is None:
            self.say("no scan: the scenario senses ideally (sensing: {model: lidar} has one)")
            return
        facts = self.current_frame().facts
        k = self.layers.selected if self.layers.selected is not None and self.layers.selected < facts.n_robots else 0
        self.layers.scan = facts.ids[k]
        self.say(f"scan of {facts.ids[k]}")

    def toggle_labels(self) -> None:
        nr = self.current_frame().facts.n_robots
        shown = self.layers.labels if self.layers.labels is not None else nr <= AUTO_LABELS_UP_TO
        self.layers.labels = not shown

    def set_speed(self, direction: int) -> None:
        i = min(range(len(SPEEDS)), key=lambda m: abs(SPEEDS[m] - self.speed))
        self.speed = SPEEDS[max(0, min(len(SPEEDS) - 1, i + direction))]
        self.say(f"speed x{self.speed:g}")

    def zoom(self, factor: float, at) -> None:
        self._ensure_view().zoom_at(at, factor)

    def drag(self, ev) -> None:
        if self._press is None:
            return
        x0, y0 = self._press
        if not self._dragged and abs(ev.pos[0] - x0) + abs(ev.pos[1] - y0) < DRAG_PX:
            return
        view = self._ensure_view()
        if not self._dragged:
            self._dragged = True
            view.pan(ev.pos[0] - x0, ev.pos[1] - y0)
        else:
            view.pan(*ev.rel)

    def fit(self) -> None:
        self.view = None

    def select_at(self, px) -> None:
        view = self._ensure_view()
        frame = self.current_frame()
        self.layers.selected = pick(view, px, frame.pos, frame.facts.radius)

    def hover_at(self, px) -> None:
        view = self._ensure_view()
        frame = self.current_frame()
        self.layers.hovered = pick(view, px, frame.pos, frame.facts.radius)

    # --- the timeline (replay) ------------------------------------------------------------
    def timeline_rect(self) -> tuple[float, float, float, float]:
        x, y, w, h = world_rect(self.canvas, self.current_frame(), self.layers)
        bar = max(10, STYLE.font_sizes(self.canvas.size)["legend"] * 0.8)
        return (x + 12, y + h - bar - 10, w - 24, bar)

    def on_timeline(self, px) -> bool:
        x, y, w, h = self.timeline_rect()
        return x <= px[0] <= x + w and y - 4 <= px[1] <= y + h + 4

    def scrub_to(self, px) -> None:
        x, _, w, _ = self.timeline_rect()
        times = self.rec.times
        t = times[0] + (times[-1] - times[0]) * min(1.0, max(0.0, (px[0] - x) / max(w, 1)))
        self.seek(self.rec.index_at(t))

    def draw_timeline(self) -> None:
        """The whole run as a bar: warning onsets (orange ticks), contacts (red), where we are."""
        rec, c = self.rec, self.canvas
        x, y, w, h = self.timeline_rect()
        t0, t1 = float(rec.times[0]), float(max(rec.times[-1], rec.times[0] + 1e-9))

        def px(t):
            return x + (min(max(t, t0), t1) - t0) / (t1 - t0) * w
        c.polygon([(x, y), (x + w, y), (x + w, y + h), (x, y + h)], STYLE.panel)
        now = px(float(rec.times[self.index]))
        c.polygon([(x, y), (now, y), (now, y + h), (x, y + h)], (205, 205, 200))
        for t in sorted(set(round(float(v), 2) for v in rec.event_times("warning").tolist())):
            c.line((px(t), y + h * 0.5), (px(t), y + h), STYLE.ttc_color(1.5), 1)
        for t in sorted(set(round(float(v), 2) for v in rec.event_times("contact").tolist())):
            c.line((px(t), y), (px(t), y + h), STYLE.contact, 2)
        c.polygon([(x, y), (x + w, y), (x + w, y + h), (x, y + h)], STYLE.bounds, 1)
        c.circle((now, y + h / 2), h / 2 + 2, STYLE.ink)

    # --- outputs --------------------------------------------------------------------------
    def toggle_recording(self) -> None:
        from .gif import GifWriter

        if self.recorder is not None:
            writer, self.recorder = self.recorder, None
            writer[0].close()
            self.say(f"saved {writer[0].path}")
            return
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / f"{self.scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}.gif"
        size = self.screen.get_size()
        self.recorder = (GifWriter(path, size, self.fps, STYLE.palette()), new_surface(size), time.perf_counter())
        self.say("recording GIF (g stops)")

    def record(self) -> None:
        if self.recorder is None:
            return
        writer, surface, last = self.recorder
        now = time.perf_counter()
        surface.fill(STYLE.paper)
        surface.blit(self.screen, (0, 0))
        writer.add(surface, previous_ms=(now - last) * 1000 if writer.frames else None)
        self.recorder = (writer, surface, now)

    def screenshot(self, path: str | Path | None = None) -> Path:
        """Save the current picture as PNG (written under a temporary name, then renamed)."""
        if path is None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self._shots += 1
            path = self.out_dir / f"{self.scenario.name}-{time.strftime('%H%M%S')}-{self._shots}-step{self.step_index}.png"
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.part.png")
        pygame.image.save(self.screen, str(tmp))
        os.replace(tmp, path)
        if not self.headless:
            self.say(f"saved {path}")
        return path

    def say(self, text: str) -> None:
        self.message, self._message_until = text, time.monotonic() + MESSAGE_SECONDS
        if not self.headless:
            print(f"view: {text}", flush=True)

    # --- drawing and the loop -------------------------------------------------------------
    def current_frame(self):
        if self.replay:
            return self.rec.frame(self.index)
        if self.last is None:
            return self.history.state_frame(self.sim)
        return self.history.frame(self.sim, self.last, self.layers.scan)

    def _ensure_view(self) -> View:
        if self.view is None:
            self.view = fitted_view(self.canvas, self.current_frame(), self.layers)
        return self.view

    def draw(self) -> None:
        frame = self.current_frame()
        self._ensure_view()
        draw_frame(self.canvas, frame, self.view, self.layers)
        if self.replay:
            self.draw_timeline()
        if self.headless:
            return
        state = "paused" if self.paused else ("finished" if self.finished else f"x{self.speed:g}")
        mode = "replay  " if self.replay else ""
        x, y, w, _ = world_rect(self.canvas, frame, self.layers)
        size = STYLE.font_sizes(self.canvas.size)["legend"]
        self.canvas.text((x + w - 8, y + 6), f"{mode}{state}  {self.clock.get_fps():.0f} fps  h: keys",
                         STYLE.muted, size, "topright")
        if self.recorder is not None:
            self.canvas.circle((x + w - 16, y + size + 18), 6, STYLE.contact)
        if self.message and time.monotonic() < self._message_until:
            bottom = self.timeline_rect()[1] - 6 if self.replay else y + world_rect(self.canvas, frame, self.layers)[3] - 6
            self.canvas.text((x + w / 2, bottom), self.message, STYLE.ink, size, "midbottom")
        if self.show_help:
            draw_key_table(self.canvas, (REPLAY_HELP if self.replay else LIVE_HELP) + COMMON_HELP)

    def frame(self, real_dt: float | None = None) -> bool:
        """One turn of the loop; `real_dt` replaces the wall clock (tests)."""
        for ev in pygame.event.get():
            if not self.handle(ev):
                return False
        elapsed = self.clock.tick(self.fps) / 1000.0
        steps = self.advance(elapsed if real_dt is None else real_dt)
        self.draw()
        pygame.display.flip()
        if self.recorder is not None and steps:
            self.record()
        return True

    def run(self) -> None:
        try:
            while self.frame():
                pass
        finally:
            self.close()

    def run_headless(self, frames: int, screenshot: str | Path) -> Path:
        """Save the picture of step `frames`: the state after that many control steps (live),
        or the recorded step of that index (replay), so the two agree on one run.

        A live frame is drawn from the step that starts at that state (its forecast is the
        warnings on screen, as a replay shows the warnings active then), so live takes one step
        more; past the end both show the final state."""
        if self.replay:
            for _ in range(frames):
                if self.finished:
                    break
                self.step_once()
        else:
            while not self.sim.finished and self.sim.step_index <= frames:
                self.step_once()
            if self.last is None or self.last.step != frames:
                self.last = None            # the run ended first: its final state
        self.draw()
        return self.screenshot(screenshot)

    def close(self) -> None:
        if self.recorder is not None:
            self.toggle_recording()
        if not self.headless:
            pygame.display.quit()


def open_window(size, title: str):
    if not has_display():
        raise UserError(NO_DISPLAY)
    os.environ.setdefault("SDL_NO_SIGNAL_HANDLERS", "1")    # SIGINT/SIGTERM stay ours (exit 130/143)
    try:
        pygame.display.init()
        screen = pygame.display.set_mode(size, pygame.RESIZABLE)
    except pygame.error as exc:
        raise UserError(f"cannot open a window ({exc}); use run --gif or view --screenshot") from None
    pygame.display.set_caption(title)
    return screen

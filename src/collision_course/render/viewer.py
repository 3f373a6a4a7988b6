"""The viewer window: a pygame window around a live Simulation, drawn by `draw_frame`.

This is the window itself; `cli/view.py` is only the `view` subcommand that parses arguments
and opens it, and `camera.py` is the world-to-pixel transform it zooms and pans.
`Viewer.frame()` is one turn of the loop (events, simulation time, drawing), so tests can post
pygame events under SDL_VIDEODRIVER=dummy, call `frame(real_dt=...)` and check the effect.
Simulation time advances by real time x speed, in whole control steps. Its predictor and
policy keys rebuild the plug-in through `Simulation.replace_plugins`, between steps.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import UserError
from ..policies import POLICIES
from ..predictors import PREDICTORS
from ..scenario.schema import PluginSpec, Scenario
from ..sim.simulation import Simulation, StepRecord
from .camera import View, pick
from .draw import STYLE, Layers, draw_frame, draw_key_table, fitted_view, world_rect
from .pygame_canvas import PygameCanvas, new_surface, pygame
from .scene import Facts, History

if TYPE_CHECKING:             # the GIF writer is imported when recording starts
    from .gif import GifWriter

HELP = [("space", "pause / resume"), ("right", "one step"), ("+  -", "faster / slower"),
        ("r", "restart"), ("wheel", "zoom"), ("drag", "pan"), ("f", "fit the world again"),
        ("click", "select a robot"), ("l", "LOS lines on / off"), ("t", "trails on / off"),
        ("n", "labels on / off"), ("p", "next predictor"), ("a", "next avoidance"),
        ("g", "start / stop GIF"), ("s", "screenshot"), ("h", "this help"), ("q  esc", "quit")]
SPEEDS = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
MAX_STEPS_PER_FRAME = 64
DRAG_PX = 4
MESSAGE_SECONDS = 2.5


def next_name(names: list[str], current: str) -> str:
    return names[(names.index(current) + 1) % len(names)] if current in names else names[0]


def switched(spec: PluginSpec, kind: str, registry) -> PluginSpec:
    """The next plug-in, keeping options it understands (a predictor's horizon), else defaults."""
    try:
        registry.get(kind).Options.model_validate(spec.options)
        return PluginSpec(kind=kind, **spec.options)
    except Exception:
        return PluginSpec(kind=kind)


class Viewer:
    def __init__(self, scenario: Scenario, size=(900, 900), fps: int = 60, out_dir: str | Path = ".",
                 paused: bool = False):
        self.scenario, self.fps, self.out_dir = scenario, fps, Path(out_dir)
        self.screen = open_window(size, f"collision-course: {scenario.name}")
        self.canvas = PygameCanvas(self.screen)
        self.clock = pygame.time.Clock()
        self.layers = Layers()
        self.paused, self.speed, self.show_help = paused, 1.0, False
        self.predictor, self.avoidance = scenario.predictor, scenario.avoidance
        self.recorder: tuple[GifWriter, Any, float] | None = None    # writer, surface, last frame time
        self.message, self._message_until = "", 0.0
        self._press: tuple[int, int] | None = None
        self._dragged = False
        self._shots = 0
        self.restart()

    # --- simulation -----------------------------------------------------------------------
    def restart(self) -> None:
        """A fresh Simulation from the scenario, with the plug-ins chosen live so far."""
        self.sim = Simulation(self.scenario, predictor=self.predictor, avoidance=self.avoidance,
                              keep_events=False)
        self.history = History(Facts.from_sim(self.sim), STYLE)
        self.last: StepRecord | None = None
        self._acc = 0.0
        self.view: View | None = None
        self.layers.selected = None

    def step_once(self) -> None:
        if self.sim.finished:
            return
        self.last = self.sim.step()
        self.history.observe(self.last)

    def advance(self, real_dt: float) -> int:
        """Whole control steps for real_dt seconds at the current speed; returns how many."""
        if self.paused or self.sim.finished:
            self._acc = 0.0
            return 0
        self._acc += real_dt * self.speed
        n = int(self._acc / self.sim.dt + 1e-9)
        if n > MAX_STEPS_PER_FRAME:             # too slow to keep up: drop time, not frames
            n, self._acc = MAX_STEPS_PER_FRAME, 0.0
        else:
            self._acc -= n * self.sim.dt
        for _ in range(n):
            self.step_once()
        return n

    def cycle_predictor(self) -> None:
        self.predictor = switched(self.sim.predictor_spec, next_name(PREDICTORS.names(), self.sim.predictor_spec.kind), PREDICTORS)
        self.sim.replace_plugins(predictor=self.predictor)
        self.say(f"predictor: {self.predictor.kind}")

    def cycle_avoidance(self) -> None:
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
            self.screen = pygame.display.get_surface()
            self.canvas = PygameCanvas(self.screen)
            self.view = None
        elif ev.type == pygame.MOUSEWHEEL:
            self.zoom(1.2 ** ev.y, pygame.mouse.get_pos())
        elif ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1:
            self._press, self._dragged = ev.pos, False
        elif ev.type == pygame.MOUSEMOTION and self._press is not None:
            self.drag(ev)
        elif ev.type == pygame.MOUSEBUTTONUP and ev.button == 1 and self._press is not None:
            if not self._dragged:
                self.select_at(ev.pos)
            self._press = None
        return True

    def key(self, ev) -> bool:
        k, ch = ev.key, getattr(ev, "unicode", "")
        if k in (pygame.K_ESCAPE, pygame.K_q):
            return False
        if k == pygame.K_SPACE:
            self.paused = not self.paused
        elif k == pygame.K_RIGHT:
            self.paused = True
            self.step_once()
        elif k in (pygame.K_PLUS, pygame.K_EQUALS, pygame.K_KP_PLUS) or ch == "+":
            self.set_speed(+1)
        elif k in (pygame.K_MINUS, pygame.K_KP_MINUS) or ch == "-":
            self.set_speed(-1)
        elif k == pygame.K_r:
            self.restart()
        else:
            self.toggle(k)
        return True

    def toggle(self, k: int) -> None:
        actions = {pygame.K_l: lambda: setattr(self.layers, "los", not self.layers.los),
                   pygame.K_t: lambda: setattr(self.layers, "trails", not self.layers.trails),
                   pygame.K_n: self.toggle_labels, pygame.K_p: self.cycle_predictor,
                   pygame.K_a: self.cycle_avoidance, pygame.K_g: self.toggle_recording,
                   pygame.K_s: self.screenshot, pygame.K_f: self.fit,
                   pygame.K_h: lambda: setattr(self, "show_help", not self.show_help)}
        if k in actions:
            actions[k]()

    def toggle_labels(self) -> None:
        shown = self.layers.labels if self.layers.labels is not None else self.sim.nr <= 40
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

    def screenshot(self) -> Path:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._shots += 1
        path = self.out_dir / f"{self.scenario.name}-{time.strftime('%H%M%S')}-{self._shots}-step{self.sim.step_index}.png"
        pygame.image.save(self.screen, str(path))
        self.say(f"saved {path}")
        return path

    def say(self, text: str) -> None:
        self.message, self._message_until = text, time.monotonic() + MESSAGE_SECONDS
        print(f"view: {text}", flush=True)

    # --- drawing and the loop -------------------------------------------------------------
    def current_frame(self):
        if self.last is None:
            return self.history.state_frame(self.sim)
        return self.history.frame(self.sim, self.last)

    def view_rect_bottom(self) -> float:
        x, y, rw, rh = world_rect(self.canvas, self.current_frame(), self.layers)
        return y + rh

    def _ensure_view(self) -> View:
        if self.view is None:
            self.view = fitted_view(self.canvas, self.current_frame(), self.layers)
        return self.view

    def draw(self) -> None:
        frame = self.current_frame()
        self._ensure_view()
        draw_frame(self.canvas, frame, self.view, self.layers)
        state = "paused" if self.paused else ("finished" if self.sim.finished else f"x{self.speed:g}")
        fps = self.clock.get_fps()
        w, h = self.canvas.size
        size = STYLE.font_sizes(self.canvas.size)["legend"]
        y = STYLE.font_sizes(self.canvas.size)["hud"] * 2 + 18
        self.canvas.text((w - 8, y), f"{state}  {fps:.0f} fps  h: keys", STYLE.muted, size, "topright")
        if self.recorder is not None:
            self.canvas.circle((w - 16, y + size + 12), 6, STYLE.contact)
        if self.message and time.monotonic() < self._message_until:
            self.canvas.text((w / 2, self.view_rect_bottom() - 6), self.message, STYLE.ink, size, "midbottom")
        if self.show_help:
            draw_key_table(self.canvas, HELP)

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

    def close(self) -> None:
        if self.recorder is not None:
            self.toggle_recording()
        pygame.display.quit()


def open_window(size, title: str):
    try:
        pygame.display.init()
        screen = pygame.display.set_mode(size, pygame.RESIZABLE)
    except pygame.error as exc:
        raise UserError(f"cannot open a window ({exc}); without a display use "
                        f"`collision-course run SCENARIO --gif out.gif`") from None
    pygame.display.set_caption(title)
    return screen

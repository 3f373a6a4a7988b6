"""The physical world: the only module that imports pymunk.

Every robot and obstacle is a dynamic circle. It is driven by a velocity servo (a kinematic
control body joined by a PivotJoint whose force is capped, the pymunk top-down idiom), so in
`physical` mode contacts, whose force is not capped, really push bodies apart instead of
being overwritten by the next velocity command. In `ghost` mode a begin handler marks each
body-body contact as not processed: the shapes pass through each other, the contact is still
reported, and the walls stay solid.

A robot with a drive (sim/kinematics.py) carries its heading as the body's angle, written in
bulk with each step's velocities; an omni robot's body keeps angle 0 (it has no front), so
scenes without drives write exactly what they always did.

Contacts are ground truth: the begin and separate callbacks of Chipmunk itself, stamped with
the end of the substep in which the shapes first (or no longer) overlap. Chipmunk has no
continuous collision detection, so the substep count is chosen so that no body moves more than
a quarter of the smallest radius per substep.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb

from ..scenario.schema import Scenario, auto_substeps

WALL = -1
DRIVE_ACCEL = 100.0   # m/s^2 the velocity servo may apply; contacts are not capped


@dataclass(frozen=True)
class Contact:
    """One begin (`end=False`) or separate (`end=True`) of a body pair, a wall being WALL."""

    t: float
    a: int
    b: int
    end: bool
    point: tuple[float, float]
    wall: str | None = None


def substeps_for(scenario: Scenario) -> int:
    """The physics substeps per control step: the scenario's rule (schema.auto_substeps), which
    validation has already held to MAX_SUBSTEPS."""
    return auto_substeps(scenario)


class World:
    """Bodies in scenario order: robots first, then obstacles (index k is body k)."""

    def __init__(self, scenario: Scenario, initial_velocity: np.ndarray | None = None,
                 heading: np.ndarray | None = None):
        self.scenario = scenario
        bodies = scenario.bodies()
        self.n = len(bodies)
        self.ids = [b.id for b in bodies]
        self.radius = np.array([b.radius for b in bodies], dtype=float)
        self.substeps = substeps_for(scenario)
        self.dt_sub = scenario.world.dt / self.substeps
        self.ghost = scenario.world.contact == "ghost"
        self.space = pymunk.Space()
        self.space.iterations = 10
        self.space.collision_slop = min(0.01, 0.05 * float(self.radius.min()))
        self._use_spatial_hash()
        self._index: dict[pymunk.Shape, int] = {}
        self._wall_name: dict[pymunk.Shape, str] = {}
        v0 = np.zeros((self.n, 2)) if initial_velocity is None else np.asarray(initial_velocity, float)
        self._dyn, self._ctrl = self._add_bodies(bodies, v0)
        self._add_walls()
        self._pending: list[Contact] = []
        self._t_sub = 0.0
        self._deferred: BaseException | None = None
        self.space.on_collision(None, None, begin=self._callback(self._begin),
                                separate=self._callback(self._separate))
        self._buf = pb.Buffer()
        self._wbuf = pb.Buffer()
        self._snap: np.ndarray | None = None
        self._layout_order()
        # the angle of every record (robots' bodies first), written with the velocities once
        # some robot has a heading to carry
        self._angle = np.zeros(self._n_records)
        if heading is not None:
            self._set_angles(heading)

    # --- building -------------------------------------------------------------------------
    def _use_spatial_hash(self) -> None:
        """Crowds of similar circles: the case Chipmunk's spatial hash is made for (faster than
        its default tree there, docs/performance.md); small worlds keep the tree."""
        if self.n < 64:
            return
        xmin, ymin, xmax, ymax = self.scenario.world.bounds
        spacing = math.sqrt((xmax - xmin) * (ymax - ymin) / self.n)
        cell = max(2.0 * float(self.radius.mean()), spacing)
        self.space.use_spatial_hash(cell, 2 * self.n)

    def _add_bodies(self, bodies, v0):
        dyn, ctrl = [], []
        for k, spec in enumerate(bodies):
            mass = math.pi * spec.radius ** 2          # unit areal density: big obstacles shove
            body = pymunk.Body(mass, math.inf)         # no spin: heading is a control state
            body.position = tuple(spec.position)
            body.velocity = tuple(v0[k])
            shape = pymunk.Circle(body, spec.radius)
            shape.friction = 0.0
            shape.elasticity = 0.0
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            control.velocity = tuple(v0[k])
            servo = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
            servo.max_bias = 0.0                       # track velocity only, never position
            servo.max_force = mass * DRIVE_ACCEL
            self.space.add(body, shape, control, servo)
            self._index[shape] = k
            dyn.append(body)
            ctrl.append(control)
        return dyn, ctrl

    def _add_walls(self) -> None:
        xmin, ymin, xmax, ymax = self.scenario.world.bounds
        corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
        static = self.space.static_body
        for k in range(4 if self.scenario.world.boundary == "walls" else 0):
            seg = pymunk.Segment(static, corners[k], corners[(k + 1) % 4], 0.0)
            self._add_static(seg, "bounds")
        for k, wall in enumerate(self.scenario.walls):
            name = wall.id or f"walls[{k}]"
            pts = [(float(p[0]), float(p[1])) for p in wall.points]
            shape: pymunk.Shape
            if wall.kind == "segment":
                shape = pymunk.Segment(static, pts[0], pts[1], wall.thickness / 2)
            else:
                shape = pymunk.Poly(static, pts, radius=wall.thickness / 2)
            self._add_static(shape, name)

    def _add_static(self, shape: pymunk.Shape, name: str) -> None:
        shape.friction = 0.0
        shape.elasticity = 0.0
        self.space.add(shape)
        self._wall_name[shape] = name

    def _layout_order(self) -> None:
        """Where each body's record sits in pymunk.batch's buffers (Chipmunk's own order)."""
        self._buf.clear()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, self._buf)
        order = np.frombuffer(self._buf.int_buf(), dtype=np.int64)
        slot = {int(b): s for s, b in enumerate(order)}
        self._n_records = len(order)
        self._dyn_slot = np.array([slot[b.id] for b in self._dyn], dtype=np.int64)
        self._ctrl_slot = np.array([slot[b.id] for b in self._ctrl], dtype=np.int64)

    # --- state ----------------------------------------------------------------------------
    def _records(self, fields) -> np.ndarray:
        self._buf.clear()
        pb.get_space_bodies(self.space, fields, self._buf)
        return np.frombuffer(self._buf.float_buf()).reshape(self._n_records, -1)

    def _snapshot(self) -> np.ndarray:
        """Every record's position and velocity, read once per physics state.

        Only `step` changes the space, so one bulk read serves the end-of-step goal check, the
        next step's observation and its velocity command (one read a step instead of three).
        """
        if self._snap is None:
            self._snap = self._records(pb.BodyFields.POSITION | pb.BodyFields.VELOCITY).copy()
        return self._snap

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities (N, 2) of all bodies, read in bulk (fresh arrays)."""
        rec = self._snapshot()[self._dyn_slot]
        return rec[:, 0:2].copy(), rec[:, 2:4].copy()

    def _command(self, velocity: np.ndarray, heading: np.ndarray | None = None) -> None:
        """Set the servo targets (and, given `heading` (n_robots,), the robots' body angles);
        every other body keeps the velocity it has."""
        rec = self._snapshot()[:, 2:4].copy()
        rec[self._ctrl_slot] = velocity
        if heading is None:
            self._wbuf.set_float_buf(rec.tobytes())   # a write-only buffer: pymunk cannot append
            pb.set_space_bodies(self.space, pb.BodyFields.VELOCITY, self._wbuf)
            return
        self._angle[self._dyn_slot[: len(heading)]] = heading
        both = np.column_stack((self._angle, rec))     # pymunk's record order: angle, velocity
        self._wbuf.set_float_buf(both.tobytes())
        pb.set_space_bodies(self.space, pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY, self._wbuf)

    def _set_angles(self, heading: np.ndarray) -> None:
        self._angle[self._dyn_slot[: len(heading)]] = heading
        self._wbuf.set_float_buf(np.ascontiguousarray(self._angle).tobytes())
        pb.set_space_bodies(self.space, pb.BodyFields.ANGLE, self._wbuf)

    def angles(self) -> np.ndarray:
        """The body angles (N,) in scenario order, read in bulk: a driven robot's heading."""
        self._buf.clear()
        pb.get_space_bodies(self.space, pb.BodyFields.ANGLE, self._buf)
        return np.frombuffer(self._buf.float_buf()).copy()[self._dyn_slot]

    def fork(self, pos: np.ndarray, vel: np.ndarray) -> World:
        """A fresh world with this one's bodies, walls and settings, at the state given.

        For look-ahead (the `rollout` predictor): bodies start at `pos` moving at `vel`, which
        is also their servo target. A fresh space has no contact history, so its begin callbacks
        are exactly the contacts of the look-ahead; a reused space would remember arbiters.
        Overlapping starts are allowed here (sensing noise, bodies in contact).
        """
        bodies = self.scenario.bodies()
        moved = [b.model_copy(update={"position": (float(p[0]), float(p[1]))}) for b, p in zip(bodies, pos)]
        nr = len(self.scenario.robots)
        shadow = self.scenario.model_copy(update={"robots": moved[:nr], "obstacles": moved[nr:]})
        return World(shadow, np.asarray(vel, dtype=float))

    def commands(self) -> np.ndarray:
        """The servo targets (N, 2) now: the velocities last commanded, whatever pushed the bodies."""
        return self._snapshot()[self._ctrl_slot][:, 2:4].copy()

    # --- stepping -------------------------------------------------------------------------
    def step(self, velocity: np.ndarray, t0: float, heading: np.ndarray | None = None) -> list[Contact]:
        """Advance one control period under `velocity` (N, 2), the robots facing `heading`
        (rad, n_robots; None: angles as they are); return its contacts in order."""
        self._command(np.asarray(velocity, dtype=float), heading)
        self._pending = []
        self._snap = None
        for k in range(self.substeps):
            self._t_sub = t0 + (k + 1) * self.dt_sub
            self.space.step(self.dt_sub)
            if self._deferred is not None:
                exc, self._deferred = self._deferred, None
                raise exc
        return self._pending

    def _callback(self, record):
        """Wrap a contact callback so that an exception raised inside it (a signal handler's
        Interrupted, say) is re-raised after the substep: cffi would print and swallow it."""
        def callback(arbiter, space, data):
            try:
                record(arbiter)
            except BaseException as exc:  # noqa: BLE001 - re-raised by step()
                self._deferred = exc
        return callback

    def _pair(self, arbiter: pymunk.Arbiter) -> tuple[int, int, str | None]:
        sa, sb = arbiter.shapes
        ia, ib = self._index.get(sa, WALL), self._index.get(sb, WALL)
        wall = self._wall_name.get(sa) or self._wall_name.get(sb)
        if ia == WALL:
            ia, ib = ib, ia
        elif ib != WALL and ib < ia:
            ia, ib = ib, ia
        return ia, ib, wall

    def _begin(self, arbiter: pymunk.Arbiter) -> None:
        a, b, wall = self._pair(arbiter)
        if self.ghost and b != WALL:
            arbiter.process_collision = False
        pts = arbiter.contact_point_set.points
        if pts:
            p = (pts[0].point_a + pts[0].point_b) / 2
            point = (float(p.x), float(p.y))
        else:
            q = self._dyn[a].position
            point = (float(q.x), float(q.y))
        self._pending.append(Contact(self._t_sub, a, b, False, point, wall))

    def _separate(self, arbiter: pymunk.Arbiter) -> None:
        a, b, wall = self._pair(arbiter)
        q = self._dyn[a].position
        self._pending.append(Contact(self._t_sub, a, b, True, (float(q.x), float(q.y)), wall))

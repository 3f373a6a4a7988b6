"""Scenario generators: `generate: {kind: ..., options}` expands into `robots` before validation.

A generator is one class in GENERATORS with a pydantic `Options` (unknown keys are errors,
reported as `generate.<key>`) and a `layout(options, rng, bounds)` that returns start
positions, headings, speeds and goals as arrays. The shared part here draws from a generator
stream of the scenario's seed (so the same file and seed give the same robots, and a new
seed gives new ones), and refuses, with the option to change, any layout in which two bodies
would overlap at start or a body or goal would not fit inside the bounds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial import cKDTree

from ..errors import ScenarioError
from ..registry import GENERATORS, Plugin, UnknownName
from .loader import add_expander, line_of, validate_model
from .schema import World

STREAM = 0x67656E          # "gen": keeps generator draws apart from the simulation's noise draws
MAX_COUNT = 20_000
TRIES = 2_000              # consecutive failed draws before `random` gives up

Len = Annotated[float, Field(strict=False, allow_inf_nan=False, gt=0, le=1e6)]
NonNeg = Annotated[float, Field(strict=False, allow_inf_nan=False, ge=0, le=1e6)]
Count = Annotated[int, Field(strict=True, ge=1, le=MAX_COUNT)]
Vec2 = tuple[Annotated[float, Field(allow_inf_nan=False)], Annotated[float, Field(allow_inf_nan=False)]]


class Common(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    robot_radius: Len = Field(0.2, description="radius of every generated robot, m")
    priority: Literal["equal", "index", "random", "levels"] = Field(
        "equal", description="equal: all 0; index: robot k gets k; random: a seeded permutation; "
                             "levels: robot k gets 1 + k mod `levels` (1, 2, 3, 1, 2, 3, ...)")
    levels: Annotated[int, Field(strict=True, ge=1, le=1000)] = Field(
        3, description="how many priority levels `priority: levels` cycles through")
    clearance: NonNeg = Field(0.05, description="least free gap between bodies at start, m")
    id_prefix: Annotated[str, Field(min_length=1, max_length=50)] = "r"
    max_accel: Optional[Len] = Field(None, description="every robot's speed-change limit, m/s^2 (default none)")


class Cruise(Common):
    speed: Annotated[float, Field(strict=False, allow_inf_nan=False, ge=0, le=1e5)] = 1.0
    speed_jitter: NonNeg = Field(0.0, description="speeds drawn from speed +/- this, m/s")


@dataclass
class Layout:
    pos: np.ndarray            # (N, 2)
    heading: np.ndarray        # (N,) degrees
    speed: np.ndarray          # (N,)
    goal: Optional[np.ndarray]  # (N, 2) or None
    walls: tuple = ()          # wall documents the generator adds (`walls:` entries)
    obstacles: tuple = ()      # obstacle documents the generator adds (`obstacles:` entries)


def _centre(bounds, centre) -> np.ndarray:
    xmin, ymin, xmax, ymax = bounds
    return np.array(centre if centre is not None else ((xmin + xmax) / 2, (ymin + ymax) / 2), float)


def _speeds(o: Cruise, rng, n: int) -> np.ndarray:
    return np.maximum(o.speed + rng.uniform(-o.speed_jitter, o.speed_jitter, n), 0.0)


def _unit(deg: np.ndarray) -> np.ndarray:
    rad = np.radians(deg)
    return np.column_stack((np.cos(rad), np.sin(rad)))


class Generator(Plugin, registry=GENERATORS):
    """Base of every generator: `class Mine(Generator, name="mine")` registers it as `mine`.

    A generator has an `Options` model and a `layout(options, rng, bounds) -> Layout`.
    """

    Options: ClassVar[type[BaseModel]]


# --- the generators ----------------------------------------------------------------------
class CircleSwapOptions(Cruise):
    count: Count = Field(description="robots on the circle")
    radius: Len = Field(description="circle radius, m")
    center: Optional[Vec2] = None
    jitter: NonNeg = Field(0.0, description="random displacement of each start, m")
    random_phase: bool = Field(False, description="turn the whole ring by a seeded random angle: "
                               "each seed is a new layout, and with no jitter still perfectly symmetric")


class CircleSwap(Generator, name="circle_swap"):
    """Robots evenly on a circle, each heading for the antipodal point: all meet in the middle."""

    Options = CircleSwapOptions
    crowding_field, bounds_field = "count", "radius"

    @staticmethod
    def layout(o: CircleSwapOptions, rng, bounds) -> Layout:
        c = _centre(bounds, o.center)
        ang = 360.0 * np.arange(o.count) / o.count
        if o.random_phase:
            ang = ang + rng.uniform(0.0, 360.0 / o.count)
        pos = c + o.radius * _unit(ang) + rng.uniform(-o.jitter, o.jitter, (o.count, 2))
        goal = 2 * c - pos
        to_goal = goal - pos
        return Layout(pos, np.degrees(np.arctan2(to_goal[:, 1], to_goal[:, 0])), _speeds(o, rng, o.count), goal)


class CrossingOptions(Cruise):
    streams: Literal[2, 3, 4] = Field(2, description="2: two streams crossing; 3: headings 0, "
                                      "angle and 2 x angle (angle 120: three-way); 4: the first two also reversed")
    per_stream: Count = 5
    angle: Annotated[float, Field(gt=0, lt=180, allow_inf_nan=False)] = Field(
        90.0, description="angle between the first two streams, deg")
    spacing: Len = Field(1.0, description="distance between robots of a stream, m")
    distance: Len = Field(3.0, description="from the crossing point to each stream's leader, m")
    lane_offset: NonNeg = Field(0.0, description="each stream shifted this far to its right, m")
    jitter: NonNeg = Field(0.0, description="random along-track displacement, m")
    center: Optional[Vec2] = None


class Crossing(Generator, name="crossing"):
    """Streams in single file through one crossing point; each robot's goal mirrors its start."""

    Options = CrossingOptions
    crowding_field, bounds_field = "spacing", "distance"

    @staticmethod
    def layout(o: CrossingOptions, rng, bounds) -> Layout:
        extra = {2: [], 3: [2 * o.angle], 4: [180.0, 180.0 + o.angle]}[o.streams]
        dirs = np.array([0.0, o.angle] + extra)
        heading = np.repeat(dirs, o.per_stream)
        u = _unit(heading)
        right = np.column_stack((u[:, 1], -u[:, 0]))
        n = len(heading)
        along = o.distance + o.spacing * np.tile(np.arange(o.per_stream), len(dirs))
        along = along + rng.uniform(-o.jitter, o.jitter, n)
        c = _centre(bounds, o.center) + o.lane_offset * right
        return Layout(c - along[:, None] * u, heading, _speeds(o, rng, n), c + along[:, None] * u)


class RandomOptions(Common):
    count: Count = Field(description="robots")
    speed_range: tuple[NonNeg, NonNeg] = Field((0.5, 1.5), description="speeds uniform in [lo, hi], m/s")
    goals: bool = Field(True, description="random goals; false: keep the random heading")
    margin: NonNeg = Field(0.0, description="keep starts and goals this far off the bounds, m")
    spread_goals: bool = Field(False, description="draw goals as starts are drawn (no two within 2 x "
                               "radius + clearance): otherwise two goals may overlap, and one robot can "
                               "never reach its goal while the other is parked on it")


class RandomCrowd(Generator, name="random"):
    """Uniform random starts (rejection-sampled, never overlapping), headings, speeds, goals."""

    Options = RandomOptions
    crowding_field, bounds_field = "count", "margin"

    @staticmethod
    def layout(o: RandomOptions, rng, bounds, avoid=None) -> Layout:
        lo_s, hi_s = sorted(o.speed_range)
        xmin, ymin, xmax, ymax = bounds
        inset = o.robot_radius + o.margin + 1e-6      # 1e-6: survives rounding to 6 decimals
        lo, hi = np.array([xmin + inset, ymin + inset]), np.array([xmax - inset, ymax - inset])
        if np.any(hi < lo):
            raise _Misfit("bounds_field", f"a robot of radius {o.robot_radius:g} with margin "
                                          f"{o.margin:g} m does not fit inside the bounds")
        pos = _scatter(rng, o.count, lo, hi, o.robot_radius, o.clearance, avoid)
        heading = rng.uniform(0.0, 360.0, o.count)
        speed = rng.uniform(lo_s, hi_s, o.count)
        goal: np.ndarray | None = None
        if o.goals and o.spread_goals:
            goal = _scatter(rng, o.count, lo, hi, o.robot_radius, o.clearance, avoid)
        elif o.goals:
            goal = rng.uniform(lo, hi, (o.count, 2))
        return Layout(pos, heading, speed, goal)


class CorridorOptions(Cruise):
    per_side: Count = Field(6, description="robots in each of the two opposing flows")
    lanes: Annotated[int, Field(strict=True, ge=1, le=1000)] = Field(2, description="rows per flow")
    spacing: Len = Field(1.0, description="along-corridor distance between robots of a lane, m")
    margin: NonNeg = Field(0.5, description="free space between the flows' ends and the end walls, m")
    offset_lanes: bool = Field(False, description="shift one flow's lanes by half a lane (no head-on)")
    jitter: NonNeg = Field(0.0, description="random displacement of each start, m")
    side_walls: bool = Field(False, description="add the corridor's two sides (the bounds' y) as "
                             "walls, so policies plan against them (the bounds alone are not planned against)")


class Corridor(Generator, name="corridor"):
    """Two opposing flows along x between the bounds (the corridor's walls); goals mirror starts."""

    Options = CorridorOptions
    crowding_field, bounds_field = "spacing", "lanes"

    @staticmethod
    def layout(o: CorridorOptions, rng, bounds) -> Layout:
        xmin, ymin, xmax, ymax = bounds
        k = np.arange(o.per_side)
        lane, slot = k % o.lanes, k // o.lanes
        width = (ymax - ymin) / o.lanes
        y = ymin + width * (lane + 0.5)
        x = xmin + o.margin + o.robot_radius + o.spacing * slot
        y2 = y + (width / 2 if o.offset_lanes else 0.0)
        y2 = np.where(y2 > ymax - o.robot_radius, y2 - width, y2)
        pos = np.vstack([np.column_stack((x, y)), np.column_stack((xmin + xmax - x, y2))])
        pos = pos + rng.uniform(-o.jitter, o.jitter, pos.shape)
        goal = np.column_stack((xmin + xmax - pos[:, 0], pos[:, 1]))
        heading = np.repeat([0.0, 180.0], o.per_side)
        walls = tuple({"id": f"{side}_wall", "kind": "segment", "points": [[xmin, y], [xmax, y]]}
                      for side, y in (("south", ymin), ("north", ymax))) if o.side_walls else ()
        return Layout(pos, heading, _speeds(o, rng, 2 * o.per_side), goal, walls)


class IntersectionOptions(Cruise):
    per_arm: Count = Field(3, description="robots entering from each of the four arms")
    width: Len = Field(4.0, description="width of each street, m")
    spacing: Len = Field(1.4, description="distance between robots of an arm, m")
    distance: Len = Field(6.0, description="from the centre to each arm's first robot, m")
    carts: Annotated[int, Field(strict=True, ge=0, le=1000)] = Field(
        2, description="non-cooperative carts (obstacles: they never give way) crossing the junction")
    cart_speed: Annotated[float, Field(strict=False, allow_inf_nan=False, ge=0, le=1e5)] = Field(
        0.8, description="carts' speed, m/s (faster than every robot makes the case infeasible)")
    cart_radius: Len = Field(0.4, description="carts' radius, m")
    jitter: NonNeg = Field(0.0, description="random along-track displacement of each robot, m")


class Intersection(Generator, name="intersection"):
    """Two streets crossing between four square blocks (convex polygon walls); a flow of robots
    keeps to the right from each arm to the opposite one, and carts (obstacles, which never
    yield) drive down the middle of the streets, timed to cross the junction with the flows.
    A cart bounces off the arena bounds like any body: keep the duration short of its return."""

    Options = IntersectionOptions
    crowding_field, bounds_field = "spacing", "distance"

    @staticmethod
    def layout(o: IntersectionOptions, rng, bounds) -> Layout:
        c = _centre(bounds, None)
        xmin, ymin, xmax, ymax = bounds
        reach = min(xmax - c[0], c[0] - xmin, ymax - c[1], c[1] - ymin)
        dirs = np.repeat([0.0, 90.0, 180.0, 270.0], o.per_arm)
        u = _unit(dirs)
        right = np.column_stack((u[:, 1], -u[:, 0]))
        lane = o.width / 4
        along = o.distance + o.spacing * np.tile(np.arange(o.per_arm), 4)
        along = along + rng.uniform(-o.jitter, o.jitter, len(along))
        start = c - along[:, None] * u + lane * right
        goal = c + along[:, None] * u + lane * right       # mirrors the start, as in `crossing`
        half, far = o.width / 2, reach + 1.0
        walls = tuple({"id": f"block_{name}", "kind": "polygon",
                       "points": [[c[0] + sx * half, c[1] + sy * half], [c[0] + sx * far, c[1] + sy * half],
                                  [c[0] + sx * far, c[1] + sy * far], [c[0] + sx * half, c[1] + sy * far]]}
                      for name, sx, sy in (("ne", 1, 1), ("nw", -1, 1), ("sw", -1, -1), ("se", 1, -1)))
        carts = []
        for k in range(o.carts):
            d = 90.0 * (k % 4)
            uc = _unit(np.array([d]))[0]
            # the cart keeps to the middle of its street and reaches the centre while the flows
            # cross there: the first with the leaders, each next one 2.5 s later (so carts do
            # not meet each other), the seed shifting each by up to a second
            t_meet = o.distance / max(o.speed, 1e-9) + 2.5 * k + rng.uniform(-1.0, 1.0)
            back = min(max(o.cart_speed, 1e-9) * t_meet, reach - o.cart_radius - 0.1)
            p = c - back * uc
            carts.append({"id": f"cart{k + 1}", "position": _pt(np.round(p, 6)), "heading": float(d),
                          "speed": float(o.cart_speed), "radius": float(o.cart_radius)})
        return Layout(start, dirs, _speeds(o, rng, len(dirs)), goal, walls, tuple(carts))


class BlindCornerOptions(Cruise):
    per_arm: Count = Field(1, description="robots entering from each of the two arms")
    width: Len = Field(2.0, description="width of each corridor, m")
    spacing: Len = Field(1.5, description="distance between robots of an arm, m")
    distance: Len = Field(6.0, description="from the junction's centre to each arm's first robot, m")
    stagger: Annotated[float, Field(strict=False, allow_inf_nan=False, ge=-1e3, le=1e3)] = Field(
        0.0, description="the north-bound arm starts this much farther back, m (0: both leaders "
                         "reach the centre together)")
    thickness: NonNeg = Field(0.1, description="walls' thickness, m")


class BlindCorner(Generator, name="blind_corner"):
    """Two corridors meeting at a right angle: one flow drives east, one north, through the
    junction. The inside corner between the two arms is a solid block (a convex polygon), so
    neither flow can see the other until both are near the junction; each corridor's outer
    side is a wall. The case a lidar cannot see round and an ideal sensor sees through."""

    Options = BlindCornerOptions
    crowding_field, bounds_field = "spacing", "distance"

    @staticmethod
    def layout(o: BlindCornerOptions, rng, bounds) -> Layout:
        c = _centre(bounds, None)
        xmin, ymin, xmax, ymax = bounds
        h = o.width / 2
        k = np.arange(o.per_arm)
        along_e = o.distance + o.spacing * k
        along_n = o.distance + o.stagger + o.spacing * k
        east = np.column_stack((c[0] - along_e, np.full(o.per_arm, c[1])))
        north = np.column_stack((np.full(o.per_arm, c[0]), c[1] - along_n))
        pos = np.vstack([east, north])
        # goals beyond the junction, in file as the robots started (the leader farthest)
        far_x = xmax - o.robot_radius - 0.1 - o.spacing * k
        far_y = ymax - o.robot_radius - 0.1 - o.spacing * k
        goal = np.vstack([np.column_stack((far_x, east[:, 1])), np.column_stack((north[:, 0], far_y))])
        heading = np.repeat([0.0, 90.0], o.per_arm)
        block = [[xmin, ymin], [c[0] - h, ymin], [c[0] - h, c[1] - h], [xmin, c[1] - h]]
        walls = ({"id": "inside_corner", "kind": "polygon", "points": block},
                 {"id": "west_arm_north", "kind": "segment", "thickness": o.thickness,
                  "points": [[xmin, c[1] + h], [c[0] - h, c[1] + h]]},
                 {"id": "south_arm_east", "kind": "segment", "thickness": o.thickness,
                  "points": [[c[0] + h, ymin], [c[0] + h, c[1] - h]]})
        return Layout(pos, heading, _speeds(o, rng, len(pos)), goal, walls)


class ParkedOptions(Cruise):
    distance: Len = Field(6.0, description="from the walker's start to the parked robot, along its path, m")
    parked_radius: Len = Field(0.5, description="radius of the parked robot, m")
    parked_offset: Len = Field(1.2, description="from the walker's path to the parked robot's centre, m")
    emerge: Len = Field(0.1, description="free gap between the parked robot and the emerging one at start, m")


class Parked(Generator, name="parked"):
    """A robot emerging from behind a parked robot: `r0` drives east; a parked robot (an
    obstacle of speed 0) stands beside its path; `r1` starts right behind it on r0's line of
    sight, hidden, and drives north across r0's path at the speed that brings both to the
    crossing point together if neither gives way."""

    Options = ParkedOptions
    crowding_field, bounds_field = "emerge", "distance"

    @staticmethod
    def layout(o: ParkedOptions, rng, bounds) -> Layout:
        c = _centre(bounds, None)
        xmin, ymin, xmax, ymax = bounds
        walker = c - np.array([o.distance, 0.0])
        parked = c - np.array([0.0, o.parked_offset])
        sight = (parked - walker) / np.hypot(*(parked - walker))
        emerger = parked + sight * (o.parked_radius + o.emerge + o.robot_radius)
        meet = np.array([emerger[0], walker[1]])
        speed = _speeds(o, rng, 1)[0]
        speeds = np.array([speed, speed * (meet[1] - emerger[1]) / (meet[0] - walker[0])])
        pos = np.vstack([walker, emerger])
        goal = np.array([[xmax - o.robot_radius - 0.1, walker[1]], [emerger[0], ymax - o.robot_radius - 0.1]])
        car = {"id": "parked", "position": _pt(np.round(parked, 6)), "heading": 90.0, "speed": 0.0,
               "radius": float(o.parked_radius)}
        return Layout(pos, np.array([0.0, 90.0]), speeds, goal, (), (car,))


# --- shared checks and the expander -----------------------------------------------------
class _Misfit(Exception):
    """A layout that breaks a rule; `which` names the generator's field to blame."""

    def __init__(self, which: str, message: str):
        self.which, self.message = which, message
        super().__init__(message)


def _scatter(rng, n, lo, hi, r, gap, avoid) -> np.ndarray:
    """Place n circles of radius r uniformly in [lo, hi], none within `gap` of another body.

    A grid of cells the size of the exclusion distance holds the placed centres, so each draw
    checks a 3 x 3 neighbourhood instead of every placed robot.
    """
    need, cell = 2 * r + gap, max(2 * r + gap, 1e-9)
    grid: dict[tuple[int, int], list[int]] = {}
    out = np.empty((n, 2))
    for k in range(n):
        for _ in range(TRIES):
            p = rng.uniform(lo, hi)
            if _free(p, out, grid, cell, need) and _clear_of(p, r, gap, avoid):
                break
        else:
            raise _Misfit("crowding_field", f"placed only {k} of {n} robots without overlap after "
                                            f"{TRIES} tries for the next one: the bounds are too crowded")
        out[k] = p
        grid.setdefault((int(p[0] // cell), int(p[1] // cell)), []).append(k)
    return out


def _free(p, placed, grid, cell, need) -> bool:
    cx, cy = int(p[0] // cell), int(p[1] // cell)
    near = [m for dx in (-1, 0, 1) for dy in (-1, 0, 1) for m in grid.get((cx + dx, cy + dy), ())]
    return not near or bool(np.min(np.hypot(*(placed[near] - p).T)) >= need)


def _clear_of(p, r, gap, avoid) -> bool:
    if avoid is None or not len(avoid[0]):
        return True
    pos, rad = avoid
    return bool(np.all(np.hypot(*(pos - p).T) >= rad + r + gap))


def _check(lay: Layout, o: Common, bounds) -> None:
    xmin, ymin, xmax, ymax = bounds
    r = o.robot_radius
    for name, pts in (("start", lay.pos), ("goal", lay.goal)):
        if pts is None:
            continue
        out = (pts[:, 0] < xmin + r) | (pts[:, 0] > xmax - r) | (pts[:, 1] < ymin + r) | (pts[:, 1] > ymax - r)
        if out.any():
            k = int(np.flatnonzero(out)[0])
            raise _Misfit("bounds_field", f"robot {_id(o, k, len(lay.pos))}'s {name} ({pts[k, 0]:.3g}, {pts[k, 1]:.3g}) "
                                          f"with radius {r:g} is not inside the bounds {list(bounds)}")
    pairs = cKDTree(lay.pos).query_pairs(2 * r + o.clearance - 1e-9, output_type="ndarray")
    if len(pairs):
        a, b = sorted(pairs[0])
        n = len(lay.pos)
        raise _Misfit("crowding_field", f"robots {_id(o, a, n)} and {_id(o, b, n)} would start "
                                        f"{math.dist(lay.pos[a], lay.pos[b]):.3g} m apart, closer than "
                                        f"2 x radius + clearance = {2 * r + o.clearance:.3g} m")


def _id(o: Common, k: int, n: int) -> str:
    return f"{o.id_prefix}{k + 1:0{max(2, len(str(n)))}d}"


def _robots(lay: Layout, o: Common, rng) -> list[dict]:
    n = len(lay.pos)
    prio = {"equal": lambda: np.zeros(n), "index": lambda: np.arange(n, dtype=float),
            "random": lambda: rng.permutation(n).astype(float),
            "levels": lambda: 1.0 + np.arange(n) % o.levels}[o.priority]()
    out = []
    for k in range(n):
        robot = {"id": _id(o, k, n), "position": _pt(lay.pos[k]),
                 "heading": round(float(lay.heading[k]) % 360.0, 6), "speed": round(float(lay.speed[k]), 6),
                 "radius": float(o.robot_radius), "priority": float(prio[k])}
        if lay.goal is not None:
            robot["goal"] = _pt(lay.goal[k])
        if o.max_accel is not None:
            robot["max_accel"] = float(o.max_accel)
        out.append(robot)
    return out


def _pt(p) -> list[float]:
    return [float(p[0]), float(p[1])]


def _rounded(lay: Layout) -> Layout:
    """Micrometres in the document; the checks then judge exactly what the schema will see."""
    return Layout(np.round(lay.pos, 6), lay.heading, lay.speed, None if lay.goal is None else np.round(lay.goal, 6),
                  lay.walls, lay.obstacles)


class _Seed(BaseModel):
    model_config = ConfigDict(extra="ignore")
    seed: Annotated[int, Field(strict=True, ge=0, le=2**63 - 1)] = 0


def _obstacles(data: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """Obstacle discs from the raw document, if well formed (the schema reports them if not)."""
    try:
        obs = data.get("obstacles") or []
        return (np.array([o["position"] for o in obs], float).reshape(-1, 2),
                np.array([o["radius"] for o in obs], float))
    except (TypeError, KeyError, ValueError, AttributeError):
        return None


def _generator(spec: Any, src: str, node):
    if not isinstance(spec, dict):
        raise ScenarioError(src, "generate", f"expected a mapping like {{kind: circle_swap, count: 12, "
                                             f"radius: 4}}, got {type(spec).__name__}", line_of(node, ("generate",)))
    if "kind" not in spec:
        raise ScenarioError(src, "generate.kind", f"required field is missing; expected one of: "
                                                  f"{', '.join(GENERATORS.names())}", line_of(node, ("generate",)))
    try:
        return GENERATORS.get(spec["kind"] if isinstance(spec["kind"], str) else repr(spec["kind"]))
    except UnknownName as exc:
        raise ScenarioError(src, "generate.kind", str(exc), line_of(node, ("generate", "kind"))) from None


def generate(data: dict, src: str = "<scenario>", node=None) -> dict:
    """The expander: a document with `generate` becomes one with `robots` (others pass through)."""
    if "generate" not in data:
        return data
    spec = data["generate"]
    gen = _generator(spec, src, node)
    if "robots" in data:
        raise ScenarioError(src, "generate", "give either robots or generate, not both",
                            line_of(node, ("generate",)))
    opts = validate_model(gen.Options, {k: v for k, v in spec.items() if k != "kind"}, src, node, ("generate",))
    if "world" not in data:
        raise ScenarioError(src, "world", "required field is missing (generate needs world.bounds)")
    bounds = validate_model(World, data["world"], src, node, ("world",)).bounds
    seed = validate_model(_Seed, data, src, node).seed
    rng = np.random.default_rng([seed, STREAM])
    try:
        extra = {"avoid": _obstacles(data)} if gen is RandomCrowd else {}
        lay = _rounded(gen.layout(opts, rng, bounds, **extra))
        _check(lay, opts, bounds)
    except _Misfit as exc:
        field = getattr(gen, exc.which)
        raise ScenarioError(src, f"generate.{field}", exc.message, line_of(node, ("generate", field))) from None
    out = {k: v for k, v in data.items() if k != "generate"}
    out["robots"] = _robots(lay, opts, rng)
    if lay.walls:
        out["walls"] = list(data.get("walls") or []) + [dict(w) for w in lay.walls]
    if lay.obstacles:
        out["obstacles"] = list(data.get("obstacles") or []) + [dict(ob) for ob in lay.obstacles]
    return out


add_expander(generate)

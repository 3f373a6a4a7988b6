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
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError
from scipy.spatial import cKDTree

from ..errors import ScenarioError
from ..registry import GENERATORS, Plugin, UnknownName
from .loader import add_expander, line_of, validate_model
from .schema import World

STREAM = 0x67656E          # "gen": keeps generator draws apart from the simulation's noise draws
MAX_COUNT = 20_000
CART_STAGGER = 2.5          # s between carts at the intersection's centre (Intersection)
TRIES = 2_000              # consecutive failed draws before `random` gives up

Len = Annotated[float, Field(strict=False, allow_inf_nan=False, gt=0, le=1e6)]
NonNeg = Annotated[float, Field(strict=False, allow_inf_nan=False, ge=0, le=1e6)]
Count = Annotated[int, Field(strict=True, ge=1, le=MAX_COUNT)]
Vec2 = tuple[Annotated[float, Field(allow_inf_nan=False)], Annotated[float, Field(allow_inf_nan=False)]]
Bounds = tuple[float, float, float, float]   # xmin, ymin, xmax, ymax
Rng = np.random.Generator
Wall = dict[str, Any]                        # a `walls:` entry, as the document would hold it
Body = dict[str, Any]                        # a `robots:` or `obstacles:` entry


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
    walls: tuple[Wall, ...] = ()      # wall documents the generator adds (`walls:` entries)
    obstacles: tuple[Body, ...] = ()  # obstacle documents the generator adds (`obstacles:` entries)
    radius: Optional[np.ndarray] = None  # (N,) each robot's radius, m (default: every one `robot_radius`)


def _centre(bounds: Bounds, centre: Optional[Vec2]) -> np.ndarray:
    xmin, ymin, xmax, ymax = bounds
    return np.array(centre if centre is not None else ((xmin + xmax) / 2, (ymin + ymax) / 2), float)


def _speeds(o: Cruise, rng: Rng, n: int) -> np.ndarray:
    return np.maximum(o.speed + rng.uniform(-o.speed_jitter, o.speed_jitter, n), 0.0)


def _unit(deg: np.ndarray) -> np.ndarray:
    rad = np.radians(deg)
    return np.column_stack((np.cos(rad), np.sin(rad)))


class Generator(Plugin, registry=GENERATORS):
    """Base of every generator: `class Mine(Generator, name="mine")` registers it as `mine`.

    A generator has an `Options` model and a `layout(options, rng, bounds) -> Layout`, and
    names the option a refused layout blames: `crowding_field` (bodies too close),
    `bounds_field` (something outside the bounds), `walls_field` (a body touching one of the
    generator's own walls).
    """

    Options: ClassVar[type[BaseModel]]
    crowding_field: ClassVar[str]
    bounds_field: ClassVar[str]
    walls_field: ClassVar[str] = ""           # generators without walls never blame one

    @staticmethod
    def layout(o: Any, rng: Rng, bounds: Bounds) -> Layout:
        raise NotImplementedError


# --- the generators ----------------------------------------------------------------------
class CircleSwapOptions(Cruise):
    count: Count = Field(description="robots on the circle")
    radius: Len = Field(description="circle radius, m")
    center: Optional[Vec2] = None
    jitter: NonNeg = Field(0.0, description="random displacement of each start, m")
    random_phase: bool = Field(False, description="turn the whole ring by a seeded random angle: "
                               "each seed is a new layout, and with no jitter still perfectly symmetric")
    radius_range: Optional[tuple[Len, Len]] = Field(
        None, description="robot radii drawn uniform in [lo, hi], m (default: every robot robot_radius); "
                          "the spacing checks use hi")


class CircleSwap(Generator, name="circle_swap"):
    """Robots evenly on a circle, each heading for the antipodal point: all meet in the middle."""

    Options = CircleSwapOptions
    crowding_field, bounds_field = "count", "radius"

    @staticmethod
    def layout(o: CircleSwapOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, o.center)
        ang = 360.0 * np.arange(o.count) / o.count
        if o.random_phase:
            ang = ang + rng.uniform(0.0, 360.0 / o.count)
        pos = c + o.radius * _unit(ang) + rng.uniform(-o.jitter, o.jitter, (o.count, 2))
        goal = 2 * c - pos
        to_goal = goal - pos
        speed = _speeds(o, rng, o.count)
        # drawn last, so a ring without radius_range is the same layout as before the option
        radius = None
        if o.radius_range is not None:
            lo, hi = sorted(o.radius_range)
            radius = rng.uniform(lo, hi, o.count)
        return Layout(pos, np.degrees(np.arctan2(to_goal[:, 1], to_goal[:, 0])), speed, goal, radius=radius)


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
    def layout(o: CrossingOptions, rng: Rng, bounds: Bounds) -> Layout:
        extra: list[float] = {2: [], 3: [2 * o.angle], 4: [180.0, 180.0 + o.angle]}[o.streams]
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
    def layout(o: RandomOptions, rng: Rng, bounds: Bounds,
               avoid: Optional[tuple[np.ndarray, np.ndarray]] = None) -> Layout:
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
    crowding_field, bounds_field, walls_field = "spacing", "lanes", "lanes"

    @staticmethod
    def layout(o: CorridorOptions, rng: Rng, bounds: Bounds) -> Layout:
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
        2, description="non-cooperative carts (obstacles: they never give way) crossing the junction, "
        "down the middle of the streets, the k-th heading 90 k deg; two never meet, a third drives "
        "head on at the first")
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
    crowding_field, bounds_field, walls_field = "spacing", "distance", "width"

    @staticmethod
    def layout(o: IntersectionOptions, rng: Rng, bounds: Bounds) -> Layout:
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
        # the carts cross the centre CART_STAGGER s apart, each shifted by the seed as far as
        # keeps consecutive ones at least `clear` apart: the time a cart needs to cross twice a
        # cart's diameter, so carts (which never yield) never meet each other there
        clear = 2.0 * 2.0 * o.cart_radius / max(o.cart_speed, 1e-9)
        shift = max(0.0, min(1.0, (CART_STAGGER - clear) / 2.0))
        for k in range(o.carts):
            d = 90.0 * (k % 4)
            uc = _unit(np.array([d]))[0]
            # the cart keeps to the middle of its street and reaches the centre while the flows
            # cross there: the first with the leaders, each next one later
            t_meet = o.distance / max(o.speed, 1e-9) + CART_STAGGER * k + rng.uniform(-shift, shift)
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
    crowding_field, bounds_field, walls_field = "spacing", "distance", "width"

    @staticmethod
    def layout(o: BlindCornerOptions, rng: Rng, bounds: Bounds) -> Layout:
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
    def layout(o: ParkedOptions, rng: Rng, bounds: Bounds) -> Layout:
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


# --- bottlenecks: rooms, doors, passages (issue 23) ---------------------------------------
# Every layout below is built from clear (free-space) dimensions: a wall's centre line lies
# half its thickness outside the free space it bounds, and an opening of clear width w is a gap
# of w between the round ends of the wall pieces on either side, so `door_width: 1.0` lets
# exactly a 1.0 m body through.
def _count_or_range(value: Any) -> Any:
    """One message for either shape (a union would report only its first branch's complaint)."""
    def count(x: Any) -> bool:
        return isinstance(x, int) and not isinstance(x, bool) and 1 <= x <= MAX_COUNT
    if count(value) or (isinstance(value, (list, tuple)) and len(value) == 2 and all(map(count, value))):
        return value
    raise PydanticCustomError("count_or_range", "Expected a count (an integer from 1 to {top}) or a "
                              "range [lo, hi] of counts, drawn per seed", {"top": f"{MAX_COUNT:,}"})


CountOrRange = Annotated[Union[Count, tuple[Count, Count]], BeforeValidator(_count_or_range)]


def _draw_count(rng: Rng, value: CountOrRange) -> int:
    """A count as given, or drawn uniformly from [lo, hi] (inclusive) when given as a pair."""
    if isinstance(value, int):
        return value
    lo, hi = sorted(value)
    return int(rng.integers(lo, hi + 1))


def _line(name: str, axis: int, at: float, lo: float, hi: float, t: float,
          openings: Sequence[tuple[float, float]] = ()) -> list[Wall]:
    """Wall segments along x (axis 0, at y = `at`) or y (axis 1, at x = `at`) from lo to hi,
    leaving each clear opening (a, b) free: the pieces stop t/2 short of it (their round ends)."""
    cuts = sorted((a - t / 2, b + t / 2) for a, b in openings)
    pieces, start = [], lo
    for a, b in cuts:
        if a > start + 1e-9:
            pieces.append((start, a))
        start = max(start, b)
    if hi > start + 1e-9:
        pieces.append((start, hi))
    out = []
    for k, (a, b) in enumerate(pieces):
        pts = [[a, at], [b, at]] if axis == 0 else [[at, a], [at, b]]
        out.append({"id": name if len(pieces) == 1 else f"{name}_{k + 1}", "kind": "segment",
                    "thickness": float(t), "points": [[round(x, 6), round(y, 6)] for x, y in pts]})
    return out


def _box_walls(name: str, x0: float, y0: float, x1: float, y1: float, t: float,
               openings: dict[str, Sequence[tuple[float, float]]] | None = None) -> list[Wall]:
    """The walls round the clear rectangle [x0, x1] x [y0, y1]; `openings` per side (south,
    north: x intervals; west, east: y intervals) are left free."""
    op = openings or {}
    h = t / 2
    return (_line(f"{name}_south", 0, y0 - h, x0 - h, x1 + h, t, op.get("south", ()))
            + _line(f"{name}_north", 0, y1 + h, x0 - h, x1 + h, t, op.get("north", ()))
            + _line(f"{name}_west", 1, x0 - h, y0 - h, y1 + h, t, op.get("west", ()))
            + _line(f"{name}_east", 1, x1 + h, y0 - h, y1 + h, t, op.get("east", ())))


def _fits(o: Common, which: str, what: str, clear: float) -> None:
    """An opening must let a robot through with room to spare (wider than its diameter)."""
    if clear <= 2 * o.robot_radius + 1e-9:
        raise _Misfit(which, f"{what} of {clear:g} m does not let a robot of diameter "
                             f"{2 * o.robot_radius:g} m through: give it more than one diameter")


def _inside(bounds: Bounds, x0: float, y0: float, x1: float, y1: float, which: str, what: str) -> None:
    xmin, ymin, xmax, ymax = bounds
    if x0 < xmin or y0 < ymin or x1 > xmax or y1 > ymax:
        raise _Misfit(which, f"{what} ({x1 - x0:.3g} m x {y1 - y0:.3g} m, walls included) does not fit "
                             f"inside the bounds {list(bounds)}")


def _spread(rng: Rng, n: int, box: tuple[float, float, float, float], o: Common, which: str) -> np.ndarray:
    """n non-overlapping centres in the clear box [x0, y0, x1, y1], inset so a robot keeps
    `clearance` from its sides (walls)."""
    x0, y0, x1, y1 = box
    inset = o.robot_radius + o.clearance
    lo, hi = np.array([x0 + inset, y0 + inset]), np.array([x1 - inset, y1 - inset])
    if np.any(hi <= lo):
        raise _Misfit(which, f"a robot of radius {o.robot_radius:g} m does not fit in a "
                             f"{x1 - x0:.3g} m x {y1 - y0:.3g} m area")
    try:
        return _scatter(rng, n, lo, hi, o.robot_radius, o.clearance, None)
    except _Misfit:
        return _jittered_grid(rng, n, lo, hi, 2 * o.robot_radius + o.clearance, which)


def _jittered_grid(rng: Rng, n: int, lo: np.ndarray, hi: np.ndarray, need: float, which: str) -> np.ndarray:
    """n centres at least `need` apart in [lo, hi] when random placement jams (it fills only
    about half the area a packing does): n cells of the coarsest square grid with enough cells,
    drawn at random, each centre shifted at random within what keeps neighbours `need` apart."""
    span = hi - lo
    pitch = max(float(np.sqrt(span[0] * span[1] / n)), need)
    while pitch >= need:
        cells = (np.floor(span / pitch).astype(int) + 1)
        if cells[0] * cells[1] >= n:
            break
        pitch *= 0.98
    else:
        raise _Misfit(which, f"{n} robots {need:.3g} m apart do not fit in a {span[0]:.3g} m x "
                             f"{span[1]:.3g} m area: the room is too crowded")
    pick = rng.choice(int(cells[0] * cells[1]), size=n, replace=False)
    used = (cells - 1) * pitch
    base = lo + (span - used) / 2 + pitch * np.column_stack((pick % cells[0], pick // cells[0]))
    slack = min((pitch - need) / 2, *((span - used) / 2))     # neighbours apart, and inside [lo, hi]
    return base + rng.uniform(-slack, slack, (n, 2))


def _far_first(pos: np.ndarray, goal: np.ndarray, gate: np.ndarray) -> np.ndarray:
    """Goals reordered so the robot nearest the gate gets the goal farthest beyond it: the first
    through then parks out of the way of those behind it, instead of on their path."""
    order_r = np.argsort(np.hypot(*(pos - gate).T), kind="stable")
    order_g = np.argsort(-np.hypot(*(goal - gate).T), kind="stable")
    out = np.empty_like(goal)
    out[order_r] = goal[order_g]
    return out


def _toward(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    d = np.asarray(target, float) - pos
    return np.degrees(np.arctan2(d[:, 1], d[:, 0]))


class RoomsOptions(Cruise):
    room_length: Len = Field(6.0, description="clear length (x) of each room, m")
    room_width: Len = Field(6.0, description="clear width (y) of each room, m")
    keep_clear: NonNeg = Field(1.0, description="starts and goals stay this far from the wall "
                               "with the opening, m (no one starts or parks in the doorway)")
    thickness: NonNeg = Field(0.1, description="walls' thickness, m")


class DoorOptions(RoomsOptions):
    per_side: CountOrRange = Field(10, description="robots in each room, or [lo, hi]: drawn per seed")
    door_width: Len = Field(1.0, description="clear width of the door, m (more than one robot diameter)")
    door_offset: Annotated[float, Field(strict=False, allow_inf_nan=False, ge=-1e6, le=1e6)] = Field(
        0.0, description="the door's centre from the middle of the wall, along it, m")


class Door(Generator, name="door"):
    """Two rooms side by side, closed by walls all round, the wall between them holding one
    door; the robots of each room are bound for goals in the other, so the two flows must take
    turns in the door. Starts and goals are spread over each room (never in the doorway)."""

    Options = DoorOptions
    crowding_field, bounds_field, walls_field = "per_side", "room_length", "room_width"

    @staticmethod
    def layout(o: DoorOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, None)
        t, L, W = o.thickness, o.room_length, o.room_width
        _fits(o, "door_width", "a door", o.door_width)
        half = W / 2 - abs(o.door_offset)
        if o.door_width / 2 > half:
            raise _Misfit("door_width", f"a door of {o.door_width:g} m at offset {o.door_offset:g} m "
                                        f"does not fit in a wall {W:g} m long")
        x0, x1, y0, y1 = c[0] - t / 2 - L, c[0] + t / 2 + L, c[1] - W / 2, c[1] + W / 2
        _inside(bounds, x0 - t, y0 - t, x1 + t, y1 + t, "room_length", "the two rooms")
        dy = c[1] + o.door_offset
        walls = (_box_walls("room", x0, y0, x1, y1, t)
                 + _line("divider", 1, float(c[0]), y0 - t / 2, y1 + t / 2, t,
                         [(dy - o.door_width / 2, dy + o.door_width / 2)]))
        n = _draw_count(rng, o.per_side)
        k = o.keep_clear
        west = (x0, y0, c[0] - t / 2 - k, y1)
        east = (c[0] + t / 2 + k, y0, x1, y1)
        pos = np.vstack([_spread(rng, n, west, o, "per_side"), _spread(rng, n, east, o, "per_side")])
        gate = np.array([c[0], dy])
        goal = np.vstack([_far_first(pos[:n], _spread(rng, n, east, o, "per_side"), gate),
                          _far_first(pos[n:], _spread(rng, n, west, o, "per_side"), gate)])
        return Layout(pos, _toward(pos, gate), _speeds(o, rng, 2 * n), goal, tuple(walls))


class SingleFileOptions(RoomsOptions):
    per_side: CountOrRange = Field(4, description="robots in each lobby, or [lo, hi]: drawn per seed")
    width: Len = Field(0.9, description="clear width of the corridor, m (1.5-2.5 robot diameters: "
                       "too narrow for two abreast)")
    length: Len = Field(6.0, description="length of the corridor between the two lobbies, m")
    room_length: Len = Field(3.0, description="clear length (x) of each lobby, m")
    room_width: Len = Field(4.0, description="clear width (y) of each lobby, m")
    keep_clear: NonNeg = Field(0.5, description="starts and goals stay this far from the lobby wall "
                               "with the corridor's mouth, m")
    side_rooms: bool = Field(False, description="bays along the corridor, alternating sides, a robot "
                             "can step into to let another pass")
    bay_length: Len = Field(1.0, description="clear length of a bay along the corridor, m")
    bay_depth: Len = Field(0.7, description="clear depth of a bay beside the corridor, m")
    bay_spacing: Len = Field(2.5, description="the corridor holds one bay per this much length, m")


class SingleFile(Generator, name="single_file"):
    """A corridor too narrow for two abreast between two lobbies, traffic both ways: the robots
    of each lobby are bound for the other, so the flows must take turns (or, with
    `side_rooms`, pass each other at the bays)."""

    Options = SingleFileOptions
    crowding_field, bounds_field, walls_field = "per_side", "length", "width"

    @staticmethod
    def layout(o: SingleFileOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, None)
        t, L, W, P, w = o.thickness, o.room_length, o.room_width, o.length, o.width
        _fits(o, "width", "a corridor", w)
        if w > W:
            raise _Misfit("width", f"a corridor {w:g} m wide does not fit a lobby {W:g} m wide")
        xa = c[0] - P / 2 - t / 2           # the west lobby's east wall line ...
        xb = c[0] + P / 2 + t / 2           # ... and the east lobby's west wall line
        y0, y1 = c[1] - W / 2, c[1] + W / 2
        depth = o.bay_depth if o.side_rooms else 0.0
        _inside(bounds, xa - t / 2 - L - t, min(y0, c[1] - w / 2 - depth) - t, xb + t / 2 + L + t,
                max(y1, c[1] + w / 2 + depth) + t, "length", "the lobbies and the corridor")
        mouth = [(c[1] - w / 2, c[1] + w / 2)]
        walls = (_box_walls("west_lobby", xa - t / 2 - L, y0, xa - t / 2, y1, t, {"east": mouth})
                 + _box_walls("east_lobby", xb + t / 2, y0, xb + t / 2 + L, y1, t, {"west": mouth}))
        cx0, cx1 = xa + t / 2, xb - t / 2                 # the corridor's clear ends
        bays: dict[str, list[tuple[float, float]]] = {"south": [], "north": []}
        if o.side_rooms:
            nb = int(P // o.bay_spacing)
            if nb < 1 or o.bay_length + 2 * t > P / max(nb, 1):
                raise _Misfit("length", f"a corridor {P:g} m long holds no bay of {o.bay_length:g} m "
                                        f"at one per {o.bay_spacing:g} m")
            _fits(o, "bay_depth", "a bay", o.bay_depth)
            _fits(o, "bay_length", "a bay", o.bay_length)
            for k in range(nb):
                bx = cx0 + (k + 0.5) * P / nb
                side = "north" if k % 2 == 0 else "south"
                a, b = bx - o.bay_length / 2, bx + o.bay_length / 2
                bays[side].append((a, b))
                ya, yb = (c[1] + w / 2, c[1] + w / 2 + o.bay_depth) if side == "north" else \
                         (c[1] - w / 2 - o.bay_depth, c[1] - w / 2)
                walls += _box_walls(f"bay{k + 1}", a, ya, b, yb, t, {"south" if side == "north" else "north": [(a, b)]})
        walls += (_line("corridor_south", 0, c[1] - w / 2 - t / 2, cx0, cx1, t, bays["south"])
                  + _line("corridor_north", 0, c[1] + w / 2 + t / 2, cx0, cx1, t, bays["north"]))
        n = _draw_count(rng, o.per_side)
        keep = o.keep_clear
        west = (xa - t / 2 - L, y0, xa - t / 2 - keep, y1)
        east = (xb + t / 2 + keep, y0, xb + t / 2 + L, y1)
        pos = np.vstack([_spread(rng, n, west, o, "per_side"), _spread(rng, n, east, o, "per_side")])
        gw, ge = np.array([xa, c[1]]), np.array([xb, c[1]])
        goal = np.vstack([_far_first(pos[:n], _spread(rng, n, east, o, "per_side"), ge),
                          _far_first(pos[n:], _spread(rng, n, west, o, "per_side"), gw)])
        heading = np.concatenate([_toward(pos[:n], gw), _toward(pos[n:], ge)])
        return Layout(pos, heading, _speeds(o, rng, 2 * n), goal, tuple(walls))


class EvacuationOptions(RoomsOptions):
    count: CountOrRange = Field(40, description="robots in the room, or [lo, hi]: drawn per seed")
    exit_width: Len = Field(1.0, description="clear width of the one exit, m")
    room_length: Len = Field(8.0, description="clear length (x) of the room, m")
    room_width: Len = Field(8.0, description="clear width (y) of the room and of the area outside, m")
    outside_length: Len = Field(6.0, description="clear length (x) of the closed area beyond the exit, m")
    keep_clear: NonNeg = Field(0.5, description="starts stay this far from the exit's wall, m")
    goal_gap: NonNeg = Field(1.5, description="goals stay this far beyond the exit's wall, m")


class Evacuation(Generator, name="evacuation"):
    """A room emptying through its one exit: every robot is bound for a goal in the closed area
    beyond it. Goals are spread over that area and the robot nearest the exit gets the farthest
    goal, so the first out park clear of the way of those behind (not all on one point)."""

    Options = EvacuationOptions
    crowding_field, bounds_field, walls_field = "count", "room_length", "room_width"

    @staticmethod
    def layout(o: EvacuationOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, None)
        t, L, W, Lo = o.thickness, o.room_length, o.room_width, o.outside_length
        _fits(o, "exit_width", "an exit", o.exit_width)
        if o.exit_width > W:
            raise _Misfit("exit_width", f"an exit {o.exit_width:g} m wide does not fit a wall {W:g} m long")
        x0 = c[0] - (L + Lo + t) / 2
        xw = x0 + L + t / 2                               # the exit wall's centre line
        x1 = xw + t / 2 + Lo
        y0, y1 = c[1] - W / 2, c[1] + W / 2
        _inside(bounds, x0 - t, y0 - t, x1 + t, y1 + t, "room_length", "the room and the area outside")
        walls = (_box_walls("room", x0, y0, x1, y1, t)
                 + _line("exit_wall", 1, xw, y0 - t / 2, y1 + t / 2, t,
                         [(c[1] - o.exit_width / 2, c[1] + o.exit_width / 2)]))
        n = _draw_count(rng, o.count)
        pos = _spread(rng, n, (x0, y0, xw - t / 2 - o.keep_clear, y1), o, "count")
        if xw + t / 2 + o.goal_gap >= x1 - o.robot_radius:
            raise _Misfit("goal_gap", f"goals {o.goal_gap:g} m beyond the exit do not fit an area "
                                      f"{Lo:g} m long")
        gate = np.array([xw, c[1]])
        goal = _far_first(pos, _spread(rng, n, (xw + t / 2 + o.goal_gap, y0, x1, y1), o, "count"), gate)
        return Layout(pos, _toward(pos, gate), _speeds(o, rng, n), goal, tuple(walls))


class TJunctionOptions(Cruise):
    per_arm: CountOrRange = Field(5, description="robots in each of the two arms, or [lo, hi]: drawn per seed")
    width: Len = Field(1.6, description="clear width of the two arms, m")
    stem_width: Len = Field(1.2, description="clear width of the stem both streams merge into, m")
    arm_length: Len = Field(8.0, description="from the junction's centre to each arm's closed end, m")
    stem_length: Len = Field(5.0, description="length of the stem, from the arms to the goal area, m")
    lobby_width: Len = Field(5.0, description="clear width (x) of the goal area at the stem's far end, m")
    lobby_depth: Len = Field(3.0, description="clear depth (y) of the goal area, m")
    spacing: Len = Field(1.0, description="distance between robots of an arm, m")
    distance: Len = Field(2.0, description="from the junction's centre to each arm's first robot, m")
    jitter: NonNeg = Field(0.0, description="random displacement of each start along and across its arm, "
                           "m (along it at most what keeps neighbours `clearance` apart)")
    thickness: NonNeg = Field(0.1, description="walls' thickness, m")


class TJunction(Generator, name="t_junction"):
    """Two streams from the two arms of a T merge into its stem and end in a closed goal area at
    the stem's far end. Goals are spread over that area, the robot nearest the junction getting
    the farthest goal, so the merged file does not stop behind the first arrivals."""

    Options = TJunctionOptions
    crowding_field, bounds_field, walls_field = "spacing", "arm_length", "width"

    @staticmethod
    def layout(o: TJunctionOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, None)
        t, w, ws, r = o.thickness, o.width, o.stem_width, o.robot_radius
        _fits(o, "stem_width", "a stem", ws)
        _fits(o, "width", "an arm", w)
        if ws > 2 * o.arm_length or ws > o.lobby_width:
            raise _Misfit("stem_width", f"a stem {ws:g} m wide does not fit the arms or the goal area")
        ya = c[1] + (o.stem_length + o.lobby_depth) / 2   # the arms' centre line
        ys = ya - w / 2 - o.stem_length                  # where the stem opens into the goal area
        xl, xr = c[0] - o.arm_length, c[0] + o.arm_length
        lx0, lx1 = c[0] - o.lobby_width / 2, c[0] + o.lobby_width / 2
        _inside(bounds, min(xl, lx0) - t, ys - o.lobby_depth - t, max(xr, lx1) + t, ya + w / 2 + t,
                "arm_length", "the T and its goal area")
        stem = [(c[0] - ws / 2, c[0] + ws / 2)]
        h = t / 2
        walls = (_box_walls("arms", xl, ya - w / 2, xr, ya + w / 2, t, {"south": stem})
                 + _box_walls("goal_area", lx0, ys - o.lobby_depth, lx1, ys, t, {"north": stem})
                 + _line("stem_west", 1, c[0] - ws / 2 - h, ys + h, ya - w / 2 - h, t)
                 + _line("stem_east", 1, c[0] + ws / 2 + h, ys + h, ya - w / 2 - h, t))
        n = _draw_count(rng, o.per_arm)
        along = o.distance + o.spacing * np.arange(n)
        slide = min(o.jitter, max((o.spacing - 2 * r - o.clearance) / 2, 0.0))   # neighbours stay apart
        along = np.concatenate([along, along]) + rng.uniform(-slide, slide, 2 * n)
        free = max(w / 2 - r - o.clearance, 0.0)
        across = np.clip(rng.uniform(-o.jitter, o.jitter, 2 * n), -free, free)
        side = np.repeat([-1.0, 1.0], n)                  # west arm (driving east), east arm
        pos = np.column_stack((c[0] + side * along, ya + across))
        reach = o.arm_length - r - o.clearance
        if along.max() > reach:
            raise _Misfit("arm_length", f"an arm {o.arm_length:g} m long does not hold {n} robots "
                                        f"{o.spacing:g} m apart from {o.distance:g} m out (last at {along.max():.3g} m)")
        gate = np.array([c[0], ya - w / 2])
        goal = _far_first(pos, _spread(rng, 2 * n, (lx0, ys - o.lobby_depth, lx1, ys), o, "lobby_depth"), gate)
        heading = np.repeat([0.0, 180.0], n)
        return Layout(pos, heading, _speeds(o, rng, 2 * n), goal, tuple(walls))


class DeadEndOptions(Cruise):
    stub_width: Len = Field(0.9, description="clear width of the dead end, m (1.5-2 robot diameters: "
                            "no one passes anyone in it)")
    stub_depth: Optional[Len] = Field(None, description="clear depth of the dead end, m (default: just "
                                      "enough for the parked robots and the goal behind them)")
    parked: Annotated[int, Field(strict=True, ge=1, le=100)] = Field(
        1, description="robots parked at their own goals in the dead end, in front of the arrival's goal")
    gap: NonNeg = Field(0.1, description="free gap between the goals in the dead end, m")
    hall_width: Len = Field(2.0, description="clear width of the hallway the dead end opens off, m")
    hall_length: Len = Field(12.0, description="clear length of the hallway (closed at both ends), m")
    distance: Len = Field(4.0, description="from the dead end's mouth to the arriving robot's start, "
                          "along the hallway, m")
    jitter: NonNeg = Field(0.5, description="random shift of the dead end along the hallway and of "
                           "the arriving robot's start, m")
    thickness: NonNeg = Field(0.1, description="walls' thickness, m")


class DeadEnd(Generator, name="dead_end"):
    """A goal at the back of a narrow dead end with a robot parked at its own goal in front of
    it (the corridor-end case): `r01` arrives along the hallway, bound for the back; the parked
    robots (`r02`, ...) stand between it and its goal, so they must step out into the hallway,
    let it in, and return. The seed picks the side r01 comes from and shifts the positions."""

    Options = DeadEndOptions
    crowding_field, bounds_field, walls_field = "gap", "hall_length", "stub_width"

    @staticmethod
    def layout(o: DeadEndOptions, rng: Rng, bounds: Bounds) -> Layout:
        c = _centre(bounds, None)
        t, r, hw, sw = o.thickness, o.robot_radius, o.hall_width, o.stub_width
        _fits(o, "stub_width", "a dead end", sw)
        _fits(o, "hall_width", "a hallway", hw)
        pitch = 2 * r + o.gap
        need = (o.parked + 1) * pitch - o.gap + 2 * o.clearance
        depth = need if o.stub_depth is None else o.stub_depth
        if depth < need - 1e-9:
            raise _Misfit("stub_depth", f"a dead end {depth:g} m deep does not hold {o.parked + 1} robots "
                                        f"{o.gap:g} m apart (needs {need:.3g} m)")
        y0, y1 = c[1] - (hw + depth) / 2, c[1] - (hw + depth) / 2 + hw   # the hallway's clear sides
        x0, x1 = c[0] - o.hall_length / 2, c[0] + o.hall_length / 2
        _inside(bounds, x0 - t, y0 - t, x1 + t, y1 + depth + t, "hall_length", "the hallway and its dead end")
        if o.hall_length / 2 - r - o.clearance - o.distance - 2 * o.jitter < 0:
            raise _Misfit("hall_length", f"a hallway {o.hall_length:g} m long does not hold a start "
                                         f"{o.distance:g} m +/- {o.jitter:g} m from a dead end shifted "
                                         f"up to {o.jitter:g} m off its middle")
        sx = float(c[0] + rng.uniform(-o.jitter, o.jitter))
        mouth = [(sx - sw / 2, sx + sw / 2)]
        h = t / 2
        walls = (_box_walls("hall", x0, y0, x1, y1, t, {"north": mouth})
                 + _line("dead_end_west", 1, sx - sw / 2 - h, y1 + h, y1 + depth + h, t)
                 + _line("dead_end_east", 1, sx + sw / 2 + h, y1 + h, y1 + depth + h, t)
                 + _line("dead_end_back", 0, y1 + depth + h, sx - sw / 2 - t, sx + sw / 2 + t, t))
        back = y1 + depth - r - o.clearance                 # the arrival's goal, at the back
        parked = np.column_stack((np.full(o.parked, sx), back - pitch * (1 + np.arange(o.parked))))
        side = 1.0 if rng.random() < 0.5 else -1.0
        start = np.array([[sx + side * (o.distance + rng.uniform(-o.jitter, o.jitter)),
                           (y0 + y1) / 2 + rng.uniform(-1, 1) * max(hw / 2 - r - o.clearance, 0.0) * 0.5]])
        pos = np.vstack([start, parked])
        goal = np.vstack([[sx, back], parked])
        heading = np.concatenate([[180.0 if side > 0 else 0.0], rng.uniform(0.0, 360.0, o.parked)])
        return Layout(pos, heading, _speeds(o, rng, 1 + o.parked), goal, tuple(walls))


# --- shared checks and the expander -----------------------------------------------------
class _Misfit(Exception):
    """A layout that breaks a rule; `which` names the generator's field to blame."""

    def __init__(self, which: str, message: str):
        self.which, self.message = which, message
        super().__init__(message)


def _scatter(rng: Rng, n: int, lo: np.ndarray, hi: np.ndarray, r: float, gap: float,
             avoid: Optional[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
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


def _free(p: np.ndarray, placed: np.ndarray, grid: dict[tuple[int, int], list[int]], cell: float,
          need: float) -> bool:
    cx, cy = int(p[0] // cell), int(p[1] // cell)
    near = [m for dx in (-1, 0, 1) for dy in (-1, 0, 1) for m in grid.get((cx + dx, cy + dy), ())]
    return not near or bool(np.min(np.hypot(*(placed[near] - p).T)) >= need)


def _clear_of(p: np.ndarray, r: float, gap: float, avoid: Optional[tuple[np.ndarray, np.ndarray]]) -> bool:
    if avoid is None or not len(avoid[0]):
        return True
    pos, rad = avoid
    return bool(np.all(np.hypot(*(pos - p).T) >= rad + r + gap))


def _check(lay: Layout, o: Common, bounds: Bounds) -> None:
    xmin, ymin, xmax, ymax = bounds
    r = o.robot_radius if lay.radius is None else float(lay.radius.max())
    for name, pts in (("start", lay.pos), ("goal", lay.goal)):
        if pts is None:
            continue
        out = (pts[:, 0] < xmin + r) | (pts[:, 0] > xmax - r) | (pts[:, 1] < ymin + r) | (pts[:, 1] > ymax - r)
        if out.any():
            k = int(np.flatnonzero(out)[0])
            raise _Misfit("bounds_field", f"robot {_id(o, k, len(lay.pos))}'s {name} ({pts[k, 0]:.3g}, {pts[k, 1]:.3g}) "
                                          f"with radius {r:g} is not inside the bounds {list(bounds)}")
    _check_walls(lay, o)
    pairs = cKDTree(lay.pos).query_pairs(2 * r + o.clearance - 1e-9, output_type="ndarray")
    if len(pairs):
        a, b = sorted(pairs[0])
        n = len(lay.pos)
        raise _Misfit("crowding_field", f"robots {_id(o, a, n)} and {_id(o, b, n)} would start "
                                        f"{math.dist(lay.pos[a], lay.pos[b]):.3g} m apart, closer than "
                                        f"2 x radius + clearance = {2 * r + o.clearance:.3g} m")


def _wall_gap(pts: np.ndarray, wall: Wall) -> np.ndarray:
    """Each point's distance to the wall's surface (negative inside a polygon wall)."""
    corners = np.array(wall["points"], float)
    ends = [(corners[0], corners[1])] if wall["kind"] == "segment" else \
        list(zip(corners, np.roll(corners, -1, axis=0)))
    dist = np.full(len(pts), np.inf)
    side = np.zeros((len(ends), len(pts)))
    for k, (a, b) in enumerate(ends):
        ab = b - a
        s = np.clip(((pts - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
        dist = np.minimum(dist, np.hypot(*(pts - a - s[:, None] * ab).T))
        side[k] = ab[0] * (pts[:, 1] - a[1]) - ab[1] * (pts[:, 0] - a[0])
    if wall["kind"] == "polygon":          # convex: inside when on one side of every edge
        inside = np.all(side >= 0, axis=0) | np.all(side <= 0, axis=0)
        dist = np.where(inside, -dist, dist)
    return dist - float(wall.get("thickness", 0.0)) / 2


def _check_walls(lay: Layout, o: Common) -> None:
    """Every start keeps `clearance` from the generator's walls, every goal is off them."""
    r = o.robot_radius
    for name, pts, need in (("start", lay.pos, r + o.clearance), ("goal", lay.goal, r)):
        if pts is None:
            continue
        for wall in lay.walls:
            gap = _wall_gap(pts, wall)
            if np.any(gap < need - 1e-9):
                k = int(np.argmin(gap))
                raise _Misfit("walls_field", f"robot {_id(o, k, len(lay.pos))}'s {name} ({pts[k, 0]:.3g}, "
                                             f"{pts[k, 1]:.3g}) is {gap[k] + r:.3g} m from wall "
                                             f"{wall.get('id', '?')!r}, less than its radius {r:g} m"
                                             + (f" + clearance {o.clearance:g} m" if name == "start" else ""))


def _id(o: Common, k: int, n: int) -> str:
    return f"{o.id_prefix}{k + 1:0{max(2, len(str(n)))}d}"


def _robots(lay: Layout, o: Common, rng: Rng) -> list[Body]:
    n = len(lay.pos)
    prio = {"equal": lambda: np.zeros(n), "index": lambda: np.arange(n, dtype=float),
            "random": lambda: rng.permutation(n).astype(float),
            "levels": lambda: 1.0 + np.arange(n) % o.levels}[o.priority]()
    out = []
    for k in range(n):
        robot: Body = {"id": _id(o, k, n), "position": _pt(lay.pos[k]),
                 "heading": round(float(lay.heading[k]) % 360.0, 6), "speed": round(float(lay.speed[k]), 6),
                 "radius": float(o.robot_radius) if lay.radius is None else round(float(lay.radius[k]), 6),
                 "priority": float(prio[k])}
        if lay.goal is not None:
            robot["goal"] = _pt(lay.goal[k])
        if o.max_accel is not None:
            robot["max_accel"] = float(o.max_accel)
        out.append(robot)
    return out


def _pt(p: Sequence[float] | np.ndarray) -> list[float]:
    return [float(p[0]), float(p[1])]


def _rounded(lay: Layout) -> Layout:
    """Micrometres in the document; the checks then judge exactly what the schema will see."""
    return Layout(np.round(lay.pos, 6), lay.heading, lay.speed, None if lay.goal is None else np.round(lay.goal, 6),
                  lay.walls, lay.obstacles, None if lay.radius is None else np.round(lay.radius, 6))


class _Seed(BaseModel):
    model_config = ConfigDict(extra="ignore")
    seed: Annotated[int, Field(strict=True, ge=0, le=2**63 - 1)] = 0


def _obstacles(data: dict[str, Any]) -> tuple[np.ndarray, np.ndarray] | None:
    """Obstacle discs from the raw document, if well formed (the schema reports them if not)."""
    try:
        obs = data.get("obstacles") or []
        return (np.array([o["position"] for o in obs], float).reshape(-1, 2),
                np.array([o["radius"] for o in obs], float))
    except (TypeError, KeyError, ValueError, AttributeError):
        return None


def _generator(spec: Any, src: str, node: Any) -> Any:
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


def generate(data: dict[str, Any], src: str = "<scenario>", node: Any = None) -> dict[str, Any]:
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
        # `which` names a class attribute (crowding_field, ...) or, for a rule of one
        # generator's own, the option itself
        field = (getattr(gen, exc.which, "") or gen.bounds_field) if exc.which.endswith("_field") else exc.which
        raise ScenarioError(src, f"generate.{field}", exc.message, line_of(node, ("generate", field))) from None
    out = {k: v for k, v in data.items() if k != "generate"}
    out["robots"] = _robots(lay, opts, rng)
    if lay.walls:
        out["walls"] = list(data.get("walls") or []) + [dict(w) for w in lay.walls]
    if lay.obstacles:
        out["obstacles"] = list(data.get("obstacles") or []) + [dict(ob) for ob in lay.obstacles]
    return out


add_expander(generate)

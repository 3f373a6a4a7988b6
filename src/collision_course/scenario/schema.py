"""The scenario schema: what a YAML scenario may say, with its defaults.

Pydantic does the type and range checks so every error carries a field path; the cross-field
rules (unique ids, bodies inside the bounds and apart at start) are validators below that
report the path of the offending element, not of the whole document.
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

# Limits keep arithmetic far from overflow (squared distances of 1e9 m are still exact
# enough) and runs finite; they are far beyond any robot scene.
COORD_LIMIT = 1e9
MAX_STEPS = 100_000_000
MAX_SUBSTEPS = 100_000

Num = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-1e12, le=1e12)]
Coord = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-COORD_LIMIT, le=COORD_LIMIT)]
Pos = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e9)]
NonNeg = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=1e9)]
Speed = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=1e5)]
Vec2 = tuple[Coord, Coord]
Id = Annotated[str, Field(strict=True, min_length=1, max_length=200)]


class Strict(BaseModel):
    """Unknown keys are errors (a typo must never be silently ignored)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# --- drives (sim/kinematics.py carries them out; docs/kinematics.md) ---------------------------
Deg = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=89.0)]
# how a driven robot is at t = 0: `moving` at its nominal speed along its heading (as the
# scenario places it, the thesis's setup), or `rest`, standing, as a real robot is switched on
Start = Literal["moving", "rest"]
START_DOC = ("how the robot is at t = 0: `moving` at its nominal speed along its heading, or `rest` "
             "(standing, as a real robot starts; it speeds up within its drive's limits)")


class OmniDrive(Strict):
    """Any velocity at once (the servo's own lag aside): the default drive."""

    model: Literal["omni"] = "omni"


class UnicycleDrive(Strict):
    """The thesis's equation (1): x' = v cos(theta), y' = v sin(theta), theta' = W, |W| <=
    max_turn_rate, |v'| <= max_accel; a limit left out is unbounded."""

    model: Literal["unicycle"]
    max_turn_rate: Optional[Pos] = Field(None, description="deg/s")
    max_accel: Optional[Pos] = Field(None, description="m/s^2, speeding up and braking")
    start: Start = Field("moving", description=START_DOC)


class DiffDrive(Strict):
    """Two driven wheels `track_width` apart: v = (vr + vl) / 2, W = (vr - vl) / track_width,
    each wheel within +-max_wheel_speed and changing by at most max_wheel_accel; it backs up
    when a command's speed is negative, unless `reverse` is false."""

    model: Literal["diff_drive"]
    track_width: Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=100)] = Field(
        description="m between the wheels")
    max_wheel_speed: Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e5)] = Field(
        description="m/s at the rim of each wheel")
    max_wheel_accel: Pos = Field(description="m/s^2 of each wheel")
    reverse: Annotated[bool, Field(strict=True)] = Field(
        True, description="the robot may back up when told to (its wheels turn either way); "
        "false: forward only")
    start: Start = Field("moving", description=START_DOC)


class AckermannDrive(Strict):
    """A car (bicycle model): W = v tan(steer) / wheelbase, |steer| <= max_steer, the steering
    turning at most max_steer_rate, |v'| <= max_accel; forward only unless `reverse`."""

    model: Literal["ackermann"]
    wheelbase: Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=100)] = Field(
        description="m between the axles")
    max_steer: Deg = Field(description="deg, either way")
    max_steer_rate: Pos = Field(description="deg/s")
    max_accel: Pos = Field(description="m/s^2, speeding up and braking")
    reverse: Annotated[bool, Field(strict=True)] = Field(False, description="the car may back up (only when asked for)")
    start: Start = Field("moving", description=START_DOC)


Drive = Annotated[Union[OmniDrive, UnicycleDrive, DiffDrive, AckermannDrive], Field(discriminator="model")]


class World(Strict):
    bounds: tuple[Coord, Coord, Coord, Coord]
    dt: Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e4)]
    duration: Pos
    contact: Literal["physical", "ghost"] = "physical"
    # walls: the bounds are solid (robots that reach them touch a wall); open: the bounds only
    # frame the scene (the thesis's MATLAB axis limits), and bodies may leave them
    boundary: Literal["walls", "open"] = "walls"
    substeps: Optional[Annotated[int, Field(strict=True, ge=1, le=100_000)]] = None
    drive: Drive = OmniDrive()               # every robot's drive unless it gives its own

    @field_validator("bounds")
    @classmethod
    def _ordered(cls, b):
        if not (b[0] < b[2] and b[1] < b[3]):
            raise PydanticCustomError("bounds", "expected xmin < xmax and ymin < ymax, got {b}", {"b": list(b)})
        return b

    @model_validator(mode="after")
    def _finite_run(self):
        if self.duration / self.dt > MAX_STEPS:
            raise FieldProblem(("world", "duration"), f"duration / dt = {self.duration / self.dt:.3g} "
                               f"control steps, more than the {MAX_STEPS:,} allowed")
        return self


class Body(Strict):
    id: Id
    position: Vec2
    heading: Num
    speed: Speed
    radius: Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e6)]


class Robot(Body):
    priority: Num = 0.0
    goal: Optional[Vec2] = None
    max_speed: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e5)]] = None
    goal_tolerance: Optional[Pos] = None     # default: the robot's radius
    # shorthand for drive: {model: unicycle, max_turn_rate, max_accel} (kinematics.py); default none
    max_turn_rate: Optional[Pos] = None      # deg/s
    max_accel: Optional[Pos] = None          # m/s^2
    drive: Optional[Drive] = None            # default: world.drive

    @property
    def top_speed(self) -> float:
        return self.max_speed if self.max_speed is not None else max(2.0 * self.speed, 1e-9)


def robot_drive(robot: Robot, world: World):
    """The drive a robot runs on: its own, else its unicycle shorthand, else the world's."""
    if robot.drive is not None:
        return robot.drive
    if robot.max_turn_rate is not None or robot.max_accel is not None:
        return UnicycleDrive(model="unicycle", max_turn_rate=robot.max_turn_rate, max_accel=robot.max_accel,
                             start="moving")
    return world.drive


def drive_top_speed(drive) -> float:
    """The fastest a drive itself can go (inf where only the robot's max_speed bounds it)."""
    return drive.max_wheel_speed if drive.model == "diff_drive" else math.inf


class Obstacle(Body):
    turn_rate: Num = 0.0


class Wall(Strict):
    """A static obstacle: a segment (with thickness) or a convex polygon."""

    id: Optional[Id] = None
    kind: Literal["segment", "polygon"]
    points: list[Vec2] = Field(min_length=2, max_length=64)
    thickness: NonNeg = 0.0

    @model_validator(mode="after")
    def _shape(self):
        if self.kind == "segment" and len(self.points) != 2:
            raise PydanticCustomError("wall", "a segment needs exactly 2 points, got {n}", {"n": len(self.points)})
        if self.kind == "polygon" and len(self.points) < 3:
            raise PydanticCustomError("wall", "a polygon needs at least 3 points, got {n}", {"n": len(self.points)})
        return self


LIDAR_DEFAULTS = {"beams": 360, "fov": 360.0, "range": 8.0, "noise": 0.01, "rate": 10.0, "coast": 1.0,
                  "accel": 1.0, "cluster_gap": 0.3, "track_events": False}


class Sensing(Strict):
    """What robots perceive; noise never touches the physics.

    `model: ideal` gives every body within `range` (walls are glass); `model: lidar` gives what
    each robot's scan shows, detected and tracked (sim/lidar.py). The lidar's own fields are
    left unset (None) in an ideal scenario, so its resolved scenario.yaml says nothing of them;
    `lidar()` gives their values in force.
    """

    model: Literal["ideal", "lidar"] = "ideal"
    range: Optional[Pos] = None
    position_noise: NonNeg = 0.0
    velocity_noise: NonNeg = 0.0
    beams: Optional[Annotated[int, Field(strict=True, ge=1, le=4096)]] = None
    fov: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=360)]] = None
    noise: Optional[NonNeg] = None
    rate: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=1e4)]] = None
    coast: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=3600)]] = None
    accel: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=100)]] = None
    cluster_gap: Optional[Pos] = None
    track_events: Optional[bool] = None

    @model_validator(mode="after")
    def _lidar_fields(self):
        if self.model != "lidar":
            for name in LIDAR_DEFAULTS:
                if name != "range" and getattr(self, name) is not None:
                    raise FieldProblem(("sensing", name), f"{name} is a lidar setting: it needs "
                                       f"model: lidar (model is {self.model})")
        return self

    def lidar(self) -> dict[str, Any]:
        """The lidar's settings in force: the scenario's, else the defaults."""
        return {k: (v if (v := getattr(self, k)) is not None else d) for k, d in LIDAR_DEFAULTS.items()}


class PluginSpec(BaseModel):
    """`{kind: name, ...options}`: the options are checked by the plug-in named by kind."""

    model_config = ConfigDict(extra="allow", frozen=True)
    kind: Id

    @property
    def options(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class Scenario(Strict):
    name: Id
    seed: Annotated[int, Field(strict=True, ge=0, le=2**63 - 1)] = 0
    world: World
    robots: list[Robot] = Field(min_length=1)
    obstacles: list[Obstacle] = []
    walls: list[Wall] = []
    sensing: Sensing = Sensing()
    predictor: PluginSpec = PluginSpec.model_validate({"kind": "los", "horizon": 3.0})
    avoidance: PluginSpec = PluginSpec(kind="priority")

    @model_validator(mode="after")
    def _cross_checks(self):
        _check_ids(self)
        _check_inside(self)
        _check_apart(self)
        _check_substeps(self)
        _check_drives(self)
        return self

    def bodies(self) -> list[Body]:
        return [*self.robots, *self.obstacles]


class FieldProblem(Exception):
    """A cross-field error that knows the exact path of the element at fault.

    Not a ValueError on purpose: pydantic lets it through instead of re-wrapping it at the
    document root, so the loader can report the element's own path.
    """

    def __init__(self, loc: tuple, message: str):  # noqa: D107
        self.loc, self.message = loc, message
        super().__init__(message)


def _loc(body_index: int, n_robots: int, field: str) -> tuple:
    if body_index < n_robots:
        return ("robots", body_index, field)
    return ("obstacles", body_index - n_robots, field)


def _check_ids(sc: Scenario) -> None:
    seen: dict[str, int] = {}
    for k, body in enumerate(sc.bodies()):
        if body.id == "wall":
            raise FieldProblem(_loc(k, len(sc.robots), "id"), "'wall' is reserved for static walls")
        if body.id in seen:
            raise FieldProblem(_loc(k, len(sc.robots), "id"), f"duplicate id {body.id!r}")
        seen[body.id] = k


def _check_inside(sc: Scenario) -> None:
    xmin, ymin, xmax, ymax = sc.world.bounds
    for k, body in enumerate(sc.bodies()):
        x, y = body.position
        r = body.radius
        if not (xmin + r <= x <= xmax - r and ymin + r <= y <= ymax - r):
            raise FieldProblem(_loc(k, len(sc.robots), "position"),
                               f"body {body.id!r} (radius {r:g}) at ({x:g}, {y:g}) is not inside "
                               f"world.bounds {list(sc.world.bounds)}")
    for k, robot in enumerate(sc.robots):
        if robot.goal is not None:
            gx, gy = robot.goal
            if not (xmin <= gx <= xmax and ymin <= gy <= ymax):
                raise FieldProblem(("robots", k, "goal"), f"goal ({gx:g}, {gy:g}) is outside world.bounds")


def auto_substeps(sc: Scenario) -> int:
    """The fewest substeps that keep every body's travel per substep <= r_min / 4.

    Chipmunk has no continuous collision detection: this is what keeps fast small bodies from
    tunnelling through each other.
    """
    if sc.world.substeps is not None:
        return sc.world.substeps
    fastest = max([r.top_speed for r in sc.robots] + [o.speed for o in sc.obstacles])
    smallest = min(b.radius for b in sc.bodies())
    return max(1, math.ceil(fastest * sc.world.dt / (0.25 * smallest) - 1e-9))


def _check_substeps(sc: Scenario) -> None:
    need = auto_substeps(sc)
    if need > MAX_SUBSTEPS:
        raise FieldProblem(("world", "dt"), f"the fastest body would need {need:,} physics substeps per "
                           f"control step (no body may move more than a quarter of the smallest radius "
                           f"per substep), more than {MAX_SUBSTEPS:,}: lower dt or the speeds, or set "
                           f"world.substeps")


def _check_apart(sc: Scenario) -> None:
    """Bodies touching at start would be a contact at t=0 that no predictor could foresee."""
    from scipy.spatial import cKDTree

    bodies = sc.bodies()
    if len(bodies) < 2:
        return
    pos = np.array([b.position for b in bodies], dtype=float)
    rad = np.array([b.radius for b in bodies], dtype=float)
    pairs = cKDTree(pos).query_pairs(2.0 * rad.max(), output_type="ndarray")
    if len(pairs):
        gap = np.hypot(*(pos[pairs[:, 1]] - pos[pairs[:, 0]]).T) - rad[pairs[:, 0]] - rad[pairs[:, 1]]
        bad = np.flatnonzero(gap <= 0)
        if len(bad):
            i, j = sorted(pairs[bad[0]])
            raise FieldProblem(_loc(int(j), len(sc.robots), "position"),
                               f"body {bodies[j].id!r} overlaps {bodies[i].id!r} at start "
                               f"(centres {math.dist(pos[i], pos[j]):.4g} m apart, radii sum "
                               f"{rad[i] + rad[j]:.4g} m)")


def _check_drives(sc: Scenario) -> None:
    """A robot whose nominal speed its drive can never reach would never keep its schedule."""
    for k, robot in enumerate(sc.robots):
        if robot.drive is not None and (robot.max_turn_rate is not None or robot.max_accel is not None):
            field = "max_turn_rate" if robot.max_turn_rate is not None else "max_accel"
            raise FieldProblem(("robots", k, field), f"{field} is the shorthand of drive: {{model: unicycle}}; "
                               f"with a drive given, put the limits inside it")
        top = drive_top_speed(robot_drive(robot, sc.world))
        if robot.speed > top:
            where = ("robots", k, "drive", "max_wheel_speed") if robot.drive is not None else ("world", "drive", "max_wheel_speed")
            raise FieldProblem(where, f"robot {robot.id!r} has speed {robot.speed:g} m/s, more than its "
                               f"drive reaches ({top:g} m/s)")

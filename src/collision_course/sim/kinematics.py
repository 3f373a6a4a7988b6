"""What each robot's drive does with a command: the velocity it can reach in one control step.

Policies say where each robot should head and how fast (a `Command`); the drive turns that into
what the robot really does this step, whichever policy spoke. Four models (scenario `drive`,
docs/kinematics.md), each applied to all of its robots at once over arrays:

- `omni`: the command as given (clipped to the robot's top speed).
- `unicycle`, the thesis's equation (1): x' = v cos(theta), y' = v sin(theta), theta' = W,
  |W| <= max_turn_rate, |v'| <= max_accel.
- `diff_drive`: two wheels `track_width` apart, v = (vr + vl) / 2, W = (vr - vl) / track_width,
  |vl|, |vr| <= max_wheel_speed, |vl'|, |vr'| <= max_wheel_accel. It turns on the spot, and
  backs up when told a negative speed (unless `reverse: false`).
- `ackermann`, the kinematic bicycle: W = v tan(steer) / wheelbase, |steer| <= max_steer,
  |steer'| <= max_steer_rate, |v'| <= max_accel, v >= 0 unless `reverse`. It cannot turn
  standing.

The diff drive's and the car's turn rates cannot change at once (wheel acceleration, steering
rate), so they aim at the commanded heading no faster than they can still stop turning on it
(W = sqrt(2 A |error|), A their angular acceleration): without that they overshoot and weave.
A robot that arrives on its goal is braked: at once for omni and for a unicycle without
max_accel, else as hard as the drive can (so it may roll past its goal; steering slows it down
ahead of the goal, `brake_decel`). A policy that declares `commands_parked` commands arrived
robots itself, and its commands go through the drive like any other.

`reach` describes, per robot, the velocities the drive can take in the next step (an arc of
headings times a band of speeds): what a policy needs to plan only velocities the robot can fly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scenario.schema import robot_drive
from .types import Command

MODELS = ("omni", "unicycle", "diff_drive", "ackermann")
# s over which a car closes its heading error: a car cannot swing onto a heading in one step,
# and aiming to made it orbit goals it could reach (measured on a goal 3 m to the side: 0.3 and
# 0.6 s orbit, 1 s arrives); closing in about a second follows an arc much as pure pursuit does
CAR_HEADING_TIME = 1.0
# rad: within this of its heading a diff drive gets up to speed before it turns (Kinematics._diff_drive)
SPEED_FIRST = np.radians(30.0)
# m/s: a car slower than this stands: it turns only as far as it moves, and which way it
# drives is told from its heading error instead
STANDING = 1e-9
# m/s: the least speed the steering's reach is computed at, so a standing car can still
# start to turn its wheels
STEER_SPEED_FLOOR = 1e-6


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles to [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class Reach:
    """The velocities each robot's drive can take in the next step: headings in
    [heading + turn_lo, heading + turn_hi] (rad) and signed speeds in [speed_lo, speed_hi]
    (m/s, negative only for a robot that may back up: a car with `reverse`, a diff drive).
    Unlimited drives have an infinite span."""

    heading: np.ndarray
    turn_lo: np.ndarray
    turn_hi: np.ndarray
    speed_lo: np.ndarray
    speed_hi: np.ndarray
    limited: np.ndarray          # robots whose drive limits anything
    # m/s, or inf: where finite, the headings are not an arc but the parabola of velocities
    # whose turn drifts at most eps/2 (Kinematics.trackable); turn_lo/hi are then unused
    drift: np.ndarray | None = None
    # m/s, or inf: the speed up to which the drift bound holds; beyond it the turn narrows down
    # to straight ahead at speed_hi (a diff drive: faster, its wheels have less left to turn)
    turn_speed: np.ndarray | None = None


def drives_of(scenario) -> list:
    return [robot_drive(r, scenario.world) for r in scenario.robots]


def turn_radius(scenario) -> np.ndarray:
    """m: the tightest circle each robot can drive (0 for all but a car)."""
    return np.array([d.wheelbase / np.tan(np.radians(d.max_steer)) if d.model == "ackermann" else 0.0
                     for d in drives_of(scenario)], float)


def brake_decel(scenario) -> np.ndarray:
    """m/s^2 each robot can brake at (inf where its drive stops at once): steering uses it to
    slow down ahead of the goal instead of rolling past it."""
    out = np.full(len(scenario.robots), np.inf)
    for k, d in enumerate(drives_of(scenario)):
        if d.model == "unicycle" and d.max_accel is not None:
            out[k] = d.max_accel
        elif d.model == "diff_drive":
            out[k] = d.max_wheel_accel
        elif d.model == "ackermann":
            out[k] = d.max_accel
    return out


class Kinematics:
    def __init__(self, scenario):
        robots = scenario.robots
        drives = drives_of(scenario)
        self.model = np.array([MODELS.index(d.model) for d in drives], np.int8)
        self.driven = self.model != 0                          # every drive but omni
        n = len(robots)

        def per(model, field, default=np.inf, scale=1.0):
            return np.array([getattr(d, field) * scale if d.model == model and getattr(d, field, None) is not None
                             else default for d in drives], float)
        uni = self.model == 1
        self.w_max = np.where(uni, np.radians(per("unicycle", "max_turn_rate")), np.inf)
        self.a_max = np.where(uni, per("unicycle", "max_accel"), np.inf)
        self.top = np.array([r.top_speed for r in robots], float)
        self.active = bool(self.driven.any())
        # the robot starts as the scenario places it: its own heading and nominal speed, or
        # standing where its drive says `start: rest`
        self.heading = np.radians([r.heading for r in robots]).astype(float)
        rest = np.array([getattr(d, "start", "moving") == "rest" for d in drives], bool)
        self.speed = np.where(rest, 0.0, np.array([r.speed for r in robots], float))
        self.turn = np.zeros(n)                                # rad/s now (diff drive, car)
        self.diff = np.flatnonzero(self.model == 2)
        self.car = np.flatnonzero(self.model == 3)
        d = self.diff
        self.track = per("diff_drive", "track_width", 1.0)[d]
        self.wheel_max = per("diff_drive", "max_wheel_speed")[d]
        self.wheel_acc = per("diff_drive", "max_wheel_accel")[d]
        self.diff_reverse = np.array([getattr(x, "reverse", False) for x in drives], bool)[d]
        v = np.minimum(self.speed[d], self.wheel_max)
        self.wheels = np.column_stack((v, v))                  # (left, right) m/s
        c = self.car
        self.wheelbase = per("ackermann", "wheelbase", 1.0)[c]
        self.steer_max = np.radians(per("ackermann", "max_steer", 0.0))[c]
        self.steer_rate = np.radians(per("ackermann", "max_steer_rate", 0.0))[c]
        self.car_acc = per("ackermann", "max_accel")[c]
        self.reverse = np.array([getattr(x, "reverse", False) for x in drives], bool)[c]
        self.steer = np.zeros(len(c))
        self._direct: tuple[np.ndarray, np.ndarray] | None = None

    def drive_directly(self, robots: np.ndarray, inputs: np.ndarray) -> None:
        """Next step only, give `robots` their drive's own inputs instead of a heading and speed
        (a learning agent's action, envs/): a diff drive's (left, right) wheel speeds, a car's
        (speed, steering angle in rad). Still within the drive's limits; other models ignore it."""
        self._direct = (np.asarray(robots, np.int64), np.asarray(inputs, float).reshape(-1, 2))

    def _direct_rows(self, group: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows of `group` driven directly this step, their inputs)."""
        if self._direct is None or not len(group):
            return np.empty(0, np.int64), np.empty((0, 2))
        robots, inputs = self._direct
        pos = np.searchsorted(group, robots)
        hit = (pos < len(group)) & (group[np.minimum(pos, len(group) - 1)] == robots)
        return pos[hit], inputs[hit]

    # --- what the world starts with ---------------------------------------------------------
    def initial_velocity(self, preferred: np.ndarray) -> np.ndarray:
        """The robots' velocities at t = 0: a driven robot moves as it is placed (its heading,
        its nominal speed, or standing with `start: rest`); an omni one already on its preferred
        velocity, as always."""
        if not self.active:
            return preferred
        out = preferred.copy()
        h = self.heading[self.driven]
        out[self.driven] = self.speed[self.driven, None] * np.column_stack((np.cos(h), np.sin(h)))
        return out

    # --- one step ----------------------------------------------------------------------------
    def limit(self, cmd: Command, braked: np.ndarray, dt: float) -> Command:
        """The reachable command nearest `cmd` from the previous state, per robot; `braked`
        robots (arrived ones, unless the policy commands them) are stopped as hard as their
        drive can."""
        if not self.active:
            if braked.any() and cmd.speed[braked].any():
                cmd = cmd.copy()
                cmd.speed[braked] = 0.0
            return cmd
        target = np.where(braked, 0.0, cmd.speed)
        # a parked driven robot stays facing as it is; an omni one takes the heading it is told
        turn = np.where(braked & self.driven, 0.0, wrap(cmd.heading - self.heading))
        max_turn = self.w_max * dt
        heading = np.where(np.isfinite(max_turn), wrap(self.heading + np.clip(turn, -max_turn, max_turn)),
                           np.where(braked & self.driven, self.heading, cmd.heading))
        dv = self.a_max * dt
        speed = np.clip(target, self.speed - dv, self.speed + dv)
        speed = np.clip(np.where(np.isfinite(dv), speed, target), 0.0, self.top)
        turn_rate = np.zeros(len(speed))
        if len(self.diff):
            self._diff_drive(cmd, braked, dt, heading, speed, turn_rate)
        if len(self.car):
            self._ackermann(cmd, braked, dt, heading, speed, turn_rate)
        self.heading, self.speed, self.turn = heading, speed, turn_rate
        self._direct = None
        return Command(heading.copy(), speed.copy())

    def _diff_drive(self, cmd, braked, dt, heading, speed, turn_rate) -> None:
        """Wheel speeds for the commanded heading and speed, within the wheels' limits: the
        forward speed first, the turn with what the wheels have left; each wheel then changes by
        at most max_wheel_accel * dt. A negative speed backs the robot up with its body on the
        commanded heading (forward only without `reverse`): told so, a robot pressed from ahead
        gets away without first turning its back to the one pressing it."""
        d, L = self.diff, self.track
        told = np.where(self.diff_reverse, cmd.speed[d], np.maximum(cmd.speed[d], 0.0))
        err = wrap(cmd.heading[d] - self.heading[d])
        err = np.where(braked[d], 0.0, err)
        alpha = 2.0 * self.wheel_acc / L                        # rad/s^2 the wheels can turn it up
        w_des = np.sign(err) * np.minimum(np.abs(err) / dt, np.sqrt(2.0 * alpha * np.abs(err)))
        # full speed within 30 deg of the heading (it turns while it drives, as a unicycle
        # does), slower beyond, on the spot beyond 90 deg; the turn takes what the wheels have
        # left beside that speed
        slow = np.clip(np.cos(err) / np.cos(np.pi / 6), 0.0, 1.0)
        v_des = np.where(braked[d], 0.0, np.sign(told) * np.minimum(np.abs(told) * slow,
                                                                      np.minimum(self.wheel_max, self.top[d])))
        w_cap = 2.0 * (self.wheel_max - np.abs(v_des)) / L
        w_des = np.clip(w_des, -w_cap, w_cap)
        rows, wheels_in = self._direct_rows(d)
        speed_first = np.abs(err) <= SPEED_FIRST
        if len(rows):
            speed_first[rows] = False
            want = np.clip(wheels_in, -self.wheel_max[rows, None], self.wheel_max[rows, None])
            mean = (want[:, 0] + want[:, 1]) / 2
            v_des[rows] = np.where(braked[d[rows]], 0.0, np.where(self.diff_reverse[rows], mean, np.maximum(mean, 0.0)))
            w_des[rows] = np.where(braked[d[rows]], 0.0, (want[:, 1] - want[:, 0]) / L[rows])
        # each wheel changes by dv -+ dw L / 2, so |dv| + |dw| L / 2 <= max_wheel_accel dt: one
        # budget for both. Braking takes it first (a robot told to slow down must, and how fast
        # it stops is what the policies count on), and so does the speed within SPEED_FIRST of
        # the heading; else the turn (it faces where it goes first). Turning first there too,
        # a diff drive told 0.15 m/s at 20 deg from standing lagged 0.06 m behind that velocity
        # for good, whatever its planning eps (tests/test_drives.py)
        budget = self.wheel_acc * dt
        v0 = (self.wheels[:, 0] + self.wheels[:, 1]) / 2
        w0 = (self.wheels[:, 1] - self.wheels[:, 0]) / L
        dv_des, dw_des = v_des - v0, w_des - w0
        # speed first only while the turn is not braking: slowing a turn down is what stops the
        # robot on its heading, and starved of it, one turning into a dead end at 0.8 m/s swung
        # past its heading into the wall
        speed_first &= ~((np.abs(w_des) < np.abs(w0)) | (w_des * w0 < 0))
        # through zero (backing up to driving forward, or back) is braking first, too
        brake = (np.abs(v_des) < np.abs(v0)) | (v_des * v0 < 0) | speed_first
        dv = np.where(brake, np.clip(dv_des, -budget, budget), 0.0)
        dw = np.clip(dw_des, -(budget - np.abs(dv)) * 2 / L, (budget - np.abs(dv)) * 2 / L)
        dv = np.where(brake, dv, np.clip(dv_des, -(budget - np.abs(dw) * L / 2), budget - np.abs(dw) * L / 2))
        v, w = v0 + dv, w0 + dw
        wheels = np.column_stack((v - w * L / 2, v + w * L / 2))
        wheels = np.clip(wheels, -self.wheel_max[:, None], self.wheel_max[:, None])
        self.wheels = wheels
        w = (wheels[:, 1] - wheels[:, 0]) / L
        heading[d] = wrap(self.heading[d] + w * dt)
        speed[d] = (wheels[:, 0] + wheels[:, 1]) / 2
        turn_rate[d] = w

    def _ackermann(self, cmd, braked, dt, heading, speed, turn_rate) -> None:
        """Speed and steering for the commanded heading: the steering turns at most
        max_steer_rate * dt toward the angle that turns the car onto the heading (no faster
        than it can still straighten on it), the speed changes by at most max_accel * dt. A
        car that may reverse backs up when the heading is more than 100 deg behind it."""
        c, L = self.car, self.wheelbase
        v0 = self.speed[c]
        err = wrap(cmd.heading[c] - self.heading[c])
        back = self.reverse & (np.where(np.abs(v0) > STANDING, v0 < 0, np.abs(err) > np.radians(100.0)))
        err = np.where(back, wrap(err + np.pi), err)            # error of the direction of travel
        err = np.where(braked[c], 0.0, err)
        v_des = np.where(braked[c], 0.0, cmd.speed[c] * np.maximum(np.cos(err), 0.3))
        v_des = np.minimum(v_des, self.top[c]) * np.where(back, -1.0, 1.0)
        rows, car_in = self._direct_rows(c)
        if len(rows):
            v_des[rows] = np.where(braked[c[rows]], 0.0, np.minimum(car_in[:, 0], self.top[c[rows]]))
        dv = self.car_acc * dt
        v = np.clip(v_des, v0 - dv, v0 + dv)
        v = np.where(self.reverse, v, np.maximum(v, 0.0))
        moving = np.maximum(np.abs(v), STEER_SPEED_FLOOR)
        alpha = moving * self.steer_rate / L                    # rad/s^2 the steering gives at this speed
        w_des = np.sign(err) * np.minimum(np.abs(err) / max(dt, CAR_HEADING_TIME), np.sqrt(2.0 * alpha * np.abs(err)))
        sign = np.where(v < 0, -1.0, 1.0)
        want = np.arctan(L * w_des / moving) * sign
        rows, car_in = self._direct_rows(c)
        if len(rows):
            want[rows] = car_in[:, 1]
        ds = self.steer_rate * dt
        steer = np.clip(np.clip(want, self.steer - ds, self.steer + ds), -self.steer_max, self.steer_max)
        self.steer = steer
        w = v * np.tan(steer) / L
        heading[c] = wrap(self.heading[c] + w * dt)
        speed[c] = v
        turn_rate[c] = w

    # --- what a policy may plan with ----------------------------------------------------------
    def arc_speed(self, rho: np.ndarray) -> np.ndarray:
        """m/s: the fastest each robot can drive round a circle of radius `rho` (inf where any
        speed can: omni robots, and cars, whose turn rate grows with their speed). A unicycle
        turns at max_turn_rate, so rho max_turn_rate; a diff drive turns with what its wheels
        have left beside its speed, 2 (max_wheel_speed - v) / track_width, so
        2 max_wheel_speed rho / (track_width + 2 rho)."""
        out = np.full(len(self.heading), np.inf)
        uni = self.model == 1
        out[uni] = self.w_max[uni] * rho[uni]
        d = self.diff
        if len(d):
            out[d] = 2.0 * self.wheel_max * rho[d] / (self.track + 2.0 * rho[d])
        return out

    def reach(self, dt: float) -> Reach:
        """The velocities each drive can take next step (see `Reach`), from the present state."""
        n = len(self.heading)
        inf = np.full(n, np.inf)
        lo, hi = -inf.copy(), inf.copy()
        s_lo, s_hi = np.zeros(n), self.top.copy()
        uni = self.model == 1
        lo[uni], hi[uni] = -self.w_max[uni] * dt, self.w_max[uni] * dt
        dv = self.a_max[uni] * dt
        s_lo[uni] = np.maximum(self.speed[uni] - dv, 0.0)
        s_hi[uni] = np.minimum(self.speed[uni] + dv, self.top[uni])
        d = self.diff
        if len(d):
            L, step = self.track, self.wheel_acc * dt
            w_max = 2.0 * self.wheel_max / L
            w0 = (self.wheels[:, 1] - self.wheels[:, 0]) / L
            v0 = (self.wheels[:, 0] + self.wheels[:, 1]) / 2
            lo[d] = np.clip(w0 - 2.0 * step / L, -w_max, w_max) * dt
            hi[d] = np.clip(w0 + 2.0 * step / L, -w_max, w_max) * dt
            s_lo[d] = np.maximum(v0 - step, np.where(self.diff_reverse, -np.minimum(self.wheel_max, self.top[d]), 0.0))
            s_hi[d] = np.minimum(np.minimum(v0 + step, self.wheel_max), self.top[d])
        c = self.car
        if len(c):
            L, ds, dv = self.wheelbase, self.steer_rate * dt, self.car_acc * dt
            v0 = self.speed[c]
            sv_lo = np.where(self.reverse, v0 - dv, np.maximum(v0 - dv, 0.0))
            sv_hi = np.minimum(v0 + dv, self.top[c])
            s_lo[c], s_hi[c] = sv_lo, sv_hi
            st_lo = np.tan(np.maximum(self.steer - ds, -self.steer_max)) / L * dt
            st_hi = np.tan(np.minimum(self.steer + ds, self.steer_max)) / L * dt
            corners = np.stack([sv_lo * st_lo, sv_lo * st_hi, sv_hi * st_lo, sv_hi * st_hi])
            lo[c], hi[c] = corners.min(axis=0), corners.max(axis=0)
        return Reach(self.heading.copy(), lo, hi, s_lo, s_hi, self.driven.copy())

    def trackable(self, dt: float, eps: float | np.ndarray) -> Reach:
        """The velocities each drive can track within `eps` metres (NH-ORCA, Alonso-Mora et al.
        2010), as a `Reach`: the headings whose turn drifts at most eps/2 and the speeds whose
        change lags at most eps/2 (a diff drive: the next step's reach of speeds).

        Turning through phi at rate W at speed s leaves the robot s (1 - cos phi) / W to the
        side of the straight line it was told to take. For a unicycle and a diff drive, whose W
        does not grow with speed, s (1 - cos phi) <= c = eps W / 2 is, in the robot's frame
        (x ahead, y to the left), y^2 <= 2 c x + c^2: the inside of a parabola round the
        heading, convex, and the same whatever the speed now (`drift` = c). A car's W is
        v tan(max_steer) / wheelbase, so its bound is an angle, arccos(1 - eps tan(max_steer)
        / (2 wheelbase)), whatever its speed: a wedge, as `reach` gives, never narrower than the
        next step's. Changing the speed by dv at acceleration a lags dv^2 / (2 a): dv <=
        sqrt(a eps). W is max_turn_rate for a unicycle, what the wheels have left beside the
        present speed for a diff drive.
        """
        r = self.reach(dt)
        n = len(self.heading)
        v = np.abs(self.speed)
        w = np.full(n, np.inf)
        uni = self.model == 1
        w[uni] = self.w_max[uni]
        d, c = self.diff, self.car
        if len(d):
            # what the wheels have left beside the present speed, but no more than the mean
            # rate of a quarter turn from rest at the wheels' acceleration (bang-bang, 2 sqrt
            # (phi / alpha) for phi = pi / 2): a standing diff drive's 2 max_wheel_speed /
            # track_width is a peak it takes most of a second to reach, and counting on it
            # planned it onto headings behind it it then spent that second turning to
            alpha = 2.0 * self.wheel_acc / self.track
            w[d] = np.minimum(2.0 * np.maximum(self.wheel_max - v[d], 0.0) / self.track,
                              np.sqrt(alpha * np.pi / 2.0) / 2.0)
        drift = np.where(np.isfinite(w) & (self.model != 3), eps * w / 2.0, np.inf)
        lo, hi = r.turn_lo.copy(), r.turn_hi.copy()
        if len(c):
            e = np.broadcast_to(np.asarray(eps, float), (n,))[c]
            theta = np.arccos(np.clip(1.0 - e * np.tan(self.steer_max) / (2.0 * self.wheelbase), -1.0, 1.0))
            standing = np.abs(self.speed[c]) < STANDING   # a car turns only as far as it moves
            lo[c] = np.where(standing, r.turn_lo[c], np.minimum(r.turn_lo[c], -theta))
            hi[c] = np.where(standing, r.turn_hi[c], np.maximum(r.turn_hi[c], theta))
        # speeds: changes that lag at most eps/2 (dv^2 / (2 a) <= eps/2, dv <= sqrt(a eps)),
        # except for a diff drive, whose speed and turn draw on one wheel budget: planning its
        # speed ahead of the next step's reach starves the turn (measured, docs/avoidance.md
        # "Drives"), so its speeds stay within that reach
        acc = np.full(n, np.inf)
        acc[uni] = self.a_max[uni]
        if len(c):
            acc[c] = self.car_acc
        dv = np.sqrt(acc * eps)
        finite = np.isfinite(acc)
        s_lo = np.where(finite, np.minimum(r.speed_lo, self.speed - dv), r.speed_lo)
        s_hi = np.where(finite, np.maximum(r.speed_hi, self.speed + dv), r.speed_hi)
        backs = np.zeros(n, bool)
        backs[c] = self.reverse
        backs[d] = self.diff_reverse
        s_lo = np.where(backs, s_lo, np.maximum(s_lo, 0.0))
        s_hi = np.minimum(s_hi, self.top)
        if len(d):
            s_hi[d] = np.minimum(s_hi[d], self.wheel_max)
        # a diff drive speeding up beyond its present speed has less left to turn with
        # (2 (max_wheel_speed - v) / track_width): above that speed, the parabola narrows to
        # straight ahead at the fastest speed (priority_orca.reach_set). Turning at its present
        # speed's rate, a robot at 1 m/s planned to 1.15 m/s at 10 deg off its heading missed
        # that velocity by 0.07 m with eps 0.06 (its wheels had 0.05 m/s left to turn with)
        turn_speed = np.full(n, np.inf)
        if len(d):
            turn_speed[d] = v[d]
        return Reach(r.heading, lo, hi, s_lo, s_hi, r.limited, drift, turn_speed)

"""Written controllers on the radar: a wall follower and Bug2 that keep their distance by the 8
ray ranges, with a guard against movers.

They read the ``radar+pose`` observation (``neatnc_mj.task.episode.observe``): the 8 radar
readings (ray k at heading + k x 45 deg, distance / ``RADAR_RANGE``, 1.0 for nothing), the
robot's pose and the goal. What each takes from the pose and goal:

* ``RadarWallFollower`` keeps a wall on one hand (right or left) at ``WallParams.distance``
  on the ranges alone. The pose serves as odometry (its own motion between two steps, for the
  mover guard, and the turn it made rounding a corner); the goal only once it is within the
  radar's reach (1 m) with the rays towards it clear, where it drives at it, as the cells'
  wall follower does once the goal is in its place grid.
* ``RadarBug2`` is Lumelsky and Stepanov's Bug2 (1987): along the M-line, the segment from
  the start to the goal, until an obstacle blocks it (the hit point); round the obstacle with
  the wall follower until it is back on the M-line nearer the goal than the hit point, with
  the way to the goal free; then along the M-line again.

The mover guard (``MoverGuard``): a range that closes faster than the robot's own motion
explains (from the pose: its translation along the ray, on the rays where that is exact), or a
hit where a ray of the last steps saw free space, is something moving; the robot stops and
waits while it is in front, and turns away from anything within ``GuardParams.near``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from neatnc_mj.world.robot import N_RADAR, OMEGA_MAX, RADAR_RANGE, RADIUS, V_MAX

ANGLES = np.arange(N_RADAR) * (2 * math.pi / N_RADAR)
"""Ray k's direction in the robot's frame (rad, counter-clockwise from ahead)."""
RAY_DIRS = np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
MIRROR = np.array([0, 7, 6, 5, 4, 3, 2, 1])
"""Ray k of a left hand is ray ``MIRROR[k]`` of the mirrored (right-hand) view."""
F, FL, L, BL, B, BR, R, FR = range(N_RADAR)
"""The rays of a right hand's view: ahead, ahead-left, left, ..., right, ahead-right."""


def ahead_of(half_width: float) -> np.ndarray:
    """The rays within ``half_width`` (rad) of ahead."""
    return np.abs((ANGLES + math.pi) % (2 * math.pi) - math.pi) <= half_width + 1e-9


GOAL_VIEW = 1.0
"""How near (m) the goal must be for the wall follower to drive at it: the radar's reach, as
the cells' place grid sees the goal within 1 m."""


def wrap(a: float) -> float:
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def command(omega: float, v: float) -> tuple[float, float]:
    """A yaw rate (rad/s, left +) and a speed (m/s) as the two outputs (``robot.commands``)."""
    turn = max(-1.0, min(1.0, omega / OMEGA_MAX))
    return turn, max(-1.0, min(1.0, 2.0 * v / V_MAX - 1.0))


@dataclass(frozen=True)
class Scan:
    """One ``radar+pose`` observation: ranges (m, ``inf`` for nothing), pose and goal."""

    ranges: np.ndarray
    pose: np.ndarray
    goal: np.ndarray

    @classmethod
    def read(cls, inputs: Sequence[float]) -> Scan:
        x = np.asarray(inputs, dtype=np.float64)
        r = x[:N_RADAR] * RADAR_RANGE
        r = np.where(x[:N_RADAR] >= 1.0, np.inf, r)
        return cls(r, x[N_RADAR : N_RADAR + 3], x[N_RADAR + 3 : N_RADAR + 5])

    def goal_local(self) -> tuple[float, float]:
        """The goal's distance (m) and bearing (rad, left +) from the robot."""
        d = self.goal - self.pose[:2]
        return float(np.hypot(*d)), wrap(math.atan2(d[1], d[0]) - self.pose[2])

    def points(self) -> np.ndarray:
        """(k, 2) the rays' hit points in the robot's frame (rays that hit only)."""
        hit = np.isfinite(self.ranges)
        return RAY_DIRS[hit] * self.ranges[hit, None]

    def clear_towards(self, dist: float, bearing: float, margin: float) -> bool:
        """Whether no hit point lies within ``margin`` of the segment from the robot to the
        point ``dist`` away at ``bearing`` (nor a ray straight at it stops short)."""
        u = np.array([math.cos(bearing), math.sin(bearing)])
        pts = self.points()
        if len(pts):
            along = pts @ u
            across = np.abs(pts @ np.array([-u[1], u[0]]))
            inside = (along > 0) & (along < dist + margin)
            if (inside & (across < margin)).any():
                return False
        k = int(round(bearing / (2 * math.pi / N_RADAR))) % N_RADAR
        return bool(self.ranges[k] > dist or abs(wrap(bearing - ANGLES[k])) > 0.3)


@dataclass(frozen=True)
class GuardParams:
    """The mover guard's figures."""

    near: float = 0.27
    """Range (m, from the robot's centre) within which anything is turned away from."""
    closing: float = 0.012
    """How much faster (m a step) than its own motion explains a range must close to count as
    something moving."""
    jump: float = 0.12
    """A range closing by more than this in one step is an edge coming into view, not motion."""
    reach: float = 0.8
    """Only ranges within this (m) are watched."""
    wait: int = 8
    """Steps to stay stopped after the last closing range seen in front."""
    front: float = 1.2
    """Half-width (rad) of the front sector where something closing stops the robot; closing
    from outside it, the robot goes on (away)."""
    max_turn: float = 0.012
    """Above this heading change (rad a step) the ranges are not compared (a turn sweeps them)."""
    still: float = 0.002
    """Below this translation (m a step) and ``still_turn`` the robot counts as standing."""
    still_turn: float = 0.005
    """(rad a step)."""
    memory: int = 10
    """With ``memory`` > 0 the guard also compares each hit with the free space the rays of
    the last ``memory`` steps saw (in the world frame, by the pose): a hit where a ray saw
    nothing moments ago is something that moved there, whatever the robot did meanwhile."""
    tolerance: float = 0.01
    """How near (m) a point behind a hit must lie to a ray's free stretch to count as in it."""
    depth: float = 0.05
    """How far (m) behind the hit that point lies."""
    end: float = 0.05
    """A free stretch counts short of its ray's hit by this (m)."""


class MoverGuard:
    """Spots ranges that close faster than the robot's motion explains, and says what to do."""

    def __init__(self, p: GuardParams) -> None:
        self.p = p
        self.prev: Scan | None = None
        self.waiting = 0
        self.moving = np.zeros(N_RADAR, dtype=bool)
        """The rays that saw something moving at the last step."""
        self.free: deque[np.ndarray] = deque(maxlen=max(1, p.memory))
        """The free stretches of the last scans: rows of origin x, y, direction x, y, length."""

    def update(self, s: Scan) -> None:
        """Compare ``s`` with the previous scan. A static surface's range changes by exactly
        the robot's translation along the ray where the ray runs along the translation (ahead
        and behind for a robot driving straight) or where the robot stands still (every ray);
        on the other rays it depends on the surface's slant, so they are not watched while
        the robot moves."""
        p, prev = self.p, self.prev
        self.prev = s
        self.moving[:] = False
        if prev is None:
            return
        dtheta = wrap(float(s.pose[2] - prev.pose[2]))
        c, sn = math.cos(prev.pose[2]), math.sin(prev.pose[2])
        dx, dy = s.pose[:2] - prev.pose[:2]
        local = np.array([c * dx + sn * dy, -sn * dx + c * dy])
        if abs(dtheta) < p.still_turn and float(np.hypot(*local)) < p.still:
            watch = np.ones(N_RADAR, dtype=bool)
        elif abs(dtheta) < p.max_turn and abs(local[1]) < 0.2 * abs(local[0]):
            watch = np.isin(np.arange(N_RADAR), (F, B))
        else:
            watch = np.zeros(N_RADAR, dtype=bool)
        own = RAY_DIRS @ local  # the translation along each ray
        with np.errstate(invalid="ignore"):
            excess = (prev.ranges - own) - s.ranges
            self.moving = (
                watch
                & np.isfinite(excess)
                & (excess > p.closing)
                & (excess < p.jump)
                & (s.ranges < p.reach)
            )
        if p.memory:
            self.moving |= self._carved(s)
        if (self.moving & ahead_of(p.front)).any():
            self.waiting = p.wait
        elif self.waiting:
            self.waiting -= 1

    def _carved(self, s: Scan) -> np.ndarray:
        """The rays whose hit lies in free space that a ray of the last scans saw through."""
        p = self.p
        a = ANGLES + s.pose[2]
        dirs = np.column_stack([np.cos(a), np.sin(a)])
        reach = np.where(np.isfinite(s.ranges), s.ranges, RADAR_RANGE)
        out = np.zeros(N_RADAR, dtype=bool)
        if self.free:
            seg = np.vstack(self.free)
            hit = np.isfinite(s.ranges) & (s.ranges < p.reach)
            # a point ``depth`` behind each hit: inside whatever was hit, so that a ray that
            # grazed a wall's face earlier does not count, while one through a mover's place does
            pts = s.pose[:2] + dirs[hit] * (s.ranges[hit, None] + p.depth)
            rel = pts[:, None, :] - seg[None, :, :2]
            along = (rel * seg[None, :, 2:4]).sum(-1)
            across = np.abs(rel[..., 0] * seg[None, :, 3] - rel[..., 1] * seg[None, :, 2])
            inside = (along > RADIUS) & (along < seg[None, :, 4] - p.end) & (across < p.tolerance)
            out[np.flatnonzero(hit)] = inside.any(1)
        self.free.append(np.column_stack([np.tile(s.pose[:2], (N_RADAR, 1)), dirs, reach]))
        return out

    def act(self, s: Scan) -> tuple[float, float] | None:
        """A command (yaw rate, speed) that overrides the controller's, or None."""
        k = int(np.argmin(s.ranges))
        if s.ranges[k] < self.p.near:
            a = wrap(float(ANGLES[k]))
            away = -1.0 if a > 0 else 1.0  # turn so that it falls behind
            if abs(a) < math.pi / 2 - 0.1:  # ahead: on the spot
                return away * OMEGA_MAX, 0.0
            return 0.5 * away * OMEGA_MAX, V_MAX  # beside or behind: get away ahead
        if self.waiting:
            return 0.0, 0.0
        return None


@dataclass(frozen=True)
class WallParams:
    """The wall follower's figures (m, rad, per second)."""

    distance: float = 0.40
    """Distance (m) kept between the robot's centre and the wall on its hand."""
    front: float = 0.65
    """A wall ahead nearer than this (m) turns the robot away from its hand."""
    front_diag: float = 0.45
    """So does a wall ahead on its hand (the diagonal ray) nearer than this (m)."""
    front_clear: float = 0.90
    """It turns until the way ahead is clear this far (m)."""
    stop: float = 0.35
    """A wall ahead this near (m) turns it on the spot."""
    corner_speed: float = 0.30
    """Speed (m/s) while turning away from a wall ahead that is not near."""
    lost: float = 0.85
    """A wall on the hand farther than this (m) is lost: round its end."""
    gain: float = 1.5
    """Heading (rad) asked per metre off the kept distance."""
    max_angle: float = 0.6
    """The largest heading (rad) towards or away from the wall it asks."""
    steer: float = 2.5
    """Yaw rate (rad/s) per radian of heading error."""
    round_margin: float = 0.05
    """The arc around a wall's end has a radius (m) of ``distance`` plus this."""
    round_speed: float = 0.30
    """Speed (m/s) along that arc."""
    search: float = 0.3
    """Yaw rate (rad/s) towards the hand while no wall is in sight."""
    guard: GuardParams = field(default_factory=GuardParams)


class RadarWallFollower:
    """Keeps a wall on one hand at a distance on the 8 ranges; at the goal once it is near and
    clear; with the mover guard."""

    def __init__(self, p: WallParams | None = None, hand: str = "right") -> None:
        if hand not in ("right", "left"):
            raise ValueError(f"hand must be 'right' or 'left', got {hand!r}")
        self.p = p if p is not None else WallParams()
        self.hand = hand
        self.sign = 1.0 if hand == "right" else -1.0
        """+1: the right hand's view as is; -1: mirrored (ranges and yaw)."""
        self.guard = MoverGuard(self.p.guard)
        self.turning = False
        self.rounding = False
        self.rounded = 0.0
        self._heading: float | None = None
        self.mode = "start"
        """What the last step did: guard, goal, turn, round, along, straight or search."""

    def activate(self, inputs: Sequence[float]) -> tuple[float, float]:
        s = Scan.read(inputs)
        self.guard.update(s)
        cmd = self.guard.act(s)
        if cmd is not None:
            self.mode = "guard"
            return command(*cmd)
        dist, bearing = s.goal_local()
        if dist < GOAL_VIEW and s.clear_towards(dist, bearing, RADIUS + 0.05):
            self.mode = "goal"
            return command(*self.toward(bearing, s))
        return command(*self.follow(s))

    def toward(self, bearing: float, s: Scan) -> tuple[float, float]:
        """At a bearing: turn to it, at speed once it is near the nose."""
        self.turning = self.rounding = False
        omega = max(-OMEGA_MAX, min(OMEGA_MAX, self.p.steer * bearing))
        return omega, V_MAX * max(0.0, math.cos(bearing)) ** 4

    def follow(self, s: Scan) -> tuple[float, float]:
        """One step of wall following (yaw rate, speed) in the scan's own frame."""
        r = s.ranges if self.sign > 0 else s.ranges[MIRROR]
        omega, v = self._right_hand(r, float(s.pose[2]) * self.sign)
        return omega * self.sign, v

    def _right_hand(self, r: np.ndarray, heading: float) -> tuple[float, float]:
        p = self.p
        last, self._heading = self._heading, heading
        turn = wrap(heading - last) if last is not None else 0.0
        side = r[R] < p.lost
        diag = r[FR] < p.lost * math.sqrt(2)
        blocked = r[F] < p.front or r[FR] < p.front_diag
        if self.turning and r[F] > p.front_clear and r[FR] > p.front_diag:
            self.turning = False
        if self.turning or blocked:  # a wall ahead: arc away from the hand, on the spot if near
            self.turning, self.rounding, self.mode = True, False, "turn"
            v = p.corner_speed * min(1.0, max(0.0, (r[F] - p.stop) / (p.front - p.stop)))
            return OMEGA_MAX, v
        if self.rounding:
            self.rounded += turn
            if side and diag and self.rounded < -0.7 or self.rounded < -2 * math.pi:
                self.rounding = False
            else:
                self.mode = "round"
                err = 0.0 if not side else p.distance - r[R]
                return -p.round_speed / (p.distance + p.round_margin) + 2.0 * err, p.round_speed
        self.mode = "along"
        if side and diag:  # the wall on the hand: its distance and our angle to it
            psi = math.atan(1.0 - math.sqrt(2.0) * r[R] / r[FR])
            if np.isfinite(r[BR]):
                psi = 0.5 * (psi + math.atan(math.sqrt(2.0) * r[R] / r[BR] - 1.0))
            dist = r[R] * math.cos(psi)
        elif diag:  # a wall begins ahead on the hand
            psi, dist = 0.0, r[FR] / math.sqrt(2.0)
        elif side:  # the wall ends ahead: along it, straight on
            psi, dist, self.mode = 0.0, r[R], "straight"
        elif np.isfinite(r[BR]) and r[BR] < p.lost * math.sqrt(2):  # it ended: round its end
            self.rounding, self.rounded, self.mode = True, 0.0, "round"
            return -p.round_speed / (p.distance + p.round_margin), p.round_speed
        else:  # nothing on the hand: drift towards it until a wall is found
            self.mode = "search"
            return -p.search, V_MAX
        want = -max(-p.max_angle, min(p.max_angle, p.gain * (dist - p.distance)))
        return max(-OMEGA_MAX, min(OMEGA_MAX, p.steer * (want - psi))), V_MAX

    @classmethod
    def fresh(cls) -> RadarWallFollower:
        return cls()


class RadarWallFollowerLeft(RadarWallFollower):
    """The left-hand radar wall follower."""

    @classmethod
    def fresh(cls) -> RadarWallFollowerLeft:
        return cls(hand="left")


@dataclass(frozen=True)
class Bug2Params:
    """Bug2's figures besides its wall follower's."""

    blocked: float = 0.55
    """Along the M-line, a range ahead nearer than this (m) is an obstacle: the hit point."""
    blocked_diag: float = 0.40
    """So is one of the two rays beside it nearer than this (m)."""
    line_gain: float = 2.0
    """Heading (rad) asked per metre off the M-line, back towards it."""
    leave_margin: float = 0.10
    """A leave point must be this much (m) nearer the goal than the hit point."""
    free: float = 0.8
    """The way to the goal must be clear this far (m, or to the goal) to leave the wall."""
    wall: WallParams = field(default_factory=WallParams)


class RadarBug2:
    """Bug2 (Lumelsky and Stepanov 1987) on the radar and the pose: along the M-line from the
    start to the goal; round an obstacle on one hand from the hit point until the M-line is met
    again nearer the goal with the way to it free."""

    def __init__(self, p: Bug2Params | None = None, hand: str = "right") -> None:
        self.p = p if p is not None else Bug2Params()
        self.hand = hand
        self.follower = RadarWallFollower(self.p.wall, hand)
        self.start: np.ndarray | None = None
        self.following = False
        self.hit_dist = math.inf
        """Distance (m) from the last hit point to the goal."""
        self.side = 0.0
        """The signed distance (m) to the M-line at the last step (left of it positive)."""

    def line(self, s: Scan) -> tuple[float, float]:
        """The robot's signed distance to the M-line (m) and how far along it it is (m)."""
        assert self.start is not None
        d = s.goal - self.start
        n = float(np.hypot(*d)) or 1.0
        q = s.pose[:2] - self.start
        return float(d[0] * q[1] - d[1] * q[0]) / n, float(d @ q) / n

    def activate(self, inputs: Sequence[float]) -> tuple[float, float]:
        s = Scan.read(inputs)
        if self.start is None:
            self.start = s.pose[:2].copy()
        guard = self.follower.guard
        guard.update(s)
        dist, bearing = s.goal_local()
        side, along = self.line(s)
        crossed = side * self.side <= 0.0 or abs(side) < 0.02
        self.side = side
        if self.following:
            nearer = dist < self.hit_dist - self.p.leave_margin
            on_line = crossed and 0.0 <= along <= float(np.hypot(*(s.goal - self.start)))
            if on_line and nearer and s.clear_towards(min(dist, self.p.free), bearing, RADIUS):
                self.following = False
        elif self._blocked(s) and not (dist < GOAL_VIEW and s.clear_towards(dist, bearing, RADIUS)):
            self.following, self.hit_dist = True, dist
            f = self.follower
            f.turning = f.rounding = False
        cmd = guard.act(s)
        if cmd is None:
            cmd = self.follower.follow(s) if self.following else self._along(s, side, bearing)
        return command(*cmd)

    def _blocked(self, s: Scan) -> bool:
        r, p = s.ranges, self.p
        return bool(r[F] < p.blocked or r[FL] < p.blocked_diag or r[FR] < p.blocked_diag)

    def _along(self, s: Scan, side: float, bearing: float) -> tuple[float, float]:
        """Along the M-line to the goal: at the goal's bearing, bent back towards the line."""
        assert self.start is not None
        d = s.goal - self.start
        line = math.atan2(d[1], d[0])
        want = line - max(-0.6, min(0.6, self.p.line_gain * side))
        if float(np.hypot(*(s.goal - s.pose[:2]))) < 0.5:
            want = bearing + float(s.pose[2])
        return self.follower.toward(wrap(want - float(s.pose[2])), s)

    @classmethod
    def fresh(cls) -> RadarBug2:
        return cls()


class RadarBug2Left(RadarBug2):
    """Bug2 on the radar rounding obstacles by the left hand."""

    @classmethod
    def fresh(cls) -> RadarBug2Left:
        return cls(hand="left")

"""Classical controllers on the navigation cells: what a learned navigator is compared with.

Both read the same 21 cells NEAT-NC's networks read (``neatnc_mj.physics.sensing.cells``: the 3 x 3
border grid
in the robot's frame, the 3 x 3 place grid of the goal, the goal's bearing as ``sin a, cos a`` and
the speed cell) and give the same two outputs (angular, linear in [-1, 1]; ``robot.commands``).
Nothing is trained. The border grid, row-major (row 0 on the robot's right, col 2 ahead)::

     6 7 8      left
     3 4 5      centre row (4: the robot's own cell)
     0 1 2      right
     behind  ahead

* ``WallFollower``: the right-hand rule. A wall ahead turns it left on the spot; a wall on its
  right keeps it going straight; no wall on its right arcs it right until it finds one. When the
  goal is in the place grid and nothing stands between, it drives at the goal.
* ``Bug2``: drives at the goal (its bearing from the head cells) until a wall is ahead, then
  follows that wall with the right-hand rule, and leaves it when the goal's bearing points
  into free space again, as Lumelsky and Stepanov's Bug2 leaves the wall on the line to the goal
  (the cells give a bearing, not a position, so the line is the bearing).

Each is a ``Policy`` (``activate(inputs) -> (angular, linear)``) with state for one episode;
``fresh()`` gives a new one per episode.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from neatnc_mj.physics.sensing.cells import BORDER, HEAD, PLACE
from neatnc_mj.world.mjcf import CONTROL_DT
from neatnc_mj.world.robot import OMEGA_MAX

AHEAD, RIGHT_AHEAD, RIGHT, RIGHT_BEHIND = 5, 2, 1, 0
LEFT_AHEAD, LEFT, CENTRE = 8, 7, 4

TURN = 1.0
"""Angular output of a turn (omega = OMEGA_MAX x TURN)."""
STOP = -1.0
"""Linear output of a turn on the spot (v = 0)."""
FULL = 1.0
"""Linear output at top speed."""
ARC = -0.2
"""Linear output while arcing round a corner (v = 0.4 V_MAX, a turn of 0.1 m radius)."""


def _border(inputs: Sequence[float]) -> list[bool]:
    return [x > 0.5 for x in inputs[BORDER]]


def _bearing(inputs: Sequence[float]) -> float:
    """The goal's bearing in the robot's frame (rad, left positive)."""
    s, c = inputs[HEAD]
    return math.atan2(s, c)


def _toward(bearing: float) -> tuple[float, float]:
    """Steer at a bearing: turn proportionally, slow down while it is far off the nose."""
    turn = max(-1.0, min(1.0, 2.0 * bearing))
    return turn, FULL if abs(bearing) < 0.5 else STOP


def _goal_clear(b: list[bool], bearing: float) -> bool:
    """Whether the cells towards the goal's bearing hold no obstacle."""
    if abs(bearing) < 0.4:
        return not (b[AHEAD] or b[CENTRE])
    if bearing > 0:
        return not (b[LEFT_AHEAD] or b[LEFT] or b[AHEAD])
    return not (b[RIGHT_AHEAD] or b[RIGHT] or b[AHEAD])


def _follow_right(b: list[bool]) -> tuple[float, float]:
    """One step of the right-hand rule."""
    if b[CENTRE] and not b[AHEAD]:
        return 0.0, FULL  # something at arm's length (a mover closing in): get away ahead
    if b[AHEAD]:
        return TURN, STOP  # blocked: turn left on the spot
    if b[RIGHT_AHEAD] and not b[RIGHT]:
        return 0.5 * TURN, FULL  # the wall closes in ahead on the right: ease left
    if b[RIGHT] or b[RIGHT_AHEAD]:
        return 0.0, FULL  # wall on the right: along it
    if b[RIGHT_BEHIND]:
        return -TURN, ARC  # the wall ended: round its corner
    return -0.3 * TURN, FULL  # no wall in sight: drift right until one is found


class WallFollower:
    """Right-hand wall following on the border cells, straight at the goal once it is in view."""

    def activate(self, inputs: Sequence[float]) -> tuple[float, float]:
        b = _border(inputs)
        if any(x > 0.5 for x in inputs[PLACE]):
            bearing = _bearing(inputs)
            if _goal_clear(b, bearing):
                return _toward(bearing)
        return _follow_right(b)

    @classmethod
    def fresh(cls) -> WallFollower:
        return cls()


class Bug2:
    """Drive at the goal's bearing; follow the wall (right hand) when blocked; leave it by the
    Pledge rule: once the turns made on the wall add up to no turn at all (the robot heads the way
    it headed when it met the wall) and the goal's bearing points into free space."""

    STEP_TURN = OMEGA_MAX * CONTROL_DT
    """Heading change (rad) of one control step at a turn output of 1."""

    def __init__(self) -> None:
        self.following = False
        self.turned = 0.0  # the robot's heading change since it met the wall (rad, left +)

    def activate(self, inputs: Sequence[float]) -> tuple[float, float]:
        b = _border(inputs)
        bearing = _bearing(inputs)
        if self.following:
            leave = abs(self.turned) < 0.5 and -1.2 < bearing < 1.2
            if leave and _goal_clear(b, bearing):
                self.following = False
            else:
                return self._wall(b)
        if b[AHEAD] or b[CENTRE]:
            self.following, self.turned = True, 0.0
            return self._wall(b)
        return _toward(bearing)

    def _wall(self, b: list[bool]) -> tuple[float, float]:
        turn, linear = _follow_right(b)
        self.turned += turn * self.STEP_TURN
        return turn, linear

    @classmethod
    def fresh(cls) -> Bug2:
        return cls()

"""The robot's response to a constant command from rest: speed, yaw rate and wheel slip.

Used by ``scripts/timestep_study.py`` and the tests to show that the motors bring the robot to
the commanded speed without slipping or overshooting.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from neatnc_mj.world.maze import Maze, Wall
from neatnc_mj.world.mjcf import TIMESTEP, build_model
from neatnc_mj.world.robot import ROLLING_RADIUS, wheel_speeds

OPEN = Maze(
    name="open",
    size=(8.0, 6.0),
    walls=(Wall(0, 0, 8, 0.1),),
    start=(1.0, 3.0, 0.0),
    goal=(7.5, 5.5),
    goal_radius=0.2,
    see_zone=(7.0, 5.0, 8.0, 6.0),
)
"""An open floor with one wall far away: room to drive straight for several seconds."""


@dataclass(frozen=True)
class Response:
    """Per substep from rest: planar speed (m/s), yaw rate (rad/s); the largest slip (m/s)."""

    dt: float
    speed: np.ndarray
    yaw_rate: np.ndarray
    slip: float
    """The largest planar speed of a wheel's contact point on the floor."""

    def rise(self, values: np.ndarray, target: float, fraction: float = 0.9) -> float:
        """Time (s) until ``values`` first reach ``fraction`` of ``target``."""
        hit = np.flatnonzero(values >= fraction * target)
        return float((hit[0] + 1) * self.dt) if len(hit) else float("nan")


def from_rest(v: float, omega: float, seconds: float = 1.5, timestep: float = TIMESTEP) -> Response:
    """Drive the settled robot from rest with a constant (v, omega) command."""
    from neatnc_mj.physics.simulator import STATE_SPEC, settled_state

    m = build_model(OPEN, timestep=timestep)
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, settled_state(m, d), STATE_SPEC)
    wl, wr = wheel_speeds(np.array([v]), np.array([omega]))
    d.ctrl[:] = [wl[0], wr[0]]
    ids = [m.body("robot/left_wheel").id, m.body("robot/right_wheel").id]
    vel = np.zeros(6)
    n = round(seconds / timestep)
    speed, yaw, slip = np.zeros(n), np.zeros(n), 0.0
    for i in range(n):
        mujoco.mj_step(m, d)
        speed[i] = np.hypot(d.qvel[0], d.qvel[1])
        yaw[i] = d.qvel[5]
        for b in ids:
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            contact = vel[3:] + np.cross(vel[:3], [0.0, 0.0, -ROLLING_RADIUS])
            slip = max(slip, float(np.hypot(contact[0], contact[1])))
    return Response(timestep, speed, yaw, slip)

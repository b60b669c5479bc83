"""What the robot measures in MuJoCo with rays: a fan (the ``rays`` border cells) and the radar.

Both are cast from the robot's centre at ``SENSOR_HEIGHT`` (above the wheels, below the top of
the walls) in the plane of the walls, and see only geom group 1 (walls and movers).
"""

from __future__ import annotations

import mujoco
import numpy as np

from neatnc_mj.world.mjcf import GROUP_OBSTACLE, ROBOT_PREFIX
from neatnc_mj.world.robot import N_RADAR, RADAR_RANGE, SENSOR_HEIGHT

N_RAYS = 40
"""Default rays in the fan: 9 degrees apart, a multiple of 8 so that fan ray 5k runs along radar
ray k. At R = 1 m neighbouring rays are 15.7 cm apart, finer than the paper's own obstacle
sampling (wall points every 20 cm) anywhere within R, and a mover (30 cm or more across) within
R is always hit. What a fan can miss is a border cell that a wall or mover enters by a sliver
narrower than one ray spacing: the default fan lights only cells a 1440-ray fan lights, and every
cell it misses is such a sliver (``tests/test_sensors.py::test_default_fan_misses_only_slivers``).
Over 300 random free poses per paper maze the border grid equals the 1440-ray fan's for 71-80%
of poses (smaze 75%, dynamic 80%, zigzag 71%); 72 rays give 84-88% at 1.5 x the cost, and ~99%
takes ~720 rays, 7 x the physics. 40 rays cost about 20 us per agent-step (0.5 us a ray)."""


class RayFan:
    """Casts ``n_rays`` evenly spaced horizontal rays (ray 0 along the heading, CCW) with
    ``mj_multiRay`` and returns their hit points, NaN where nothing is within ``radius``."""

    def __init__(self, model: mujoco.MjModel, n_rays: int = N_RAYS, radius: float = 1.0) -> None:
        if n_rays < 1:
            raise ValueError(f"n_rays must be >= 1, got {n_rays}")
        if not radius > 0:
            raise ValueError(f"radius must be > 0, got {radius}")
        self.model = model
        self.n_rays = n_rays
        self.radius = radius
        self.angles = np.arange(n_rays) * (2 * np.pi / n_rays)
        self._body = model.body(ROBOT_PREFIX + "base").id
        self._group = np.zeros(6, dtype=np.uint8)
        self._group[GROUP_OBSTACLE] = 1
        self._geom = np.zeros(n_rays, dtype=np.int32)

    def prepare(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ray directions (n, K, 3), origins (n, 3) and a distance buffer (n, K) for poses."""
        a = self.angles[None, :] + poses[:, 2:3]
        vec = np.zeros((len(poses), self.n_rays, 3))
        vec[..., 0] = np.cos(a)
        vec[..., 1] = np.sin(a)
        pnt = np.empty((len(poses), 3))
        pnt[:, :2] = poses[:, :2]
        pnt[:, 2] = SENSOR_HEIGHT
        return vec, pnt, np.empty((len(poses), self.n_rays))

    def cast_one(self, data: mujoco.MjData, pnt: np.ndarray, vec: np.ndarray, dist: np.ndarray):
        """Cast one agent's fan into ``dist`` (-1 where nothing is within the radius)."""
        mujoco.mj_multiRay(
            self.model,
            data,
            pnt,
            vec.reshape(-1),
            self._group,
            1,
            self._body,
            self._geom,
            dist,
            None,
            self.n_rays,
            self.radius,
        )

    def points(self, poses: np.ndarray, vec: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """(n, K, 2) world hit points from cast distances, NaN rows where nothing was hit."""
        d = np.where((dist < 0) | (dist > self.radius), np.nan, dist)
        return np.stack([poses[:, 0:1] + d * vec[..., 0], poses[:, 1:2] + d * vec[..., 1]], -1)

    def cast(self, data: mujoco.MjData, pose: np.ndarray) -> np.ndarray:
        """(K, 2) hit points of one agent at ``pose`` whose world state is in ``data``."""
        poses = np.asarray(pose, dtype=np.float64).reshape(1, 3)
        vec, pnt, dist = self.prepare(poses)
        self.cast_one(data, pnt[0], vec[0], dist[0])
        return self.points(poses, vec, dist)[0]


class Radar:
    """The baselines' 8 range readings, cast once per control step from the robot's radar sites
    (its centre at ``SENSOR_HEIGHT``, ray k along heading + k x 45 deg): distance / ``radius``
    in [0, 1], 1.0 where nothing is within ``radius``. The same readings as MuJoCo rangefinders
    on those sites (``tests/test_sensors.py``) without computing them at every substep."""

    def __init__(self, model: mujoco.MjModel, radius: float = RADAR_RANGE) -> None:
        self.fan = RayFan(model, N_RADAR, radius)
        self.radius = radius

    def prepare(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.fan.prepare(poses)

    def cast_one(self, data: mujoco.MjData, pnt: np.ndarray, vec: np.ndarray, dist: np.ndarray):
        self.fan.cast_one(data, pnt, vec, dist)

    def readings(self, dist: np.ndarray) -> np.ndarray:
        """Cast distances (n, 8), -1 for no hit -> readings in [0, 1]."""
        v = dist / self.radius
        return np.where((v < 0) | (v > 1.0), 1.0, v)

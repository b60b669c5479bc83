"""An env's renderer: made at the first frame, made anew after a fork, never part of a pickle.

``MazeEnv``, ``MazeVectorEnv`` and ``MazeVecEnv`` draw through an ``EnvRenderer``. The OpenGL
renderer behind it belongs to the process that made it: a child forked after a frame gets a
renderer of its own at its first frame (``neatnc_mj.viz.renderproc`` draws for it), and the parent's
copy is kept there untouched, since an OpenGL call on it in the child hangs in EGL. A pickle or a
deep copy of an env carries the size and camera only; the copy makes its renderer when it draws.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from neatnc_mj.world.maze import Maze

_INHERITED: list[Any] = []
"""Renderers a forked child inherited from its parent: kept, never used or freed here."""


class EnvRenderer:
    """Frames of poses in an env's maze, ``width`` x ``height`` pixels from ``camera``."""

    def __init__(self, width: int, height: int, camera: str) -> None:
        self.width, self.height, self.camera = width, height, camera
        self._renderer: Any = None
        self._pid: int | None = None
        """The process that made ``_renderer``."""

    def frame(
        self, maze: Maze, pose: Sequence[float], movers: np.ndarray | None = None
    ) -> np.ndarray:
        """(height, width, 3) uint8 picture of the robot at ``pose`` and the movers at
        ``movers`` (n, 2) in ``maze``."""
        r = self._renderer
        if r is not None and (self._pid != os.getpid() or r.maze is not maze):
            self.close()
            r = None
        if r is None:
            from neatnc_mj.viz.renderproc import make_renderer

            r = make_renderer(maze, width=self.width, height=self.height)
            self._renderer, self._pid = r, os.getpid()
        r.set_pose(pose, movers)
        return r.render(camera=self.camera)

    def frames(self, maze: Maze, poses: np.ndarray, movers: np.ndarray) -> list[np.ndarray]:
        """One frame per robot: robot ``i`` at ``poses[i]``, the movers at ``movers[i]`` (each
        robot's own, shape (n, m, 2)) or at ``movers`` (shared, (m, 2))."""
        own = movers.ndim == 3
        return [self.frame(maze, p, movers[i] if own else movers) for i, p in enumerate(poses)]

    def close(self) -> None:
        """Free the renderer (one inherited through a fork is only let go of)."""
        r, self._renderer = self._renderer, None
        if r is None:
            return
        if self._pid == os.getpid():
            r.close()
        else:
            _INHERITED.append(r)

    def __getstate__(self) -> dict[str, Any]:
        return {"width": self.width, "height": self.height, "camera": self.camera}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state)

"""Rendering that survives ``fork``: frames drawn by a fresh interpreter of our own.

OpenGL does not survive ``fork``: a child forked after its parent set up EGL (Mesa's driver
threads are gone, its locks may be held) hangs in its first context, which is what
``gymnasium.vector.AsyncVectorEnv``'s default start method does to a process that has rendered.
``make_renderer`` notices that case (OpenGL set up in another process than this one) and gives
a ``ProcessRenderer`` instead of a ``MazeRenderer``: the same ``set_pose``/``render``/``close``,
drawn by ``python -m neatnc_mj.viz.renderproc`` (started with ``subprocess``, so nothing of this
process, OpenGL or ``__main__``, comes along), the same pixels.

The pipe between the two carries JSON headers and raw frame bytes, never pickles.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from collections.abc import Sequence
from typing import IO, Any

import numpy as np

from neatnc_mj.viz.render import MazeRenderer, RenderError, forked_after_gl
from neatnc_mj.world.maze import Maze, maze_from_dict


def make_renderer(maze: Maze, *, width: int = 640, height: int = 480) -> Any:
    """A ``MazeRenderer``, or where this process was forked after OpenGL a ``ProcessRenderer``."""
    if forked_after_gl():
        return ProcessRenderer(maze, width=width, height=height)
    return MazeRenderer(maze, width=width, height=height)


def _send(out: IO[bytes], header: dict[str, Any], payload: bytes = b"") -> None:
    head = json.dumps(header).encode()
    out.write(struct.pack("<II", len(head), len(payload)) + head + payload)
    out.flush()


def _recv(inp: IO[bytes]) -> tuple[dict[str, Any], bytes] | None:
    size = inp.read(8)
    if len(size) < 8:
        return None
    n_head, n_payload = struct.unpack("<II", size)
    head = json.loads(inp.read(n_head))
    return head, inp.read(n_payload)


class ProcessRenderer:
    """``MazeRenderer``'s drawing of poses (``set_pose``, ``render``, ``close``) done by a
    child interpreter of its own."""

    def __init__(self, maze: Maze, *, width: int = 640, height: int = 480) -> None:
        self.maze, self.width, self.height = maze, width, height
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [sys.executable, "-m", "neatnc_mj.viz.renderproc"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        self._pose: list[float] = list(maze.start)
        self._movers: list[list[float]] | None = None
        self._call({"maze": maze.to_dict(), "width": width, "height": height})

    def _call(self, header: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
        p = self._proc
        if p is None:
            raise RenderError("the renderer is closed")
        try:
            _send(p.stdin, header)  # type: ignore[arg-type]
            reply = _recv(p.stdout)  # type: ignore[arg-type]
        except (BrokenPipeError, OSError):
            reply = None
        if reply is None:
            raise RenderError(f"the rendering process stopped (exit code {p.poll()})")
        if "error" in reply[0]:
            raise RenderError(reply[0]["error"])
        return reply

    def set_pose(self, pose: Sequence[float], movers: np.ndarray | None = None) -> None:
        """Put the robot at ``pose`` (x, y, heading) and the movers at ``movers`` (n, 2)."""
        self._pose = [float(v) for v in pose]
        self._movers = None if movers is None else np.asarray(movers, float).tolist()

    def render(self, camera: str = "top") -> np.ndarray:
        """(height, width, 3) uint8 picture of the current pose from ``camera``."""
        head, data = self._call({"pose": self._pose, "movers": self._movers, "camera": camera})
        return np.frombuffer(data, dtype=np.uint8).reshape(head["shape"]).copy()

    def close(self) -> None:
        """Stop the rendering process."""
        p, self._proc = self._proc, None
        if p is not None:
            try:
                p.stdin.close()  # type: ignore[union-attr]
                p.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                p.kill()

    def __del__(self) -> None:
        self.close()


def main() -> None:
    """Serve a ``ProcessRenderer``: frames for the poses it sends until its pipe closes."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything the C libraries print goes to stderr, not into the frames
    inp = sys.stdin.buffer
    first = _recv(inp)
    if first is None:
        return
    try:
        head = first[0]
        r = MazeRenderer(maze_from_dict(head["maze"]), width=head["width"], height=head["height"])
    except Exception as e:  # the caller raises it as a RenderError
        _send(out, {"error": str(e)})
        return
    _send(out, {"ok": True})
    while (msg := _recv(inp)) is not None:
        head = msg[0]
        try:
            movers = None if head["movers"] is None else np.array(head["movers"])
            r.set_pose(head["pose"], movers)
            frame = r.render(camera=head["camera"])
        except Exception as e:
            _send(out, {"error": str(e)})
            continue
        _send(out, {"shape": list(frame.shape)}, frame.tobytes())
    r.close()


if __name__ == "__main__":
    main()

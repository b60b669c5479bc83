"""Frames per second of the renderer (one robot; as videos draw, with MSAA, with shadows) and the
time to make the MP4 of a 1,000-step episode (trail, panel and H.264 encoding included), one run.

python scripts/bench_render.py --maze smaze --width 640 --height 480 --frames 200 [--record]

``--record`` writes ``docs/performance/records/render-MAZE-WxH.json`` (``scripts/bench_record.py``).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_record import Recorder, add_flags

from neatnc_mj.task.episode import Trace
from neatnc_mj.viz import render as R
from neatnc_mj.world.maze import Maze
from neatnc_mj.world.mazegen import resolve_maze

EPISODE = 1000


def synthetic_trace(maze: Maze, steps: int) -> Trace:
    """A wiggly drive across the arena with changing cells: what a real episode costs to draw."""
    w, h = maze.size
    s = np.linspace(0.0, 1.0, steps)
    x = 0.15 * w + 0.7 * w * s
    y = 0.5 * h + 0.3 * h * np.sin(2 * np.pi * s) + 0.03 * np.sin(60 * np.pi * s)
    th = np.arctan2(np.gradient(y), np.gradient(x))
    tr = Trace()
    for t in range(steps):
        cells = np.zeros(21)
        cells[t % 9] = cells[9 + (t // 7) % 9] = 1.0
        cells[18:20] = np.sin(0.01 * t), np.cos(0.01 * t)
        cells[20] = 0.8
        tr.poses.append(np.array([x[t], y[t], th[t]]))
        tr.movers.append(np.array([mv.position(mv.speed * t) for mv in maze.movers]))
        tr.cells.append(cells)
        tr.fitness.append(0.5 * t)
    return tr


def fps(
    maze: Maze,
    trace: Trace,
    width: int,
    height: int,
    frames: int,
    shadows: bool,
    antialias: bool = True,
) -> float:
    """Bare frames per second: set a recorded pose, draw (no trail, no panel, no encoding)."""
    with R.MazeRenderer(
        maze, width=width, height=height, shadows=shadows, antialias=antialias
    ) as r:
        r.render("top")  # warm up
        idx = np.linspace(0, len(trace.poses) - 1, frames).astype(int)
        t0 = time.perf_counter()
        for t in idx:
            r.set_pose(trace.poses[t], trace.movers[t])
            r.render("top")
        return frames / (time.perf_counter() - t0)


def gl_renderer() -> str:
    """Which OpenGL implementation draws (e.g. llvmpipe = Mesa on the CPU)."""
    try:
        from OpenGL import GL

        return GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as e:  # PyOpenGL missing or no current context
        return f"unknown ({type(e).__name__})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="smaze")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--frames", type=int, default=200, help="frames to time in each fps test")
    add_flags(p, "render-MAZE-WxH")
    a = p.parse_args()
    rec = Recorder(a, "bench_render.py", f"render-{a.maze}-{a.width}x{a.height}")
    maze = resolve_maze(a.maze)
    trace = synthetic_trace(maze, EPISODE)
    with R.MazeRenderer(maze, width=a.width, height=a.height) as r:
        r.render("top")
        gl = gl_renderer()
    plain = fps(maze, trace, a.width, a.height, a.frames, shadows=False, antialias=False)
    smooth = fps(maze, trace, a.width, a.height, a.frames, shadows=False)
    shadow = fps(maze, trace, a.width, a.height, a.frames, shadows=True, antialias=False)
    # the whole pipeline on a whole 1,000-step episode (trails grow as it goes)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.mp4"
        t0 = time.perf_counter()
        n = R.render_video(maze, trace, out, width=a.width, height=a.height, fps=10)
        t_video = time.perf_counter() - t0
        size = out.stat().st_size
    print(
        f"maze {maze.name}, {a.width} x {a.height}, MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}"
        f", OpenGL renderer: {gl}"
    )
    print(f"render, video      : {plain:7.1f} frames/s (no shadows, no MSAA: pose + draw + read)")
    print(f"render, 4x MSAA    : {smooth:7.1f} frames/s (--antialias; maps)")
    print(f"render, shadows    : {shadow:7.1f} frames/s (--shadows, no MSAA)")
    print(
        f"1,000-step MP4     : {t_video:7.1f} s = {n / t_video:.1f} frames/s, the default video "
        f"(trail, panel, H.264 at 10 fps), {size / 1e6:.2f} MB"
    )

    rec.write(
        {
            "maze": maze.name,
            "width": a.width,
            "height": a.height,
            "frames": a.frames,
            "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
            "gl_renderer": gl,
            "fps": {"video": plain, "msaa": smooth, "shadows": shadow},
            "video": {"frames": n, "seconds": t_video, "bytes": size},
        }
    )


if __name__ == "__main__":
    main()

"""``neatnc render``: the MP4 of a run's winner and a PNG map of its path (and its population's).

The winner is re-simulated with the movers it was scored with, recording its trace; the video is
drawn from that trace only after its fitness is checked against the stored one, so the video is
the episode that was scored. Traces are the interface: another backend (PPO) only has to give a
``Trace`` to be rendered the same way.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from neatnc_mj.algos import load_run
from neatnc_mj.cli.args import UserError, add_trust_arg
from neatnc_mj.studies.traces import (  # noqa: F401 (the library's, named here as before)
    FITNESS_TOL,
    POLICY_RTOL,
    multi_traces,
    population_traces,
    winner_trace,
)

if TYPE_CHECKING:  # the command line starts without importing mujoco
    from neatnc_mj.task.episode import Trace
    from neatnc_mj.world.maze import Maze


def _check_output(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
    from neatnc_mj.cli.args import check_out_file

    p = check_out_file(path, suffixes, flag)
    if not p.parent.is_dir():
        raise UserError(f"{flag} {p}: folder {p.parent} does not exist")
    return p


def render_run(
    run: str | Path,
    out: str | Path | None = None,
    *,
    png: str | Path | None = None,
    camera: str = "top",
    fps: float = 10.0,
    stride: int = 1,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    antialias: bool = False,
    population: bool = False,
    progress: bool = True,
    strict: bool = True,
    trust_checkpoint: bool = False,
) -> list[Path]:
    """Render a finished run's winner: ``out`` .mp4 (or .png: a map), ``png`` a map; the paths.

    Maps are twice the video's width and height (1280 x 960 by default). ``population`` also
    draws the final generation's paths faintly in the video (the map always has them).
    Raises ``UserError`` (one line) on a bad run, path, option or OpenGL backend; a file is
    written whole or not at all."""
    from neatnc_mj.viz.render import (
        CAMERAS,
        MazeRenderer,
        check_size,
    )

    video = mp_map = None
    if out is not None:
        o = _check_output(out, (".mp4", ".png"), "--out")
        video, mp_map = (o, None) if o.suffix.lower() == ".mp4" else (None, o)
    if png is not None:
        if mp_map is not None:
            raise UserError(f"two maps asked for (--out {out} and --png {png}): give one")
        mp_map = _check_output(png, (".png",), "--png")
    if video is None and mp_map is None:
        raise UserError("nothing to write: give --out FILE.mp4 and/or --png FILE.png")
    if camera not in CAMERAS:
        raise UserError(f"--camera {camera!r}: choose one of {', '.join(CAMERAS)}")
    if not (isinstance(stride, int) and stride >= 1):
        raise UserError(f"--stride must be a whole number >= 1, got {stride!r}")
    if not fps > 0:
        raise UserError(f"--fps must be > 0, got {fps!r}")
    check_size(width, height)
    info = load_run(run)
    # fail on a missing OpenGL backend before any simulation
    MazeRenderer(info.maze, width=16, height=16).close()
    if "mazes" in info.winner:  # a multi-maze run: one video (and map) per maze
        jobs = list(zip(info.winner["mazes"], multi_traces(info, strict), strict=True))
        others: list[Trace] = []
    else:
        jobs = [(info.maze, winner_trace(info, strict))]
        drawn = population or mp_map is not None
        others = population_traces(info, trust_checkpoint) if drawn else []
    written = []
    for k, (maze, trace) in enumerate(jobs):
        tag = f"-{k}" if len(jobs) > 1 else ""
        v = video.with_name(f"{video.stem}{tag}{video.suffix}") if video is not None else None
        mp = mp_map.with_name(f"{mp_map.stem}{tag}{mp_map.suffix}") if mp_map is not None else None
        written += _draw(
            maze, trace, v, mp, others, camera, fps, stride, width, height, shadows,
            antialias, population, progress,
        )  # fmt: skip
    return written


def _draw(
    maze: Maze,
    trace: Trace,
    video: Path | None,
    mp_map: Path | None,
    others: list[Trace],
    camera: str,
    fps: float,
    stride: int,
    width: int,
    height: int,
    shadows: bool,
    antialias: bool,
    population: bool,
    progress: bool,
) -> list[Path]:
    from neatnc_mj.viz.render import render_map, render_video

    written = []
    if video is not None:
        render_video(
            maze,
            trace,
            video,
            camera=camera,
            fps=fps,
            stride=stride,
            width=width,
            height=height,
            others=others if population else (),
            shadows=shadows,
            antialias=antialias,
            wrap=_progress(video, progress),
        )
        written.append(video)
    if mp_map is not None:
        w, h = min(2 * width, 4096), min(2 * height, 4096)
        render_map(maze, trace, mp_map, others=others, width=w, height=h, shadows=shadows)
        written.append(mp_map)
    return written


def _progress(path: Path, on: bool) -> Any:
    def wrap(frames: Iterator[np.ndarray], n: int) -> Iterable[np.ndarray]:
        from tqdm import tqdm

        return tqdm(frames, total=n, unit="frame", desc=f"render {path.name}", file=sys.stderr)

    return wrap if on else None


def cmd_render(args: argparse.Namespace) -> None:
    written = render_run(
        args.run,
        args.out,
        png=args.png,
        camera=args.camera,
        fps=args.fps,
        stride=args.stride,
        width=args.width,
        height=args.height,
        shadows=args.shadows,
        antialias=args.antialias,
        population=args.population,
        progress=not args.quiet,
        trust_checkpoint=args.trust_checkpoint,
    )
    for p in written:
        print(f"wrote {p}")


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "render",
        help="write an MP4 of a run's winner and/or a PNG map of its path",
        description="Re-simulate the winner of an evolution run with the movers it was scored "
        "with (its fitness is checked against the stored one) and draw that episode: an H.264 "
        "MP4 with a trail and a heads-up panel of its navigation cells, and/or a top-down PNG "
        "map with its path and, faintly, the final generation's paths. Headless: MUJOCO_GL=egl "
        "is used when no display is set.",
    )
    s.add_argument("run", help="run folder (from neatnc evolve)")
    add_trust_arg(s)
    s.add_argument("--out", help="output .mp4 (a video) or .png (a map)")
    s.add_argument("--png", help="also write a top-down map of the paths to this .png")
    s.add_argument("--camera", default="top", choices=["top", "follow"], help="default: top")
    s.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    s.add_argument(
        "--stride",
        type=int,
        default=1,
        help="keep every k-th control step (default 1: one frame per 0.1 s step, so fps 10 "
        "is real time)",
    )
    s.add_argument("--width", type=int, default=640, help="frame width, even (default 640)")
    s.add_argument("--height", type=int, default=480, help="frame height, even (default 480)")
    s.add_argument("--shadows", action="store_true", help="cast shadows (slower)")
    s.add_argument(
        "--antialias",
        action="store_true",
        help="4x multisampling in the video: smoother edges, about 2.5x slower on software "
        "OpenGL (maps always have it)",
    )
    s.add_argument(
        "--population",
        action="store_true",
        help="also draw the final generation's paths faintly in the video (they met their own "
        "generation's movers; the movers shown are the winner's)",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_render)

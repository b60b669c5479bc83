"""Videos and maps of runs: a finished run's winner drawn, and a sweep's best runs for its report.

``render_run`` writes the winner's MP4 and a PNG map of its path (and its population's);
``report`` writes a sweep's report with the video of the best run of every algorithm and maze.

The winner is re-simulated with the movers it was scored with, recording its trace; the video is
drawn from that trace only after its fitness is checked against the stored one, so the video is
the episode that was scored. Traces are the interface: another backend (PPO) only has to give a
``Trace`` to be rendered the same way.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from neatnc_mj.algos import load_run
from neatnc_mj.core.errors import UserError
from neatnc_mj.core.io import check_out_file
from neatnc_mj.studies.traces import multi_traces, population_traces, winner_trace

if TYPE_CHECKING:  # the command line starts without importing mujoco
    from neatnc_mj.task.episode import Trace
    from neatnc_mj.world.maze import Maze


def _check_output(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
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


def report_videos(
    root: str | Path,
    folder: str | Path,
    *,
    progress: bool = True,
    on_render: Callable[[Path, Mapping[str, Any]], None] | None = None,
) -> dict[str, Path]:
    """The videos of a sweep's best runs (``report.best_runs``), one per algorithm and maze, in
    ``folder`` as ``KEY.mp4``: run keys to files. A video already there is kept; ``on_render``
    hears of each one about to be drawn (its path and row). A run that re-simulates a little
    otherwise warns, and the others go on."""
    from neatnc_mj.studies.report import ReportError, best_runs, load_rows

    root = Path(root)
    if not root.is_dir():
        raise ReportError(f"{root} is not a folder: give the --out folder of an experiment")
    videos = {}
    for row in best_runs(load_rows(root)):
        video = Path(folder) / f"{row['key']}.mp4"
        if not video.is_file():
            video.parent.mkdir(parents=True, exist_ok=True)
            if on_render is not None:
                on_render(video, row)
            render_run(root / row["run"], video, progress=progress, strict=False)
        videos[row["key"]] = video
    return videos


def report(
    root: str | Path,
    out: str | Path | None = None,
    *,
    videos: bool = False,
    progress: bool = True,
    on_render: Callable[[Path, Mapping[str, Any]], None] | None = None,
) -> Path:
    """``report.write_report`` of the sweep in ``root`` to ``out`` (default ``root/report.md``);
    with ``videos``, first the best runs' videos in ``videos/`` beside it, linked from it."""
    from neatnc_mj.studies.report import write_report

    out = Path(out) if out is not None else Path(root) / "report.md"
    found = (
        report_videos(root, out.parent / "videos", progress=progress, on_render=on_render)
        if videos
        else {}
    )
    return write_report(root, out, found)

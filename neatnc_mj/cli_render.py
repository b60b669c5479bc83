"""``neatnc render``: the MP4 of a run's winner and a PNG map of its path (and its population's).

The winner is re-simulated with the movers it was scored with, recording its trace; the video is
drawn from that trace only after its fitness is checked against the stored one, so the video is
the episode that was scored. Traces are the interface: another backend (PPO) only has to give a
``Trace`` to be rendered the same way.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from neatnc_mj import algorithms
from neatnc_mj.cli import UserError, add_trust_arg
from neatnc_mj.runfolder import RunInfo, load_run

if TYPE_CHECKING:  # the command line starts without importing mujoco
    from neatnc_mj.episode import Trace
    from neatnc_mj.maze import Maze

FITNESS_TOL = 1e-6
"""How far a re-simulated fitness may be from the stored one (paper units)."""
POLICY_RTOL = 1e-7
"""The same for a PPO policy, relative: its float32 network goes through torch's CPU kernels,
which round in other ways on other CPUs (1e-8 relative seen between two x86-64 machines)."""


def _sensing(spec: dict[str, Any]) -> dict[str, Any]:
    """The sensing options a run was made with (``cells``, ``radar_range``), and its
    ``fitness`` where it is not the paper's."""
    out = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
    return out | ({"fitness": spec["fitness"]} if spec.get("fitness", "paper") != "paper" else {})


def _options(spec: dict[str, Any]) -> dict[str, Any]:
    """The simulator options an evolution run was made with (its sensing and ``motion``)."""
    return {**_sensing(spec), "motion": spec.get("motion", "physics")}


def _mismatch(message: str, strict: bool, run: Path | None = None) -> None:
    if run is not None:
        from neatnc_mj.evolve import version_note

        message += version_note(run)
    if strict:
        raise UserError(message)
    warnings.warn(message + " (drawn anyway)", stacklevel=3)


def winner_trace(info: RunInfo, strict: bool = True) -> Trace:
    """Re-simulate a run's winner with its movers; its trace, checked against its fitness (a
    mismatch raises, or with ``strict=False`` warns: another CPU can round one run otherwise)."""
    from neatnc_mj.episode import Trace
    from neatnc_mj.evolve import evaluate_nets

    algo = info.spec["algo"]
    w = info.winner
    if "mazes" in w:  # a multi-maze run: its episode in the first of its mazes
        return multi_traces(info, strict)[0]
    if algorithms.get(algo).family == "classical":
        from neatnc_mj.baseline import drive

        res = drive(algo, info.maze, int(info.spec["seed"]), record=True, **_options(info.spec))
        got, want = float(res.fitness[0]), float(w["fitness"])
        if not abs(got - want) <= FITNESS_TOL:
            _mismatch(
                f"{info.path}: the controller now scores {got!r}, the run stored {want!r}; the "
                "code changed, so a video would not show the scored episode",
                strict,
                info.path,
            )
        return res.traces[0]
    if algo == "ppo":
        from neatnc_mj.ppo import load_model, run_policy

        trace = Trace()
        ep = run_policy(
            load_model(info.path),
            info.maze,
            info.spec["observation"],
            info.spec["seed"],
            trace,
            sensing=_sensing(info.spec),
        )
        got, want = float(ep["fitness"]), float(w["fitness"])
        if not abs(got - want) <= max(FITNESS_TOL, POLICY_RTOL * abs(want)):
            _mismatch(
                f"{info.path}: the deterministic policy now scores {got!r}, the run stored "
                f"{want!r}; a video would not show the scored episode",
                strict,
                info.path,
            )
        return trace
    res = evaluate_nets(
        info.maze, algo, [w["net"]], w["phases"], record=[0], options=_options(info.spec)
    )
    got, want = float(res.fitness[0]), float(w["fitness"])
    if not abs(got - want) <= FITNESS_TOL:
        _mismatch(
            f"{info.path}: the re-simulated winner scores {got!r}, the run stored {want!r}; "
            "the code or the run's files changed, so a video would not show the scored episode",
            strict,
            info.path,
        )
    return res.traces[0]


def population_traces(info: RunInfo, trust: bool = False) -> list[Trace]:
    """Traces of the final generation's population, re-simulated with that generation's movers
    (none for a PPO run, which has one policy). The population is in ``checkpoint.pkl``, a
    pickle, read only if this user's key signed it (or with ``trust``); otherwise, or where
    there is none (an exported folder), the winner is drawn alone, with a warning."""
    from neatnc_mj.evolve import evaluate_genomes
    from neatnc_mj.io import UntrustedFile, read_signed_pickle

    algo = info.spec["algo"]
    if algorithms.get(algo).family != "neat":  # one policy, no population
        return []
    ck, st = info.path / "checkpoint.pkl", info.path / "stats.json"
    if not ck.is_file() or not st.is_file():
        warnings.warn(
            f"{info.path} has no checkpoint.pkl (an exported run?): the final generation's "
            "paths are not drawn, only the winner's",
            stacklevel=2,
        )
        return []
    try:
        ckpt = read_signed_pickle(ck, trust)
    except UntrustedFile as e:
        warnings.warn(f"{e}; only the winner's path is drawn", stacklevel=2)
        return []
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        raise UserError(f"{ck} is unreadable (truncated or corrupt: {e})") from None
    try:
        stats = json.loads(st.read_text())
        genomes = list(ckpt["population"].population.values())
        last = stats[-1]
        if "phases" in last:
            phases = np.asarray(last["phases"], dtype=np.float64)
        else:  # a run from before the phases were recorded: draw them again from the seed
            from neatnc_mj.evolve import generation_phases

            phases = generation_phases(
                int(info.spec["seed"]), len(info.maze.movers), int(last["generation"])
            )
    except (OSError, ValueError, KeyError, IndexError, AttributeError, TypeError) as e:
        raise UserError(f"{info.path}: cannot read the final population: {e}") from None
    if not genomes:
        return []
    n = len(genomes)
    res = evaluate_genomes(
        info.maze,
        algo,
        str(info.path / "config.ini"),
        genomes,
        phases,
        record=range(n),
        options=_options(info.spec),
    )
    for i, g in enumerate(genomes):
        stored = getattr(g, "fitness", None)
        if stored is not None and not abs(float(res.fitness[i]) - stored) <= FITNESS_TOL:
            raise UserError(
                f"{info.path}: genome {g.key} of the final population re-simulates to "
                f"{float(res.fitness[i])!r}, the run stored {stored!r}"
            )
    return [res.traces[i] for i in range(n)]


def _check_output(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
    from neatnc_mj.cli import check_out_file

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
    from neatnc_mj.render import (
        CAMERAS,
        MazeRenderer,
        RenderError,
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
    try:
        check_size(width, height)
    except RenderError as e:
        raise UserError(str(e)) from None
    info = load_run(run)
    try:  # fail on a missing OpenGL backend before any simulation
        MazeRenderer(info.maze, width=16, height=16).close()
    except RenderError as e:
        raise UserError(str(e)) from None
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


def multi_traces(info: RunInfo, strict: bool = True) -> list[Trace]:
    """The winner of a multi-maze run in each of its mazes (with its movers there); the mean
    fitness is checked against the stored one."""
    import copy

    from neatnc_mj.evolve import evaluate_nets

    w, traces, fits = info.winner, [], []
    base = copy.deepcopy(w["net"])  # each episode starts from the network's fresh state
    for maze, ph in zip(w["mazes"], w["phases"], strict=True):
        opts = _options(info.spec)
        res = evaluate_nets(maze, info.spec["algo"], [copy.deepcopy(base)], ph, [0], opts)
        traces.append(res.traces[0])
        fits.append(float(res.fitness[0]))
    got, want = float(np.mean(fits)), float(w["fitness"])
    if not abs(got - want) <= FITNESS_TOL:
        _mismatch(
            f"{info.path}: the re-simulated winner scores {got!r} (mean of its mazes), the run "
            f"stored {want!r}",
            strict,
            info.path,
        )
    return traces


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
    from neatnc_mj.render import RenderError, render_map, render_video

    written = []
    try:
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
    except RenderError as e:
        raise UserError(str(e)) from None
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

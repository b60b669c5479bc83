"""``neatnc render``: the MP4 of a run's winner and a PNG map of its path.

Drawn by ``neatnc_mj.studies.renderrun.render_run``.
"""

from __future__ import annotations

import argparse

from neatnc_mj.cli.args import add_trust_arg


def cmd_render(args: argparse.Namespace) -> None:
    from neatnc_mj.studies.renderrun import render_run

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

"""``neatnc view``: watch a run's winner in MuJoCo's interactive viewer."""

from __future__ import annotations

import argparse


def cmd_view(args: argparse.Namespace) -> None:
    from neatnc_mj.studies.viewer import view

    view(args.run, speed=args.speed, loop=args.loop, live=args.live, seconds=args.seconds)


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "view",
        help="watch a run's winner in MuJoCo's viewer (needs a display)",
        description="Replay the winner's scored episode in MuJoCo's own viewer in real time, "
        "with its path and the navigation-cell panel. Space pauses; the right and left arrows "
        "step while paused. --live runs the network in the viewer's physics instead: drag the "
        "robot or a mover (double-click it, then Ctrl + right-drag) and watch it react. Without "
        "a display, use `neatnc render` for an MP4.",
    )
    s.add_argument("run", help="run folder (evolution or PPO)")
    s.add_argument("--speed", type=float, default=1.0, help="playback speed (default 1.0)")
    s.add_argument("--loop", action="store_true", help="start the replay again at its end")
    s.add_argument("--live", action="store_true", help="run the controller live in the viewer")
    s.add_argument("--seconds", type=float, help="close the viewer after this many seconds")
    s.set_defaults(func=cmd_view)

"""``neatnc world``: the MuJoCo world (MJCF) of a maze, as a file."""

from __future__ import annotations

import argparse


def cmd_world(args: argparse.Namespace) -> None:
    from neatnc_mj.core.io import check_out_file
    from neatnc_mj.world.mjcf import write_world

    out = check_out_file(args.out, (".xml",), "--out")
    maze = write_world(args.maze, out)
    print(f"wrote {out} (maze {maze.name!r}, {len(maze.walls)} walls, {len(maze.movers)} movers)")


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "world",
        help="write the MuJoCo world (MJCF) of a maze",
        description="Write the MJCF world of a maze: floor, walls, goal, see zone, movers, robot.",
    )
    s.add_argument("maze", help="maze name (smaze, dynamic, zigzag or 1, 2, 3) or maze file")
    s.add_argument("--out", required=True, help="output .xml file")
    s.set_defaults(func=cmd_world)

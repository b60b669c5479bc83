"""``neatnc mazes``: the paper's mazes, one line each."""

from __future__ import annotations

import argparse


def cmd_mazes(args: argparse.Namespace) -> None:
    from neatnc_mj.world.maze import ALIASES, PAPER_MAZES, paper_maze

    alias = {v: k for k, v in ALIASES.items() if k.isdigit()}
    print(f"{'name':8} {'alias':5} {'walls':>5} {'movers':>6}  start (m)        goal (m)")
    for name in PAPER_MAZES:
        m = paper_maze(name)
        sx, sy, _ = m.start
        gx, gy = m.goal
        print(
            f"{name:8} {alias[name]:5} {len(m.walls):5d} {len(m.movers):6d}  "
            f"({sx:.2f}, {sy:.2f})     ({gx:.2f}, {gy:.2f})"
        )
    print("A maze file (.json or .toml, see README) can be passed wherever a name is.")


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("mazes", help="list the paper's mazes", description="List the mazes.")
    s.set_defaults(func=cmd_mazes)

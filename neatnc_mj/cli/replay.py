"""``neatnc replay``: a run's winner re-run in its world, its metrics printed."""

from __future__ import annotations

import argparse


def cmd_replay(args: argparse.Namespace) -> None:
    from neatnc_mj.algos.neat.replay import replay

    r = replay(args.run)
    terms = ", ".join(f"{k} {v:.1f}" for k, v in r["terms"].items())
    for name, m in zip(r.get("mazes", []), r.get("per_maze", []), strict=True):
        print(
            f"{name:28} fitness {m['fitness']:8.1f}, path {m['path_length']:.0f} cm, "
            f"{'success' if m['success'] else 'no success'}"
        )
    print(
        f"winner of generation {r['generation']}: fitness {r['fitness']:.1f}, "
        f"path {r['path_length']:.0f} cm, {'success' if r['success'] else 'no success'}, "
        f"{'collided' if r['collided'] else 'no collision'}, {r['steps']} steps\n"
        f"terms: {terms}"
    )
    if r["reproduces"]:
        print(f"reproduces the stored fitness {r['stored_fitness']:.1f}")
    else:
        print(
            f"does not reproduce the stored fitness {r['stored_fitness']!r} (now "
            f"{r['fitness']!r}){r['version_note'] or ': the run files or the code changed'}"
        )


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "replay",
        help="re-run a run's winner in its world and print its metrics",
        description="Re-run the winner of an evolution run with the movers it was scored with.",
    )
    s.add_argument("run", help="run folder")
    s.set_defaults(func=cmd_replay)

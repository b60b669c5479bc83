"""Replay committed winners and say which still reproduce their stored fitness and success.

``python scripts/replay_check.py [RESULTS] [--seeds 0,1]``: every evolution algorithm and maze of
the results folder (default the grid, ``docs/experiment/results``) at the given seeds (two seeds:
a dozen runs), replayed with the installed versions; a Markdown table, and exit status 1 if any
run does not reproduce. ``scripts/check_latest.sh`` runs it with the newest versions.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from neatnc_mj.algos.neat.replay import replay
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.runs.provenance import version_note


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", default="docs/experiment/results", type=Path)
    ap.add_argument("--seeds", default="0,1", help="comma-separated seeds, or all (default 0,1)")
    args = ap.parse_args(argv)
    seeds = None if args.seeds == "all" else {int(s) for s in args.seeds.split(",")}
    rows = sorted((args.results / "rows").glob("*.json"))
    picked = []
    for p in rows:
        row = json.loads(p.read_text())
        if row.get("algo") != "ppo" and (seeds is None or int(row.get("seed", -1)) in seeds):
            picked.append((p.stem, args.results / "runs" / p.stem))
    if not picked:
        print(f"no evolution runs with seeds {args.seeds} in {args.results}", file=sys.stderr)
        return 2
    print("| run | stored fitness | replayed | difference | fitness | success |")
    print("|---|---|---|---|---|---|")
    bad = 0
    note = ""
    for key, run in picked:
        stored = json.loads((run / "result.json").read_text())
        try:
            r = replay(run)
        except NeatncError as e:  # a bad run file names itself
            print(f"| {key} | | cannot replay: {e} | | no | no |")
            bad += 1
            continue
        same_success = r["success"] == stored["winner"]["success"]
        ok = r["reproduces"] and same_success
        bad += not ok
        note = note or version_note(run)
        print(
            f"| {key} | {r['stored_fitness']:.6f} | {r['fitness']:.6f} | "
            f"{r['fitness'] - r['stored_fitness']:.1e} | "
            f"{'yes' if r['reproduces'] else 'no'} | {'yes' if same_success else 'no'} |"
        )
    print(
        f"\n{len(picked) - bad} of {len(picked)} reproduce their stored fitness (within 1e-6) "
        f"and success{note}"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

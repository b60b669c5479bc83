"""The baselines' table from their ``evaluate`` records (``docs/benchmark/baselines/*.json``):
success (exact 95% interval), collisions and time-outs per controller and family, as markdown.

Each record ``ALGO--FAMILY.json`` is what ``neatnc evaluate --algo ALGO --mazes SPEC --phases 1
--out ...`` wrote for the family's maze set; the table names the command under it.

    python scripts/baselines_table.py [--dir docs/benchmark/baselines]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from neatnc_mj.algos import registry as algorithms

FAMILIES = {
    "4x3": "random:100@1000:movers=1",
    "3x3": "random:50@6000:cols=3:rows=3:movers=1",
    "5x4": "random:50@3000:cols=5:rows=4:movers=1",
    "6x4": "random:50@5000:cols=6:rows=4:movers=1",
    "loops": "random:50@4000:loops=0.3:movers=1",
}
"""The families of the table: short name -> held-out maze set (one mover each)."""


def cell(record: dict) -> str:
    """``success% [lo-hi] c C t T`` of one record."""
    o = record["overall"]
    runs = [r for m in record["per_maze"] for r in m["runs"]]
    coll = sum(r["collided"] for r in runs)
    timeouts = len(runs) - o["successes"] - coll
    lo, hi = o["ci95"]
    return f"{100 * o['success_rate']:.0f}% [{100 * lo:.0f}-{100 * hi:.0f}] c{coll} t{timeouts}"


RECORDS = Path(__file__).resolve().parent.parent / "docs/benchmark/baselines"


def markdown(d: Path = RECORDS) -> str:
    """The table of every classical controller of the registry in the five families."""
    head = " | ".join(f"{f} `{s}`" for f, s in FAMILIES.items())
    out = [f"| controller (senses) | {head} |", "|---" * (len(FAMILIES) + 1) + "|"]
    for name in algorithms.names("classical"):
        a = algorithms.get(name)
        cells = []
        for f in FAMILIES:
            p = d / f"{name}--{f}.json"
            cells.append(cell(json.loads(p.read_text())) if p.is_file() else "-")
        what = a.observation + (", the maze" if a.uses_map else "")
        out.append(f"| `{name}` ({what}) | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", default="docs/benchmark/baselines")
    print(markdown(Path(ap.parse_args().dir)))


if __name__ == "__main__":
    main()

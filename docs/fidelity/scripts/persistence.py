"""Once a run's best reaches the goal, do the later generations' best still reach it?

Movers' phases are drawn anew every generation (in the authors' code and in ours), so a
controller that arrived once may miss in the next draw; the paper counts a run by its final
generation's best. This prints, for our NEAT-NC runs (results folders of ``neatnc
experiment``) and for the authors' own code (CSVs of ``authors.py``): runs whose best reached
the goal in some generation, the share of the generations after the first such whose best
reached it too, and how many of those runs' final best reached it.

    python docs/fidelity/scripts/persistence.py docs/fidelity/results/zigzag/spine \
        docs/experiment/results docs/fidelity/authors/zigzag.csv --maze zigzag
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path


def ours(folder: Path, maze: str) -> list[list[bool]]:
    """Per NEAT-NC run in ``folder``: whether each generation's best reached the goal."""
    out = []
    for row in sorted((folder / "rows").glob(f"neat-nc-{maze}-s*.json")):
        stats = json.loads((folder / "runs" / row.stem / "stats.json").read_text())
        out.append([bool(g["best"]["success"]) for g in stats])
    return out


def authors(path: Path) -> list[list[bool]]:
    """Per run of the authors' code: whether each generation's best genome reached the goal."""
    with path.open() as f:
        return [[c == "1" for c in r["generation_reached"].split()] for r in csv.DictReader(f)]


def summary(runs: list[list[bool]]) -> str:
    found = [r for r in runs if any(r)]
    later = [g for r in found for g in r[r.index(True) + 1 :]]
    kept = sum(later) / len(later) if later else float("nan")
    final = sum(r[-1] for r in found)
    return (
        f"{len(runs)} runs, {len(found)} reached the goal in some generation; of the "
        f"{len(later)} generations after the first arrival {100 * kept:.0f}% had a best that "
        f"reached it; final best reached it in {final} of those {len(found)} runs"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sources", type=Path, nargs="+", help="results folders or authors' CSVs")
    ap.add_argument("--maze", default="zigzag")
    a = ap.parse_args()
    for src in a.sources:
        runs = authors(src) if src.suffix == ".csv" else ours(src, a.maze)
        print(f"{src}: {summary(runs)}")


if __name__ == "__main__":
    main()

"""The Markdown tables of docs/robustness.md from ``neatnc robustness`` records.

    python scripts/robustness_tables.py docs/robustness/results/*.json

One table per record (kind of perturbation): a row per algorithm and maze, a column per level,
each cell the pooled successes / episodes and the rate.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def table(rec: dict) -> str:
    levels = rec["levels"]
    rows: dict[tuple[str, str], dict[float, dict]] = {}
    for c in rec["curves"]:
        rows.setdefault((c["algo"], c["maze"]), {})[c["level"]] = c
    head = "| controller | maze | " + " | ".join(f"{rec['kind']}={x:g}" for x in levels) + " |"
    out = [head, "|---|---|" + "---|" * len(levels)]
    order = ["smaze", "dynamic", "zigzag"]
    for (algo, maze), pts in sorted(
        rows.items(), key=lambda kv: (order.index(kv[0][1]) if kv[0][1] in order else 9, kv[0])
    ):
        n = next(iter(pts.values()))["controllers"]
        cells = []
        for x in levels:
            c = pts.get(float(x))
            cells.append(
                "-" if c is None else f"{c['successes']}/{c['episodes']} ({c['success_rate']:.0%})"
            )
        out.append(f"| {algo} ({n}) | {maze} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main() -> None:
    for p in sys.argv[1:]:
        rec = json.loads(Path(p).read_text())
        print(
            f"**{rec['kind']}** ({rec['episodes']} episodes per controller and level, seeds "
            f"{rec['seed']}-{rec['seed'] + rec['episodes'] - 1}; `{Path(p).name}`)\n"
        )
        print(table(rec))
        print()


if __name__ == "__main__":
    main()

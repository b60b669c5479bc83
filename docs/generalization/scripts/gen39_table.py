"""The issue-39 runs' success per family, pooled over seeds with per-seed figures: a markdown table.

    python docs/generalization/scripts/gen39_table.py [ROOT]  # results/gen39 or runs/gen39

Reads each run folder's ``eval-FAMILY.json`` (``stream.sh``'s evaluations); a recipe is a folder
name without its ``-sS``. Intervals: exact (Clopper-Pearson) over the pooled episodes.
"""

from __future__ import annotations

import json
import re
import sys
from collections import defaultdict
from pathlib import Path

from scipy import stats

FAMILIES = ("held", "3x3", "5x4", "6x4", "loops")


def main(root: str = "docs/generalization/results/gen39") -> None:
    rows: dict[str, dict[str, list[tuple[int, int, int]]]] = defaultdict(lambda: defaultdict(list))
    for d in sorted(Path(root).glob("*-s*")):
        m = re.fullmatch(r"(.+)-s(\d+)", d.name)
        if not m:
            continue
        for fam in FAMILIES:
            f = d / f"eval-{fam}.json"
            if f.is_file():
                o = json.loads(f.read_text())["overall"]
                rows[m.group(1)][fam].append((int(m.group(2)), o["successes"], o["episodes"]))
    print("| recipe | " + " | ".join(FAMILIES) + " |")
    print("|---|" + "---|" * len(FAMILIES))
    for recipe, fams in rows.items():
        cells = []
        for fam in FAMILIES:
            runs = fams.get(fam, [])
            if not runs:
                cells.append("-")
                continue
            k, n = sum(r[1] for r in runs), sum(r[2] for r in runs)
            ci = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
            per = ", ".join(f"s{s}: {100 * a / b:.0f}" for s, a, b in runs)
            cells.append(
                f"{k}/{n} = {100 * k / n:.0f}% ({100 * ci.low:.0f}-{100 * ci.high:.0f}; {per})"
            )
        print(f"| {recipe} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(*sys.argv[1:])

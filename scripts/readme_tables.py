"""The README's grid table, generated from the committed rows (not copied by hand).

Reads ``docs/experiment/results/rows/*.json`` (the paper-budget grid), computes per maze and
algorithm what the README shows beside the paper's Table 3 (success of the winner, the paper's
*final best*, mean fitness, mean path of the successful runs, mean time per run) and writes the
table between ``<!-- grid:begin -->`` and ``<!-- grid:end -->`` in README.md
(``--check``: exit 1 if the README's table is not the one the rows give):

    python scripts/readme_tables.py [--check]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from neatnc_mj.studies.report import PAPER_TABLE, _label, load_rows
from neatnc_mj.studies.stats import sort_algos

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "experiment" / "results"
BEGIN, END = "<!-- grid:begin -->", "<!-- grid:end -->"
MAZES = (("smaze", "1 S maze"), ("dynamic", "2 dynamic"), ("zigzag", "3 zigzag"))


def _n(x: float) -> str:
    return f"{x:,.0f}"


def grid_table(rows: list[dict]) -> str:
    """The Markdown table of ``rows`` beside the paper's."""
    out = [
        "| maze | algorithm | n | success, ours / paper | final best | mean fitness, ours / "
        "paper | mean path (cm), ours / paper | time (s), ours / paper |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for maze, name in MAZES:
        here = [r for r in rows if r["maze"] == maze]
        for algo in sort_algos({r["algo"] for r in here}):
            rs = [r for r in here if r["algo"] == algo]
            paper = PAPER_TABLE.get((maze, algo))
            ok = [r["path_length"] for r in rs if r["success"]]
            final = [r["final_best_success"] for r in rs if r.get("final_best_success") is not None]
            cells = [
                f"{np.mean([r['success'] for r in rs]):.0%}",
                f"{np.mean(final):.0%}" if final else "—",
                _n(np.mean([r["fitness"] for r in rs])),
                _n(np.mean(ok)) if ok else "—",
                _n(np.mean([r["wall_time_s"] for r in rs])),
            ]
            theirs = (
                [f"{paper.success:.0f}%", None, _n(paper.fitness), _n(paper.path), _n(paper.time)]
                if paper
                else ["—", None, "—", "—", "—"]
            )
            joined = [c if t is None else f"{c} / {t}" for c, t in zip(cells, theirs, strict=True)]
            out.append(f"| {name} | {_label(algo)} | {len(rs)} | " + " | ".join(joined) + " |")
    return "\n".join(out) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the README is out of date")
    a = p.parse_args()
    readme = ROOT / "README.md"
    text = readme.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{readme}: no {BEGIN} ... {END} markers")
    new = re.sub(
        re.escape(BEGIN) + ".*?" + re.escape(END),
        lambda _: f"{BEGIN}\n{grid_table(load_rows(RESULTS))}{END}",
        text,
        flags=re.S,
    )
    if a.check:
        sys.exit(0 if new == text else 1)
    readme.write_text(new)
    print(f"wrote the grid table of {readme}")


if __name__ == "__main__":
    main()

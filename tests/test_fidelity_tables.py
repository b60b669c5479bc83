"""scripts/fidelity_tables.py: the study's table, with the authors' own code beside our runs."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "fidelity_tables.py"
AUTHORS_COLUMNS = [
    "seed", "wall_s", "best_fitness", "path_length", "success_final", "success_winner",
    "generation_best", "generation_reached",
]  # fmt: skip


def test_a_table_line_per_variant_and_for_the_authors_code(tmp_path: Path) -> None:
    ours = tmp_path / "results" / "zigzag" / "spine"
    (ours / "rows").mkdir(parents=True)
    budget = {"neat-nc": {"cells": "spine", "generations": 10, "pop": 50}}
    (ours / "experiment.json").write_text(json.dumps({"budget": budget}))
    for seed, ok, final in ((0, True, True), (1, True, False), (2, False, False)):
        row = {"algo": "neat-nc", "maze": "zigzag", "seed": seed, "fitness": 1000.0 * (seed + 1)}
        row |= {"success": ok, "final_best_success": final, "path_length": 2000.0 + seed}
        (ours / "rows" / f"neat-nc-zigzag-s{seed}.json").write_text(json.dumps(row))
    with (tmp_path / "results" / "zigzag.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(AUTHORS_COLUMNS)
        # 21 of 30 runs' best genome ever reaches the goal (the paper's 70%, Fisher p = 1), in
        # generation 1; in the final generation only 15 still do
        for seed in range(30):
            ok, final = int(seed < 21), int(seed < 15)
            best = f"100.0 {6000.0 if ok else 300.0} 250.0"
            w.writerow([seed, 60.0, 5.0, 2100.0, final, final, best, f"0 {ok} {final}"])

    cmd = [sys.executable, str(SCRIPT), str(tmp_path / "results")]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    lines = [line for line in out.splitlines() if line.startswith("| zigzag")]
    assert len(lines) == 2
    authors = next(line for line in lines if "authors" in line).split(" | ")
    assert authors[5] == "21/30 = 70% [51, 85]" and authors[6] == "1"
    assert authors[7].startswith("15/30 = 50%")
    assert authors[10] == f"{(21 * 6000 + 9 * 300) / 30:,.0f} / 6,268"
    spine = next(line for line in lines if "`spine`" in line).split(" | ")
    assert spine[4] == "3" and spine[5].startswith("2/3 = 67%") and spine[7].startswith("1/3")
    assert spine[11].startswith("2000 / ")  # path over the winner's successes: seeds 0 and 1

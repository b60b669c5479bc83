"""The tables of ``docs/fidelity.md`` from the study's results folders.

Every folder under ROOT that holds ``rows/`` (one ``neatnc experiment`` per variant) becomes one
line per (algorithm, maze): its sensing (from ``experiment.json``), runs, success of the winner
and of the final generation's best (the paper's convention), each with a 95% Clopper-Pearson
interval and Fisher's exact test against the paper's rate (its 30 runs), mean fitness and the
mean path of the successful runs. A CSV under ROOT named ``<maze>.csv`` with the columns of
``docs/fidelity/scripts/authors.py`` (the authors' own 2D code, seeded runs) becomes a line of
its own, set ``authors``: its winner is the best genome ever (its best generation's best), its
path the final generation's best agent's (what their code records). The tables replace what
lies between the markers ``<!-- tables:begin -->`` and ``<!-- tables:end -->`` in OUT (or are
printed).

    python scripts/fidelity_tables.py docs/fidelity/results docs/experiment/results \
        docs/fidelity/authors --out docs/fidelity.md
"""

from __future__ import annotations

import argparse
import csv
import json
import re
from pathlib import Path

import numpy as np
from scipy import stats

from neatnc_mj.core.io import write_atomic
from neatnc_mj.studies.report import PAPER_TABLE

PAPER_RUNS = 30
BEGIN, END = "<!-- tables:begin -->", "<!-- tables:end -->"


def _rate(k: int, n: int) -> str:
    if not n:
        return "—"
    ci = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
    return f"{k}/{n} = {100 * k / n:.0f}% [{100 * ci.low:.0f}, {100 * ci.high:.0f}]"


def _fisher(k: int, n: int, paper_pct: float) -> str:
    kp = round(paper_pct / 100 * PAPER_RUNS)
    p = stats.fisher_exact([[k, n - k], [kp, PAPER_RUNS - kp]]).pvalue
    return f"{p:.2g}"


def variant_lines(root: Path) -> list[dict]:
    """One record per (folder, algorithm, maze) under ``root``."""
    out = []
    for rows_dir in sorted(root.rglob("rows")):
        folder = rows_dir.parent
        meta = json.loads((folder / "experiment.json").read_text())
        rows = [json.loads(p.read_text()) for p in sorted(rows_dir.glob("*.json"))]
        for algo, maze in sorted({(r["algo"], r["maze"]) for r in rows}):
            mine = [r for r in rows if r["algo"] == algo and r["maze"] == maze]
            budget = meta["budget"][algo]
            sensing = budget.get("cells") or f"radar {budget.get('radar_range')} m"
            if algo == "ppo":
                sensing += f", envs {budget.get('envs')}"
            if budget.get("motion", "physics") != "physics":
                sensing += f", {budget['motion']} motion"
            ok = [r for r in mine if r["success"]]
            out.append(
                {
                    "folder": folder.as_posix(),
                    "set": "grid" if "experiment" in str(root) or root.name == "grid" else "study",
                    "algo": algo,
                    "maze": maze,
                    "sensing": sensing,
                    "n": len(mine),
                    "k": len(ok),
                    "k_final": sum(bool(r.get("final_best_success")) for r in mine),
                    "fitness": float(np.mean([r["fitness"] for r in mine])),
                    "path": float(np.mean([r["path_length"] for r in ok])) if ok else None,
                    "seeds": sorted(r["seed"] for r in mine),
                }
            )
    return out


def authors_lines(root: Path) -> list[dict]:
    """One record per CSV of the authors' own code under ``root`` (its name is the maze)."""
    out = []
    for path in sorted(root.rglob("*.csv")):
        with path.open() as f:
            rows = list(csv.DictReader(f))
        if not rows or "success_winner" not in rows[0]:
            continue
        # the winner as our rows define it: the best genome ever, in the episode that gave its
        # fitness (neat-python's own winner is re-scored whenever it survives as an elite)
        best = [[float(v) for v in r["generation_best"].split()] for r in rows]
        reached = [[v == "1" for v in r["generation_reached"].split()] for r in rows]
        ok = [r for r, b, g in zip(rows, best, reached, strict=True) if g[int(np.argmax(b))]]
        final = [r for r in rows if r["success_final"] == "1"]
        out.append(
            {
                "folder": path.as_posix(),
                "set": "authors",
                "algo": "neat-nc",
                "maze": path.stem,
                "sensing": "authors' 2D code",
                "n": len(rows),
                "k": len(ok),
                "k_final": len(final),
                "fitness": float(np.mean([max(b) for b in best])),
                # their code records the path of the final generation's best agent
                "path": float(np.mean([float(r["path_length"]) for r in final])) if final else None,
                "seeds": sorted(int(r["seed"]) for r in rows),
            }
        )
    return out


def table(lines: list[dict]) -> str:
    head = (
        "| maze | algorithm | sensing | set | runs | success (winner), 95% CI | Fisher p vs paper "
        "| success (final best) | Fisher p | paper | mean fitness / paper | path (cm) / paper |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    body = []
    order = {"smaze": 0, "dynamic": 1, "zigzag": 2}
    for v in sorted(lines, key=lambda v: (order.get(v["maze"], 9), v["algo"], v["folder"])):
        pr = PAPER_TABLE.get((v["maze"], v["algo"]))
        path = f"{v['path']:.0f}" if v["path"] is not None else "—"
        cells = [v["maze"], v["algo"], f"`{v['sensing']}`", v["set"], str(v["n"])]
        for k in (v["k"], v["k_final"]):
            cells += [_rate(k, v["n"]), _fisher(k, v["n"], pr.success) if pr else "—"]
        if pr:
            cells += [f"{pr.success:g}%", f"{v['fitness']:,.0f} / {pr.fitness:,.0f}"]
            cells += [f"{path} / {pr.path:,.0f}"]
        else:
            cells += ["—", f"{v['fitness']:,.0f}", path]
        body.append("| " + " | ".join(cells) + " |")
    return head + "\n".join(body) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("roots", type=Path, nargs="+", help="folders holding results folders")
    ap.add_argument("--out", type=Path, help="Markdown file whose tables section to replace")
    a = ap.parse_args()
    lines = [v for root in a.roots for v in variant_lines(root) + authors_lines(root)]
    text = table(lines)
    if a.out is None:
        print(text)
        return
    doc = a.out.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"{a.out}: no {BEGIN} ... {END} markers to put the tables between")
    new = re.sub(
        re.escape(BEGIN) + ".*?" + re.escape(END),
        lambda _: f"{BEGIN}\n{text}{END}",
        doc,
        flags=re.S,
    )
    write_atomic(a.out, new)
    print(f"wrote the tables of {a.out}")


if __name__ == "__main__":
    main()

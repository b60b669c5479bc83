"""Issue 24's lever tables: a recipe against the plain geodesic recipe on the same seeds.

Each run folder ``ROOT/<recipe>-s<seed>`` holds ``eval-held.json`` (the 100 held-out mazes with
their mover) and ``eval-held-nomovers.json`` (the same mazes without it), as
``docs/generalization/scripts/geodesic.sh`` with ``NOMOVERS=1`` writes them. For each recipe the
row gives the pooled successes with and without the mover, per seed, and the episodes that
arrive without the mover but not with it ("lost to the mover", with the collisions among them);
then Fisher's exact test on the pooled successes against the baseline's same seeds, and
Wilcoxon's signed-rank test over the per-seed differences:

    python scripts/paired_levers.py docs/generalization/results neat-nc-geo-slow0.3
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from scipy.stats import fisher_exact, wilcoxon

from neatnc_mj.studies.evaluate import success_interval


def episodes(path: Path) -> dict[str, dict]:
    """Maze name -> its one episode's record."""
    record = json.loads(path.read_text())
    return {m["maze"]: m["runs"][0] for m in record["per_maze"]}


def seeds_of(root: Path, recipe: str) -> list[int]:
    out = []
    for d in root.glob(f"{recipe}-s*"):
        tail = d.name[len(recipe) + 2 :]
        if tail.isdigit() and (d / "eval-held.json").is_file():
            out.append(int(tail))
    return sorted(out)


def row(root: Path, recipe: str, seeds: list[int]) -> dict:
    """Pooled and per-seed numbers of ``recipe`` over ``seeds``."""
    per_seed, free, lost, hits = [], 0, 0, 0
    for s in seeds:
        d = root / f"{recipe}-s{s}"
        held = episodes(d / "eval-held.json")
        per_seed.append(sum(e["success"] for e in held.values()))
        nomov = d / "eval-held-nomovers.json"
        if nomov.is_file():
            for name, e in episodes(nomov).items():
                with_it = held[f"{name}:movers=1"]
                free += e["success"]
                if e["success"] and not with_it["success"]:
                    lost += 1
                    hits += bool(with_it["collided"])
        else:
            free = None
    return {"per_seed": per_seed, "k": sum(per_seed), "n": 100 * len(seeds), "free": free,
            "lost": lost, "hits": hits}  # fmt: skip


def line(name: str, r: dict, seeds: list[int]) -> str:
    lo, hi = success_interval(r["k"], r["n"])
    span = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else seeds
    free = "—" if r["free"] is None else f"{r['free']}/{r['n']} = {100 * r['free'] / r['n']:.0f}%"
    lost = "—" if r["free"] is None else f"{r['lost']} ({r['hits']})"
    seeds_text = ", ".join(map(str, r["per_seed"]))
    return (
        f"| {name} | {span} | {r['k']}/{r['n']} = {100 * r['k'] / r['n']:.0f}% "
        f"({100 * lo:.0f}%-{100 * hi:.0f}%) | {seeds_text} | {free} | {lost} |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root", type=Path, help="the folder of the run folders")
    p.add_argument("recipes", nargs="+", help="run-folder names without -sSEED")
    p.add_argument("--baseline", default="neat-nc-geo", help="the recipe compared with")
    a = p.parse_args()
    print(
        "| recipe | seeds | held-out with the mover | per seed | without the mover "
        "| lost to the mover (collisions) |\n|---|---|---|---|---|---|"
    )
    rows = {}
    for recipe in [a.baseline, *a.recipes]:
        seeds = seeds_of(a.root, recipe)
        if not seeds:
            raise SystemExit(f"no {recipe}-sSEED folders with eval-held.json under {a.root}")
        rows[recipe] = (row(a.root, recipe, seeds), seeds)
    base_seeds = set(rows[a.baseline][1])
    for recipe, (r, seeds) in rows.items():
        print(line(recipe, r, seeds))
    for recipe in a.recipes:
        r, seeds = rows[recipe]
        common = [s for s in seeds if s in base_seeds]
        mine, base = row(a.root, recipe, common), row(a.root, a.baseline, common)
        table = [[mine["k"], mine["n"] - mine["k"]], [base["k"], base["n"] - base["k"]]]
        diffs = [x - y for x, y in zip(mine["per_seed"], base["per_seed"], strict=True)]
        w = wilcoxon(diffs).pvalue if any(diffs) and len(diffs) > 1 else float("nan")
        extra = ""
        if mine["free"] is not None and base["free"] is not None:
            free = [[x["free"], x["n"] - x["free"]] for x in (mine, base)]
            extra = f"; without the mover Fisher p = {fisher_exact(free).pvalue:.2g}"
        print(
            f"{recipe} against {a.baseline} on seeds {common}: {mine['k']}/{mine['n']} against "
            f"{base['k']}/{base['n']}, Fisher p = {fisher_exact(table).pvalue:.2g}, per seed "
            f"{', '.join(f'{d:+d}' for d in diffs)}, Wilcoxon p = {w:.2g}{extra}"
        )


if __name__ == "__main__":
    main()

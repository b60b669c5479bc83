"""The generalisation study's tables and pictures from its run folders.

Every run folder ``RUNS/<algo>-s<seed>`` (or ``ppo-<observation>-s<seed>``) holds
``eval-held.json`` and ``eval-paper.json`` (``neatnc evaluate``). Prints the Markdown tables
(per algorithm: success on the held-out mazes pooled over seeds with an exact 95% interval, the
per-seed range, mean fitness, mean path of successes; then per paper maze) and, with ``--png``,
draws the best and the worst held-out episodes of the best run of each algorithm:

    python scripts/generalization_tables.py runs/gen --png docs/generalization
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from neatnc_mj.studies.evaluate import success_interval

LABELS = {"neat-nc": "NEAT-NC (cells)", "neat": "NEAT (radar)", "ppo-radar": "PPO (radar)"}
LABELS["ppo-cells"] = "PPO (cells)"
LABELS["ppo-cells-geo"] = "PPO (cells), geodesic reward"
LABELS["ppo-cells-geo-lstm"] = "RecurrentPPO (cells), geodesic reward"
LABELS["neat-nc-g30"] = "NEAT-NC (cells), 30 generations"
LABELS["neat-nc-geo"] = "NEAT-NC (cells), geodesic fitness"
LABELS["neat-nc-geo-k6"] = "NEAT-NC (cells), geodesic fitness, 6 mazes per generation"
LABELS["neat-nc-geo-p100"] = "NEAT-NC (cells), geodesic fitness, population 100"
LABELS["neat-nc-geo-g30"] = "NEAT-NC (cells), geodesic fitness, 30 generations"
LABELS["neat-nc-geo-g30-v"] = (
    "NEAT-NC (cells), geodesic fitness, 30 generations, winner picked on 20 validation mazes"
)
LABELS["neat-nc-geo-v"] = "NEAT-NC (cells), geodesic fitness, winner picked on 20 validation mazes"
LABELS["neat-nc-geo-m3"] = "NEAT-NC (cells), geodesic fitness, 3 movers per training maze"
LABELS["neat-nc-geo-c4"] = "NEAT-NC (cells), geodesic fitness, 4 generations in 2 x 2 mazes first"
LABELS["neat-nc-geo-n"] = "NEAT-NC (cells), geodesic fitness, novelty search"
LABELS["neat-nc-geo-mv0.5"] = "NEAT-NC (cells, a mover-only cell reads 0.5), geodesic fitness"
LABELS["neat-nc-geo-slow0.3"] = (
    "NEAT-NC (cells), geodesic fitness, movers at 0.3 times their speed in the first 5 generations"
)
LABELS["neat-nc-geo-wary2-0.6"] = (
    "NEAT-NC (cells), geodesic fitness, charged 2 a step within 0.6 m of the mover"
)
LABELS["neat-nc-geo-a1"] = "NEAT-NC (cells that show the mover's next second), geodesic fitness"
LABELS["neat-nc-geo-r"] = "NEAT-NC (cells), geodesic fitness, trained with movers on the route"
LABELS["neat-nc-geo-mv0.5-a1"] = (
    "NEAT-NC (cells that show the mover apart and its next second), geodesic fitness"
)
LABELS["wall-follower"] = "wall follower (cells, written; not trained)"
LABELS["wall-follower-nomovers"] = "wall follower, the same mazes without their mover"
LABELS["bug2"] = "Bug2 (cells, written; not trained)"
LABELS["bug2-nomovers"] = "Bug2, the same mazes without their mover"
PAPER = {"smaze": "the S maze", "dynamic": "the dynamic maze", "zigzag": "the zigzag"}


def label(key: str) -> str:
    """``neat-nc`` -> NEAT-NC (cells); ``neat-nc-smaze`` -> NEAT-NC (cells), the S maze only."""
    for maze, words in PAPER.items():
        if key.endswith("-" + maze):
            return f"{LABELS.get(key[: -len(maze) - 1], key)}, {words} only"
    return LABELS.get(key, key)


def order(keys) -> list[str]:  # noqa: ANN001
    base = list(LABELS)
    return sorted(
        keys, key=lambda k: (next((i for i, b in enumerate(base) if k.startswith(b)), 9), k)
    )


def load(root: Path) -> dict[str, list[tuple[Path, dict, dict]]]:
    out: dict[str, list] = defaultdict(list)
    for d in sorted(root.iterdir()):
        m = re.fullmatch(r"(.+)-s(\d+)", d.name)
        if not m or not (d / "eval-held.json").is_file():
            continue
        held = json.loads((d / "eval-held.json").read_text())
        paper = (
            json.loads((d / "eval-paper.json").read_text())
            if (d / "eval-paper.json").is_file()
            else None
        )
        out[m.group(1)].append((d, held, paper))
    return out


def pct(k: int, n: int) -> str:
    lo, hi = success_interval(k, n)
    return f"{k}/{n} = {k / n:.0%} ({lo:.0%}-{hi:.0%})"


def without_movers(root: Path) -> str:
    """Per recipe, success in the same held-out mazes without their mover
    (``eval-held-nomovers.json``) beside success with it, for the runs that have both."""
    lines = [
        "| trained | seeds | with the mover | without it | per seed without |",
        "|---|---|---|---|---|",
    ]
    rows: dict[str, list] = defaultdict(list)
    for d in sorted(root.iterdir()):
        m = re.fullmatch(r"(.+)-s(\d+)", d.name)
        if m and (d / "eval-held-nomovers.json").is_file() and (d / "eval-held.json").is_file():
            rows[m.group(1)].append(
                [json.loads((d / f).read_text())["overall"] for f in
                 ("eval-held.json", "eval-held-nomovers.json")]
            )  # fmt: skip
    for algo in order(rows):
        w, wo = zip(*rows[algo], strict=True)
        k1, n1 = sum(o["successes"] for o in w), sum(o["episodes"] for o in w)
        k2, n2 = sum(o["successes"] for o in wo), sum(o["episodes"] for o in wo)
        per = ", ".join(f"{o['success_rate']:.0%}" for o in wo)
        lines.append(f"| {label(algo)} | {len(w)} | {pct(k1, n1)} | {pct(k2, n2)} | {per} |")
    return "\n".join(lines) if rows else ""


def tables(runs: dict[str, list]) -> str:
    lines = [
        "| trained | seeds | held-out success (95% CI) | per seed | mean fitness "
        "| mean path of successes (cm) |",
        "|---|---|---|---|---|---|",
    ]
    for algo in order(runs):
        rs = runs[algo]
        k = sum(h["overall"]["successes"] for _, h, _ in rs)
        n = sum(h["overall"]["episodes"] for _, h, _ in rs)
        per = [h["overall"]["success_rate"] for _, h, _ in rs]
        fit = np.mean([h["overall"]["mean_fitness"] for _, h, _ in rs])
        paths = [
            e["path_length"]
            for _, h, _ in rs
            for m in h["per_maze"]
            for e in m["runs"]
            if e["success"]
        ]
        path = f"{np.mean(paths):.0f}" if paths else "-"
        lines.append(
            f"| {label(algo)} | {len(rs)} | {pct(k, n)} | {min(per):.0%}-{max(per):.0%} "
            f"| {fit:.0f} | {path} |"
        )
    with_paper = [a for a in order(runs) if any(p for _, _, p in runs[a])]
    if not with_paper:
        return "\n".join(lines)
    lines += ["", "| trained | S maze | dynamic | zigzag |", "|---|---|---|---|"]
    for algo in with_paper:
        cells = []
        for name in ("smaze", "dynamic", "zigzag"):
            k = n = 0
            for _, _, p in runs[algo]:
                for m in (p or {}).get("per_maze", []):
                    if m["maze"] == name:
                        k, n = k + m["successes"], n + m["episodes"]
            cells.append(pct(k, n) if n else "-")
        lines.append(f"| {label(algo)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def pictures(runs: dict[str, list], out: Path, n: int = 6) -> list[Path]:
    """The ``n`` best and ``n`` worst held-out episodes of each algorithm's best run."""
    from neatnc_mj.algos import load_run
    from neatnc_mj.studies.evaluate import evaluate_run
    from neatnc_mj.viz.mazeplot import grid_png
    from neatnc_mj.world.mazegen import maze_set

    written = []
    out.mkdir(parents=True, exist_ok=True)
    for algo, rs in runs.items():
        d, held, _ = max(
            rs, key=lambda r: (r[1]["overall"]["success_rate"], r[1]["overall"]["mean_fitness"])
        )
        eps = sorted(
            ((e["fitness"], m["maze"], e["seed"]) for m in held["per_maze"] for e in m["runs"]),
            reverse=True,
        )
        chosen = eps[:n] + eps[-n:]
        info = load_run(d)
        items = []
        for fit, name, seed in chosen:
            (maze,) = maze_set(name)
            rec = evaluate_run(info, [maze], phases=1, seed=seed, keep_paths=True)
            ep = rec["per_maze"][0]["runs"][0]
            assert abs(ep["fitness"] - fit) < 1e-6, (name, ep["fitness"], fit)
            tag = "arrived" if ep["success"] else ("collided" if ep["collided"] else "timed out")
            items.append((maze, rec["_paths"][name], f"{name} {tag}"))
        written.append(grid_png(items, out / f"{algo}-best-worst.png", cols=n))
    return written


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path)
    p.add_argument("--png", type=Path, help="folder for the best/worst pictures")
    a = p.parse_args()
    runs = load(a.runs)
    print(tables(runs))
    extra = without_movers(a.runs)
    if extra:
        print("\n" + extra)
    if a.png:
        for w in pictures(runs, a.png):
            print(f"wrote {w}")


if __name__ == "__main__":
    main()

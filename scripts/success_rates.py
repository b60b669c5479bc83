"""Success rate of NEAT-NC and vanilla NEAT over seeds at the paper's budget, per maze.

Each (algo, maze, seed) is one evolution run in its own folder under --out; a run folder that
already holds result.json is skipped, so the script can be stopped and started again.

    python scripts/success_rates.py --seeds 10 --out runs/success --jobs 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from neatnc_mj.evolve import RunSpec, evolve

PAPER = {"smaze": 93.33, "dynamic": 100.0, "zigzag": 70.0}


def job(spec: RunSpec, out: str) -> dict:
    folder = Path(out)
    if (folder / "checkpoint.pkl").is_file():
        return evolve(None, folder, workers=1, resume=True)
    return evolve(spec, folder, workers=1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--mazes", default="smaze,dynamic,zigzag")
    p.add_argument("--algos", default="neat-nc,neat")
    p.add_argument("--generations", type=int, default=10)
    p.add_argument("--pop", type=int, default=50)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default="runs/success")
    a = p.parse_args()
    root = Path(a.out)
    specs = [
        (RunSpec(maze, algo, a.generations, a.pop, seed), str(root / f"{algo}-{maze}-s{seed}"))
        for algo in a.algos.split(",")
        for maze in a.mazes.split(",")
        for seed in range(a.seeds)
    ]
    t0 = time.perf_counter()
    results = {}
    with ProcessPoolExecutor(a.jobs) as pool:
        futures = {pool.submit(job, s, o): (s, o) for s, o in specs}
        for n, f in enumerate(as_completed(futures), 1):
            s, _ = futures[f]
            try:
                r = f.result()
            except Exception as e:  # one failed run must not stop the others
                print(f"[{n}/{len(specs)}] {s.algo} {s.maze} seed {s.seed} FAILED: {e!r}")
                continue
            results[(s.algo, s.maze, s.seed)] = r
            print(
                f"[{n}/{len(specs)} {time.perf_counter() - t0:6.0f} s] {s.algo:7} {s.maze:7} "
                f"seed {s.seed}: fitness {r['best_fitness']:8.1f} success {r['success']}",
                flush=True,
            )
    rows = []
    for algo in a.algos.split(","):
        for maze in a.mazes.split(","):
            rs = [results[(algo, maze, k)] for k in range(a.seeds) if (algo, maze, k) in results]
            if not rs:
                continue
            ok = sum(r["success"] for r in rs)
            rows.append(
                {
                    "algo": algo,
                    "maze": maze,
                    "runs": len(rs),
                    "success": ok,
                    "rate": 100.0 * ok / len(rs),
                    "mean_best_fitness": sum(r["best_fitness"] for r in rs) / len(rs),
                    "mean_path_cm": sum(r["path_length"] for r in rs) / len(rs),
                    "mean_wall_s": sum(r["wall_time_s"] for r in rs) / len(rs),
                    "paper_rate": PAPER.get(maze) if algo == "neat-nc" else None,
                }
            )
    (root / "summary.json").write_text(json.dumps(rows, indent=2) + "\n")
    print(
        "\n| algo | maze | success | rate | paper (NEAT-NC) | mean best fitness | "
        "mean path (cm) | mean wall (s) |\n|---|---|---|---|---|---|---|---|"
    )
    for r in rows:
        paper = f"{r['paper_rate']:.0f}%" if r["paper_rate"] is not None else "-"
        print(
            f"| {r['algo']} | {r['maze']} | {r['success']}/{r['runs']} | {r['rate']:.0f}% | "
            f"{paper} | {r['mean_best_fitness']:.0f} | {r['mean_path_cm']:.0f} | "
            f"{r['mean_wall_s']:.0f} |"
        )
    print(f"total wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()

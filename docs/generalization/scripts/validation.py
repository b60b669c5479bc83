"""The winner chosen on a fixed validation draw instead of its luckiest generation (issue 14).

For a family run (``neatnc evolve --train-mazes ...``): every genome of its final generation and
the run's own winner drive in 10 validation mazes (``random:10@500:movers=1``: neither training
nor held-out mazes), one mover draw each; the genome with the best mean fitness there drives in
the held-out mazes exactly as ``neatnc evaluate`` drives a run's winner (``--phases 1``, seed 0).
Writes ``eval-held-validated.json`` beside the run's ``eval-held.json``:

    python docs/generalization/scripts/validation.py runs/gen/budget/neat-nc-g30-s2
"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

import numpy as np

from neatnc_mj.algos.neat.config import make_net
from neatnc_mj.algos.neat.evaluator import evaluate_genomes, evaluate_nets
from neatnc_mj.core.io import write_json
from neatnc_mj.studies.evaluate import episode_phases, success_interval, summarize
from neatnc_mj.world.mazegen import maze_set

VALIDATION = "random:10@500:movers=1"
HELD = "random:100@1000:movers=1"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path)
    a = p.parse_args()
    spec = json.loads((a.run / "run.json").read_text())["spec"]
    ckpt = pickle.loads((a.run / "checkpoint.pkl").read_bytes())  # our own run's resume state
    cfg_path = str(a.run / "config.ini")
    pop = ckpt["population"]
    genomes = [ckpt["best"]["genome"], *pop.population.values()]
    options = {"cells": spec["cells"], "radar_range": spec["radar_range"], "motion": "physics"}
    val = maze_set(VALIDATION)
    scores = np.mean(
        [
            evaluate_genomes(
                m, spec["algo"], cfg_path, genomes, episode_phases(m, 0), (), options
            ).fitness
            for m in val
        ],
        axis=0,
    )
    pick = int(np.argmax(scores))
    cfg = pop.config
    eps = []
    for m in maze_set(HELD):
        net = make_net(genomes[pick], cfg)
        res = evaluate_nets(m, spec["algo"], [net], episode_phases(m, 0), (), options)
        e = res.summary(0)
        eps.append({"maze": m.name, **{k: e[k] for k in ("fitness", "success", "path_length")}})
    overall = summarize(eps)
    overall["ci95"] = list(success_interval(overall["successes"], overall["episodes"]))
    record = {
        "run": str(a.run),
        "validation": VALIDATION,
        "picked": "the run's winner" if pick == 0 else f"final generation genome {pick - 1}",
        "validation_mean_fitness": float(scores[pick]),
        "winner_validation_mean_fitness": float(scores[0]),
        "overall": overall,
        "episodes": eps,
    }
    write_json(a.run / "eval-held-validated.json", record)
    print(
        f"{a.run}: picked {record['picked']} (validation {scores[pick]:.0f}, the winner's "
        f"{scores[0]:.0f}); held-out {overall['successes']}/{overall['episodes']}"
    )


if __name__ == "__main__":
    main()

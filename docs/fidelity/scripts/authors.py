"""Run the authors' own 2D NEAT-NC code (HHNM/NEAT-NC, unmodified) for many seeded runs.

Their ``main.py`` runs 30 unseeded runs of one hard-coded maze at 60 frames a second in a
window. This driver imports their modules unchanged and only: draws no window
(``SDL_VIDEODRIVER=dummy``), lifts the frame cap and the 2 s pause after each generation, picks
the maze, seeds Python's and numpy's global generators per run (their code uses both), and
keeps a list of the agents each generation makes (a subclass of their ``Agent`` that changes
nothing else) to know which genome reached the goal.

    python authors.py REPO --maze 3 --runs 30 --out authors-zigzag.csv

``REPO`` is a checkout of HHNM/NEAT-NC (``fetch`` brings it); run it in a virtual environment
with their requirements (neat-python 1.1.0, numpy 1.26, pygame 2.1.3 on Python 3.11).
A row per run: ``best_fitness`` and ``path_length`` as their ``main.py`` records them (the
winner's fitness; the path of the final generation's best agent), ``success_final`` the paper's
convention (their ``best_reached_goal``: the final generation's best agent reached the goal),
``success_winner`` whether neat-python's winner reached the goal in its latest episode
(neat-python keeps the winner by reference, so an elite re-scored in a later generation carries
its latest fitness: that is their ``best_fitness``); per generation the best fitness and whether
that genome reached the goal (the best genome ever, as our rows count it, is the best
generation's best).
"""

from __future__ import annotations

import argparse
import csv
import os
import random
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("repo", type=Path, help="a checkout of HHNM/NEAT-NC")
    parser.add_argument("--maze", type=int, default=3, help="1 S maze, 2 dynamic, 3 zigzag")
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--generations", type=int, default=10)
    parser.add_argument("--out", type=Path, required=True, help="CSV, a row per run (resumes)")
    args = parser.parse_args()
    if not (args.repo / "main.py").is_file():
        sys.exit(f"error: {args.repo} holds no main.py: pass a checkout of HHNM/NEAT-NC")

    sys.path.insert(0, str(args.repo))
    os.chdir(args.repo)
    import main as authors  # their module; its __main__ block does not run on import
    import neat
    import numpy as np
    import pygame

    pygame.time.delay = lambda ms: None
    authors.FPS = 0  # clock.tick(0): no frame cap
    make_maze = authors.create_maze
    authors.create_maze = lambda Environment=1: make_maze(Environment=args.maze)
    made: list = []

    class Agent(authors.Agent):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            made.append(self)

    authors.Agent = Agent
    generations: list[tuple[float, int]] = []
    episodes: dict[int, tuple[float, int]] = {}  # genome key -> its latest (fitness, reached)

    def eval_genomes(genomes, config) -> None:
        made.clear()
        authors.eval_genomes(genomes, config)
        assert len(made) == len(genomes), "their eval_genomes makes one agent per genome"
        for (key, genome), agent in zip(genomes, made, strict=True):
            episodes[key] = (genome.fitness, int(agent.reached_goal))
        key, best = max(genomes, key=lambda kg: kg[1].fitness)
        generations.append((best.fitness, episodes[key][1]))

    done = set()
    if args.out.exists():
        with args.out.open() as f:
            done = {int(row["seed"]) for row in csv.DictReader(f)}
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with args.out.open("w", newline="") as f:
            csv.writer(f).writerow(
                [
                    "seed",
                    "wall_s",
                    "best_fitness",
                    "path_length",
                    "success_final",
                    "success_winner",
                    "generation_best",
                    "generation_reached",
                ]
            )
    config_path = args.repo / "config" / "config-neatPC.txt"
    for seed in range(args.first_seed, args.first_seed + args.runs):
        if seed in done:
            continue
        random.seed(seed)
        np.random.seed(seed)  # noqa: NPY002 (their code draws from the global generator)
        generations.clear()
        episodes.clear()
        start = time.time()
        config = neat.Config(
            neat.DefaultGenome,
            neat.DefaultReproduction,
            neat.DefaultSpeciesSet,
            neat.DefaultStagnation,
            str(config_path),
        )
        population = neat.Population(config)
        winner = population.run(eval_genomes, args.generations)
        fitness, reached = episodes[winner.key]
        assert fitness == winner.fitness, "the winner's fitness is its latest episode's"
        row = [
            seed,
            round(time.time() - start, 1),
            round(winner.fitness, 3),
            round(authors.best_agent_length, 3),
            int(authors.best_reached_goal),
            reached,
            " ".join(f"{b:.1f}" for b, _ in generations),
            " ".join(str(r) for _, r in generations),
        ]
        with args.out.open("a", newline="") as f:
            csv.writer(f).writerow(row)
        print(
            f"seed {seed}: fitness {row[2]}, final {row[4]}, winner {row[5]}, {row[1]} s",
            flush=True,
        )


if __name__ == "__main__":
    main()

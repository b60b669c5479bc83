"""``neatnc train-ppo``: the paper's PPO baseline."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neatnc_mj.cli.args import (
    add_fitness_arg,
    add_perturb_arg,
    add_sensing_args,
    add_tensorboard_arg,
    add_trust_arg,
)


def cmd_train_ppo(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from neatnc_mj.algos.ppo.spec import TRAIN_THREADS, PPOSpec
    from neatnc_mj.algos.ppo.train import train_ppo

    if args.resume:
        out, spec = Path(args.resume), None
    else:
        spec = PPOSpec(
            args.train_mazes or args.maze,
            args.steps,
            args.seed,
            args.observation,
            args.n_steps,
            envs=args.envs,
            cells=args.cells,
            radar_range=args.radar_range,
            train_mazes=args.train_mazes,
            fitness=args.fitness,
            perturb=args.perturb,
            recurrent=args.recurrent,
        )
        name = "multi" if args.train_mazes else Path(str(args.maze)).stem
        out = Path(args.out or f"runs/ppo-{name}-s{args.seed}")
    bars: list[tqdm] = []

    def on_progress(done: int, total: int) -> None:
        if not bars:
            bars.append(
                tqdm(
                    total=total,
                    initial=done,
                    unit="step",
                    desc=f"ppo {out.name}",
                    file=sys.stderr,
                    disable=args.quiet,
                    mininterval=0.5,
                )
            )
        bars[0].update(min(done, total) - bars[0].n)

    try:
        r = train_ppo(
            spec,
            out,
            resume=bool(args.resume),
            on_progress=on_progress,
            tensorboard=args.tensorboard,
            trust_checkpoint=args.trust_checkpoint,
        )
    finally:
        for b in bars:
            b.close()
    ok = "reached the goal" if r["success"] else "did not reach the goal"
    print(
        f"run       {out}\n"
        f"task      ppo on {r['maze']}, seed {r['seed']}, {r['agent_steps']:,} steps, "
        f"{r['episodes']} episodes\n"
        f"final     deterministic policy: fitness {r['best_fitness']:.1f}, {ok}, "
        f"path {r['path_length']:.0f} cm\n"
        f"cost      {r['wall_time_s']:.1f} s ({r['agent_steps'] / max(r['wall_time_s'], 1e-9):,.0f}"
        f" steps/s)\n"
        f"torch     {TRAIN_THREADS} thread for acting and updates (measured: as fast as 2 on a "
        "quiet 2-core machine, 3 x faster on a busy one)\n"
        f"files     {out}/result.json, model.zip, checkpoint.pkl, checkpoint.json"
    )


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "train-ppo",
        help="train the paper's PPO baseline (Stable-Baselines3) in a MuJoCo maze",
        description="Train PPO with the paper's settings (MLP [128, 128], gamma 1, GAE lambda 1, "
        "n_steps 4096, batch 128, lr 3e-4) on the radar observation.",
    )
    s.add_argument("--maze", default="smaze", help="maze name or file (default: smaze)")
    s.add_argument(
        "--train-mazes",
        metavar="SET",
        help="train in a maze set instead of one maze, a new maze from it at every episode: "
        "comma-separated names, files, random@SEED, random:N@SEED (e.g. random:50@0)",
    )
    s.add_argument("--steps", type=int, default=500_000, help="training steps (default 500000)")
    s.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    s.add_argument("--out", help="run folder (default: runs/ppo-MAZE-sSEED)")
    s.add_argument(
        "--observation",
        default="radar",
        choices=["radar", "cells"],
        help="radar (the paper's) or cells",
    )
    add_fitness_arg(s)
    s.add_argument("--n-steps", type=int, default=4096, help="rollout length (paper: 4096)")
    s.add_argument(
        "--envs",
        type=int,
        default=1,
        help="robots gathering each rollout, stepped together in one simulator (default 1, the "
        "paper's; 8 or 16 train several times faster, same rollout and batch sizes)",
    )
    s.add_argument(
        "--recurrent",
        action="store_true",
        help="sb3-contrib's RecurrentPPO (an LSTM of 128 before the MLP, its memory carried "
        "through each episode) instead of PPO; several times slower to train on a CPU",
    )
    add_sensing_args(s, motion=False)
    add_perturb_arg(s, "to train under (domain randomisation), drawn at every env reset")
    add_tensorboard_arg(s, "SB3's rollout and train scalars")
    s.add_argument("--resume", metavar="RUN", help="continue the PPO run in folder RUN")
    add_trust_arg(s)
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_train_ppo)

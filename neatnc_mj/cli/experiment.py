"""``neatnc experiment``: a sweep of the paper's grid (algorithms x mazes x seeds), resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neatnc_mj.cli.args import (
    UserError,
    add_perturb_arg,
    add_sensing_args,
    add_tensorboard_arg,
    add_trust_arg,
)


def _split(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _hms(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def cmd_experiment(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from neatnc_mj.studies.experiment import (
        Budget,
        Progress,
        plan,
        run_experiment,
    )

    out = Path(args.out)
    bars: list[tqdm] = []

    def on_progress(p: Progress) -> None:
        if not bars:
            bars.append(
                tqdm(
                    total=p.total,
                    initial=p.skipped,
                    unit="run",
                    desc=f"experiment {out}",
                    file=sys.stderr,
                    disable=args.quiet,
                    dynamic_ncols=True,
                )
            )
            if p.skipped:
                bars[0].write(f"{p.skipped} of {p.total} runs already done in {out}: skipped")
        bar = bars[0]
        if p.last and not args.quiet:
            bar.write(p.last, file=sys.stderr)
        p.last = ""
        bar.n = p.done + p.failed + p.skipped
        bar.set_postfix_str(
            f"done {p.done + p.skipped}, running {p.running}, failed {p.failed}, "
            f"left ~{_hms(p.eta_s())}",
            refresh=False,
        )
        bar.refresh()

    budget = Budget(
        args.generations,
        args.pop,
        args.steps,
        args.envs,
        args.cells,
        args.radar_range,
        args.motion,
        args.perturb,
    )
    # `kill` (SIGTERM) stops a sweep like Ctrl-C (core.signals, under cli.main): rows so far
    # stay, its time is logged
    try:
        from neatnc_mj.world.mazegen import set_names

        jobs = plan(
            set_names(args.mazes),
            _split(args.algos),
            args.runs,
            budget,
            args.first_seed,
            args.tensorboard,
            args.trust_checkpoint,
        )
        prog = run_experiment(
            jobs,
            out,
            backend=args.backend,
            n_jobs=args.jobs,
            address=args.address,
            retries=args.retries,
            on_progress=on_progress,
        )
    finally:
        for bar in bars:
            bar.close()
    print(
        f"sweep     {out}: {prog.total} runs, {prog.done} run now, {prog.skipped} already done, "
        f"{prog.failed} failed, in {_hms(prog.elapsed_s)}"
    )
    print(f"files     {out}/results.csv, rows/*.json, runs/*/; report: neatnc report {out}")
    if prog.failed:
        raise UserError(
            f"{prog.failed} run(s) failed (reasons in {out}/failed/): fix the cause and run the "
            "same command again; finished runs are kept"
        )


def register(sub: argparse._SubParsersAction) -> None:
    from neatnc_mj.algos.registry import PAPER, names

    s = sub.add_parser(
        "experiment",
        help="run the paper's grid of runs (algorithms x mazes x seeds), resumable",
        description="Run every (algorithm, maze, seed) job of a grid, each an independent seeded "
        "run, in parallel. Rows are written atomically to OUT/rows/; started again, the sweep "
        "skips finished runs and resumes the others from their checkpoints.",
    )
    s.add_argument(
        "--mazes",
        default="smaze,dynamic,zigzag",
        help="comma-separated mazes: names, files, random@SEED, random:N@SEED",
    )
    s.add_argument(
        "--algos",
        default=",".join(PAPER),
        help=f"comma-separated, of {', '.join(names())} (the classical controllers "
        "wall-follower and bug2 are not trained: one episode per seed)",
    )
    s.add_argument("--runs", type=int, default=30, help="seeds per algorithm and maze (30)")
    s.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    s.add_argument("--out", default="results", help="results folder (default: results)")
    s.add_argument("--generations", type=int, default=10, help="NEAT generations per run (10)")
    s.add_argument("--pop", type=int, default=50, help="NEAT population (50)")
    s.add_argument("--steps", type=int, default=500_000, help="PPO steps per run (500000)")
    s.add_argument(
        "--envs", type=int, default=1, help="PPO robots per rollout (1, the paper's; see train-ppo)"
    )
    add_sensing_args(s)
    add_perturb_arg(s, "every run trains under (domain randomisation)")
    add_tensorboard_arg(s, "every run in its own subfolder DIR/KEY")
    add_trust_arg(s)
    s.add_argument("--jobs", type=int, help="runs at once (default: every core)")
    s.add_argument("--backend", default="local", choices=["local", "ray"], help="local or ray")
    s.add_argument(
        "--address",
        help="Ray cluster address for ray.init (default: start a local Ray instance)",
    )
    s.add_argument("--retries", type=int, default=2, help="retries of a run whose worker dies (2)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_experiment)

"""``neatnc evaluate``: a run's winner in held-out mazes, with success rates and a map grid."""

from __future__ import annotations

import argparse


def cmd_evaluate(args: argparse.Namespace) -> None:
    from neatnc_mj.algos import controller_info, load_run
    from neatnc_mj.cli.args import UserError, check_out_file
    from neatnc_mj.core.io import write_json
    from neatnc_mj.studies.evaluate import evaluate_run, refuse_training, training_mazes
    from neatnc_mj.world.mazegen import maze_set

    out = check_out_file(args.out, (".json",), "--out")  # before anything runs
    if args.png is not None:
        check_out_file(args.png, (".png",), "--png")
    if args.phases < 1:
        raise UserError(f"--phases must be at least 1, got {args.phases}")
    if (args.run is None) == (args.algo is None):
        raise UserError("give a run folder or --algo NAME of a classical controller (one of them)")
    info = load_run(args.run) if args.run is not None else controller_info(args.algo, args.cells)
    mazes = maze_set(args.mazes)
    refuse_training(mazes, training_mazes(info.path, info.spec))
    total = len(mazes) * args.phases
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="episode", desc="evaluate", leave=False)
    try:
        rec = evaluate_run(
            info,
            mazes,
            args.phases,
            args.seed,
            on_episode=bar.update if bar is not None else None,
            keep_paths=args.png is not None,
            perturb=args.perturb,
        )
    finally:
        if bar is not None:
            bar.close()
    paths = rec.pop("_paths", None)
    write_json(out, rec)
    o = rec["overall"]
    of = f" of {info.path}" if info.path is not None else ""
    lo, hi = o["ci95"]
    path = f"{o['mean_path_success']:.0f} cm" if o["mean_path_success"] is not None else "-"
    if len(mazes) <= 30:
        for m in rec["per_maze"]:
            mp = f"{m['mean_path_success']:.0f} cm" if m["mean_path_success"] is not None else "-"
            print(
                f"{m['maze']:28} success {m['successes']}/{m['episodes']}  fitness "
                f"{m['mean_fitness']:8.0f}  path {mp}"
            )
    print(
        f"overall   {info.spec['algo']}{of}: success {o['successes']}/{o['episodes']} "
        f"= {o['success_rate']:.0%} (95% CI {lo:.0%}-{hi:.0%}) in {len(mazes)} held-out mazes x "
        f"{args.phases} mover draws; mean fitness {o['mean_fitness']:.0f}; mean path of the "
        f"successful episodes {path}"
    )
    print(f"files     {out}")
    if args.png is not None:
        from neatnc_mj.viz.mazeplot import grid_png

        by_name = {m.name: m for m in mazes}
        items = [
            (by_name[m["maze"]], paths[m["maze"]], f"{m['maze']} {m['successes']}/{m['episodes']}")
            for m in rec["per_maze"]
        ]
        print(f"          {grid_png(items, args.png)}")


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "evaluate",
        help="a run's winner in held-out mazes: success rates and maps",
        description="Drive a finished run's winner (evolution, PPO or a classical run), or a "
        "classical controller (--algo), in every maze of a set, "
        "--phases mover draws each (episode p of every maze draws the phases that "
        "MazeEnv.reset(seed=SEED + p) draws), and write per maze and overall the success rate "
        "(overall with an exact 95% interval), the mean fitness and the mean path of the "
        "successful episodes. Mazes the run trained in are refused.",
    )
    from neatnc_mj.algos.registry import names
    from neatnc_mj.cli.args import add_perturb_arg

    s.add_argument("run", nargs="?", help="finished run folder (evolution, PPO or classical)")
    s.add_argument(
        "--algo",
        choices=names(trains=False),
        help="instead of a run: a classical controller, which needs no training",
    )
    s.add_argument(
        "--cells",
        help="the border-cell model the controller reads (with --algo; default spine)",
    )
    s.add_argument(
        "--mazes",
        required=True,
        help="maze set: comma-separated names, files, random@SEED and random:N@SEED "
        "(N generated mazes from seed SEED on), e.g. random:100@1000",
    )
    s.add_argument("--phases", type=int, default=3, help="mover phase draws per maze (3)")
    s.add_argument("--seed", type=int, default=0, help="first episode seed (0)")
    s.add_argument("--out", required=True, help="the record (.json)")
    add_perturb_arg(s, "to evaluate under, drawn per episode from its seed")
    s.add_argument("--png", help="also a grid of small maps of the paths (.png)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_evaluate)

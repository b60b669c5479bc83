"""``neatnc robustness``: success against the level of one perturbation, as a JSON and a plot."""

from __future__ import annotations

import argparse


def _levels(text: str) -> list[float]:
    try:
        out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--levels {text!r}: comma-separated numbers, e.g. 0,0.05,0.1"
        ) from None
    if not out:
        raise argparse.ArgumentTypeError("--levels needs at least one number")
    return out


def cmd_robustness(args: argparse.Namespace) -> None:
    from pathlib import Path

    from neatnc_mj.cli.args import check_out_file
    from neatnc_mj.studies.robustness import plot, robustness, targets

    out = check_out_file(args.out, (".json",), "--out")
    if args.png is not None:
        check_out_file(args.png, (".png",), "--png")
    mazes = [m for m in (args.mazes or "").split(",") if m]
    found = targets(args.runs, args.algo or [], mazes)
    total = len(found) * len(args.levels)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="point", desc=f"robustness {args.perturb}", leave=False)
    try:
        rec = robustness(
            found,
            args.perturb,
            args.levels,
            Path(out),
            episodes=args.episodes,
            seed=args.seed,
            workers=args.workers,
            on_point=bar.update if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    for c in rec["curves"]:
        lo, hi = c["ci95"]
        print(
            f"{c['algo']:14} {c['maze']:8} {rec['kind']}={c['level']:<7g} success "
            f"{c['successes']:>4}/{c['episodes']:<4} = {c['success_rate']:4.0%} "
            f"(95% CI {lo:.0%}-{hi:.0%}, {c['controllers']} controller(s))"
        )
    print(f"files     {out}")
    if args.png is not None:
        print(f"          {plot(rec, args.png)}")


def register(sub: argparse._SubParsersAction) -> None:
    import os

    from neatnc_mj.algos.registry import names

    s = sub.add_parser(
        "robustness",
        help="success against the level of one perturbation (curves with intervals)",
        description="Drive each run's winner in its own maze (and each --algo classical "
        "controller in each of --mazes) --episodes times at every level of one perturbation; "
        "episode p meets the movers and perturbations MazeEnv.reset(seed=SEED + p) draws, the "
        "same for every controller. Writes per controller and level the successes, and per "
        "algorithm and maze the pooled success rate with an exact 95%% interval; a second call "
        "with the same --out goes on where the first stopped.",
    )
    s.add_argument("runs", nargs="*", help="finished run folders (evolution, PPO, classical)")
    s.add_argument(
        "--perturb",
        required=True,
        metavar="KIND",
        help="the perturbation a curve varies: flip, radar_noise, radar_dropout, heading_noise, "
        "wheel_noise, motor, delay, friction, mass, wheel_radius, mover_speed; or default (the "
        "preset, every knob scaled by the level: 0 nominal, 1 the preset)",
    )
    s.add_argument(
        "--levels", type=_levels, required=True, help="comma-separated levels, e.g. 0,0.1,0.2"
    )
    s.add_argument(
        "--algo", action="append", choices=names(trains=False), help="a classical controller too"
    )
    s.add_argument("--mazes", help="with --algo: the mazes it drives in, e.g. smaze,dynamic")
    s.add_argument("--episodes", type=int, default=10, help="episodes per point (default 10)")
    s.add_argument("--seed", type=int, default=0, help="first episode seed (default 0)")
    s.add_argument(
        "--workers", type=int, default=os.cpu_count(), help="processes (default: all cores)"
    )
    s.add_argument("--out", required=True, help="the record (.json); resumed if it exists")
    s.add_argument("--png", help="also the curves (.png)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_robustness)

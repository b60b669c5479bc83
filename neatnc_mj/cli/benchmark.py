"""``neatnc benchmark``: runs or classical controllers in the benchmark suite's families."""

from __future__ import annotations

import argparse
from typing import Any


def cmd_benchmark(args: argparse.Namespace) -> None:
    from neatnc_mj.cli.args import UserError, check_out_file
    from neatnc_mj.core.io import write_atomic
    from neatnc_mj.studies import benchmark as bench

    out = check_out_file(args.out, (".json",), "--out")  # before anything runs
    if not (args.runs or args.algo or args.with_):
        raise UserError("give run folders, --algo NAME (a classical controller) or --with RECORD")
    if args.phases < 1:
        raise UserError(f"--phases must be at least 1, got {args.phases}")
    others = [(w, bench.read_record(w)) for w in args.with_ or []]
    suite = bench.get_suite(args.suite)
    names = [n.strip() for n in args.families.split(",")] if args.families else None
    extra = bench.user_family(args.mazes) if args.mazes is not None else None
    fams = suite.select(names, extra)
    ctrls = bench.controllers(args.runs, args.algo or [], args.cells, args.label)
    cache = bench.Cache.beside(out)
    if ctrls:
        rec = _run(bench, ctrls, fams, suite.count, args, cache)
    else:  # only earlier records: their table and plot
        rec = bench.empty_like(others[0][1])
    name = suite.name if ctrls else others[0][1].get("suite", suite.name)
    rec = bench.combine({**rec, "suite": name, "command": _command(args)}, others)
    title = f"Benchmark, suite {name}"
    write_atomic(out, bench.dumps(rec))
    md = out.with_suffix(".md")
    write_atomic(md, bench.markdown(rec, title))
    png = bench.plot(rec, out.with_suffix(".png"), title)
    cache.clear()
    for c in rec["controllers"]:
        for f in rec["families"]:
            if f["name"] in c["rows"]:
                print(bench.success_line(f, c, rec["phases"]))
    print(f"files     {out}, {md}, {png}")


def _run(
    bench: Any, ctrls: list, fams: list, count: int, args: argparse.Namespace, cache: Any
) -> dict[str, Any]:
    """``run_benchmark`` under a progress bar (none with ``--quiet``)."""
    if args.quiet:
        return bench.run_benchmark(ctrls, fams, count, args.phases, args.seed, cache=cache)
    from tqdm import tqdm

    with tqdm(total=0, unit="episode", desc="building mazes", leave=False) as bar:

        def start(total: int) -> None:
            bar.total = total
            bar.refresh()

        return bench.run_benchmark(
            ctrls,
            fams,
            count,
            args.phases,
            args.seed,
            on_episode=bar.update,
            on_family=bar.set_description,
            on_start=start,
            cache=cache,
        )


def _command(args: argparse.Namespace) -> str:
    """The command that makes the record again (its options as given)."""
    parts = ["neatnc benchmark", *args.runs]
    parts += [f"--algo {a}" for a in args.algo or []]
    for flag, v in (
        ("--cells", args.cells),
        ("--label", args.label),
        ("--suite", args.suite),
        ("--families", args.families),
        ("--mazes", args.mazes),
    ):
        if v is not None:
            parts.append(f"{flag} {v}")
    parts += [f"--phases {args.phases}", f"--seed {args.seed}"]
    parts += [f"--with {w}" for w in args.with_ or []]
    return " ".join(parts + [f"--out {args.out}"])


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "benchmark",
        help="runs or classical controllers in the benchmark suite: success per family",
        description="Drive finished runs of one recipe (the interval is then over runs), or "
        "classical controllers (--algo, the interval over their episodes, pooled), through "
        "the named families of held-out mazes of a suite (seeds 100000-199999, reserved for "
        "the benchmark), each episode as long as its maze's step limit, and write per family "
        "success K/N with a 95% interval, time-outs and collisions with walls and with "
        "movers: the record (--out, .json), a markdown table and a plot beside it (.md, "
        ".png). Running the same command again after an interruption goes on where it stopped.",
    )
    s.add_argument("runs", nargs="*", help="finished run folders of one recipe")
    s.add_argument(
        "--algo",
        action="append",
        metavar="NAME",
        help="a classical controller, which needs no training (repeat for several)",
    )
    s.add_argument("--cells", help="the border-cell model of --algo (default spine)")
    s.add_argument("--label", help="the runs' column in the table (default: the folder or algo)")
    s.add_argument("--suite", default="full", help="full (100 mazes a family) or quick (3)")
    s.add_argument("--families", help="only these families of the suite (comma-separated)")
    s.add_argument(
        "--mazes",
        metavar="SPEC",
        help="add a family 'user' of your own: any maze set (names, files, random:N@SEED...)",
    )
    s.add_argument("--phases", type=int, default=1, help="mover draws per maze (1)")
    s.add_argument("--seed", type=int, default=0, help="first episode seed (0)")
    s.add_argument(
        "--with",
        dest="with_",
        action="append",
        metavar="RECORD",
        help="add the controllers of an earlier benchmark record (.json) to the table and plot",
    )
    s.add_argument("--out", required=True, help="the record (.json); .md and .png beside it")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_benchmark)

"""``neatnc report``: the Markdown report of a sweep, optionally with its best runs' videos."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from neatnc_mj.cli.args import check_out_file


def cmd_report(args: argparse.Namespace) -> None:
    from neatnc_mj.studies.renderrun import report

    def rendering(video: Path, row: Mapping[str, Any]) -> None:
        print(f"rendering {video} (best {row['algo']} run on {row['maze']})")

    out = check_out_file(args.out, (".md",), "--out") if args.out else None
    path = report(
        args.results, out, videos=args.videos, progress=not args.quiet, on_render=rendering
    )
    print(f"wrote {path}")


def register(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser(
        "report",
        help="write the Markdown report of a sweep (table, p-values, CD diagrams, plots)",
        description="Write RESULTS/report.md: the paper's table beside ours, Kruskal-Wallis, "
        "chi-square and Dunn tests, critical-difference diagrams and convergence plots (PNG).",
    )
    s.add_argument("results", help="results folder of `neatnc experiment`")
    s.add_argument("--out", help="report file (default: RESULTS/report.md)")
    s.add_argument(
        "--videos",
        action="store_true",
        help="render the winner of the best run of every algorithm and maze to videos/ beside "
        "the report, and link them",
    )
    s.add_argument("--quiet", action="store_true", help="no progress bars")
    s.set_defaults(func=cmd_report)

"""The ``neatnc`` command: mazes, worlds, evolution, replay."""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence

from neatnc_mj.cli.args import (  # noqa: F401 (the names the commands and tests use)
    TMP_EXTRA,
    UserError,
    _cells_arg,
    _range_arg,
    add_fitness_arg,
    add_sensing_args,
    add_tensorboard_arg,
    add_trust_arg,
    check_out_file,
)
from neatnc_mj.core.errors import NeatncError


def _cmd_mazes(args: argparse.Namespace) -> None:
    from neatnc_mj.world.maze import ALIASES, PAPER_MAZES, paper_maze

    alias = {v: k for k, v in ALIASES.items() if k.isdigit()}
    print(f"{'name':8} {'alias':5} {'walls':>5} {'movers':>6}  start (m)        goal (m)")
    for name in PAPER_MAZES:
        m = paper_maze(name)
        sx, sy, _ = m.start
        gx, gy = m.goal
        print(
            f"{name:8} {alias[name]:5} {len(m.walls):5d} {len(m.movers):6d}  "
            f"({sx:.2f}, {sy:.2f})     ({gx:.2f}, {gy:.2f})"
        )
    print("A maze file (.json or .toml, see README) can be passed wherever a name is.")


def _cmd_world(args: argparse.Namespace) -> None:
    from neatnc_mj.core.io import write_atomic
    from neatnc_mj.world.mazegen import resolve_maze
    from neatnc_mj.world.mjcf import world_xml

    out = check_out_file(args.out, (".xml",), "--out")
    maze = resolve_maze(args.maze)
    write_atomic(out, world_xml(maze))
    print(f"wrote {out} (maze {maze.name!r}, {len(maze.walls)} walls, {len(maze.movers)} movers)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``neatnc`` and its subcommands."""
    p = argparse.ArgumentParser(
        prog="neatnc",
        description="NEAT-NC in MuJoCo: evolve navigation controllers for a differential-drive "
        "robot in the paper's mazes.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    s = sub.add_parser("mazes", help="list the paper's mazes", description="List the mazes.")
    s.set_defaults(func=_cmd_mazes)

    s = sub.add_parser(
        "world",
        help="write the MuJoCo world (MJCF) of a maze",
        description="Write the MJCF world of a maze: floor, walls, goal, see zone, movers, robot.",
    )
    s.add_argument("maze", help="maze name (smaze, dynamic, zigzag or 1, 2, 3) or maze file")
    s.add_argument("--out", required=True, help="output .xml file")
    s.set_defaults(func=_cmd_world)

    for register in _extra_commands():
        register(sub)
    return p


def _extra_commands() -> list[Callable[[argparse._SubParsersAction], None]]:
    from neatnc_mj.cli import evaluate as cli_evaluate
    from neatnc_mj.cli import evolve as cli_evolve
    from neatnc_mj.cli import experiment as cli_experiment
    from neatnc_mj.cli import maze as cli_maze
    from neatnc_mj.cli import ppo as cli_ppo
    from neatnc_mj.cli import render as cli_render
    from neatnc_mj.cli import robustness as cli_robustness
    from neatnc_mj.cli import view as cli_view

    return [
        cli_evolve.register,
        cli_ppo.register,
        cli_render.register,
        cli_view.register,
        cli_experiment.register,
        cli_maze.register,
        cli_evaluate.register,
        cli_robustness.register,
    ]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``neatnc``: user errors print one line and exit 2."""
    args = build_parser().parse_args(argv)
    warnings.formatwarning = _warning_line
    # `kill` (SIGTERM) stops a command as Ctrl-C does: atomic writes remove their temporary files
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        args.func(args)
    except NeatncError as e:
        print(f"neatnc {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"neatnc {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `neatnc ... | head`: the reader left, as every Unix tool ends
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        return 141
    except OSError as e:
        if e.errno not in _DISK_ERRORS:
            if _TERMINATED:
                print(f"neatnc {args.command}: interrupted", file=sys.stderr)
                return 130
            raise
        where = f" {e.filename}" if e.filename else ""
        print(
            f"neatnc {args.command}: error: cannot write{where}: {e.strerror}; nothing was left "
            "half-written (writes are atomic): free space or choose another --out, then run it "
            "again (runs resume from their last checkpoint)",
            file=sys.stderr,
        )
        return 1
    except Exception:
        if _TERMINATED:  # a kill inside an import or a C extension turns into another error
            print(f"neatnc {args.command}: interrupted", file=sys.stderr)
            return 130
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


def _warning_line(message, category, filename, lineno, line=None) -> str:  # noqa: ANN001
    """Warnings as one line that says what happened, not where in the code."""
    return f"neatnc: warning: {message}\n"


_TERMINATED = False
"""Whether SIGTERM arrived: whatever it interrupted, the command ends as interrupted."""


def _terminate(signum: int, frame: object) -> None:
    global _TERMINATED
    _TERMINATED = True
    raise KeyboardInterrupt


_DISK_ERRORS = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM}
_DISK_ERRORS |= {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ELOOP}
"""Errors of the disk, not of the program: one line, no traceback."""

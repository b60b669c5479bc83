"""The ``neatnc`` command's parser and ``main``: any ``NeatncError`` is one line, exit status 2.

Each command is a module of ``cli/`` (its ``register`` adds its parser).
"""

from __future__ import annotations

import argparse
import errno
import os
import sys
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
from neatnc_mj.core import signals
from neatnc_mj.core.errors import NeatncError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``neatnc`` and its subcommands."""
    p = argparse.ArgumentParser(
        prog="neatnc",
        description="NEAT-NC in MuJoCo: evolve navigation controllers for a differential-drive "
        "robot in the paper's mazes.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for register in _commands():
        register(sub)
    return p


def _commands() -> list[Callable[[argparse._SubParsersAction], None]]:
    """Each command's ``register``, in the order ``neatnc --help`` lists them."""
    from neatnc_mj.cli import benchmark as cli_benchmark
    from neatnc_mj.cli import evaluate as cli_evaluate
    from neatnc_mj.cli import evolve as cli_evolve
    from neatnc_mj.cli import experiment as cli_experiment
    from neatnc_mj.cli import maze as cli_maze
    from neatnc_mj.cli import mazes as cli_mazes
    from neatnc_mj.cli import ppo as cli_ppo
    from neatnc_mj.cli import render as cli_render
    from neatnc_mj.cli import replay as cli_replay
    from neatnc_mj.cli import report as cli_report
    from neatnc_mj.cli import robustness as cli_robustness
    from neatnc_mj.cli import view as cli_view
    from neatnc_mj.cli import world as cli_world

    return [
        cli_mazes.register,
        cli_world.register,
        cli_evolve.register,
        cli_replay.register,
        cli_ppo.register,
        cli_render.register,
        cli_view.register,
        cli_experiment.register,
        cli_report.register,
        cli_maze.register,
        cli_evaluate.register,
        cli_robustness.register,
        cli_benchmark.register,
    ]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``neatnc``: user errors print one line and exit 2."""
    args = build_parser().parse_args(argv)
    warnings.formatwarning = _warning_line
    try:
        # `kill` (SIGTERM) stops a command as Ctrl-C does: atomic writes remove their temporary
        # files, a sweep logs its time
        with signals.sigterm_interrupts():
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
            if signals.terminated():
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
        if signals.terminated():  # a kill inside an import or a C extension: another error
            print(f"neatnc {args.command}: interrupted", file=sys.stderr)
            return 130
        raise
    return 0


def _warning_line(message, category, filename, lineno, line=None) -> str:  # noqa: ANN001
    """Warnings as one line that says what happened, not where in the code."""
    return f"neatnc: warning: {message}\n"


_DISK_ERRORS = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM}
_DISK_ERRORS |= {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ELOOP}
"""Errors of the disk, not of the program: one line, no traceback."""

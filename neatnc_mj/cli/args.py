"""What every ``neatnc`` command shares: the user-error class and the common options.

The command modules (``cli_*.py``) and ``cli.py`` (the parser and ``main``) import this module;
it imports none of them, so the command line has no import circle.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from neatnc_mj.core.errors import NeatncError


class UserError(NeatncError):
    """A problem with the user's input: printed as one line, exit status 2."""


def _cells_arg(text: str) -> str:
    from neatnc_mj.physics.sensing.border import canonical_cells

    try:
        return canonical_cells(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _range_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0:
        raise argparse.ArgumentTypeError(
            f"the radar range must be a distance > 0 (m), got {text!r}"
        )
    return value


def add_tensorboard_arg(s: argparse.ArgumentParser, what: str) -> None:
    """``--tensorboard DIR``: TensorBoard event files of ``what``."""
    s.add_argument(
        "--tensorboard",
        metavar="DIR",
        help=f"write TensorBoard event files ({what}) to DIR (needs the ppo extra)",
    )


def check_out_file(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
    """``path`` if a file can be written there, else a one-line ``UserError`` that says why:
    the wrong suffix, a folder, a symbolic link, under a regular file, or a name too long for
    the file system (the atomic write's temporary name included). Missing folders are fine:
    writes create them."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UserError(f"{flag} {p}: give a path ending in {' or '.join(suffixes)}")
    parts = [part for part in p.parts if part != "/"]
    if any(len(part.encode()) + TMP_EXTRA > 255 for part in parts) or len(str(p)) > 4000:
        raise UserError(f"{flag} {str(p)[:60]}...: a name too long for the file system")
    if p.is_symlink():
        raise UserError(f"{flag} {p}: is a symbolic link; give the path of a file itself")
    if p.is_dir():
        raise UserError(f"{flag} {p}: is a folder; give a file path ending in {suffixes[0]}")
    for up in p.parents:
        if up.exists() or up.is_symlink():
            if not up.is_dir():
                raise UserError(f"{flag} {p}: {up} is a file, not a folder")
            break
    return p


TMP_EXTRA = 24
"""What an atomic write adds to a name for its temporary file (``.NAME.XXXXXXXX.tmp.mp4``);
names are held to 255 bytes, the limit of Linux's file systems."""


def add_fitness_arg(s: argparse.ArgumentParser) -> None:
    """``--fitness paper|geodesic``: the displacement term of the fitness (PPO: of the reward)."""
    s.add_argument(
        "--fitness",
        choices=["paper", "geodesic"],
        default="paper",
        help="paper (the default): progress towards the goal in a straight line; geodesic: "
        "progress along the maze (not deceptive where the goal lies behind a wall)",
    )


def add_trust_arg(s: argparse.ArgumentParser) -> None:
    """``--trust-checkpoint``: read a resume file this user's key did not sign."""
    s.add_argument(
        "--trust-checkpoint",
        action="store_true",
        help="read checkpoint.pkl even if your key did not sign it (a pickle can run code: "
        "only for files you trust)",
    )


def add_sensing_args(
    s: argparse.ArgumentParser, *, cells: bool = True, radar: bool = True, motion: bool = True
) -> None:
    """The sensing options shared by the commands that run a robot."""
    from neatnc_mj.physics.sensing.border import DEFAULT_CELLS

    if cells:
        s.add_argument(
            "--cells",
            type=_cells_arg,
            default=DEFAULT_CELLS,
            help=f"border-cell model (NEAT-NC's input): spine, geometry, paper or rays, with "
            f"options as MODEL:key=value (default {DEFAULT_CELLS}; see README)",
        )
    if motion:
        s.add_argument(
            "--motion",
            choices=["physics", "kinematic"],
            default="physics",
            help="physics (MuJoCo, the default) or kinematic: the paper's 2D kinematics written "
            "into the robot's pose, a study factor (evolution only)",
        )
    if radar:
        s.add_argument(
            "--radar-range",
            type=_range_arg,
            default=1.0,
            help="range of the 8 radar rays in m (the baselines' input; default 1.0)",
        )


def _perturb_arg(text: str) -> str | None:
    from neatnc_mj.physics.perturb import PerturbError, parse_perturb

    try:
        p = parse_perturb(text)
    except PerturbError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return p.spec if p is not None else None


def add_perturb_arg(s: argparse.ArgumentParser, what: str) -> None:
    """``--perturb SPEC``: the one spelling of the perturbations (``neatnc_mj.physics.perturb``)."""
    from neatnc_mj.physics.perturb import PRESETS

    s.add_argument(
        "--perturb",
        type=_perturb_arg,
        default=None,
        metavar="SPEC",
        help=f"perturbations {what}: name=value or name=lo:hi (drawn per episode), comma "
        "separated, from flip, radar_noise, radar_dropout, heading_noise, wheel_noise, motor, "
        "delay, friction, mass, wheel_radius, mover_speed, timestep; or a preset "
        f"({', '.join(PRESETS)}); see docs/robustness.md (default: none, the nominal robot)",
    )

"""A finished run folder, read: its spec (older formats mapped here), its maze, and the checks
every family's reader shares.

Every command that reads a run someone made (``evaluate``, ``render``, ``view``, the study
scripts) loads it through ``neatnc_mj.algos.load_run``, which reads the spec here and hands the
folder to the driver of the algorithm that made it: evolution (``winner.json``, never the
pickles), PPO (``model.zip``, its pickled entries refused) or a classical controller
(``result.json``). Errors are one line.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.runs.runjson import read_run_json

if TYPE_CHECKING:  # the command line starts without importing mujoco
    from neatnc_mj.world.maze import Maze


class RunFolderError(NeatncError, ValueError):
    """A folder that is not a (finished) run, or whose files cannot be read."""


@dataclass
class RunInfo:
    """What ``evaluate``, ``render`` and ``view`` need of a run."""

    path: Path | None
    """The run folder (None for a classical controller asked for by name)."""
    spec: dict[str, Any]
    maze: Maze | None
    winner: dict[str, Any]


def read_spec(p: Path) -> tuple[str | None, dict[str, Any]]:
    """The algorithm and the spec of the run in ``p`` (``run.json``, older formats mapped)."""
    if not p.is_dir():
        raise RunFolderError(f"run folder {p} does not exist")
    if not (p / "run.json").is_file():
        raise RunFolderError(f"{p} is not a run folder (no run.json)")
    algo, spec, _ = read_run_json(p)
    return algo, {**spec, "algo": algo}


def maze_of(p: Path) -> Maze:
    """The maze a run was made in (``maze.json``)."""
    from neatnc_mj.world.maze import maze_from_dict

    try:
        data = json.loads((p / "maze.json").read_text())
    except (OSError, ValueError) as e:
        raise RunFolderError(f"{p}/maze.json cannot be read: {e}") from None
    return maze_from_dict(data, str(p / "maze.json"))


def require(p: Path, names: tuple[str, ...], what: str) -> None:
    """A one-line error naming the files of ``names`` that ``p`` lacks."""
    missing = [n for n in names if not (p / n).is_file()]
    if missing:
        raise RunFolderError(f"{p} is not a finished {what} (missing {', '.join(missing)})")


def fitness_of(p: Path, name: str, record: Any, key: str) -> float:
    """The fitness ``record`` (read from ``p/name``) stores under ``key``."""
    fit = record.get(key) if isinstance(record, dict) else None
    if isinstance(fit, bool) or not isinstance(fit, (int, float)):
        raise RunFolderError(f"{p}/{name} does not say the episode's fitness")
    return float(fit)


def read_json_or_none(path: Path) -> Any | None:
    """The JSON in ``path``; None if it is missing, a warning and None if it is unreadable."""
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        warnings.warn(f"{path}: skipped, not readable JSON ({e})", stacklevel=3)
        return None

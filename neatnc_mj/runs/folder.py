"""A finished run folder, read: its spec (older formats mapped here), its maze, and the checks
every family's reader shares.

Every command that reads a run someone made (``evaluate``, ``render``, ``view``, the study
scripts) loads it through ``neatnc_mj.algos.load_run``, which reads the spec here and hands the
folder to the driver of the algorithm that made it: evolution (``winner.json``, never the
pickles), PPO (``model.zip``, its pickled entries refused) or a classical controller
(``result.json``). Errors are one line.
"""

from __future__ import annotations

import contextlib
import json
import os
import warnings
from collections.abc import Iterator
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


class RunFolder:
    """A run's folder: the one place that names its files, reads the shared ones checked, and
    holds the folder's lock for whoever writes it (a new run, a resume)."""

    RUN, MAZE, MAZES, CURRICULUM, VALIDATION = (
        "run.json", "maze.json", "mazes.json", "curriculum.json", "validation.json",
    )  # fmt: skip
    CONFIG, STATS, RESULT, WINNER_JSON, WINNER_PKL = (
        "config.ini", "stats.json", "result.json", "winner.json", "winner.pkl",
    )  # fmt: skip
    CHECKPOINT, PPO_CHECKPOINT, PPO_PROGRESS, MODEL, FINAL_EPISODE = (
        "checkpoint.pkl", "checkpoint.zip", "checkpoint.json", "model.zip", "final_episode.json",
    )  # fmt: skip

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def file(self, name: str) -> Path:
        """The path of one of the folder's files (``RunFolder.STATS``, ...)."""
        if name not in NAMES:
            raise ValueError(f"{name!r} is not a run folder's file")
        return self.path / name

    run = property(lambda self: self.path / RunFolder.RUN, doc="``run.json``: the spec.")
    maze = property(lambda self: self.path / RunFolder.MAZE, doc="``maze.json``: the maze.")
    mazes = property(lambda self: self.path / RunFolder.MAZES, doc="The training set.")
    curriculum = property(lambda self: self.path / RunFolder.CURRICULUM, doc="Curriculum mazes.")
    validation = property(lambda self: self.path / RunFolder.VALIDATION, doc="Validation set.")
    config = property(lambda self: self.path / RunFolder.CONFIG, doc="The NEAT config.")
    stats = property(lambda self: self.path / RunFolder.STATS, doc="Per-generation records.")
    result = property(lambda self: self.path / RunFolder.RESULT, doc="The finished run.")
    winner_json = property(lambda self: self.path / RunFolder.WINNER_JSON, doc="The winner.")
    winner_pkl = property(lambda self: self.path / RunFolder.WINNER_PKL, doc="Its genome.")
    checkpoint = property(lambda self: self.path / RunFolder.CHECKPOINT, doc="Evolution state.")
    ppo_checkpoint = property(lambda self: self.path / RunFolder.PPO_CHECKPOINT, doc="PPO's.")
    ppo_progress = property(lambda self: self.path / RunFolder.PPO_PROGRESS, doc="Its curve.")
    model = property(lambda self: self.path / RunFolder.MODEL, doc="A trained policy.")
    final_episode = property(lambda self: self.path / RunFolder.FINAL_EPISODE, doc="Its episode.")

    def read_stats(self) -> list[dict[str, Any]]:
        """``stats.json``: one record (a JSON object) per generation, or a one-line error."""
        p = self.stats
        try:
            stats = json.loads(p.read_text())
        except FileNotFoundError:
            raise RunFolderError(f"{p} is missing: the run folder is incomplete") from None
        except (OSError, ValueError) as e:
            raise RunFolderError(f"{p} cannot be read: {' '.join(str(e).split())}") from None
        if not isinstance(stats, list) or not all(isinstance(g, dict) for g in stats):
            raise RunFolderError(f"{p} is not a list of per-generation records")
        return stats

    @contextlib.contextmanager
    def claim(self, error: type[Exception]) -> Iterator[None]:
        """Make the folder for a new run and hold its lock while the block runs; ``error`` (one
        line) if it cannot be used: a file, a dangling link, a folder with files, or one that
        another process is writing (checked under the lock, so two runs started together into
        one folder cannot both go on)."""
        from neatnc_mj.core.io import folder_lock

        out = self.path
        if out.is_symlink() and not out.exists():
            raise error(
                f"{out} is a link to {os.readlink(out)}, which does not exist: choose another --out"
            )
        if out.exists() and not out.is_dir():
            raise error(f"{out} is a file, not a run folder: choose another --out")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise error(f"cannot make run folder {out}: {e.strerror or e}") from None
        with folder_lock(out, f"{out} is being written by another run: choose another --out"):
            if any(out.iterdir()):
                raise error(
                    f"{out} already holds files (another run?): resume it with --resume "
                    f"{out}, or choose an empty --out"
                )
            yield

    @contextlib.contextmanager
    def lock(self, busy: str) -> Iterator[None]:
        """Hold the folder's lock (a resume), or ``FolderBusy(busy)`` if a run holds it."""
        from neatnc_mj.core.io import folder_lock

        with folder_lock(self.path, busy):
            yield


NAMES = tuple(v for k, v in vars(RunFolder).items() if k.isupper())
"""Every file a run folder can hold."""

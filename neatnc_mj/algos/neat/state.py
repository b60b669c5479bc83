"""An evolution run's own state: its generators (world, mazes, perturbations), the mover phases of
each generation, and the files of its folder read back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.neat.config import EvolveError
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.core.io import (
    UntrustedFile,
    read_signed_pickle,
)
from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.world.maze import Maze, draw_phases, maze_from_dict


def world_rng(seed: int) -> np.random.Generator:
    """The generator that draws a run's mover phases, one draw per generation."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x6E63]))


def perturb_rng(seed: int) -> np.random.Generator:
    """The generator of a perturbed run's episode seeds, one per episode (apart from the
    world's, so a run whose perturbations are all nominal is the nominal run, bit for bit)."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x7072]))


def maze_rng(seed: int) -> np.random.Generator:
    """The generator that draws a multi-maze run's mazes, one draw per generation."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x6D7A]))


def train_set(out: Path, name: str = RunFolder.MAZES) -> list[Maze]:
    """The training mazes of a multi-maze run folder (``mazes.json``; or its validation set,
    ``validation.json``)."""
    data = _read(out / name, "json")
    if not isinstance(data, list) or not data:
        raise EvolveError(f"{out / name} does not hold a list of mazes")
    return [maze_from_dict(d, f"{out / name}[{i}]") for i, d in enumerate(data)]


def generation_phases(seed: int, n_movers: int, generation: int) -> np.ndarray:
    """The mover phases that generation ``generation`` of a run with ``seed`` faced."""
    rng = world_rng(seed)
    for _ in range(generation):
        draw_phases(rng, n_movers)
    return draw_phases(rng, n_movers)


def _read(path: Path, kind: str, trust: bool = False) -> Any:
    """A run file's content (``json``, or ``pickle``: a checkpoint signed by this user's key, or
    any with ``trust``), or an ``EvolveError`` that names the file when it is missing, unsigned,
    truncated or corrupt."""
    try:
        if kind == "json":
            return json.loads(path.read_bytes())
        return read_signed_pickle(path, trust)
    except UntrustedFile:
        raise  # as it is: its message names the file and --trust-checkpoint
    except FileNotFoundError:
        raise EvolveError(f"{path} is missing: the run folder is incomplete") from None
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        why = " ".join(str(e).split()) or type(e).__name__
        raise EvolveError(f"{path} is unreadable (truncated or corrupt: {why})") from None


def _read_run(out: Path) -> tuple[RunSpec, Maze]:
    """The spec and the maze of the run in folder ``out``."""
    from neatnc_mj.runs.runjson import read_run_json

    files = RunFolder(out)
    _, stored, _ = read_run_json(out)
    try:
        spec = RunSpec(**stored)
    except TypeError as e:
        raise EvolveError(f"{files.run} does not describe a run ({e})") from None
    return spec, maze_from_dict(_read(files.maze, "json"), str(files.maze))

"""The versions a run was made with, and how they differ from this environment's."""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from neatnc_mj import __version__
from neatnc_mj.core.errors import NeatncError


def versions() -> dict[str, str]:
    """Versions of what produced a result."""
    return {
        "neatnc_mj": __version__,
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "neat-python": metadata.version("neat-python"),
        "numpy": np.__version__,
    }


def version_changes(recorded: Any) -> list[str]:
    """What differs between the versions a run recorded (``run.json``'s ``versions``) and the
    installed ones, as ``"mujoco 4.0.1 -> 4.1.0"`` (empty if nothing, or nothing recorded)."""
    if not isinstance(recorded, dict):
        return []
    now = versions()
    return [
        f"{k} {recorded[k]} -> {now[k]}"
        for k in ("mujoco", "numpy", "neat-python", "python", "neatnc_mj")
        if k in recorded and str(recorded[k]) != now[k]
    ]


def version_note(run: str | Path) -> str:
    """`` (versions differ from the run's: mujoco 4.0.1 -> 4.1.0, ...)`` where the run's recorded
    versions differ from the installed ones (they can round a run otherwise), else ``""``."""
    from neatnc_mj.runs.runjson import read_run_json

    try:
        recorded = read_run_json(Path(run))[2].get("versions")
    except NeatncError:
        return ""
    changes = version_changes(recorded)
    return f" (versions differ from the run's: {', '.join(changes)})" if changes else ""

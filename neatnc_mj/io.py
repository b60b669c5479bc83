"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import json
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON, atomically."""
    write_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_pickle(path: str | Path, obj: Any) -> None:
    """Pickle ``obj`` to ``path``, atomically."""
    write_atomic(path, pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


def new_run_folder(out: Path) -> str | None:
    """Create ``out`` for a new run; the reason it cannot be used if it already holds files."""
    if out.exists() and not out.is_dir():
        return f"{out} is a file, not a run folder: choose another --out"
    if out.exists() and any(out.iterdir()):
        return (
            f"{out} already holds files (another run?): resume it with --resume {out}, "
            "or choose an empty --out"
        )
    out.mkdir(parents=True, exist_ok=True)
    return None

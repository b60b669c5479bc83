"""The layout of ``run.json``, every run folder's description: written and read back here.

``{"algo": NAME, "spec": {...}, "versions": {...}}``: the algorithm (``neatnc_mj.algorithms``),
the options that define the run, and the versions that made it. Runs made before an option
existed were made with its value in ``OLD_SPEC_DEFAULTS``; every reader fills those in here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

OLD_SPEC_DEFAULTS = {"cells": "rays", "radar_range": 1.0}
"""What runs made before these options existed were made with (the ray fan, 1 m)."""


def write_run_json(out: Path, algo: str, spec: dict[str, Any], versions: dict[str, str]) -> None:
    """Write ``out/run.json``, the one layout of every algorithm's (atomically)."""
    from neatnc_mj.io import write_json

    write_json(out / "run.json", {"algo": algo, "spec": spec, "versions": versions})


def with_old_defaults(spec: dict[str, Any]) -> dict[str, Any]:
    """A stored spec with what older runs were made with filled in (``OLD_SPEC_DEFAULTS``)."""
    return {**OLD_SPEC_DEFAULTS, **spec}

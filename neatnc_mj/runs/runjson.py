"""The layout of ``run.json``, every run folder's description: written and read back here.

``{"algo": NAME, "spec": {...}, "versions": {...}}``: the algorithm (``neatnc_mj.algos.registry``),
the options that define the run, and the versions that made it. Runs made before an option
existed were made with its value in ``OLD_SPEC_DEFAULTS``; every reader fills those in here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from neatnc_mj.core.errors import NeatncError

OLD_SPEC_DEFAULTS = {"cells": "rays", "radar_range": 1.0}
"""What runs made before these options existed were made with (the ray fan, 1 m)."""


def write_run_json(out: Path, algo: str, spec: dict[str, Any], versions: dict[str, str]) -> None:
    """Write ``out/run.json``, the one layout of every algorithm's (atomically)."""
    from neatnc_mj.core.io import write_json

    write_json(out / "run.json", {"algo": algo, "spec": spec, "versions": versions})


def with_old_defaults(spec: dict[str, Any]) -> dict[str, Any]:
    """A stored spec with what older runs were made with filled in (``OLD_SPEC_DEFAULTS``)."""
    return {**OLD_SPEC_DEFAULTS, **spec}


class RunJsonError(NeatncError, ValueError):
    """A ``run.json`` that is missing, unreadable or not a run's description."""


def read_run_json(out: Path) -> tuple[str | None, dict[str, Any], dict[str, Any]]:
    """``out/run.json`` read: the algorithm it names (None in runs that predate the key and
    have none in their spec), the spec with older runs' defaults filled in, and the whole
    record (its ``versions`` too); a one-line ``RunJsonError`` otherwise."""
    p = Path(out) / "run.json"
    try:
        stored = json.loads(p.read_bytes())
    except FileNotFoundError:
        raise RunJsonError(f"{p} is missing: {out} is not a run folder") from None
    except (OSError, ValueError) as e:
        why = " ".join(str(e).split()) or type(e).__name__
        raise RunJsonError(f"{p} is unreadable (truncated or corrupt: {why})") from None
    except RecursionError:
        raise RunJsonError(f"{p} is nested too deeply to be a run's description") from None
    if not isinstance(stored, dict) or not isinstance(stored.get("spec"), dict):
        raise RunJsonError(f"{p} does not describe a run (no spec)")
    algo = stored.get("algo", stored["spec"].get("algo"))
    if stored["spec"].get("perturb") is not None:  # checked here, before anything runs with it
        from neatnc_mj.physics.perturb import parse_perturb

        try:
            parse_perturb(stored["spec"]["perturb"])
        except ValueError as e:
            raise RunJsonError(f"{p}: its perturb is not a perturbation spec ({e})") from None
    return algo if isinstance(algo, str) else None, with_old_defaults(stored["spec"]), stored

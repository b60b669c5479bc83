"""Copy a results folder of ``neatnc experiment`` without its checkpoints, to commit or share.

Keeps every row, ``results.csv``, ``experiment.json`` and each run's records (``stats.json``,
``checkpoint.json`` with PPO's episode returns, ``result.json``, ``run.json``, the winner's
``winner.json`` or the PPO model), so ``neatnc report``, ``neatnc replay`` and ``neatnc render``
work on the copy; drops the resume state (``checkpoint.pkl``; PPO's older ``checkpoint.zip``),
every pickle (``winner.pkl``: nothing reads it from a shared folder) and the sweep lock. Runs
that have no row yet (unfinished) are left out; files already in the destination are replaced.
PPO models are about 0.45 MB each: ``--models best`` keeps only those of the best run of each
algorithm and maze (the ones ``neatnc report --videos`` renders).

    python scripts/export_results.py runs/paper-grid docs/experiment/results --models best
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

DROP = {"checkpoint.pkl", "checkpoint.zip", "winner.pkl", ".lock"}
"""Resume state and pickles: a shared folder's winners are read from ``winner.json``."""


def export(src: Path, dst: Path, models: str = "all") -> tuple[int, int]:
    """Copy ``src`` into ``dst`` (PPO models: ``all`` or the ``best`` runs'); return (rows,
    bytes) copied."""
    from neatnc_mj.report import best_runs

    if not (src / "rows").is_dir():
        raise SystemExit(f"export_results: {src} has no rows/: give a `neatnc experiment` folder")
    dst.mkdir(parents=True, exist_ok=True)
    n_bytes = 0
    for name in ("experiment.json", "results.csv"):
        if (src / name).is_file():
            shutil.copy2(src / name, dst / name)
            n_bytes += (src / name).stat().st_size
    rows = sorted((src / "rows").glob("*.json"))
    best = {r["key"] for r in best_runs([json.loads(p.read_text()) for p in rows])}
    (dst / "rows").mkdir(exist_ok=True)
    for row in rows:
        shutil.copy2(row, dst / "rows" / row.name)
        run = src / "runs" / row.stem
        if not run.is_dir():
            continue
        (dst / "runs" / row.stem).mkdir(parents=True, exist_ok=True)
        for f in run.iterdir():
            if f.name == "model.zip" and models == "best" and row.stem not in best:
                (dst / "runs" / row.stem / f.name).unlink(missing_ok=True)
                continue
            if f.is_file() and f.name not in DROP:
                shutil.copy2(f, dst / "runs" / row.stem / f.name)
                n_bytes += f.stat().st_size
    return len(rows), n_bytes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("src", type=Path, help="results folder of `neatnc experiment`")
    p.add_argument("dst", type=Path, help="where the copy goes (created or updated)")
    p.add_argument("--models", choices=("all", "best"), default="all", help="PPO models to keep")
    args = p.parse_args()
    n, size = export(args.src, args.dst, args.models)
    print(f"exported {n} rows and their runs to {args.dst} ({size / 1e6:.1f} MB)", file=sys.stderr)


if __name__ == "__main__":
    main()

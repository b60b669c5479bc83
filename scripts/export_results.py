"""Copy a results folder of ``neatnc experiment`` without its checkpoints, to commit or share.

Keeps every row, ``results.csv``, ``experiment.json`` and each run's records (``stats.json``,
``checkpoint.json`` with PPO's episode returns, ``result.json``, ``run.json``, the winner or
model), so ``neatnc report``, ``neatnc replay`` and ``neatnc render`` work on the copy; drops the
resume state (NEAT's ``checkpoint.pkl``, PPO's ``checkpoint.zip``) and the sweep lock. Runs
that have no row yet (unfinished) are left out; files already in the destination are replaced.

    python scripts/export_results.py runs/paper-grid docs/experiment/results
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

DROP = {"checkpoint.pkl", "checkpoint.zip", ".lock"}


def export(src: Path, dst: Path) -> tuple[int, int]:
    """Copy ``src`` into ``dst``; return (rows, bytes) copied."""
    if not (src / "rows").is_dir():
        raise SystemExit(f"export_results: {src} has no rows/: give a `neatnc experiment` folder")
    dst.mkdir(parents=True, exist_ok=True)
    n_bytes = 0
    for name in ("experiment.json", "results.csv"):
        if (src / name).is_file():
            shutil.copy2(src / name, dst / name)
            n_bytes += (src / name).stat().st_size
    rows = sorted((src / "rows").glob("*.json"))
    (dst / "rows").mkdir(exist_ok=True)
    for row in rows:
        shutil.copy2(row, dst / "rows" / row.name)
        run = src / "runs" / row.stem
        if not run.is_dir():
            continue
        (dst / "runs" / row.stem).mkdir(parents=True, exist_ok=True)
        for f in run.iterdir():
            if f.is_file() and f.name not in DROP:
                shutil.copy2(f, dst / "runs" / row.stem / f.name)
                n_bytes += f.stat().st_size
    return len(rows), n_bytes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("src", type=Path, help="results folder of `neatnc experiment`")
    p.add_argument("dst", type=Path, help="where the copy goes (created or updated)")
    args = p.parse_args()
    n, size = export(args.src, args.dst)
    print(f"exported {n} rows and their runs to {args.dst} ({size / 1e6:.1f} MB)", file=sys.stderr)


if __name__ == "__main__":
    main()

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
import sys
import warnings
import zipfile
from pathlib import Path

DROP = {"checkpoint.pkl", "checkpoint.zip", "winner.pkl", ".lock"}
"""Resume state and pickles: a shared folder's winners are read from ``winner.json``."""


def _copy(src: Path, dst: Path, data: bytes | None = None) -> int:
    """Copy ``src`` (or write ``data``) to ``dst`` atomically: a kill leaves the old file or the
    new one, never a truncated one. The bytes written."""
    from neatnc_mj.core.io import write_atomic

    body = src.read_bytes() if data is None else data
    write_atomic(dst, body)
    return len(body)


def export(src: Path, dst: Path, models: str = "all") -> tuple[int, int]:
    """Copy ``src`` into ``dst`` (PPO models: ``all`` or the ``best`` runs'); return (rows,
    bytes) copied. Rows that ``neatnc report`` skips (bad names or types) are skipped here too,
    with the same warning; PPO models lose their pickled bytes (``ppo.strip_pickles``)."""
    from neatnc_mj.studies.report import best_runs, load_rows

    if not (src / "rows").is_dir():
        raise SystemExit(f"export_results: {src} has no rows/: give a `neatnc experiment` folder")
    dst.mkdir(parents=True, exist_ok=True)
    n_bytes = 0
    for name in ("experiment.json", "results.csv"):
        if (src / name).is_file():
            n_bytes += _copy(src / name, dst / name)
    rows = load_rows(src)
    best = {r["key"] for r in best_runs(rows)}
    (dst / "rows").mkdir(exist_ok=True)
    for row in rows:
        key = row["key"]
        n_bytes += _copy(src / "rows" / f"{key}.json", dst / "rows" / f"{key}.json")
        run = src / "runs" / key
        if not run.is_dir() or run.is_symlink():
            continue
        (dst / "runs" / key).mkdir(parents=True, exist_ok=True)
        for f in run.iterdir():
            target = dst / "runs" / key / f.name
            if f.name == "model.zip" and models == "best" and key not in best:
                target.unlink(missing_ok=True)
                continue
            if f.is_symlink() or not f.is_file() or f.name in DROP:
                continue
            if f.name == "model.zip":
                from neatnc_mj.algos.ppo.policy import strip_pickles

                try:
                    data = strip_pickles(f.read_bytes())
                except (ValueError, KeyError, zipfile.BadZipFile) as e:
                    warnings.warn(
                        f"{f}: not exported, not a model of this program ({e})", stacklevel=1
                    )
                    continue
                n_bytes += _copy(f, target, data)
            else:
                n_bytes += _copy(f, target)
    return len(rows), n_bytes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("src", type=Path, help="results folder of `neatnc experiment`")
    p.add_argument("dst", type=Path, help="where the copy goes (created or updated)")
    p.add_argument("--models", choices=("all", "best"), default="all", help="PPO models to keep")
    args = p.parse_args()
    import neatnc_mj.algos.ppo.train  # noqa: F401
    import neatnc_mj.core.io  # noqa: F401  (imported before a kill can land inside an import)
    import neatnc_mj.studies.report  # noqa: F401
    from neatnc_mj.core.signals import sigterm_interrupts

    try:
        with sigterm_interrupts():  # `kill` ends it as Ctrl-C: no temporary files
            n, size = export(args.src, args.dst, args.models)
    except KeyboardInterrupt:
        print("export_results: interrupted; every file copied so far is whole", file=sys.stderr)
        sys.exit(130)
    print(f"exported {n} rows and their runs to {args.dst} ({size / 1e6:.1f} MB)", file=sys.stderr)


if __name__ == "__main__":
    main()

"""scripts/export_results.py: a results folder copied without checkpoints, best models only."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "export_results.py"
PPO_RUN = ROOT / "docs" / "experiment" / "results" / "runs" / "ppo-smaze-s10"


def _row(root: Path, key: str, algo: str, fitness: float) -> None:
    row = {"key": key, "algo": algo, "maze": "smaze", "seed": 0, "fitness": fitness}
    (root / "rows").mkdir(parents=True, exist_ok=True)
    (root / "rows" / f"{key}.json").write_text(json.dumps(row))


def test_export_drops_checkpoints_and_keeps_the_best_model(tmp_path: Path) -> None:
    src, dst = tmp_path / "src", tmp_path / "dst"
    for key, algo, fit in (("ppo-smaze-s0", "ppo", 10.0), ("ppo-smaze-s1", "ppo", 20.0)):
        _row(src, key, algo, fit)
        run = src / "runs" / key
        run.mkdir(parents=True)
        for name in ("checkpoint.zip", "checkpoint.json", "result.json"):
            (run / name).write_text(name)
        (run / "model.zip").write_bytes((PPO_RUN / "model.zip").read_bytes())
    _row(src, "neat-smaze-s0", "neat", 5.0)
    (src / "runs/neat-smaze-s0").mkdir()
    for name in ("checkpoint.pkl", "stats.json", "winner.pkl", "winner.json"):
        (src / "runs/neat-smaze-s0" / name).write_text(name)
    (src / "runs/neat-smaze-s1").mkdir()  # unfinished: no row
    (src / "runs/neat-smaze-s1/checkpoint.pkl").write_text("x")
    (src / "experiment.json").write_text("{}")
    (src / ".lock").write_text("")
    # a model left in the destination by an earlier export of a run no longer the best
    (dst / "runs/ppo-smaze-s0").mkdir(parents=True)
    (dst / "runs/ppo-smaze-s0/model.zip").write_text("old")

    cmd = [sys.executable, str(SCRIPT), str(src), str(dst), "--models", "best"]
    subprocess.run(cmd, check=True, capture_output=True)
    files = sorted(p.relative_to(dst).as_posix() for p in dst.rglob("*") if p.is_file())
    assert files == [
        "experiment.json",
        "rows/neat-smaze-s0.json",
        "rows/ppo-smaze-s0.json",
        "rows/ppo-smaze-s1.json",
        "runs/neat-smaze-s0/stats.json",
        "runs/neat-smaze-s0/winner.json",  # no pickle: a shared folder's winner is its JSON
        "runs/ppo-smaze-s0/checkpoint.json",
        "runs/ppo-smaze-s0/result.json",
        "runs/ppo-smaze-s1/checkpoint.json",
        "runs/ppo-smaze-s1/model.zip",
        "runs/ppo-smaze-s1/result.json",
    ]
    with zipfile.ZipFile(dst / "runs/ppo-smaze-s1/model.zip") as z:
        assert b":serialized:" not in z.read("data")  # no pickled bytes are shared


def test_the_exported_model_loads_and_acts_as_the_original(tmp_path: Path) -> None:
    import numpy as np
    import pytest

    pytest.importorskip("stable_baselines3")
    from neatnc_mj.algos.ppo.policy import load_model, predict_actions, strip_pickles

    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_bytes((PPO_RUN / "run.json").read_bytes())
    (run / "model.zip").write_bytes(strip_pickles((PPO_RUN / "model.zip").read_bytes()))
    obs = np.random.default_rng(0).uniform(0, 1, (50, 8)).astype(np.float32)
    a, b = (predict_actions(load_model(r), obs) for r in (PPO_RUN, run))
    assert a.tobytes() == b.tobytes() and np.ptp(a) > 0


def test_export_skips_the_rows_report_skips(tmp_path: Path) -> None:
    src, dst = tmp_path / "src", tmp_path / "dst"
    _row(src, "neat-smaze-s0", "neat", 5.0)
    (src / "rows" / "bad.json").write_text(
        json.dumps({"key": "../../../X", "algo": "neat", "maze": "smaze"})
    )
    (src / "rows" / "worse.json").write_text(json.dumps({"algo": "neat", "maze": "a/../../X"}))
    done = subprocess.run(
        [sys.executable, str(SCRIPT), str(src), str(dst)], capture_output=True, text=True
    )
    assert done.returncode == 0
    assert "bad.json: skipped" in done.stderr and "worse.json: skipped" in done.stderr
    assert sorted(p.name for p in (dst / "rows").iterdir()) == ["neat-smaze-s0.json"]


def test_export_refuses_a_folder_without_rows(tmp_path: Path) -> None:
    cmd = [sys.executable, str(SCRIPT), str(tmp_path), str(tmp_path / "dst")]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode != 0 and "has no rows/" in done.stderr
    assert not (tmp_path / "dst").exists()

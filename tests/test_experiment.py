"""Sweeps: keyed rows, a killed and restarted sweep, worker deaths, the Ray backend, bad input."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from neatnc_mj.cli.main import main
from neatnc_mj.studies.experiment import (
    Budget,
    ExperimentError,
    Job,
    Results,
    plan,
    run_experiment,
    run_job,
)

TINY = Budget(generations=2, pop=6, steps=64)


def crash_once(job: Job, root: str) -> dict:
    """A runner whose worker process dies the first time it sees a job."""
    marker = Path(root) / f"crashed-{job.key}"
    if not marker.exists():
        marker.touch()
        os._exit(1)
    return run_job(job, root)


def csv_keys(root: Path) -> list[str]:
    with open(root / "results.csv") as f:
        return [r["key"] for r in csv.DictReader(f)]


def test_plan_is_seed_major_and_keyed() -> None:
    jobs = plan(["smaze", "3"], ["neat-nc", "ppo"], 2, TINY, first_seed=5)
    assert [j.key for j in jobs] == [
        "neat-nc-smaze-s5",
        "ppo-smaze-s5",
        "neat-nc-zigzag-s5",
        "ppo-zigzag-s5",
        "neat-nc-smaze-s6",
        "ppo-smaze-s6",
        "neat-nc-zigzag-s6",
        "ppo-zigzag-s6",
    ]
    assert jobs[0].budget.of("neat-nc") == {"generations": 2, "pop": 6, "cells": "spine"}
    assert jobs[1].budget.of("ppo") == {"steps": 64, "envs": 1, "radar_range": 1.0}


def test_rows_match_the_runs_and_a_second_sweep_skips_them(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat-nc", "neat"], 1, TINY)
    prog = run_experiment(jobs, tmp_path, n_jobs=2)
    assert (prog.done, prog.failed, prog.skipped) == (2, 0, 0)
    for job in jobs:
        row = json.loads((tmp_path / "rows" / f"{job.key}.json").read_text())
        result = json.loads((tmp_path / "runs" / job.key / "result.json").read_text())
        assert row["fitness"] == result["best_fitness"]
        assert row["path_length"] == result["path_length"]
        assert row["success"] == result["success"]
        assert row["generations"] == 2
    mtimes = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "rows").iterdir()}
    again = run_experiment(jobs, tmp_path, n_jobs=2)
    assert (again.done, again.skipped) == (0, 2)
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "rows").iterdir()} == mtimes
    assert sorted(csv_keys(tmp_path)) == sorted(j.key for j in jobs)
    # the first sweep's wall-clock time is logged; the second ran nothing and logs nothing
    (sweep,) = json.loads((tmp_path / "experiment.json").read_text())["sweeps"]
    assert (sweep["finished"], sweep["failed"], sweep["jobs"]) == (2, 0, 2)
    assert sweep["interrupted"] is False and 0 < sweep["wall_s"] < 600


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_killed_sweep_restarts_with_one_row_per_job(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = ["--mazes", "smaze", "--algos", "neat-nc,neat", "--runs", "2"]
    args += ["--generations", "2", "--pop", "6", "--jobs", "1", "--quiet", "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "neatnc_mj", "experiment", *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    rows = out / "rows"
    deadline = time.monotonic() + 120
    while not (rows.is_dir() and any(rows.glob("*.json"))) and time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be killed"
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = {p.name: p.stat().st_mtime_ns for p in rows.glob("*.json")}
    assert 1 <= len(first) < 4, "kill the sweep while jobs are left"
    assert main(["experiment", *args]) == 0
    keys = sorted(p.stem for p in rows.iterdir())
    want = sorted(j.key for j in plan(["smaze"], ["neat-nc", "neat"], 2, Budget(2, 6)))
    assert keys == want  # exactly one row per job, no temporary files left
    assert sorted(csv_keys(out)) == want
    assert {n: (rows / n).stat().st_mtime_ns for n in first} == first  # not run twice
    # the interrupted runs resumed to exactly what an uninterrupted sweep gives
    clean = tmp_path / "clean"
    assert main(["experiment", *args[:-1], str(clean)]) == 0
    for key in want:
        a = json.loads((rows / f"{key}.json").read_text())
        b = json.loads((clean / "rows" / f"{key}.json").read_text())
        assert (a["fitness"], a["path_length"], a["success"]) == (
            b["fitness"],
            b["path_length"],
            b["success"],
        )


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_terminated_sweep_logs_its_time_and_resumes(tmp_path: Path) -> None:
    args = ["--mazes", "smaze", "--algos", "neat-nc", "--runs", "3", "--generations", "2"]
    args += ["--pop", "6", "--jobs", "1", "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "neatnc_mj", "experiment", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    rows = tmp_path / "rows"
    deadline = time.monotonic() + 120
    while not (rows.is_dir() and any(rows.glob("*.json"))) and time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)  # `kill PID`: the coordinating process only
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "neatnc experiment: interrupted"
    (sweep,) = json.loads((tmp_path / "experiment.json").read_text())["sweeps"]
    assert sweep["interrupted"] is True and 1 <= sweep["finished"] < 3
    assert main(["experiment", *args]) == 0
    assert len(list(rows.glob("*.json"))) == 3
    sweeps = json.loads((tmp_path / "experiment.json").read_text())["sweeps"]
    assert [s["interrupted"] for s in sweeps] == [True, False]
    assert sum(s["finished"] for s in sweeps) == 3


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_local_worker_death_is_retried(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat"], 2, TINY)
    prog = run_experiment(jobs, tmp_path, n_jobs=1, retries=2, runner=crash_once)
    assert (prog.done, prog.failed) == (2, 0)
    assert sorted(Results(tmp_path).done()) == sorted(j.key for j in jobs)


def test_local_worker_death_without_retries_fails_the_job(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat"], 1, TINY)
    prog = run_experiment(jobs, tmp_path, n_jobs=1, retries=0, runner=crash_once)
    assert (prog.done, prog.failed) == (0, 1)
    assert "died" in (tmp_path / "failed" / f"{jobs[0].key}.txt").read_text()
    again = run_experiment(jobs, tmp_path, n_jobs=1, retries=0, runner=crash_once)
    assert (again.done, again.failed) == (1, 0)  # started again, the failed job runs
    assert not (tmp_path / "failed" / f"{jobs[0].key}.txt").exists()


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_ray_backend_runs_a_tiny_grid_on_a_local_instance(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers need crash_once
    jobs = plan(["smaze"], ["neat-nc", "neat"], 1, TINY)
    # every job's first worker dies; Ray retries it on a fresh worker
    prog = run_experiment(jobs, tmp_path, backend="ray", n_jobs=2, retries=1, runner=crash_once)
    assert (prog.done, prog.failed) == (2, 0)
    assert all((tmp_path / f"crashed-{j.key}").exists() for j in jobs)
    assert not ray.is_initialized()  # the instance it started is shut down
    local = tmp_path / "local"
    run_experiment(jobs, local, n_jobs=1)
    for job in jobs:
        a = json.loads((tmp_path / "rows" / f"{job.key}.json").read_text())
        b = json.loads((local / "rows" / f"{job.key}.json").read_text())
        assert a["fitness"] == b["fitness"]  # the same run, whichever backend ran it


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algos", "neat-nc,dqn"], "unknown algorithm 'dqn'"),
        (["--mazes", "smaze,nowhere"], "nowhere"),
        (["--runs", "0"], "--runs must be at least 1"),
        (["--pop", "1"], "--pop must be at least 2"),
        (["--algos", "neat,neat"], "must not repeat"),
        (["--jobs", "0"], "--jobs must be at least 1"),
        (["--address", "auto"], "--address is for --backend ray"),
    ],
)
def test_bad_sweeps_get_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    base = ["experiment", "--mazes", "smaze", "--algos", "neat", "--runs", "1"]
    assert main([*base, "--generations", "1", "--pop", "4", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "rows").exists()


def test_a_folder_keeps_its_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["experiment", "--mazes", "smaze", "--algos", "neat", "--runs", "1", "--pop", "4"]
    assert main([*base, "--generations", "1", "--out", str(tmp_path), "--quiet"]) == 0
    capsys.readouterr()
    assert main([*base, "--generations", "2", "--out", str(tmp_path)]) == 2
    assert "pass --generations 1 --pop 4" in capsys.readouterr().err


def test_one_sweep_at_a_time_in_a_folder(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat"], 1, TINY)
    with Results(tmp_path).lock(), pytest.raises(ExperimentError, match="another sweep"):
        run_experiment(jobs, tmp_path, n_jobs=1)


def crash_seed_0(job: Job, root: str) -> dict:
    """A runner whose worker process dies every time it runs seed 0."""
    if job.seed == 0:
        os._exit(1)
    return run_job(job, root)


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_one_job_that_keeps_crashing_takes_only_its_own_retries(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat"], 4, TINY)
    prog = run_experiment(jobs, tmp_path, n_jobs=2, retries=1, runner=crash_seed_0)
    assert (prog.done, prog.failed) == (3, 1)
    assert sorted(Results(tmp_path).done()) == [f"neat-smaze-s{s}" for s in (1, 2, 3)]
    assert "died 2 times" in (tmp_path / "failed" / "neat-smaze-s0.txt").read_text()


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                status = (d / "status").read_text()
            except OSError:
                continue
            if f"\nPPid:\t{pid}\n" in status:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        return "\nState:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="needs Linux's /proc")
def test_sigterm_stops_a_sweep_in_seconds_and_leaves_no_worker(tmp_path: Path) -> None:
    args = ["--mazes", "zigzag", "--algos", "neat-nc", "--runs", "2", "--generations", "10"]
    args += ["--pop", "30", "--jobs", "2", "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "neatnc_mj", "experiment", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob("runs/*/checkpoint.pkl")) and time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the sweep has no worker processes to stop"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert time.monotonic() - t0 < 10
    while [w for w in workers if _alive(w)] and time.monotonic() - t0 < 10:
        time.sleep(0.1)  # a process being reaped is gone a moment later
    assert not [w for w in workers if _alive(w)], "a worker is still running"
